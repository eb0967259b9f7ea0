"""The verification suite: each case's error beside its bound (``nucdeform verify``).

Every case solves a set-up by nucdeform's finite elements
(:mod:`nucdeform.verification.setups`) and compares it with an independent
solution: the radial boundary-value problem (:mod:`nucdeform.verification.radial`),
Lamé's linear solution, finite differences, Hertz's contact, or the limit it must recover. An
error is relative (to the reference's value) unless its name says otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from ..mechanics.interior import CompressibleFluid, IncompressibleFluid
from ..model.standard import hertz_force_nN
from .halfspace import halfspace_aspiration as halfspace_curve
from .halfspace import ring_displacement, theret_wall_function
from .radial import cored_sphere, fluid_filled_sphere, radial_solution
from .setups import indented_sphere, pressurised_cylinder, pressurised_sphere

__all__ = ["Check", "CASES", "run", "lame_sphere_displacement", "lame_cylinder_displacement"]


@dataclass(frozen=True)
class Check:
    """One compared number: ``error`` against ``bound`` (passed when error <= bound)."""

    case: str
    what: str
    error: float
    bound: float

    @property
    def passed(self) -> bool:
        return bool(self.error <= self.bound)


def _relative(value: float, reference: float) -> float:
    return abs(value / reference - 1.0)


def _converged(sphere) -> None:
    if not sphere.converged:
        raise RuntimeError(f"the finite-element solve did not converge: {sphere.message}")


def _nodal_radius_error(body, u: np.ndarray, reference, kind: str) -> float:
    """The largest relative error of a node's deformed distance from the centre (sphere)
    or radius (cylinder) against reference(R)."""
    X, y = body.mesh.points_rz, body.deformed_points_rz(u)
    R, r = (X[:, 0], y[:, 0]) if kind == "cylinder" else (np.hypot(*X.T), np.hypot(*y.T))
    exact = reference(R)
    return float(np.max(np.abs(r - exact) / exact))


def lame_sphere_displacement(R, a, b, E, nu, p):
    """Linear elastic thick sphere under internal pressure p (Lamé): u_r(R)."""
    return p * a**3 / (E * (b**3 - a**3)) * ((1 - 2 * nu) * R + (1 + nu) * b**3 / (2 * R**2))


def lame_cylinder_displacement(R, a, b, E, nu, p):
    """Linear elastic thick cylinder, plane strain, internal pressure p (Lamé): u_r(R)."""
    return p * a**2 * (1 + nu) / (E * (b**2 - a**2)) * ((1 - 2 * nu) * R + b**2 / R)


# the spheres of the interior cases: thick (the tube's radii, 10 kPa) and thin (the
# nucleus's shell, 60 kPa), each under an outer pressure that compresses it by a few %
THICK = dict(inner_radius_um=1.0, outer_radius_um=1.75, youngs_modulus_kPa=10.0, poisson_ratio=0.4)
THIN = dict(inner_radius_um=2.7, outer_radius_um=2.8, youngs_modulus_kPa=60.0, poisson_ratio=0.3)
PRESSURES_KPA = {"thick": 2.0, "thin": 0.05}
# through the thick wall the error is the wall's discretisation; along the meridian the
# symmetric solution needs few elements
MESHES = {"thick": dict(size_um=0.3, wall_elements=8), "thin": dict(size_um=0.3, wall_elements=2)}
SPHERES = {"thick": THICK, "thin": THIN}


def _reference_args(sphere: dict) -> tuple:
    return (sphere["inner_radius_um"], sphere["outer_radius_um"], sphere["youngs_modulus_kPa"], sphere["poisson_ratio"])


def shell_inflation() -> Iterator[Check]:
    """The nuclear shell inflated to a hoop stretch of 1.27, and a thick sphere to 1.36."""
    for name, (inner, outer, E, nu, p, size, wall, bound) in {
        "nuclear shell inflated (2.7/2.8 um, 60 kPa, 0.8 kPa)": (2.7, 2.8, 60.0, 0.3, 0.8, 0.2, 2, 1e-4),
        "thick sphere inflated (1/1.75 um, 10 kPa, 2 kPa)": (1.0, 1.75, 10.0, 0.4, 2.0, 0.15, 4, 1e-3),
        "thick sphere compressed (1/1.75 um, 10 kPa, 3 kPa out)": (1.0, 1.75, 10.0, 0.4, -3.0, 0.15, 4, 1e-3),
        "nuclear shell compressed (2.7/2.8 um, 60 kPa, 0.05 kPa out)": (2.7, 2.8, 60.0, 0.3, -0.05, 0.15, 4, 1e-3),
    }.items():
        load = {"inner_pressure_kPa": p} if p > 0 else {"outer_pressure_kPa": -p}
        sphere = pressurised_sphere(inner, outer, E, nu, **load, size_um=size, wall_elements=wall)
        _converged(sphere)
        reference = radial_solution(
            "sphere", inner, outer, E, nu, p_inner=load.get("inner_pressure_kPa", 0.0),
            p_outer=load.get("outer_pressure_kPa", 0.0),
        )  # fmt: skip
        error = _nodal_radius_error(sphere.shell, sphere.shell_displacement(), reference, "sphere")
        yield Check(name + " vs radial BVP", "largest nodal radius error", error, bound)


def cylinder_inflation() -> Iterator[Check]:
    body, state = pressurised_cylinder(1.0, 1.75, 10.0, 0.4, 1.0)
    if not state.converged:
        raise RuntimeError(f"the finite-element solve did not converge: {state.message}")
    reference = radial_solution("cylinder", 1.0, 1.75, 10.0, 0.4, p_inner=1.0)
    error = _nodal_radius_error(body, state.x, reference, "cylinder")
    yield Check(
        "thick cylinder inflated, plane strain (1 kPa) vs radial BVP", "largest nodal radius error", error, 1e-3
    )


def lame_limits() -> Iterator[Check]:
    """A load of 1e-4 E: the large-strain solution within 1e-3 of Lamé's linear one."""
    E, nu, p = 10.0, 0.4, 1e-3
    sphere = pressurised_sphere(1.0, 1.75, E, nu, inner_pressure_kPa=p, size_um=0.2, wall_elements=3, steps=1)
    _converged(sphere)
    X, y = sphere.shell.mesh.points_rz, sphere.shell.deformed_points_rz(sphere.shell_displacement())
    u = np.hypot(*y.T) - np.hypot(*X.T)
    exact = lame_sphere_displacement(np.hypot(*X.T), 1.0, 1.75, E, nu, p)
    yield Check(
        "thick sphere, load 1e-4 E, vs Lamé", "largest displacement error / largest", _max_ratio(u, exact), 1e-3
    )
    body, state = pressurised_cylinder(1.0, 1.75, E, nu, p, size_um=0.25, wall_elements=4, steps=1)
    if not state.converged:
        raise RuntimeError(f"the finite-element solve did not converge: {state.message}")
    X, y = body.mesh.points_rz, body.deformed_points_rz(state.x)
    exact = lame_cylinder_displacement(X[:, 0], 1.0, 1.75, E, nu, p)
    error = _max_ratio((y - X)[:, 0], exact)
    yield Check("thick cylinder, load 1e-4 E, vs Lamé", "largest displacement error / largest", error, 1e-3)


def _max_ratio(values: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(values - exact)) / np.max(np.abs(exact)))


def _radii_and_pressure(case: str, sphere, reference, bound: float) -> Iterator[Check]:
    yield Check(case, "inner radius", _relative(sphere.inner_radius_um, reference.inner_radius_um), bound)
    yield Check(case, "outer radius", _relative(sphere.outer_radius_um, reference.outer_radius_um), bound)
    yield Check(case, "interior pressure", _relative(sphere.interior_pressure_kPa, reference.inner_pressure_kPa), bound)


def compressible_fluid() -> Iterator[Check]:
    """Fluid of K = 5 kPa in thick and thin spheres under outer pressure, against the
    radial BVP with the self-consistent interior pressure p = K (V0/V - 1)."""
    for kind, sphere in SPHERES.items():
        p = PRESSURES_KPA[kind]
        fe = pressurised_sphere(**sphere, outer_pressure_kPa=p, interior="fluid", interior_bulk_modulus_kPa=5.0,
                                **MESHES[kind])  # fmt: skip
        _converged(fe)
        reference = fluid_filled_sphere(*_reference_args(sphere), 5.0, p)
        yield from _radii_and_pressure(f"{kind} sphere, fluid K = 5 kPa, {p:g} kPa outside", fe, reference, 1e-4)


def incompressible_fluid() -> Iterator[Check]:
    """An incompressible fluid: the cavity keeps its volume while the compressible wall is
    squeezed; pressure and outer radius against the BVP with the inner radius held."""
    for kind, sphere in SPHERES.items():
        p = PRESSURES_KPA[kind]
        fe = pressurised_sphere(**sphere, outer_pressure_kPa=p, interior="fluid", **MESHES[kind])
        _converged(fe)
        case = f"{kind} sphere, incompressible fluid, {p:g} kPa outside"
        reference = fluid_filled_sphere(*_reference_args(sphere), math.inf, p)
        yield Check(case, "|V/V0 - 1| (absolute)", abs(fe.cavity_volume_ratio - 1.0), 1e-8)
        # the nodes' mean radius: the quadratic meridian's volume differs from the sphere's
        # by its interpolation error, ~1e-8 on these meshes
        yield Check(
            case, "inner radius vs R_i (unchanged)", _relative(fe.inner_radius_um, sphere["inner_radius_um"]), 1e-6
        )
        yield Check(case, "outer radius", _relative(fe.outer_radius_um, reference.outer_radius_um), 1e-4)
        yield Check(case, "interior pressure", _relative(fe.interior_pressure_kPa, reference.inner_pressure_kPa), 1e-4)


def solid_core() -> Iterator[Check]:
    """A core of E = 1 kPa bonded to thick and thin spheres under outer pressure: the core
    deforms homogeneously, the shell follows its radial BVP with the core's pressure."""
    for kind, sphere in SPHERES.items():
        p = PRESSURES_KPA[kind]
        fe = pressurised_sphere(**sphere, outer_pressure_kPa=p, interior="solid", core_youngs_modulus_kPa=1.0,
                                core_poisson_ratio=0.3, **MESHES[kind])  # fmt: skip
        _converged(fe)
        reference, stretch = cored_sphere(*_reference_args(sphere), 1.0, 0.3, p)
        case = f"{kind} sphere, solid core E = 1 kPa, {p:g} kPa outside"
        yield from _radii_and_pressure(case, fe, reference, 1e-4)
        # homogeneous: every core node at lambda R
        core = fe.core
        u_core = fe.state.x[fe.shell.ndof :]
        X, y = core.mesh.points_rz, core.deformed_points_rz(u_core)
        error = float(np.max(np.abs(y - stretch * X)) / sphere["inner_radius_um"])
        yield Check(case, "core nodes from lambda R (/ R_i)", error, 1e-4)


def volume_derivatives() -> Iterator[Check]:
    """The fluid terms' residual and tangent against central differences of their energy
    and residual, at a deformed state of the nuclear shell."""
    sphere = pressurised_sphere(**THIN, outer_pressure_kPa=0.05, size_um=0.4, wall_elements=1)
    _converged(sphere)
    body, u0 = sphere.shell, sphere.shell_displacement()
    u = u0 + 0.01 * np.random.default_rng(0).standard_normal(len(u0)) * (u0 != 0)
    for name, term in (
        ("compressible fluid", CompressibleFluid(body, 5.0)),
        ("incompressible fluid", _augmented(body)),
    ):
        direction = np.where(u == 0.0, 0.0, np.random.default_rng(1).standard_normal(len(u)))
        h = 1e-6
        fd_energy = (term.energy(u + h * direction) - term.energy(u - h * direction)) / (2 * h)
        slope = float(term.gradient(u)[0] @ direction)
        yield Check(f"{name}: residual vs finite differences", "relative", _relative(slope, fd_energy), 1e-6)
        fd_gradient = (term.gradient(u + h * direction)[0] - term.gradient(u - h * direction)[0]) / (2 * h)
        exact = term.hessian(u)[0][0] @ direction
        error = float(np.linalg.norm(exact - fd_gradient) / np.linalg.norm(exact))
        yield Check(f"{name}: tangent vs finite differences", "relative", error, 1e-6)


def _augmented(body) -> IncompressibleFluid:
    term = IncompressibleFluid(body, penalty_kPa=50.0)
    term.multiplier_kPa = 0.7  # a multiplier and a penalty both at work
    return term


def empty_limits() -> Iterator[Check]:
    """K -> 0 and E_core -> 0 recover the empty shell (1e-6 kPa against 60 kPa)."""
    base = dict(**THIN, outer_pressure_kPa=0.05, **MESHES["thin"])
    empty = pressurised_sphere(**base)
    _converged(empty)
    for name, extra in (
        ("fluid, K = 1e-6 kPa", dict(interior="fluid", interior_bulk_modulus_kPa=1e-6)),
        ("solid core, E = 1e-6 kPa", dict(interior="solid", core_youngs_modulus_kPa=1e-6, core_poisson_ratio=0.3)),
    ):
        filled = pressurised_sphere(**base, **extra)
        _converged(filled)
        for face in ("inner", "outer"):
            value, reference = getattr(filled, f"{face}_radius_um"), getattr(empty, f"{face}_radius_um")
            yield Check(f"thin sphere, {name}, vs the empty shell", f"{face} radius", _relative(value, reference), 1e-6)


# the Hertz check's sphere and the depths that give a contact radius a/R ~ 0.045 (a^2 = R* d
# per contact: the probe's R* = R R_t / (R + R_t) takes most of the depth; a plate's two
# contacts take half each), where Hertz holds within 2 % (its (a/R)^2 departure)
HERTZ_SPHERE = dict(radius_um=2.8, youngs_modulus_kPa=1.0, poisson_ratio=0.3, probe_radius_um=2.5)
HERTZ_DEPTHS_UM = {"sphere": 0.02, "flat": 0.0113}
# dE/d(depth) by central differences over +-10 % of the depth: the difference's own error
# for E ~ d^(5/2) is 0.125 h^2 ~ 1e-3, and the contact tolerance's scatter of the approach
# (~0.01 nm) is ~1 % of the step where +-2 % (0.2 nm) made it 4 % (measured)
ENERGY_STEP = 0.1


def hertz_contact() -> Iterator[Check]:
    """A homogeneous sphere (E = 1 kPa, nu = 0.3, R = 2.8 um) pressed by a 2.5 um probe
    and by a plate to a/R ~ 0.045: Hertz's force (its two contacts in series) within 2 %,
    the substrate's reaction equal and opposite, and dE/d(depth) = F within 1 %."""
    for shape, depth in HERTZ_DEPTHS_UM.items():
        depths = [depth * (1 - ENERGY_STEP), depth, depth * (1 + ENERGY_STEP)]
        pressed = indented_sphere(depths, shape, **HERTZ_SPHERE)
        force = pressed.indenter_force_nN[1]
        probe = None if shape == "flat" else HERTZ_SPHERE["probe_radius_um"]
        hertz = float(hertz_force_nN(depth, HERTZ_SPHERE["youngs_modulus_kPa"], HERTZ_SPHERE["poisson_ratio"],
                                     HERTZ_SPHERE["radius_um"], probe))  # fmt: skip
        ratio = pressed.contact_radius_um[1] / HERTZ_SPHERE["radius_um"]
        case = f"homogeneous sphere, {'2.5 um probe' if probe else 'plate'}, a/R = {ratio:.3f}"
        yield Check(case, "force against Hertz", _relative(force, hertz), 0.02)
        yield Check(case, "substrate reaction against the indenter's force",
                    abs(pressed.substrate_force_nN[1] + force) / force, 1e-6)  # fmt: skip
        slope = (pressed.energy_fJ[2] - pressed.energy_fJ[0]) / (depths[2] - depths[0])
        yield Check(case, "dE/d(depth) against the force", _relative(slope, force), 0.01)


# Theret et al. (1988) tabulate Phi = 2.0-2.1 for usual walls: 2.1 is what most analyses use
THERET_WALL_FUNCTION = 2.1


def theret_slope(poisson_ratio: float) -> float:
    """Theret's d(L / R_p) / d(dP / E), 3 Phi (1 - nu^2) / (2 pi 0.75) with Phi = 2.1 (its
    compressible form: 3 Phi / (2 pi) at nu = 0.5)."""
    return 3 * THERET_WALL_FUNCTION * (1 - poisson_ratio**2) / (2 * math.pi * 0.75)


def halfspace_aspiration() -> Iterator[Check]:
    """The aspiration's independent reference (:mod:`~nucdeform.verification.halfspace`):
    its ring kernel against a loaded disc's exact displacements (Boussinesq), an infinitely
    thick wall against Sneddon's penny-shaped crack (Phi = 2 exactly), and a sharp wall of
    R_p / 2 against Theret's Phi."""
    case = "half-space aspiration (boundary integral)"
    yield Check(case, "a loaded disc's centre, 2 (1 - nu^2) p a / E", _relative(ring_displacement(0.0, 0.0, 1.0),
                                                                             math.pi / 2), 1e-10)  # fmt: skip
    yield Check(case, "a loaded disc's rim, 4 (1 - nu^2) p a / (pi E)", _relative(ring_displacement(1.0, 0.0, 1.0),
                                                                               1.0), 1e-8)  # fmt: skip
    yield Check(case, "a wall 12 R_p thick: Sneddon's Phi = 2", _relative(theret_wall_function(12.0, panels=120), 2.0),
                0.01)  # fmt: skip
    yield Check(case, "a sharp wall R_p / 2: Theret's Phi = 2.1",
                _relative(theret_wall_function(0.5, panels=120), THERET_WALL_FUNCTION), 0.03)  # fmt: skip
    slopes = theret_approach()
    yield Check(case, "the sphere's slope falls at every step of R / R_p (0: it does)",
                float(not np.all(np.diff(list(slopes.values())) < 0)), 0.5)  # fmt: skip
    largest = max(slopes)
    yield Check(case, f"the slope at R / R_p = {largest:g} (lip R_p / 50, dP / E 0.04-0.05) against Theret's",
                slopes[largest] - 1.0, 0.05)  # fmt: skip


THERET_APPROACH_RATIOS = (5.0, 10.0, 20.0, 40.0, 80.0)


def theret_approach(ratios=THERET_APPROACH_RATIOS, lip_over_bore: float = 0.02, poisson_ratio: float = 0.49,
                    panels: int = 120) -> dict[float, float]:  # fmt: skip
    """The reference sphere's slope d(L / R_p) / d(dP / E) between dP / E = 0.04 and 0.05,
    over Theret's 3 Phi (1 - nu^2) / (2 pi 0.75) with Phi = 2.1, for a wall R_p / 2 and a
    lip of ``lip_over_bore``, at each R / R_p: Theret's limit as the sphere flattens."""
    theret = theret_slope(poisson_ratio)
    out = {}
    for ratio in ratios:
        length = halfspace_curve([0.04, 0.05], 0.5, lip_over_bore, ratio, poisson_ratio, panels).length_over_bore
        out[ratio] = float((length[1] - length[0]) / 0.01 / theret)
    return out


CASES: dict[str, Callable[[], Iterator[Check]]] = {
    "shell_inflation": shell_inflation,
    "cylinder_inflation": cylinder_inflation,
    "lame_limits": lame_limits,
    "compressible_fluid": compressible_fluid,
    "incompressible_fluid": incompressible_fluid,
    "solid_core": solid_core,
    "volume_derivatives": volume_derivatives,
    "empty_limits": empty_limits,
    "hertz_contact": hertz_contact,
    "halfspace_aspiration": halfspace_aspiration,
}


def run(cases: list[str] | None = None, on_check: Callable[[Check], None] | None = None,
        registry: dict[str, Callable[[], Iterator[Check]]] | None = None) -> list[Check]:  # fmt: skip
    """Run the named cases of ``registry`` (default :data:`CASES`; all by default), calling
    ``on_check`` with each check as it is made; a case that fails to solve is a failed check
    with an infinite error."""
    registry = CASES if registry is None else registry
    checks = []
    for name in cases or list(registry):
        try:
            made = list(registry[name]())
        except RuntimeError as error:
            made = [Check(name, f"did not run: {error}", math.inf, 0.0)]
        for check in made:
            checks.append(check)
            if on_check is not None:
                on_check(check)
    return checks
