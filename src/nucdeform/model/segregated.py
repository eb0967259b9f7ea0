"""The paper's segregated contact-ellipsoid method (supplement, Fig. S5 and S6).

The coupled problem is split into two subproblems that share a rigid
ellipsoid of revolution with equatorial semiaxis a and polar semiaxis c,
centred at the tube's mid-length:

- **N(a, c)**: the nuclear shell pressed inside a rigid concave scaffold of
  that shape (frictionless), from a contact-free start (a sphere just larger
  than the shell, moved to (a, c)); the shell is held by u_r = 0 on the axis
  and its mean axial displacement = 0 (the symmetric answer has it anyway).
- **T(a, c)**: the tube, in its true stress-free geometry, expanded from
  inside by a rigid ellipsoid of that shape, from a contact-free start (an
  ellipsoid thinner than the lumen, widened to a); base clamped, free edge
  free.

Both contacts are the augmented-Lagrangian penalty of
:mod:`nucdeform.mechanics.contact` against the exact signed distance to the ellipse.

The contact ellipsoid
---------------------
For each a the search starts from c0(a), the c of the prolate spheroid with
the shell's original outer area (MODEL.md, eq. 2),

    A(a, c) = 2 pi a^2 (1 + arccos(a/c) / ((a/c) sqrt(1 - (a/c)^2))) = 4 pi R_o^2,

and reduces c until the deformed shell and tube "coincide at all contact
points" (the paper). Operationally (``segregated.coincidence``):

- ``"contact_extent"`` (default): the axial length of the contact on the
  shell equals that on the tube. At c0 the shell, which loses area when
  squeezed, touches the scaffold only around its equator while the tube
  wraps most of the ellipsoid; reducing c lengthens the first and shortens
  the second. Both lengths are geometric, so with rigid surfaces this c*(a) does not
  depend on E_s.
- ``"contact_force"``: the total normal forces the two bodies exert on the
  ellipsoid, sum_s A_s p_s (nN), are equal (a global action = reaction).

A point of a body is in contact where its gap to the ellipsoid is below
1 nm (``CONTACT_GAP_UM``; the penetration left by the contact is below
0.1 nm); each contact edge is placed between nodes where the interpolated
gap crosses that threshold, so that the length moves continuously with c.

c* is bracketed by steps of 4 % of c0 downward from the start (upward if the
condition is already passed there) and refined by Brent's method to
``segregated.polar_semiaxis_tolerance_um``. The start is c0, except that the
ellipsoid's tips are kept ``segregated.tip_clearance_um`` (0.5 um) inside
the tube's ends:
for a < 1.62 um the area-preserving c0 is longer than the tube itself.

Folded elements. While building this, the tube's subproblem reached
states 1-7 fJ above the others depending on the path: quadratic elements
next to the contact had folded over at an edge (the inner surface's nodes out
of order) while det F stayed positive at every Gauss point. Every body now
also requires det d(z, r)/d(xi, eta) > 0 at the elements' nodes (its energy
is +inf otherwise, see :mod:`nucdeform.mechanics.bodies`); since then all paths to a
given (a, c) give the same energies to 1e-3 fJ (tested).

The energy curve and the equilibrium
------------------------------------
E_tot(a) = E_N(a, c*) + E_T(a, c*), both relative to the stress-free bodies,
on a grid of a; the grid minimum is refined by a bounded minimiser on its two
neighbours. A minimum at an end of the grid is reported as such (no result).

What is exploited to make it cheap
----------------------------------
- Warm starts: each subproblem moves its ellipsoid from the last converged
  state to the next (a, c) (continuation along c and along a).
- A cache of every subproblem solved, keyed by (a, c).
- Scaling in E_s: with a rigid scaffold the shell's displacement at fixed
  nu_s does not depend on E_s and its energy is proportional to it (the
  strain-energy density is linear in E at fixed nu), so one set of shell
  solves serves every E_s (:meth:`SegregatedModel.equilibrium` takes E_s);
  the tube's subproblem does not involve the shell's moduli at all.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..mechanics.bodies import ElasticBody
from ..mechanics.contact import AugmentedLagrangianContact, RigidEllipse, SegmentContact
from ..mechanics.geometry import fine_zone_half_length_um, node_dofs, shell_mesh, tube_mesh
from ..mechanics.linear import SaddleSolver
from ..mechanics.materials import NeoHookean
from ..mechanics.problem import Assembly, LinearConstraint, Problem
from ..mechanics.solver import solve
from ..validation import ComputationError
from .analysis import SHAPE_QUANTITIES, indirect_force_nN, shell_shape, tube_wall, wall_thickness
from .engulfment import volume_mean_axial_displacement
from .parameters import Parameters, refuse_exact_multipliers

__all__ = [
    "spheroid_area_um2",
    "area_preserving_polar_semiaxis_um",
    "SubproblemResult",
    "EllipsoidSubproblem",
    "SegregatedModel",
    "CurvePoint",
    "SegregatedEquilibrium",
    "SegregatedError",
    "contact_edges_um",
]

log = logging.getLogger(__name__)


class SegregatedError(ComputationError):
    """A subproblem or a contact ellipsoid that could not be computed; says where and why."""


# --------------------------------------------------------------------------- geometry
def spheroid_area_um2(equatorial_semiaxis_um: float, polar_semiaxis_um: float) -> float:
    """Area of the prolate spheroid (c >= a), MODEL.md eq. 2 (um^2); 4 pi a^2 at c = a."""
    a, c = float(equatorial_semiaxis_um), float(polar_semiaxis_um)
    if c < a:
        raise ValueError(f"a prolate spheroid needs c >= a, got a = {a!r} um, c = {c!r} um")
    # arccos(a/c) / ((a/c) sqrt(1 - (a/c)^2)) = (c/a) arcsin(e) / e, e the eccentricity
    e = math.sqrt((c - a) * (c + a)) / c
    ratio = e * e
    arcsin_over_e = math.asin(e) / e if e > 1e-4 else 1.0 + ratio / 6.0 + 3.0 * ratio * ratio / 40.0
    return 2.0 * math.pi * a * a * (1.0 + (c / a) * arcsin_over_e)


def area_preserving_polar_semiaxis_um(equatorial_semiaxis_um: float, radius_um: float) -> float:
    """c0(a): the polar semiaxis of the prolate spheroid with the area of a sphere of ``radius_um``."""
    a = float(equatorial_semiaxis_um)
    if not 0.0 < a < radius_um:
        raise ValueError(f"the equatorial semiaxis must lie in (0, {radius_um}) um, got {a!r}")
    target = 4.0 * math.pi * radius_um**2
    high = radius_um * radius_um / a
    while spheroid_area_um2(a, high) < target:
        high *= 2.0
    return float(brentq(lambda c: spheroid_area_um2(a, c) - target, a, high, xtol=1e-13, rtol=1e-14))


CONTACT_GAP_UM = 1e-3  # a point is in contact where its gap to the ellipsoid is below 1 nm


def contact_edges_um(z_um: np.ndarray, gap_um: np.ndarray, threshold_um: float = CONTACT_GAP_UM) -> tuple[float, float]:
    """Axial positions (um) of the two ends of the contact along a chain of nodes.

    The chain's nodes are in order along the surface; the contact runs from
    the first to the last node whose gap is below ``threshold_um``, and each
    end lies where the gap, interpolated linearly between that node and its
    outer neighbour, equals the threshold. (The gap moves continuously with
    the state, so the edges do too; a rule on the nodes in contact would jump
    by a node spacing.)
    """
    inside = np.flatnonzero(gap_um < threshold_um)
    if len(inside) == 0:
        return math.nan, math.nan
    edges = []
    for end, outward in ((inside[0], -1), (inside[-1], 1)):
        neighbour = end + outward
        position = z_um[end]
        if 0 <= neighbour < len(z_um):
            g_out, g_in = gap_um[neighbour], gap_um[end]
            fraction = (threshold_um - g_in) / (g_out - g_in)
            position = z_um[end] + fraction * (z_um[neighbour] - z_um[end])
        edges.append(float(position))
    return min(edges), max(edges)


# --------------------------------------------------------------------------- subproblems
@dataclass
class SubproblemResult:
    """One subproblem at one ellipsoid (a, c): its energy and its contact."""

    name: str
    equatorial_semiaxis_um: float
    polar_semiaxis_um: float
    converged: bool
    message: str
    energy_fJ: float = math.nan
    contact_z_min_um: float = math.nan
    contact_z_max_um: float = math.nan
    contact_force_nN: float = math.nan
    max_penetration_nm: float = math.nan
    newton_iterations: int = 0
    wall_time_s: float = 0.0
    actin_thickness_min_nm: float | None = None
    x: np.ndarray | None = field(default=None, repr=False)
    multipliers_kPa: np.ndarray | None = field(default=None, repr=False)

    @property
    def contact_length_um(self) -> float:
        return self.contact_z_max_um - self.contact_z_min_um

    def summary(self) -> dict:
        out = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("x", "multipliers_kPa")}
        out["contact_length_um"] = self.contact_length_um
        return out


class EllipsoidSubproblem:
    """One body against a rigid ellipsoid that is moved, from the last converged
    state, to each requested (a, c). Results are cached by (a, c)."""

    def __init__(
        self,
        name: str,
        body: ElasticBody,
        boundary: str,
        side: str,
        fixed: np.ndarray,
        constraints: list[LinearConstraint],
        parameters: Parameters,
        start_semiaxes_um: tuple[float, float] | Callable[[float, float], tuple[float, float]],
        centre_z_um: float,
        thickness: Callable[[np.ndarray], np.ndarray] | None = None,
    ):
        self.name = name
        self.body = body
        self.parameters = parameters
        self.start = start_semiaxes_um
        self.ellipse = RigidEllipse(1.0, 1.0, centre_z_um, side)
        refuse_exact_multipliers(parameters, "the segregated method")
        settings = parameters.contact
        if settings.formulation == "segment_to_segment":
            self.contact = SegmentContact(body, boundary, self.ellipse, settings.penalty_kPa_per_um,
                                          settings.smoothing_um, 1.0, parameters.solver.state_cache,
                                          settings.points_per_edge)  # fmt: skip
        else:
            self.contact = AugmentedLagrangianContact(
                body,
                boundary,
                self.ellipse,
                settings.penalty_kPa_per_um,
                settings.smoothing_um,
                state_cache=parameters.solver.state_cache,
            )
        self.assembly = Assembly([body], [self.contact])
        # one solver of the Newton systems for every solve of this subproblem: its pattern
        # and symbolic analysis carry over from one ellipsoid to the next
        self.linear = SaddleSolver(parameters.solver.linear_solver)
        self.fixed = np.asarray(fixed, dtype=int)
        self.constraints = constraints
        self.thickness = thickness
        self.x: np.ndarray | None = None  # last converged state (None: the contact-free start)
        self.cache: dict[tuple[float, float], SubproblemResult] = {}
        self.solves = 0

    def _set_ellipse(self, a: float, c: float) -> None:
        self.ellipse.equatorial_semiaxis_um, self.ellipse.polar_semiaxis_um = float(a), float(c)

    def solve(self, a: float, c: float) -> SubproblemResult:
        key = (round(float(a), 10), round(float(c), 10))
        if key in self.cache:
            return self.cache[key]
        # a rigid scaffold's subproblem has no snap to pass: a failure is a missing point of the curve
        # (and its steps may be cut to 1e-4, as the method was validated with)
        settings = dataclasses.replace(
            self.parameters.solver,
            relaxation_iterations=0,
            min_step_fraction=min(1e-4, self.parameters.solver.min_step_fraction),
        )
        if self.x is None:
            start = self.start(a, c) if callable(self.start) else self.start
            x0 = np.zeros(self.assembly.ndof)
            self.contact.multipliers_kPa = np.zeros_like(self.contact.multipliers_kPa)
        else:
            start = (self.ellipse.equatorial_semiaxis_um, self.ellipse.polar_semiaxis_um)
            x0 = self.x
            settings = dataclasses.replace(settings, initial_steps=1, max_step_fraction=1.0)
        a0, c0 = start
        saved = (self.contact.multipliers_kPa.copy(), start)
        self.contact.penalty = self.parameters.contact.penalty_kPa_per_um

        def set_load(t: float) -> None:
            self._set_ellipse(a0 + t * (a - a0), c0 + t * (c - c0))

        aug = self.contact.augmentation(self.assembly, self.parameters.contact)
        problem = Problem(
            self.assembly, self.fixed, lambda t: np.zeros(len(self.fixed)), set_load, self.constraints, aug
        )
        solved = solve(problem, settings, x0=x0, linear=self.linear)
        self.solves += 1
        if not solved.converged:
            self.contact.multipliers_kPa = saved[0]
            self._set_ellipse(*saved[1])
            result = SubproblemResult(
                self.name,
                a,
                c,
                False,
                f"{self.name}(a = {a:.4f} um, c = {c:.4f} um): {solved.message}",
                wall_time_s=solved.wall_time_s,
            )
            self.cache[key] = result
            return result
        self.x = solved.x
        x = solved.x
        pressure = self.contact.pressure_kPa(x)
        z = self.contact.slave_points(x)[:, 1]
        z_min, z_max = contact_edges_um(z, self.contact.node_state(x).gap)
        result = SubproblemResult(
            self.name,
            a,
            c,
            True,
            solved.message,
            energy_fJ=float(self.body.energy(x)),
            contact_z_min_um=z_min,
            contact_z_max_um=z_max,
            contact_force_nN=float(np.sum(self.contact.areas_um2 * pressure)),
            max_penetration_nm=1e3 * self.contact.penetration_um(x),
            newton_iterations=solved.total_newton_iterations,
            wall_time_s=solved.wall_time_s,
            actin_thickness_min_nm=None if self.thickness is None else self._min_thickness_nm(x, pressure),
            x=x.copy(),
            multipliers_kPa=self.contact.multipliers_kPa.copy(),
        )
        self.cache[key] = result
        return result

    def _min_thickness_nm(self, x, pressure) -> float:
        thickness = self.thickness(x)
        in_contact = pressure > 0
        return 1e3 * float(np.nanmin(thickness[in_contact])) if np.any(in_contact) else math.nan


def _nucleus_subproblem(parameters: Parameters, centre: float) -> EllipsoidSubproblem:
    nuc = parameters.nucleus
    mesh = shell_mesh(nuc, parameters.mesh, centre_z_um=centre)
    body = ElasticBody(mesh, NeoHookean(nuc.youngs_modulus_kPa, nuc.poisson_ratio), parameters.solver)
    fixed = mesh.dofs("axis", "r")
    holding = volume_mean_axial_displacement(body)
    radius = nuc.outer_radius_um + parameters.contact.growth_clearance_um
    return EllipsoidSubproblem("N", body, "outer", "inside", fixed, [holding], parameters, (radius, radius), centre)


def _tube_subproblem(parameters: Parameters, centre: float) -> EllipsoidSubproblem:
    act, nuc = parameters.actin, parameters.nucleus
    half = fine_zone_half_length_um(nuc)
    mesh = tube_mesh(act, parameters.mesh, fine_zone_um=(centre - half, centre + half))
    body = ElasticBody(mesh, NeoHookean(act.youngs_modulus_kPa, act.poisson_ratio), parameters.solver)
    base = mesh.boundary_nodes("base")
    fixed = np.concatenate([node_dofs(base, "z"), node_dofs(base, "r")])
    thin = act.inner_radius_um - parameters.contact.growth_clearance_um

    def thickness(x):
        deformed = body.deformed_points_rz(x)
        return wall_thickness(deformed[mesh.boundary_nodes("inner")], deformed[mesh.boundary_nodes("outer")])

    return EllipsoidSubproblem(
        "T", body, "inner", "outside", fixed, [], parameters, lambda a, c: (thin, c), centre, thickness=thickness
    )


# --------------------------------------------------------------------------- the method
@dataclass
class CurvePoint:
    """One point of the energy curve: the contact ellipsoid at a and its energies (fJ)."""

    equatorial_semiaxis_um: float
    polar_semiaxis_um: float
    energy_nucleus_fJ: float
    energy_actin_fJ: float
    converged: bool = True
    message: str = ""
    area_preserving_polar_semiaxis_um: float = math.nan

    @property
    def energy_total_fJ(self) -> float:
        return self.energy_nucleus_fJ + self.energy_actin_fJ

    def to_dict(self) -> dict:
        return {
            "equatorial_semiaxis_um": self.equatorial_semiaxis_um,
            "polar_semiaxis_um": self.polar_semiaxis_um,
            "energy_nucleus_fJ": self.energy_nucleus_fJ,
            "energy_actin_fJ": self.energy_actin_fJ,
            "energy_total_fJ": self.energy_total_fJ,
            "converged": self.converged,
            "message": self.message,
        }


@dataclass
class SegregatedEquilibrium:
    """The minimum of E_tot(a) for one E_s, with the curve it was found on."""

    youngs_modulus_kPa: float
    converged: bool
    message: str
    curve: list[CurvePoint]
    point: CurvePoint | None = None
    nucleus: SubproblemResult | None = None
    actin: SubproblemResult | None = None
    wall_time_s: float = 0.0
    subproblem_solves: int = 0


class SegregatedModel:
    """Both subproblems for one set of parameters, their caches, and the method on top.

    The shell's subproblem is solved at the parameters' E_s; other E_s reuse
    it scaled (see the module docstring).
    """

    def __init__(self, parameters: Parameters):
        parameters.check_method("segregated")  # before any meshing
        self.parameters = parameters
        self.centre_z_um = 0.5 * parameters.actin.length_um
        self.nucleus = _nucleus_subproblem(parameters, self.centre_z_um)
        self.actin = _tube_subproblem(parameters, self.centre_z_um)
        self.reference_modulus_kPa = parameters.nucleus.youngs_modulus_kPa
        # the ellipsoid's tips stay inside the tube's ends
        self.polar_semiaxis_cap_um = self.centre_z_um - parameters.segregated.tip_clearance_um

    @property
    def subproblem_solves(self) -> int:
        return self.nucleus.solves + self.actin.solves

    def subproblems(self, a: float, c: float) -> tuple[SubproblemResult, SubproblemResult]:
        """Both subproblems at (a, c), converged or not."""
        return self.nucleus.solve(a, c), self.actin.solve(a, c)

    def pair(self, a: float, c: float) -> tuple[SubproblemResult, SubproblemResult]:
        """Both subproblems at (a, c); raises SegregatedError if either fails."""
        n, t = self.subproblems(a, c)
        for r in (n, t):
            if not r.converged:
                raise SegregatedError(r.message)
            if not np.isfinite(r.contact_length_um):
                raise SegregatedError(f"{r.name}(a = {a:.4f} um, c = {c:.4f} um): no contact with the ellipsoid")
        return n, t

    def mismatch(self, a: float, c: float, youngs_modulus_kPa: float) -> float:
        """Shell minus tube: contact length (um) or normal contact force (nN)."""
        n, t = self.pair(a, c)
        if self.parameters.segregated.coincidence == "contact_extent":
            return n.contact_length_um - t.contact_length_um
        scale = youngs_modulus_kPa / self.reference_modulus_kPa
        return scale * n.contact_force_nN - t.contact_force_nN

    def contact_ellipsoid(self, a: float, youngs_modulus_kPa: float | None = None) -> CurvePoint:
        """The contact ellipsoid's c at a, and the energies there (for E_s, default the parameters')."""
        E = self.reference_modulus_kPa if youngs_modulus_kPa is None else float(youngs_modulus_kPa)
        seg = self.parameters.segregated
        c0 = area_preserving_polar_semiaxis_um(a, self.parameters.nucleus.outer_radius_um)
        f = lambda c: self.mismatch(a, c, E)
        step = 0.04 * c0
        c_start = min(c0, self.polar_semiaxis_cap_um)
        previous_c, previous_m = c_start, f(c_start)
        direction = -1.0 if previous_m < 0 else 1.0
        for _ in range(40):
            c = previous_c + direction * step
            if c > c0 or c > self.polar_semiaxis_cap_um:
                raise SegregatedError(
                    f"no contact ellipsoid at a = {a:.4f} um: the shell's and the tube's "
                    f"contacts do not coincide for any c up to "
                    f"{min(c0, self.polar_semiaxis_cap_um):.4f} um"
                )
            if c <= a:
                raise SegregatedError(
                    f"no contact ellipsoid at a = {a:.4f} um: the shell's and the tube's "
                    f"contacts do not coincide for any c in (a, c0 = {c0:.4f}] um"
                )
            m = f(c)
            if np.sign(m) != np.sign(previous_m) or m == 0.0:
                break
            previous_c, previous_m = c, m
        else:
            raise SegregatedError(f"no contact ellipsoid at a = {a:.4f} um within 40 steps of {step:.3f} um")
        low, high = sorted((previous_c, c))
        c_star = float(brentq(f, low, high, xtol=seg.polar_semiaxis_tolerance_um))
        n, t = self.pair(a, c_star)
        return CurvePoint(
            a, c_star, n.energy_fJ * E / self.reference_modulus_kPa, t.energy_fJ, area_preserving_polar_semiaxis_um=c0
        )

    def _point(self, a: float, E: float) -> CurvePoint:
        try:
            return self.contact_ellipsoid(a, E)
        except SegregatedError as error:
            log.warning("%s", error)
            return CurvePoint(a, math.nan, math.nan, math.nan, converged=False, message=str(error))

    def energy_curve(
        self, a_values, youngs_modulus_kPa: float | None = None, on_point: Callable[[CurvePoint], None] | None = None
    ) -> list[CurvePoint]:
        E = self.reference_modulus_kPa if youngs_modulus_kPa is None else float(youngs_modulus_kPa)
        curve = []
        for a in a_values:
            point = self._point(float(a), E)
            curve.append(point)
            if on_point is not None:
                on_point(point)
        return curve

    def equilibrium(
        self, youngs_modulus_kPa: float | None = None, on_point: Callable[[CurvePoint], None] | None = None
    ) -> SegregatedEquilibrium:
        """E_tot(a) on the grid, its minimum refined by a bounded minimiser."""
        start = time.perf_counter()
        solves0 = self.subproblem_solves
        E = self.reference_modulus_kPa if youngs_modulus_kPa is None else float(youngs_modulus_kPa)
        seg = self.parameters.segregated
        grid = np.linspace(*self.parameters.segregated_semiaxis_range_um(), seg.grid_points)
        curve = self.energy_curve(grid, E, on_point)

        def finish(converged, message, point=None):
            n = t = None
            if point is not None:
                n, t = self.pair(point.equatorial_semiaxis_um, point.polar_semiaxis_um)
            return SegregatedEquilibrium(
                E,
                converged,
                message,
                sorted(curve, key=lambda p: p.equatorial_semiaxis_um),
                point,
                n,
                t,
                time.perf_counter() - start,
                self.subproblem_solves - solves0,
            )

        ok = [i for i, p in enumerate(curve) if p.converged]
        if len(ok) < 3:
            return finish(
                False,
                f"only {len(ok)} of {len(curve)} points of the energy curve converged: "
                + "; ".join(p.message for p in curve if not p.converged),
            )
        i = min(ok, key=lambda k: curve[k].energy_total_fJ)
        if i in (0, len(curve) - 1):
            return finish(
                False,
                f"the energy curve's minimum lies at the end of the grid (a = "
                f"{curve[i].equatorial_semiaxis_um:.3f} um): widen segregated.equatorial_semiaxis_*",
            )
        low, high = grid[i - 1], grid[i + 1]
        # a neighbour that failed (e.g. its contact ellipsoid is longer than the tube):
        # move it halfway towards the minimum, twice at most
        for side in ("low", "high"):
            neighbour = curve[i - 1] if side == "low" else curve[i + 1]
            edge = low if side == "low" else high
            for _ in range(2):
                if neighbour.converged:
                    break
                edge = 0.5 * (edge + grid[i])
                neighbour = self._point(edge, E)
                curve.append(neighbour)
                if on_point is not None:
                    on_point(neighbour)
            if not neighbour.converged:
                return finish(
                    False,
                    f"the energy curve's minimum at a = {grid[i]:.3f} um cannot be bracketed: {neighbour.message}",
                )
            if neighbour.energy_total_fJ <= curve[i].energy_total_fJ:
                return finish(
                    False,
                    f"the energy curve's minimum lies below a = {edge:.3f} um, where the "
                    "contact ellipsoid cannot be computed",
                )
            low, high = (edge, high) if side == "low" else (low, edge)
        refined: dict[float, CurvePoint] = {}

        def total(a):
            point = self._point(float(a), E)
            refined[float(a)] = point
            if on_point is not None:
                on_point(point)
            return point.energy_total_fJ if point.converged else math.inf

        best = minimize_scalar(
            total, bounds=(low, high), method="bounded", options={"xatol": seg.equatorial_semiaxis_tolerance_um}
        )
        curve += list(refined.values())
        point = refined.get(float(best.x))
        if point is None or not point.converged:
            return finish(False, f"the refined minimum at a = {best.x:.4f} um did not converge")
        if point.energy_total_fJ > curve[i].energy_total_fJ:
            point = curve[i]
        return finish(
            True,
            f"minimum of E_tot at a = {point.equatorial_semiaxis_um:.4f} um "
            f"({len(curve)} points, {self.subproblem_solves - solves0} subproblem solves)",
            point,
        )


def segregated_quantities(model, equilibrium) -> dict[str, float]:
    """The full-engulfment quantities from the segregated method's two subproblems."""
    n, t, point = equilibrium.nucleus, equilibrium.actin, equilibrium.point
    # the contacts' multipliers belong to the states analysed, not to the last solve
    model.nucleus.contact.multipliers_kPa = n.multipliers_kPa.copy()
    model.actin.contact.multipliers_kPa = t.multipliers_kPa.copy()
    shape = shell_shape(model.nucleus.body, n.x)
    in_contact = model.actin.contact.pressure_kPa(t.x) > 0
    wall = tube_wall(model.actin.body, t.x, in_contact)
    scale = equilibrium.youngs_modulus_kPa / model.reference_modulus_kPa
    pressure_n = scale * model.nucleus.contact.pressure_kPa(n.x)
    return {
        **{k: shape[k] for k in SHAPE_QUANTITIES},
        "contact_ellipsoid_equatorial_semiaxis_um": point.equatorial_semiaxis_um,
        "contact_ellipsoid_polar_semiaxis_um": point.polar_semiaxis_um,
        "contact_ellipsoid_aspect_ratio": point.polar_semiaxis_um / point.equatorial_semiaxis_um,
        "area_preserving_polar_semiaxis_um": point.area_preserving_polar_semiaxis_um,
        "actin_thickness_at_contact_nm": wall["actin_thickness_at_contact_nm"],
        "actin_thickness_at_base_nm": wall["actin_thickness_at_base_nm"],
        "energy_nucleus_fJ": point.energy_nucleus_fJ,
        "energy_actin_fJ": point.energy_actin_fJ,
        "energy_total_fJ": point.energy_total_fJ,
        "nucleus_area_ratio": shape["nucleus_area_ratio"],
        # the scaffold's axial force on the shell, balanced by its holding constraint
        "nucleus_holding_force_nN": -scale * float(model.nucleus.contact.gradient(n.x)[0][0::2].sum()),
        "base_reaction_nN": wall["base_reaction_nN"],
        "max_penetration_nm": max(n.max_penetration_nm, t.max_penetration_nm),
        "indirect_force_nN": indirect_force_nN(
            model.centre_z_um,
            model.actin.contact.slave_points(t.x)[:, 1],
            -model.actin.contact.gradient(t.x)[0][node_dofs(model.actin.contact.slave_nodes, "z")],
        ),
        "max_contact_pressure_nucleus_kPa": float(pressure_n.max()),
        "max_contact_pressure_actin_kPa": float(model.actin.contact.pressure_kPa(t.x).max()),
        "contact_extent_nucleus_z_min_um": n.contact_z_min_um,
        "contact_extent_nucleus_z_max_um": n.contact_z_max_um,
        "contact_extent_actin_z_min_um": t.contact_z_min_um,
        "contact_extent_actin_z_max_um": t.contact_z_max_um,
        "nucleus_centre_z_um": shape["nucleus_centre_z_um"],
    }
