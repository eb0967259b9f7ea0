"""Quantities of a converged full-engulfment state (MODEL.md, "Quantities reported").

Definitions
-----------
- ``equatorial_semiaxis_um`` a, ``polar_semiaxis_um`` c: from the extents of
  the nucleus's deformed outer surface, a = max r, c = (z_max - z_min) / 2.
  The default aspect ratio c/a uses the extents because they are what a
  microscope measures of a nucleus (its length and width) and need no model of
  the shape; a least-squares ellipse fit (r/a)^2 + ((z - z0)/c)^2 = 1 to the
  outer nodes is reported beside them (``*_fit_um``), so a user sees how far
  the shape is from an ellipse.
- actin wall thickness at a point of the tube's inner surface: the distance
  along the inner surface's normal (into the wall) to the deformed outer
  surface. ``actin_thickness_at_contact_nm`` is its minimum over the contact
  region (tube nodes with positive contact pressure),
  ``actin_thickness_at_base_nm`` its value at the base.
- energies: the bodies' strain energies (fJ), relative to their true
  stress-free states; the contact penalty's energy is reported apart.
- ``nucleus_area_ratio``: deformed / initial area of the outer surface.
- ``nucleus_holding_force_nN``: the axial force of the support that holds
  the nucleus (the multiplier of its mean-axial-position constraint), +z.
- ``base_reaction_nN``: the axial reaction of the bead on the tube's base,
  the sum of the internal nodal forces there (= int sigma_zz dA by virtual
  work), +z. Global equilibrium: base_reaction + holding_force = 0.
- ``indirect_force_nN``: the paper's indirect estimate of the polymerisation
  force, the axial component of the contact force on the tube summed over the
  base-side half of the nucleus (points beyond its centre), nN.
- ``max_penetration_nm``: the largest overlap of the surfaces left by the
  augmented-Lagrangian contact (below ``contact.penetration_tolerance_nm``),
  over both contact passes.
- ``nucleus_cap_inversion_um``: how far a pole of the outer surface lies
  inside the surface's axial extreme: 0 for convex caps; more than the shell's
  thickness means a cap has buckled inwards, and c (from the extents) then
  measures the shoulders, not the poles.
- the interior (:mod:`nucdeform.mechanics.interior`): ``nucleus_volume_ratio``,
  the deformed over the initial volume of the cavity the shell's inner surface
  encloses (for every interior, the empty one included);
  ``interior_pressure_kPa``, the pressure the interior exerts on the shell
  (> 0 compressed; 0 for the empty shell): the fluid's p, or for a solid core the
  uniform pressure that best fits its forces on the shell; ``energy_core_fJ``, the
  core's strain energy or the fluid's stored energy U (0 empty), part of
  ``energy_total_fJ``.
"""

from __future__ import annotations

import math

import numpy as np

from ..mechanics.contact import contact_force_nN, tributary_areas
from ..mechanics.geometry import BodyMesh, node_dofs
from ..mechanics.interior import core_pressure_kPa
from ..mechanics.loads import EnclosedVolume
from .engulfment import HOLD, EngulfmentModel, cap_inversion_um

# the quantities of :func:`shell_shape` that are reported as they are
SHAPE_QUANTITIES = (
    "equatorial_semiaxis_um",
    "polar_semiaxis_um",
    "aspect_ratio",
    "equatorial_semiaxis_fit_um",
    "polar_semiaxis_fit_um",
    "aspect_ratio_fit",
)

__all__ = [
    "analyse",
    "analyse_state",
    "interior_state",
    "ellipse_fit",
    "wall_thickness",
    "contact_profile",
    "shell_shape",
    "tube_wall",
    "indirect_force_nN",
    "max_penetration_nm",
]


def ellipse_fit(points_rz: np.ndarray) -> tuple[float, float, float]:
    """Least-squares ellipse (r/a)^2 + ((z - z0)/c)^2 = 1 through points of a meridian.

    Linear in (A, B, D): A r^2 + B z^2 + D z = 1, then z0 = -D / (2B),
    a^2 = (1 + B z0^2) / A, c^2 = (1 + B z0^2) / B.

    Parameters
    ----------
    points_rz : (n, 2) array
        Points (r, z) in um, e.g. the deformed outer nodes of the shell.

    Returns
    -------
    a, c, z0 : float
        The semiaxes and the centre's z, um.

    Examples
    --------
    >>> theta = np.linspace(0.0, np.pi, 50)
    >>> a, c, z0 = ellipse_fit(np.stack([1.5 * np.sin(theta), 6.0 - 3.0 * np.cos(theta)], axis=1))
    >>> round(a, 6), round(c, 6), round(z0, 6)
    (1.5, 3.0, 6.0)
    """
    r, z = points_rz[:, 0], points_rz[:, 1]
    zc = z.mean()
    zs = z - zc
    M = np.stack([r**2, zs**2, zs], axis=1)
    A, B, D = np.linalg.lstsq(M, np.ones_like(r), rcond=None)[0]
    z0 = -D / (2 * B)
    k = 1 + B * z0**2
    return float(np.sqrt(k / A)), float(np.sqrt(k / B)), float(z0 + zc)


def wall_thickness(inner_rz: np.ndarray, outer_rz: np.ndarray) -> np.ndarray:
    """Thickness (um) at each inner-surface node, along the inner surface's normal.

    The normal at a node is rot90 of the chain's central-difference tangent,
    pointing into the wall (+r for a straight tube); the thickness is the
    distance along it to the first crossing of the outer chain (straight
    segments between its nodes); NaN where the normal crosses nothing.

    Parameters
    ----------
    inner_rz, outer_rz : (n, 2) and (m, 2) arrays
        The deformed inner and outer node chains (r, z), um, ordered along +z.

    Returns
    -------
    (n,) array
        The thickness at each inner node, um.

    Examples
    --------
    >>> z = np.linspace(0.0, 2.0, 5)
    >>> inner = np.stack([np.full(5, 1.0), z], axis=1)
    >>> outer = np.stack([np.full(5, 1.75), z], axis=1)
    >>> wall_thickness(inner, outer).round(6).tolist()
    [0.75, 0.75, 0.75, 0.75, 0.75]
    """
    tangent = np.gradient(inner_rz, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)  # (t_z, -t_r): +r for t = +z
    q1, q2 = outer_rz[:-1], outer_rz[1:]
    d = q2 - q1
    out = np.full(len(inner_rz), np.nan)
    for i, (p, n) in enumerate(zip(inner_rz, normal)):
        # p + s n = q1 + tau d  ->  [n, -d] [s, tau]^T = q1 - p
        det = n[0] * (-d[:, 1]) - n[1] * (-d[:, 0])
        rhs = q1 - p
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (rhs[:, 0] * (-d[:, 1]) - rhs[:, 1] * (-d[:, 0])) / det
            tau = (n[0] * rhs[:, 1] - n[1] * rhs[:, 0]) / det
        ok = (np.abs(det) > 1e-14) & (tau >= -1e-9) & (tau <= 1 + 1e-9) & (s > 0)
        if np.any(ok):
            out[i] = s[ok].min()
    return out


def _tube_contact_forces(model: EngulfmentModel, x: np.ndarray):
    """The closest points of the tube's contact nodes on the nucleus, and the total
    contact force on those nodes over every pass, (s, 2) in (r, z), nN."""
    contact = model.contact
    u_nucleus, u_actin = (x[model.assembly.slice(body)] for body in (model.nucleus, model.actin))
    force = BodyMesh.to_rz(contact_force_nN(model.contacts, model.assembly, x, model.actin))[contact.slave_nodes]
    return contact.node_state(u_actin, u_nucleus), force


def contact_profile(model: EngulfmentModel, x: np.ndarray, forces=None) -> dict[str, np.ndarray]:
    """Contact pressure along the tube's inner surface: deformed z, r (um), pressure (kPa).

    The pressure at a tube node is the normal component of the total contact
    force on it (every pass, :func:`nucdeform.mechanics.contact.contact_force_nN`), along
    the nucleus's outward normal at the node's closest point, over the node's
    *deformed* tributary area. ``in_contact`` marks the nodes that carry a
    compressive force and touch the nucleus (gap within the contact tolerance).
    ``forces``: :func:`_tube_contact_forces` of this state, when already computed.
    """
    contact = model.contact
    projection, force = _tube_contact_forces(model, x) if forces is None else forces
    normal_force = np.sum(force * projection.normal, axis=1)
    deformed = model.actin.deformed_points_rz(x[model.assembly.slice(model.actin)])
    area_def = tributary_areas(deformed, contact.slave_edges)[contact.slave_nodes]
    touching = projection.gap <= 1e-3 * model.parameters.contact.penetration_tolerance_nm + contact.delta
    points = deformed[contact.slave_nodes]
    return {
        "z_um": points[:, 1],
        "r_um": points[:, 0],
        "pressure_kPa": normal_force / area_def,
        "force_nN": normal_force,
        "in_contact": (normal_force > 0) & touching,
    }


def max_penetration_nm(model: EngulfmentModel, x: np.ndarray) -> float:
    """The largest overlap of the two surfaces over every contact pass (nm)."""
    return 1e3 * max(c.penetration_um(*model.assembly.term_states(c, x)) for c in model.contacts)


def shell_shape(body, u: np.ndarray) -> dict[str, float]:
    """The shape of a deformed shell: a = max r and c = (z_max - z_min) / 2 of its
    outer surface, c/a, the ellipse fit's semiaxes and c/a, the outer area over the
    initial one, and the centre's z (um), keyed by their quantity names."""
    mesh = body.mesh
    deformed = body.deformed_points_rz(u)
    outer = deformed[mesh.boundary_nodes("outer")]
    a = float(outer[:, 0].max())
    c = float(0.5 * (outer[:, 1].max() - outer[:, 1].min()))
    a_fit, c_fit, _ = ellipse_fit(outer)
    edges = mesh.boundaries["outer"].edges
    area_ratio = float(tributary_areas(deformed, edges).sum() / tributary_areas(mesh.points_rz, edges).sum())
    return {
        "equatorial_semiaxis_um": a,
        "polar_semiaxis_um": c,
        "aspect_ratio": c / a,
        "equatorial_semiaxis_fit_um": a_fit,
        "polar_semiaxis_fit_um": c_fit,
        "aspect_ratio_fit": c_fit / a_fit,
        "nucleus_area_ratio": area_ratio,
        "nucleus_centre_z_um": float(0.5 * (outer[:, 1].max() + outer[:, 1].min())),
    }


def indirect_force_nN(z_centre_um: float, z_um: np.ndarray, axial_force_nN: np.ndarray) -> float:
    """The paper's indirect estimate of the polymerisation force, nN (+z).

    f_ind = sum of the axial contact forces on the tube's contact nodes whose
    deformed height lies beyond the nucleus's centre (the base-side half).

    Parameters
    ----------
    z_centre_um : float
        The nucleus's centre, um.
    z_um, axial_force_nN : (s,) arrays
        The contact nodes' deformed heights (um) and the axial contact force on each (nN).

    Examples
    --------
    >>> indirect_force_nN(6.0, np.array([4.0, 5.5, 6.5, 8.0]), np.array([-1.0, -0.5, 0.5, 1.0]))
    1.5
    """
    return float(np.asarray(axial_force_nN)[np.asarray(z_um) > z_centre_um].sum())


def inner_mask(body, slave_nodes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """A mask over the contact's slave nodes carried over to the tube's inner chain."""
    inner = body.mesh.boundary_nodes("inner")
    by_node = np.zeros(body.mesh.npoints, dtype=bool)
    by_node[slave_nodes] = values
    return by_node[inner]


def tube_wall(body, u: np.ndarray, in_contact: np.ndarray) -> dict[str, float]:
    """The tube's wall thickness (nm): its minimum over the inner nodes ``in_contact``
    (a mask over the inner chain) and at the base; the base's axial reaction (nN)."""
    mesh = body.mesh
    deformed = body.deformed_points_rz(u)
    thickness = wall_thickness(deformed[mesh.boundary_nodes("inner")], deformed[mesh.boundary_nodes("outer")])
    base = mesh.boundary_nodes("base")
    measured = thickness[in_contact]
    measured = measured[np.isfinite(measured)]  # a normal that crosses no outer surface (at the tube's lip)
    at_contact = float(measured.min()) if measured.size else np.nan
    return {
        "actin_thickness_at_contact_nm": 1e3 * at_contact,  # nan where the inner surface touches nothing
        "actin_thickness_at_base_nm": 1e3 * float(thickness[-1]),
        "base_reaction_nN": float(body.gradient(u)[node_dofs(base, "z")].sum()),
    }


def interior_state(model: EngulfmentModel, x: np.ndarray) -> dict[str, float]:
    """The interior's quantities in the state ``x``: the cavity's volume ratio, the
    pressure on the shell (kPa) and the interior's stored energy (fJ)."""
    asm = model.assembly
    u_nucleus = x[asm.slice(model.nucleus)]
    cavity = model.fluid.enclosed if model.fluid is not None else EnclosedVolume(model.nucleus, "inner")
    volume_ratio = cavity.value(u_nucleus) / cavity.reference_um3
    pressure = energy = 0.0
    if model.fluid is not None:
        pressure = model.fluid.pressure_kPa(u_nucleus)
        energy = model.fluid.energy(u_nucleus)
    elif model.core is not None:
        u_core = x[asm.slice(model.core)]
        pressure = core_pressure_kPa(model.nucleus, u_nucleus, model.core, u_core)
        energy = model.core.energy(u_core)
    return {
        "nucleus_volume_ratio": float(volume_ratio),
        "interior_pressure_kPa": float(pressure),
        "energy_core_fJ": float(energy),
    }


def analyse(model: EngulfmentModel, solved) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """The quantities and the contact profile of a converged solve (a
    :class:`~nucdeform.mechanics.solver.SolveResult` of ``model``); the holding force
    is the multiplier of the nucleus's hold."""
    return analyse_state(model, solved.x, solved.multipliers_nN[HOLD])


def analyse_state(
    model: EngulfmentModel, x: np.ndarray, holding_force_nN: float
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """The reported quantities of the converged state ``x`` and its contact profile."""
    asm = model.assembly
    u_nucleus, u_actin = (x[asm.slice(body)] for body in (model.nucleus, model.actin))
    shape = shell_shape(model.nucleus, u_nucleus)
    forces = _tube_contact_forces(model, x)  # once: the profile and the indirect force share it
    profile = contact_profile(model, x, forces)
    in_contact = profile["in_contact"]
    wall = tube_wall(model.actin, u_actin, inner_mask(model.actin, model.contact.slave_nodes, in_contact))
    energy_nucleus, energy_actin = model.nucleus.energy(u_nucleus), model.actin.energy(u_actin)
    interior = interior_state(model, x)
    z_contact = profile["z_um"][in_contact]
    penalty_energy = sum(c.energy(*asm.term_states(c, x)) for c in model.contacts)
    quantities = {
        **{k: shape[k] for k in SHAPE_QUANTITIES},
        "actin_thickness_at_contact_nm": wall["actin_thickness_at_contact_nm"],
        "actin_thickness_at_base_nm": wall["actin_thickness_at_base_nm"],
        "energy_nucleus_fJ": float(energy_nucleus),
        "energy_actin_fJ": float(energy_actin),
        "energy_core_fJ": interior["energy_core_fJ"],
        "energy_total_fJ": float(energy_nucleus + energy_actin + interior["energy_core_fJ"]),
        "energy_contact_penalty_fJ": float(penalty_energy),
        "nucleus_area_ratio": shape["nucleus_area_ratio"],
        "nucleus_volume_ratio": interior["nucleus_volume_ratio"],
        "interior_pressure_kPa": interior["interior_pressure_kPa"],
        "nucleus_holding_force_nN": float(holding_force_nN),
        "base_reaction_nN": wall["base_reaction_nN"],
        "max_penetration_nm": max_penetration_nm(model, x),
        "max_contact_pressure_kPa": float(profile["pressure_kPa"].max()),
        "indirect_force_nN": indirect_force_nN(shape["nucleus_centre_z_um"], profile["z_um"], forces[1][:, 1]),
        # NaN where nothing touches (a position of the path outside the tube)
        "contact_extent_z_min_um": float(z_contact.min()) if z_contact.size else math.nan,
        "contact_extent_z_max_um": float(z_contact.max()) if z_contact.size else math.nan,
        "nucleus_centre_z_um": shape["nucleus_centre_z_um"],
        "nucleus_cap_inversion_um": max(cap_inversion_um(model, x)),
    }
    return quantities, profile
