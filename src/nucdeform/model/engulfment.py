"""Load paths that reach the model's states.

Full engulfment by growth ("shrink-fit")
----------------------------------------
Pushing the hollow shell into the tube makes its front cap snap through
(STACK.md), so the fully engulfed state is reached by growth instead. The
tube is meshed with its inner radius at R_n + clearance (it clears the
nucleus) and the same wall thickness; a growth map moves its stress-free
state to the true one. A mesh point at radius R has the stress-free radius

    rho_s(R) = R - s (R_n + clearance - R_i),   s: 0 -> 1 (the load factor),

so F_g = diag(1, 1, rho_s / R) in (z, r, theta) and the tube's energy is
int det(F_g) psi(F F_g^-1) dV, exactly the energy relative to the true
stress-free tube at s = 1.

Boundary conditions (physical configuration):
- nucleus: u_r = 0 on the axis; held axially at the tube's mid-length by one
  linear constraint, its volume-weighted mean axial displacement = 0 (a
  Lagrange multiplier: its value is the holding force, nN, the membrane's
  reaction, spread over the nucleus as a uniform body force);
- tube: base (z = L, on the bead) clamped at its physical radius at every
  step, u_z = 0 and r = rho_s(R); free edge and outer surface free;
- contact between the nucleus's outer and the tube's inner surface, in two
  passes (:mod:`nucdeform.mechanics.contact`).

The nucleus's interior (``nucleus.interior``, :mod:`nucdeform.mechanics.interior`):
nothing (the paper's hollow shell), a fluid filling the cavity (an energy term
of its volume; incompressible: the volume held by an augmented Lagrangian whose
updates join the contact's at the end of the path), or a solid core meshed to
the axis and bonded node by node to the shell's inner surface (u_r = 0 on its
axis too). The interior is part of the model through every load path: growth,
moduli continuation and the engulfment path.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..mechanics.bodies import ElasticBody
from ..mechanics.contact import AugmentedLagrangianContact, SegmentContact, SplineSurface, contact_augmentations
from ..mechanics.events import Event, EventKind
from ..mechanics.geometry import fine_zone_half_length_um, node_dofs, tube_mesh
from ..mechanics.interior import CompressibleFluid, IncompressibleFluid, bonded_core
from ..mechanics.linear import SaddleSolver
from ..mechanics.materials import NeoHookean
from ..mechanics.problem import Assembly, LinearConstraint, Problem
from ..mechanics.solver import SolveResult, solve
from .nucleus import interior_text, nucleus_bodies
from .parameters import Parameters

__all__ = [
    "EngulfmentModel",
    "build_full_engulfment",
    "solve_full_engulfment",
    "volume_mean_axial_displacement",
    "cap_inversion_um",
    "cap_inverted",
    "outside_tube",
    "continue_full_engulfment",
    "grown_problem",
]

log = logging.getLogger(__name__)


@dataclass
class EngulfmentModel:
    """The two bodies, their contact, and the load path's problem."""

    parameters: Parameters
    nucleus: ElasticBody
    actin: ElasticBody
    contact: AugmentedLagrangianContact
    problem: Problem
    centre_z_um: float
    growth_shift_um: float
    contacts: tuple[AugmentedLagrangianContact, ...] = ()  # every pass; ``contact`` is the first
    core: ElasticBody | None = None  # a solid interior
    fluid: CompressibleFluid | IncompressibleFluid | None = None  # a fluid interior
    bonds: tuple[LinearConstraint, ...] = ()  # the core's ties to the shell
    # the solver of the Newton systems shared by every solve of this model (the growth path, a
    # continuation in E_s, the engulfment path's moves): its pattern and analysis carry over
    linear: SaddleSolver | None = None

    def __post_init__(self) -> None:
        if not self.contacts:
            self.contacts = (self.contact,)
        if self.linear is None:
            self.linear = SaddleSolver(self.parameters.solver.linear_solver)

    @property
    def assembly(self) -> Assembly:
        return self.problem.assembly

    def stored_energy(self, x: np.ndarray) -> float:
        """The elastic energy of every body plus the fluid interior's (fJ): the energy
        a snap releases."""
        fluid = 0.0 if self.fluid is None else self.fluid.energy(*self.assembly.term_states(self.fluid, x))
        return float(sum(self.assembly.body_energies(x)) + fluid)


# the name of the constraint that holds the nucleus (its multiplier is the holding force);
# every hold (mean position, a cap's position along the path) carries it
HOLD = "nucleus_hold"


def _tube_growth(body: ElasticBody, shift_um: float, s: float) -> np.ndarray:
    R = body.quadrature_radius_um
    ones = np.ones_like(R)
    return np.stack([ones, ones, (R - s * shift_um) / R])


def volume_mean_axial_displacement(
    body: ElasticBody, value: Callable[[float], float] = lambda t: 0.0
) -> LinearConstraint:
    """The body's volume-weighted mean axial displacement, sum_a V_a u_z,a / V = value(t).

    Its multiplier is the axial force that holds the body, spread over it as a
    uniform body force (weighting each node by its volume; equal node weights
    would load the small polar nodes as much as the equatorial ones and dent
    the poles)."""
    volumes = body.nodal_volumes_um3
    return LinearConstraint(HOLD, 2 * np.arange(body.mesh.npoints), volumes / volumes.sum(), value)


def build_full_engulfment(
    parameters: Parameters,
    supports: tuple[str, ...] = ("base",),
    contact_boundary: str = "inner",
    fine_zone_um: tuple[float, float] | None = None,
    nucleus_centre_z_um: float | None = None,
) -> EngulfmentModel:
    """Meshes, bodies, contact and boundary conditions of the growth path.

    ``supports``: the tube's boundaries clamped at their physical radius, the
    base on the bead by default; ``("base", "free_edge")`` clamps both ends (a
    set-up symmetric about the mid-length, used to test the solve).
    ``contact_boundary``: the tube's surface that touches the nucleus,
    ``"inner"``, or ``"lumen"`` (the free edge too, for a nucleus leaving the
    tube). ``fine_zone_um``: the axial range meshed at ``mesh.size_um``
    (default: 1.6 nuclear radii either side of the mid-length).
    ``nucleus_centre_z_um``: where the nucleus sits (default: the mid-length;
    a path into the tube starts with it outside the free edge).
    """
    nuc, act, mesh = parameters.nucleus, parameters.actin, parameters.mesh
    middle = 0.5 * act.length_um
    centre = middle if nucleus_centre_z_um is None else float(nucleus_centre_z_um)
    clearance = parameters.contact.growth_clearance_um
    mesh_inner = nuc.outer_radius_um + clearance
    shift = mesh_inner - act.inner_radius_um
    # fine elements where the elongated nucleus can reach
    half = fine_zone_half_length_um(nuc)
    zone = (middle - half, middle + half) if fine_zone_um is None else fine_zone_um
    tube = tube_mesh(act, mesh, fine_zone_um=zone, inner_radius_um=mesh_inner)
    actin = ElasticBody(tube, NeoHookean(act.youngs_modulus_kPa, act.poisson_ratio), parameters.solver)
    bodies = nucleus_bodies(parameters, centre)
    nucleus, core, fluid = bodies.shell, bodies.core, bodies.fluid
    nucleus_mesh = nucleus.mesh
    contacts = _contacts(parameters, nucleus, actin, contact_boundary)
    contact = contacts[0]
    assembly = Assembly([nucleus, actin] + ([core] if core else []), contacts + ([fluid] if fluid else []))
    offset = assembly.offsets[1]

    axis = nucleus_mesh.boundary_nodes("axis")
    unknown = set(supports) - {"base", "free_edge"}
    if unknown or not supports:
        raise ValueError(f"supports must be a non-empty choice of 'base' and 'free_edge', got {supports!r}")
    base = np.concatenate([tube.boundary_nodes(name) for name in supports])
    core_axis = [] if core is None else [assembly.slice(core).start + core.mesh.dofs("axis", "r")]
    fixed = np.concatenate([node_dofs(axis, "r"), offset + node_dofs(base, "r"), offset + node_dofs(base, "z"),
                            *core_axis])  # fmt: skip
    n_axis, n_base = len(axis), len(base)
    n_core_axis = len(fixed) - n_axis - 2 * n_base

    def prescribed(t: float) -> np.ndarray:
        return np.concatenate([np.zeros(n_axis), np.full(n_base, -t * shift), np.zeros(n_base), np.zeros(n_core_axis)])

    def set_load(t: float) -> None:
        actin.set_growth(_tube_growth(actin, shift, t))

    holding = volume_mean_axial_displacement(nucleus)
    bonds = [] if core is None else bonded_core(assembly, nucleus, core, fixed)
    augmentations = contact_augmentations(contacts, assembly, parameters.contact)
    if isinstance(fluid, IncompressibleFluid):
        augmentations.append(fluid.augmentation(assembly, parameters.contact.max_augmentations))
    problem = Problem(assembly, fixed, prescribed, set_load, [holding] + bonds, augmentations)
    return EngulfmentModel(
        parameters, nucleus, actin, contact, problem, centre, shift, tuple(contacts), core, fluid, tuple(bonds)
    )


def _contacts(parameters: Parameters, nucleus: ElasticBody, actin: ElasticBody, contact_boundary: str) -> list:
    """The contact of the tube's ``contact_boundary`` with the nucleus's outer surface and,
    with ``contact.passes = 2`` on the inner surface, the second pass the other way."""
    settings = parameters.contact
    if settings.formulation == "segment_to_segment":
        # the tube's surface, integrated over its edges, against the nucleus's spline: one
        # pass (the quadrature points see a fold of the shell between the tube's nodes)
        master = SplineSurface(nucleus, "outer", basis=settings.master_spline)
        return [SegmentContact(actin, contact_boundary, master, settings.penalty_kPa_per_um,
                               settings.smoothing_um, 1.0, parameters.solver.state_cache,
                               settings.points_per_edge, settings.multipliers)]  # fmt: skip
    # slave: the tube's inner nodes; master: the spline through the nucleus's outer
    # nodes, convex as seen from the tube, so that the closest point is unique
    two_pass = parameters.contact.passes == 2 and contact_boundary == "inner"
    weight = 0.5 if two_pass else 1.0  # two passes, each with half the area: as stiff as one
    contact = AugmentedLagrangianContact(
        actin,
        contact_boundary,
        SplineSurface(nucleus, "outer", basis=settings.master_spline),
        parameters.contact.penalty_kPa_per_um,
        parameters.contact.smoothing_um,
        weight,
        parameters.solver.state_cache,
    )
    contacts = [contact]
    if two_pass:
        # the second pass: the nucleus's outer nodes kept out of the tube (rot90 of the
        # inner chain, which runs along +z, points into the lumen)
        contacts.append(
            AugmentedLagrangianContact(
                nucleus,
                "outer",
                SplineSurface(actin, "inner"),
                parameters.contact.penalty_kPa_per_um,
                parameters.contact.smoothing_um,
                weight,
                parameters.solver.state_cache,
            )
        )
    return contacts


def cap_inversion_um(model: EngulfmentModel, x: np.ndarray) -> tuple[float, float]:
    """How far each pole of the nucleus's outer surface (+z, then -z) lies inside the
    surface's axial extreme (um): 0 for a convex or flattened cap, about the dimple's
    depth for a cap pushed in."""
    u_nucleus = x[model.assembly.slice(model.nucleus)]
    z = model.nucleus.deformed_points_rz(u_nucleus)[model.nucleus.mesh.boundary_nodes("outer"), 1]
    # the outer chain runs from the +z pole (first node) to the -z pole (last)
    return float(z.max() - z[0]), float(z[-1] - z.min())


def cap_inverted(model: EngulfmentModel, x: np.ndarray) -> bool:
    """A cap pushed in by more than the shell's thickness (a squeezed cap flattens and
    may dimple by a few nm; an inverted, buckled one lies deeper)."""
    return max(cap_inversion_um(model, x)) > model.parameters.nucleus.shell_thickness_um


def outside_tube(model: EngulfmentModel, x: np.ndarray) -> dict | None:
    """Where the nucleus's outer surface reaches beyond the tube's ends in the state ``x``
    (past the free edge, z < 0, or into the bead, z > L): the state then is no longer
    the engulfed one the model describes. None while it lies inside."""
    u_nucleus = x[model.assembly.slice(model.nucleus)]
    z = model.nucleus.deformed_points_rz(u_nucleus)[model.nucleus.mesh.boundary_nodes("outer"), 1]
    length = model.parameters.actin.length_um
    if z.min() >= 0.0 and z.max() <= length:
        return None
    ends = [
        name
        for name, past in (
            ("free edge (z = 0)", z.min() < 0.0),
            (f"base on the bead (z = {length:g} um)", z.max() > length),
        )
        if past
    ]
    end = " and its ".join(ends)
    return {"z_min_um": float(z.min()), "z_max_um": float(z.max()), "end": end}


class _FitWatch:
    """An ``on_step`` that stops a path at its first state where the nucleus no longer
    fits the tube (:func:`outside_tube`), and keeps where that was."""

    def __init__(self, model: EngulfmentModel):
        self.model = model
        self.first: tuple[float, dict] | None = None

    def __call__(self, t: float, x: np.ndarray) -> str | None:
        where = outside_tube(self.model, x)
        if where is None:
            return None
        self.first = (t, where)
        return "does not fit"


def _does_not_fit(result: SolveResult, parameters: Parameters, t: float, where: dict, along: str) -> SolveResult:
    """``result`` as the model reads it where the nucleus no longer fits the tube (at load
    factor ``t`` of the path ``along``): the model's answer for the cell, a new result
    with its ``does_not_fit`` event (the solver's own record is not changed)."""
    nuc, length = parameters.nucleus, parameters.actin.length_um
    message = (
        f"does not fit: the nucleus ({interior_text(nuc)}, E_s = {nuc.youngs_modulus_kPa:g} kPa) grows longer "
        f"than the {length:g} um tube: at {along} {t:.4g} its outer surface spans z = "
        f"{where['z_min_um']:.3f} to {where['z_max_um']:.3f} um, past the tube's {where['end']}, so it is no "
        "longer engulfed. The state there is kept"
    )
    event = Event(EventKind.DOES_NOT_FIT, message, load_factor_before=t, body="nucleus",
                  cause="nucleus_longer_than_tube", details=where)  # fmt: skip
    return dataclasses.replace(result, converged=False, message=message, instability=event)


def solve_full_engulfment(
    parameters: Parameters, on_step: Callable[[float, np.ndarray], None] | None = None
) -> tuple[EngulfmentModel, SolveResult]:
    """Follow the growth path to the fully engulfed equilibrium.

    Returns the model and the solver's result; check ``result.converged``
    (the analysis refuses a state that did not converge). Two outcomes are the
    model's answer for the cell rather than failures, reported in
    ``result.instability`` with the load factor of the last converged state:

    - ``kind = "instability"``: the path stopped after the hollow shell's cap
      buckled inwards (:func:`cap_inverted`);
    - ``kind = "does_not_fit"``: the nucleus grew longer than the tube, its
      outer surface reaching past the free edge or into the bead
      (:func:`outside_tube`; an incompressible nucleus squeezed by a tube
      narrower than it keeps its volume by elongating). The path stops at the
      first such step.
    """
    model = build_full_engulfment(parameters)
    inverted_at: list[float] = []
    fits = _FitWatch(model)

    def step(t: float, x: np.ndarray) -> str | None:
        if not inverted_at and cap_inverted(model, x):
            inverted_at.append(t)
        if on_step is not None:
            on_step(t, x)
        return fits(t, x)

    result = solve(model.problem, parameters.solver, on_step=step, linear=model.linear)
    if fits.first is not None:
        result = _does_not_fit(result, parameters, *fits.first, "growth factor")
    elif not result.converged and result.instability is None and inverted_at:
        depth = max(cap_inversion_um(model, result.x))
        message = (
            f"instability: the hollow shell's cap buckled inwards during the growth (inverted by "
            f"{depth:.3f} um at load factor {result.load_factor:.6g}, more than the shell's thickness "
            f"{parameters.nucleus.shell_thickness_um:.3g} um, first at load factor {inverted_at[0]:.6g}); "
            f"past load factor {result.load_factor:.6g} no equilibrium was found ({result.message}). "
            "The last converged state is kept"
        )
        # the model reads the solver's failure as the instability it is: a new result with its event
        event = Event(EventKind.INSTABILITY, message, load_factor_before=result.load_factor, body="nucleus",
                      cause="cap_inversion", details={"first_inverted_load_factor": inverted_at[0],
                                                      "cap_inversion_um": depth})  # fmt: skip
        result = dataclasses.replace(result, message=message, instability=event)
    if not result.converged:
        log.warning("full engulfment did not converge: %s", result.message)
    return model, result


def grown_problem(
    model: EngulfmentModel,
    constraints: list[LinearConstraint] | None = None,
    set_load: Callable[[float], None] = lambda t: None,
) -> Problem:
    """The model's problem with the tube fully grown (its supports at their final
    values), optionally another hold (``constraints``, in place of the model's; a
    solid core's bonds are kept) and another load."""
    base = model.problem
    fixed_values = base.prescribed(1.0)
    return Problem(
        model.assembly,
        base.fixed_dofs,
        lambda t: fixed_values,
        set_load,
        base.constraints if constraints is None else list(constraints) + list(model.bonds),
        base.augmentation,
    )


def continue_full_engulfment(
    model: EngulfmentModel, x: np.ndarray, parameters: Parameters, settings=None
) -> SolveResult:
    """From the converged full engulfment ``x`` of ``model``, the one for ``parameters``,
    which may differ from the model's only in the nucleus's moduli: E_s and nu_s are
    moved linearly along the load factor (the tube fully grown, the nucleus held),
    with the contact's multipliers carried over. ``model`` is updated in place."""
    old, new = model.parameters, parameters
    if (
        old.with_values(
            {
                "nucleus.youngs_modulus_kPa": new.nucleus.youngs_modulus_kPa,
                "nucleus.poisson_ratio": new.nucleus.poisson_ratio,
            }
        )
        != new
    ):
        raise ValueError("a continuation changes only nucleus.youngs_modulus_kPa and nucleus.poisson_ratio")
    (E0, nu0), (E1, nu1) = ((p.nucleus.youngs_modulus_kPa, p.nucleus.poisson_ratio) for p in (old, new))
    model.problem.set_load(1.0)

    def set_load(t: float) -> None:
        model.nucleus.set_material(NeoHookean(E0 + t * (E1 - E0), nu0 + t * (nu1 - nu0)))

    fits = _FitWatch(model)
    result = solve(
        grown_problem(model, set_load=set_load), settings or new.solver, x0=x, on_step=fits, linear=model.linear
    )
    if fits.first is not None:
        result = _does_not_fit(result, new, *fits.first, f"the continuation from E_s = {E0:g} kPa, load factor")
    if result.converged:
        model.parameters = new
    else:
        set_load(0.0)
    return result
