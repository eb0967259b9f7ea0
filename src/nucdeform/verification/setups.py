"""Finite-element set-ups the verification compares with the radial references
(:mod:`nucdeform.verification.radial`): a sphere under uniform pressure with each
interior, and a thick cylinder in plane strain; and a homogeneous sphere indented
between rigid tools, compared with Hertz.

The sphere is the nucleus's own mesh (a half annulus with its poles on the axis),
u_r = 0 on the axis and u_z = 0 on the equator (which the symmetric solution
has). The pressures grow with the load factor from 0; the interior is built by
the same classes as the engulfment model's (:mod:`nucdeform.mechanics.interior`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mechanics.bodies import ElasticBody
from ..mechanics.geometry import core_mesh, node_dofs, shell_mesh, tube_mesh
from ..mechanics.interior import (
    PENALTY_PER_MODULUS,
    CompressibleFluid,
    IncompressibleFluid,
    bonded_core,
    core_pressure_kPa,
)
from ..mechanics.loads import EnclosedVolume, FollowerPressure
from ..mechanics.materials import NeoHookean
from ..mechanics.problem import Assembly, Problem
from ..mechanics.settings import SolverSettings
from ..mechanics.solver import SolveResult, solve
from ..model.assays import build_indentation
from ..model.parameters import INTERIORS, Actin, MeshSettings, Nucleus, Parameters
from ..validation import ParameterError, choice, number, positive, positive_or_infinite
from ..validation import poisson_ratio as valid_poisson_ratio

__all__ = ["PressurisedSphere", "pressurised_sphere", "pressurised_cylinder", "IndentedSphere", "indented_sphere"]

# tighter than the engulfment's defaults (the references are exact to ~1e-10), above the
# round-off of an incompressible interior's stiff penalty (~1e-11 nN)
VERIFICATION_SOLVER = SolverSettings(residual_tolerance=1e-11, absolute_tolerance_nN=1e-10, initial_steps=8)


@dataclass
class PressurisedSphere:
    """The outcome of :func:`pressurised_sphere`.

    ``inner_radius_um`` and ``outer_radius_um``: the deformed radii of the faces (the
    mean distance of their nodes from the centre); ``interior_pressure_kPa``: the
    pressure on the inner face (the applied one for an empty sphere, the fluid's or
    the core's otherwise); ``cavity_volume_ratio``: V/V0 of the cavity.
    ``shell``, ``core`` and ``state`` give the bodies and the solver's result.
    """

    converged: bool
    message: str
    inner_radius_um: float
    outer_radius_um: float
    interior_pressure_kPa: float
    cavity_volume_ratio: float
    shell: ElasticBody
    core: ElasticBody | None
    state: SolveResult

    def shell_displacement(self) -> np.ndarray:
        return self.state.x[: self.shell.ndof]


def pressurised_sphere(
    inner_radius_um: float,
    outer_radius_um: float,
    youngs_modulus_kPa: float,
    poisson_ratio: float,
    inner_pressure_kPa: float = 0.0,
    outer_pressure_kPa: float = 0.0,
    interior: str = "empty",
    interior_bulk_modulus_kPa: float = math.inf,
    core_youngs_modulus_kPa: float | None = None,
    core_poisson_ratio: float | None = None,
    size_um: float = 0.15,
    wall_elements: int = 4,
    steps: int | None = None,
    solver: SolverSettings | None = None,
) -> PressurisedSphere:
    """A hollow sphere of compressible neo-Hookean material under uniform follower
    pressures, empty or filled (``interior``: "empty", "fluid" or "solid").

    Parameters
    ----------
    inner_radius_um, outer_radius_um : float
        The faces' radii, um.
    youngs_modulus_kPa, poisson_ratio : float
        The shell's law.
    inner_pressure_kPa, outer_pressure_kPa : float
        Pressures on the faces, kPa (an inner pressure only for an empty sphere: a
        filled one's is the interior's).
    interior : {"empty", "fluid", "solid"}
    interior_bulk_modulus_kPa : float
        The fluid's bulk modulus, kPa; ``math.inf`` (default): incompressible.
    core_youngs_modulus_kPa, core_poisson_ratio : float
        The solid core's law (required for ``interior="solid"``).
    size_um, wall_elements, steps : mesh size along the meridian (um), elements through
        the wall, initial load steps (None: the solver settings').
    solver : SolverSettings, optional
        Default: tolerances 1e-11 relative, 1e-10 nN.

    Returns
    -------
    PressurisedSphere

    Examples
    --------
    >>> s = pressurised_sphere(1.0, 1.75, 10.0, 0.4, outer_pressure_kPa=2.0, interior="fluid", size_um=0.3,
    ...                        wall_elements=2)
    >>> s.converged, abs(s.cavity_volume_ratio - 1) < 1e-8, s.interior_pressure_kPa > 2.0
    (True, True, True)
    """
    nu = poisson_ratio
    interior = choice("interior", interior, INTERIORS)
    inner_pressure = number("inner_pressure_kPa", inner_pressure_kPa)
    outer_pressure = number("outer_pressure_kPa", outer_pressure_kPa)
    if interior != "empty" and inner_pressure != 0.0:
        raise ParameterError(
            f"inner_pressure_kPa = {inner_pressure!r} is not allowed with interior = {interior!r}: the interior "
            "sets the inner face's pressure"
        )
    bulk = positive_or_infinite("interior_bulk_modulus_kPa", interior_bulk_modulus_kPa)
    core_law = None
    if interior == "solid":
        if core_youngs_modulus_kPa is None or core_poisson_ratio is None:
            raise ParameterError("interior = 'solid' needs core_youngs_modulus_kPa and core_poisson_ratio")
        core_law = NeoHookean(
            positive("core_youngs_modulus_kPa", core_youngs_modulus_kPa),
            valid_poisson_ratio("core_poisson_ratio", core_poisson_ratio),
        )
    nucleus = Nucleus(
        inner_radius_um=inner_radius_um,
        outer_radius_um=outer_radius_um,
        youngs_modulus_kPa=youngs_modulus_kPa,
        poisson_ratio=nu,
    )
    mesh_settings = MeshSettings(size_um=size_um, nucleus_wall_elements=wall_elements)
    shell = ElasticBody(shell_mesh(nucleus, mesh_settings), NeoHookean(nucleus.youngs_modulus_kPa, nu))
    fluid = None
    if interior == "fluid":
        penalty = PENALTY_PER_MODULUS * nucleus.youngs_modulus_kPa
        fluid = IncompressibleFluid(shell, penalty) if math.isinf(bulk) else CompressibleFluid(shell, bulk)
    core = None if core_law is None else ElasticBody(core_mesh(nucleus, mesh_settings), core_law)
    problem, assembly = _sphere_problem(shell, inner_pressure, outer_pressure, fluid, core)
    state = solve(problem, _with_steps(solver or VERIFICATION_SOLVER, steps))
    u_shell = state.x[assembly.slice(shell)]
    deformed = shell.deformed_points_rz(u_shell)
    radii = {face: float(np.hypot(*deformed[shell.mesh.boundary_nodes(face)].T).mean()) for face in ("inner", "outer")}
    if fluid is not None:
        pressure = fluid.pressure_kPa(u_shell)
    elif core is not None:
        pressure = core_pressure_kPa(shell, u_shell, core, state.x[assembly.slice(core)])
    else:
        pressure = inner_pressure
    cavity = EnclosedVolume(shell, "inner")
    return PressurisedSphere(
        state.converged,
        state.message,
        radii["inner"],
        radii["outer"],
        float(pressure),
        cavity.value(u_shell) / cavity.reference_um3,
        shell,
        core,
        state,
    )


def _sphere_problem(shell: ElasticBody, inner_pressure: float, outer_pressure: float, fluid, core):
    """The pressurised sphere's problem: follower pressures on its faces (scaled by the load
    factor), the fluid or the bonded core inside, the axis and the equator held (by
    symmetry: no u_r on the axis, no u_z at z = 0). Returns (problem, assembly)."""
    loads = [FollowerPressure(shell, "outer", outer_pressure, "outside")]
    if inner_pressure:
        loads.append(FollowerPressure(shell, "inner", inner_pressure, "inside"))
    bodies = [shell] + ([core] if core is not None else [])
    assembly = Assembly(bodies, list(loads) + ([fluid] if fluid is not None else []))
    fixed = []
    for body in bodies:
        start = assembly.slice(body).start
        points = body.mesh.points_rz
        equator = np.flatnonzero(np.isclose(points[:, 1], 0.0, atol=1e-12))
        fixed += [start + body.mesh.dofs("axis", "r"), start + node_dofs(equator, "z")]
    fixed = np.unique(np.concatenate(fixed))
    bonds = [] if core is None else bonded_core(assembly, shell, core, fixed)
    augmentation = None
    if isinstance(fluid, IncompressibleFluid):
        augmentation = fluid.augmentation(assembly, max_updates=30)

    def set_load(t: float) -> None:
        for load in loads:
            load.scale = t

    return Problem(assembly, fixed, lambda t: np.zeros(len(fixed)), set_load, bonds, augmentation), assembly


def pressurised_cylinder(
    inner_radius_um: float,
    outer_radius_um: float,
    youngs_modulus_kPa: float,
    poisson_ratio: float,
    inner_pressure_kPa: float,
    size_um: float = 0.25,
    wall_elements: int = 6,
    steps: int | None = None,
    solver: SolverSettings | None = None,
) -> tuple[ElasticBody, SolveResult]:
    """A thick-walled cylinder in plane strain (a ring 0.5 um long, u_z = 0 at both
    ends) under an inner follower pressure: (the body, the solver's result)."""
    actin = Actin(
        inner_radius_um=inner_radius_um,
        thickness_um=outer_radius_um - inner_radius_um,
        length_um=0.5,
        youngs_modulus_kPa=youngs_modulus_kPa,
        poisson_ratio=poisson_ratio,
    )
    mesh = tube_mesh(actin, MeshSettings(size_um=size_um, actin_wall_elements=wall_elements))
    body = ElasticBody(mesh, NeoHookean(youngs_modulus_kPa, poisson_ratio))
    load = FollowerPressure(body, "inner", inner_pressure_kPa, "inside")
    fixed = 2 * np.concatenate([mesh.boundary_nodes("free_edge"), mesh.boundary_nodes("base")])
    problem = Problem(
        Assembly([body], [load]), fixed, lambda t: np.zeros(len(fixed)), set_load=lambda t: setattr(load, "scale", t)
    )
    return body, solve(problem, _with_steps(solver or VERIFICATION_SOLVER, steps))


def _with_steps(settings: SolverSettings, steps: int | None) -> SolverSettings:
    """``settings`` with ``steps`` initial load steps (None: its own)."""
    if steps is None or steps == settings.initial_steps:
        return settings
    return SolverSettings(**{**settings.__dict__, "initial_steps": steps})


@dataclass
class IndentedSphere:
    """The outcome of :func:`indented_sphere` at each depth (um, from first touch): the
    force on the indenter and on the substrate (nN, +z), the stored energy (fJ) and the
    radius of the indenter's contact (um)."""

    depths_um: list[float]
    indenter_force_nN: list[float]
    substrate_force_nN: list[float]
    energy_fJ: list[float]
    contact_radius_um: list[float]


def indented_sphere(depths_um, shape: str = "sphere", radius_um: float = 2.8, youngs_modulus_kPa: float = 1.0,
                    poisson_ratio: float = 0.3, probe_radius_um: float = 2.5, mesh_size_um: float = 0.3,
                    pole_size_um: float = 0.02, penetration_tolerance_nm: float = 0.01) -> IndentedSphere:  # fmt: skip
    """A homogeneous sphere (the nucleus's shell and a bonded core of the same law) on a
    rigid plane, pressed by a rigid sphere (``shape`` "sphere") or plate ("flat") through
    ``depths_um`` in turn, each continued from the last: the indentation's own model
    (:func:`nucdeform.model.assays.build_indentation`). The contact tolerance is a share
    of the small depths Hertz holds at (0.01 nm, the penalty's rounding, of ~10 nm; the
    default 0.1 nm is 1 % of them)."""
    parameters = Parameters().with_values({
        "nucleus.outer_radius_um": radius_um, "nucleus.youngs_modulus_kPa": youngs_modulus_kPa,
        "nucleus.poisson_ratio": poisson_ratio, "nucleus.interior": "solid",
        "nucleus.core_youngs_modulus_kPa": youngs_modulus_kPa, "nucleus.core_poisson_ratio": poisson_ratio,
        "indenter.shape": shape, "indenter.radius_um": probe_radius_um, "mesh.size_um": mesh_size_um,
        "mesh.pole_size_um": pole_size_um, "contact.penetration_tolerance_nm": penetration_tolerance_nm,
    })  # fmt: skip
    model, place = build_indentation(parameters)
    out = IndentedSphere([], [], [], [], [])
    x, reached = None, 0.0
    for depth in depths_um:
        problem = model.problem(lambda t, d0=reached, d1=float(depth): place(d0 + t * (d1 - d0)))
        state = solve(problem, parameters.solver, x0=x, linear=model.linear)
        if not state.converged:
            raise RuntimeError(f"the indented sphere did not converge at depth {depth:g} um: {state.message}")
        x, reached = state.x, float(depth)
        out.depths_um.append(reached)
        out.indenter_force_nN.append(model.tool_force_nN("indenter", x))
        out.substrate_force_nN.append(model.tool_force_nN("substrate", x))
        out.energy_fJ.append(model.stored_energy(x))
        out.contact_radius_um.append(model.contact_radius_um("indenter", x))
    return out
