"""Frictionless contact in axisymmetry: an augmented-Lagrangian penalty on the signed gap.

Formulation (node-to-surface, one pass)
---------------------------------------
Slave points are the nodes s of one body's boundary (in the full-engulfment
scenario the tube's inner surface), each with the tributary area of the
surface of revolution in the reference state,

    A_s = int N_s 2 pi R dS   (um^2, positive for quadratic edges).

The master is a curve x(t) in the r-z plane, the generating curve of a
surface of revolution, either

- :class:`SplineSurface`: the deformed boundary of another body, as the
  uniform Catmull-Rom spline through its nodes. It interpolates the nodes and
  is C1: the closest-point gap of a point near it is then C1 on both sides.
  (The finite elements' own quadratic edges meet at kinks; a penetrating
  point near a convex kink has two projections and its gap a kink, which
  made Newton's method crawl.) Each span depends on four consecutive nodes;
  at an end on the axis the curve is continued by the mirror image (r -> -r)
  of the next node, so it meets the axis at a right angle, elsewhere by
  linear extrapolation. The spline differs from the quadratic edges by
  O(h^3 kappa^2) (measured in the tests).
- :class:`RigidEllipse`: the ellipse r = a sin(theta), z = z0 - c cos(theta),
  a rigid scaffold (for the segregated method).

The signed gap of a slave point p is its distance to the closest point
x(t) of the curve, positive on the allowed side: with n the unit normal
(rot90 of the tangent x_t, times the side's sign),

    g = n . (p - x(t)),   (p - x(t)) . x_t(t) = 0.

With the curve linear in the master's nodal positions y_j,
x(t) = sum_j w_j(t) o y_j (component-wise weights, so that the mirror ghost
fits), and for a variation dX = (dp, dy_j):

    D dX = dp - sum_j w_j o dy_j,      (the relative motion)
    T dX = x_t . D dX,    Nd dX = n . sum_j w_j' o dy_j,
    dg/dX = n . D,
    d2g/dX2 = -(T Nd^T + Nd T^T)/m - kappa/(m L^2) T T^T - g/m Nd Nd^T,

with L = |x_t|, kappa = n . x_tt and m = L^2 - g kappa (implicit
differentiation of the closest-point condition). Beyond a free end of the
curve the nearest point is the end x_e and g = +-|p - x_e|, with
d2g/dX2 = D^T (I - u u^T) D / |p - x_e| (u the unit vector to p, times sign).

Energy (augmented Lagrangian)
-----------------------------
With multipliers lambda_s (kPa, zero at first) and the shifted gap
g~ = g - lambda/eps,

    Pi_c = sum_s A_s e(g~_s),     p_s = -e'(g~_s)   (the contact pressure, kPa),

and a penalty ramp made twice differentiable over a width delta (so that
Newton's method does not cycle when a point enters or leaves contact):

    e(g) = eps/2 g^2 + eps delta^2 / 6        g <= -delta,
    e(g) = eps (delta - g)^3 / (12 delta)     -delta < g < delta,
    e(g) = 0                                  g >= delta,

i.e. p = lambda - eps g in contact. The load path is followed with a soft
penalty eps (fast Newton convergence); at its end the Uzawa update
lambda <- p, each followed by a new equilibrium, drives the penetration, and
the gap wherever a pressure is carried, to zero (to a tolerance) at fixed eps: the answer does not depend on eps.
Residual and tangent are the exact first and second derivatives of Pi_c for
a fixed choice of nearest span.

Why this formulation (measured on the default full-engulfment case,
``benchmarks/full_engulfment.py``): soft penalty + augmentation, 73
Newton iterations, 2.1 s; the same spline with a stiff plain penalty
(1e4 kPa/um), 284 iterations, 24 s; a plain penalty against the elements'
quadratic edges (this package's first version), 335 iterations (57 s under
a profiler); the IPC barrier probe of STACK.md (FElupe + ipctk), 500-1500
iterations at 3k dofs. The answer is the same to 1e-4 whichever penalty is
used (tested).

Two passes
----------
One pass keeps the slave's nodes out of the master's curve, but not the
master's nodes out of the slave's surface: a sharp fold of the master can
pierce the slave between its nodes. That is what stopped the full
engulfment in a narrow tube (inner radius 0.7 um, default cell): at growth
factor 0.94 the hollow shell's equator, squeezed by 1.1 um, formed a
ridge that slid between the tube's inner nodes and went through the wall
(11 fJ "released" by the overlap, then an inverted tube element). So the
full-engulfment scenario adds a second pass by default
(``contact.passes = 2``): the nucleus's outer nodes against the C1 spline
through the tube's inner nodes, augmented together with the first
(:func:`joint_augmentation`), so that both overlaps end below the
tolerance. The contact force on a body is the sum over the passes
(:func:`contact_force_nN`). On the paper's case the second pass moves c/a by
6e-4 (relative) and the energies by 0.02 %, below the discretisation error
(README, mesh convergence).

Action equals reaction by construction:
Pi_c depends only on differences of positions, so its forces on the two
bodies sum to zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .bodies import ElasticBody
from .geometry import BodyMesh, EdgeQuadrature, node_dofs, quadratic_edge_functions
from .problem import Augmentation
from .settings import MULTIPLIER_METHODS

__all__ = [
    "AugmentedLagrangianContact",
    "SegmentContact",
    "SplineSurface",
    "RigidEllipse",
    "Projection",
    "tributary_areas",
    "joint_augmentation",
    "contact_force_nN",
]

_ROT = np.array([[0.0, -1.0], [1.0, 0.0]])  # rot90 in (r, z): (a, b) -> (-b, a)
_MIRROR = np.array([-1.0, 1.0])  # r -> -r


def tributary_areas(points_rz: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """A_s = int N_s 2 pi R dS on the reference surface of revolution, per node (um^2)."""
    x = points_rz[edges]  # (e, 3, 2)
    r = np.einsum("ea,aq->eq", x[..., 0], EdgeQuadrature.N)
    tangent = np.einsum("eak,aq->eqk", x, EdgeQuadrature.dN)
    ds = np.linalg.norm(tangent, axis=-1)
    local = np.einsum("aq,eq,eq,q->ea", EdgeQuadrature.N, 2 * np.pi * r, ds, EdgeQuadrature.weights)
    areas = np.zeros(len(points_rz))
    np.add.at(areas, edges.ravel(), local.ravel())
    return areas


@dataclass
class Projection:
    """Closest points of slave points on a master curve, and how they move with it.

    ``nodes`` (s, J) are the master nodes the closest point depends on, with
    component-wise weights ``weights`` and their t-derivatives ``dweights``,
    (s, J, 2) in (r, z); J = 0 for a rigid master. ``end_point`` marks points
    whose nearest point is a free end of the curve.
    """

    gap: np.ndarray
    point: np.ndarray
    tangent: np.ndarray
    second: np.ndarray
    normal: np.ndarray
    nodes: np.ndarray
    weights: np.ndarray
    dweights: np.ndarray
    end_point: np.ndarray
    location: np.ndarray  # curve parameter of the closest point (span index + t, or theta)


# projections kept per contact (the states of one Newton iteration and its line search)
PROJECTIONS_KEPT = 4
# sets of slave nodes whose weights a mortar contact keeps (loaded, active: two per contact)
WEIGHT_SETS_KEPT = 4
# the Catmull-Rom basis as polynomials: b_q(t) = sum_k CATMULL_ROM_POWERS[k, q] t^k
CATMULL_ROM_POWERS = 0.5 * np.array([[0.0, 2.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [2.0, -5.0, 4.0, -1.0],
                                     [-1.0, 3.0, -3.0, 1.0]])  # fmt: skip
# the uniform cubic B-spline basis, the same way: C2 (its curvature continuous), but it
# passes near its control points, not through them (inside a convex chain by about
# h^2 kappa / 6: 1 nm for the nucleus's outer nodes at the default mesh)
B_SPLINE_POWERS = np.array([[1.0, 4.0, 1.0, 0.0], [-3.0, 0.0, 3.0, 0.0], [3.0, -6.0, 3.0, 0.0],
                            [-1.0, 3.0, -3.0, 1.0]]) / 6.0  # fmt: skip
SPLINE_BASES = {"catmull_rom": CATMULL_ROM_POWERS, "b_spline": B_SPLINE_POWERS}
# a Newton step on the curve parameter below this has converged: the iteration converges
# quadratically, so the error left after the step is about its square, 1e-14, round-off
PROJECTION_STEP_TOLERANCE = 1e-7


def _closest_parameter(residual, t0, lower, upper, iterations=12):
    """Newton on f(t) = (p - x(t)) . x_t(t) = 0 for each candidate, t clamped to [lower,
    upper], for at most ``iterations`` (fewer once every step is below
    PROJECTION_STEP_TOLERANCE); a step is taken only where f' < 0 (a distance minimum).

    ``residual(t)`` returns f and f' with the shape of t."""
    t = np.clip(t0, lower, upper)
    for _ in range(iterations):
        f, df = residual(t)
        step = np.where(df < 0, -f / np.where(df < 0, df, -1.0), 0.0)
        moved = np.clip(t + step, lower, upper)
        converged = np.abs(moved - t).max(initial=0.0) < PROJECTION_STEP_TOLERANCE
        t = moved
        if converged:
            break
    return t


def _closest_on_curve(p, evaluate, t0, lower, upper, iterations=12):
    """:func:`_closest_parameter` on a curve given by ``evaluate(t)``: x, x_t, x_tt with
    shape t.shape + (2,); p broadcasts."""

    def residual(t):
        x, xt, xtt = evaluate(t)
        rho = p - x
        return np.sum(rho * xt, axis=-1), -np.sum(xt * xt, axis=-1) + np.sum(rho * xtt, axis=-1)

    return _closest_parameter(residual, t0, lower, upper, iterations)


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u . v over a last axis of two components (r, z)."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]


def _closest_on_cubics(p, D0, D1, D2, D3, t0):
    """:func:`_closest_parameter` on cubic spans x(t) = D0 + D1 t + D2 t^2 + D3 t^3 (t in
    [0, 1]; D_k of shape (s, candidates, 2), p of shape (s, 1, 2)). For a cubic,
    f(t) = (p - x) . x_t is a quintic in t: its coefficients once, then Newton by Horner's
    rule on scalars, not on the curve's points (a third of the work per iteration)."""
    a = p - D0
    d11, d12, d13, d22, d23, d33 = _dot(D1, D1), _dot(D1, D2), _dot(D1, D3), _dot(D2, D2), _dot(D2, D3), _dot(D3, D3)
    c0, c1, c2 = _dot(a, D1), 2 * _dot(a, D2) - d11, 3 * _dot(a, D3) - 3 * d12
    c3, c4, c5 = -4 * d13 - 2 * d22, -5 * d23, -3 * d33
    e2, e3, e4, e5 = 2 * c2, 3 * c3, 4 * c4, 5 * c5

    def residual(t):
        f = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))))
        return f, c1 + t * (e2 + t * (e3 + t * (e4 + t * e5)))

    return _closest_parameter(residual, t0, 0.0, 1.0)


class SplineSurface:
    """The C1 Catmull-Rom curve through the nodes of a body's boundary chain (a deformable master).

    ``normal_sign`` = +1 when rot90 of the chain's direction points to the
    side where the slave belongs (the shell's outer chain runs from the +z
    pole to the -z pole, and rot90 points outwards). ``basis``: ``"catmull_rom"``
    (C1, through the nodes) or ``"b_spline"`` (C2, the nodes its control points).
    """

    def __init__(self, body: ElasticBody, boundary: str, normal_sign: float = 1.0, basis: str = "catmull_rom"):
        if basis not in SPLINE_BASES:
            raise ValueError(f"basis must be one of {tuple(SPLINE_BASES)}, got {basis!r}")
        self.basis = basis
        self.powers = SPLINE_BASES[basis]
        self.body = body
        self.bodies = (body,)
        self.sign = float(normal_sign)
        self.nodes = body.mesh.boundaries[boundary].nodes
        ref = body.mesh.points_rz[self.nodes]
        n = len(self.nodes)
        if n < 3:
            raise ValueError(f"boundary {boundary!r} has {n} nodes; a spline surface needs at least 3")
        scale = float(np.ptp(ref, axis=0).max())
        # extended chain [ghost, y_0 .. y_{n-1}, ghost] as component-wise combinations of the nodes
        P = np.zeros((n + 2, n, 2))
        P[np.arange(1, n + 1), np.arange(n)] = 1.0
        self.free_start = abs(ref[0, 0]) > 1e-9 * scale
        self.free_end = abs(ref[-1, 0]) > 1e-9 * scale
        for ghost, end, next_ in ((0, 0, 1), (n + 1, n - 1, n - 2)):
            if abs(ref[end, 0]) <= 1e-9 * scale:
                P[ghost, next_] = _MIRROR
            else:
                P[ghost, end], P[ghost, next_] = 2.0, -1.0
        self.extension = P
        self._ghosts = P[[0, n + 1]]  # the other rows of P are the identity
        spans = np.arange(n - 1)
        self.span_nodes = np.clip(spans[:, None] + np.arange(-1, 3)[None], 0, n - 1)  # (n-1, 4) real nodes
        # Q[i, k, j, c]: weight of span node j in extended row i + k, component c
        Q = np.zeros((n - 1, 4, 4, 2))
        for i in spans:
            for j, node in enumerate(self.span_nodes[i]):
                if j > 0 and node in self.span_nodes[i][:j]:
                    continue  # a clipped duplicate: its weight sits on the first copy
                Q[i, :, j] = P[i : i + 4, node]
        self.span_weights = Q

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Deformed chain nodes (n, 2), (r, z)."""
        return self.body.mesh.points_rz[self.nodes] + BodyMesh.to_rz(u)[self.nodes]

    def project(self, p: np.ndarray, u: np.ndarray) -> Projection:
        y = self.positions(u)
        n = len(y)
        extended = np.empty((n + 2, 2))
        extended[1 : n + 1] = y
        extended[[0, n + 1]] = np.einsum("gjc,jc->gc", self._ghosts, y)
        control = np.stack([extended[i : i + n - 1] for i in range(4)], axis=1)  # (n-1, 4, 2)
        # every span as a cubic, x(t) = D0 + D1 t + D2 t^2 + D3 t^3: (n-1, power, 2)
        cubics = self.powers @ control
        # candidate spans: both spans at each of the two nearest nodes
        distance2 = (p[:, None, 0] - y[None, :, 0]) ** 2 + (p[:, None, 1] - y[None, :, 1]) ** 2
        nearest = np.argpartition(distance2, 1, axis=1)[:, :2]
        cand = np.clip(np.concatenate([nearest - 1, nearest], axis=1), 0, n - 2)  # (s, 4)
        D = cubics[cand]  # (s, 4, power, 2)
        D0, D1, D2, D3 = D[:, :, 0], D[:, :, 1], D[:, :, 2], D[:, :, 3]
        # Newton starts from the projection on the span's chord x(0) -> x(1): within
        # O(h^2 kappa) of the closest point, so fewer iterations than from mid-span
        chord = D1 + D2 + D3
        start = _dot(p[:, None] - D0, chord) / _dot(chord, chord)
        t = _closest_on_cubics(p[:, None], D0, D1, D2, D3, start)
        tt = t[..., None]
        x = D0 + tt * (D1 + tt * (D2 + tt * D3))
        rho = p[:, None] - x
        best = np.argmin(_dot(rho, rho), axis=1)
        rows = np.arange(len(p))
        span, t = cand[rows, best], t[rows, best]
        a1, a2, a3 = D1[rows, best], D2[rows, best], D3[rows, best]
        tt = t[:, None]
        point = x[rows, best]
        tangent = a1 + tt * (2 * a2 + 3 * tt * a3)
        second = 2 * a2 + 6 * tt * a3
        ones = np.ones_like(t)
        b = np.stack([ones, t, t * t, t * t * t], axis=1) @ self.powers
        db = np.stack([0 * t, ones, 2 * t, 3 * t * t], axis=1) @ self.powers
        Q = self.span_weights[span]  # (s, 4 rows, 4 nodes, 2)
        weights = np.einsum("sq,sqjc->sjc", b, Q)
        dweights = np.einsum("sq,sqjc->sjc", db, Q)
        end_point = ((span == 0) & (t <= 0.0) & self.free_start) | ((span == n - 2) & (t >= 1.0) & self.free_end)
        return _finish(
            p,
            point,
            tangent,
            second,
            self.sign,
            self.nodes[self.span_nodes[span]],
            weights,
            dweights,
            end_point,
            span + t,
        )


class RigidEllipse:
    """A rigid ellipsoid of revolution: r = a sin(theta), z = z0 - c cos(theta), theta in [0, pi].

    ``side`` is where the slave belongs: ``"inside"`` (a scaffold around the
    nucleus) or ``"outside"`` (a scaffold expanding the tube). The semiaxes
    and centre may be changed between solves (a load path).
    """

    bodies: tuple = ()

    def __init__(
        self, equatorial_semiaxis_um: float, polar_semiaxis_um: float, centre_z_um: float, side: str = "inside"
    ):
        if side not in ("inside", "outside"):
            raise ValueError(f"side must be 'inside' or 'outside', got {side!r}")
        if equatorial_semiaxis_um <= 0 or polar_semiaxis_um <= 0:
            raise ValueError(
                f"the ellipse's semiaxes must be > 0 um, got a = {equatorial_semiaxis_um!r}, c = {polar_semiaxis_um!r}"
            )
        self.equatorial_semiaxis_um = float(equatorial_semiaxis_um)
        self.polar_semiaxis_um = float(polar_semiaxis_um)
        self.centre_z_um = float(centre_z_um)
        # theta grows from the -z pole along r > 0: rot90 of the tangent points to the axis (inside)
        self.sign = 1.0 if side == "inside" else -1.0

    @property
    def shape(self) -> tuple[float, float, float, float]:
        """What its projections depend on: the semiaxes, the centre and the side."""
        return (self.equatorial_semiaxis_um, self.polar_semiaxis_um, self.centre_z_um, self.sign)

    def _evaluate(self, theta):
        a, c = self.equatorial_semiaxis_um, self.polar_semiaxis_um
        s, k = np.sin(theta), np.cos(theta)
        x = np.stack([a * s, self.centre_z_um - c * k], axis=-1)
        xt = np.stack([a * k, c * s], axis=-1)
        xtt = np.stack([-a * s, c * k], axis=-1)
        return x, xt, xtt

    def project(self, p: np.ndarray) -> Projection:
        grid = np.linspace(0.0, np.pi, 65)
        x, _, _ = self._evaluate(grid)
        start = grid[np.argmin(np.linalg.norm(p[:, None] - x[None], axis=-1), axis=1)]
        theta = _closest_on_curve(p, self._evaluate, start, 0.0, np.pi)
        point, tangent, second = self._evaluate(theta)
        s = len(p)
        empty = np.zeros((s, 0, 2))
        return _finish(
            p,
            point,
            tangent,
            second,
            self.sign,
            np.zeros((s, 0), dtype=int),
            empty,
            empty,
            np.zeros(s, dtype=bool),
            theta,
        )


def _finish(p, point, tangent, second, sign, nodes, weights, dweights, end_point, location) -> Projection:
    normal = sign * (tangent @ _ROT.T) / np.linalg.norm(tangent, axis=1)[:, None]
    gap = np.sum(normal * (p - point), axis=1)
    if np.any(end_point):
        dist = np.linalg.norm(p - point, axis=1)
        gap = np.where(end_point, np.sign(gap) * dist, gap)
    return Projection(gap, point, tangent, second, normal, nodes, weights, dweights, end_point, location)


def _gap_derivatives(p: np.ndarray, pr: Projection):
    """dg/dX (s, 2 + 2J) and d2g/dX2 (s, 2 + 2J, 2 + 2J), X = (p, y_0, ..., y_{J-1}) in (r, z)."""
    s, J = pr.nodes.shape
    eye = np.broadcast_to(np.eye(2), (s, 2, 2))
    # D: (s, 2, 2 + 2J), the relative motion p - x; DT: the motion of the tangent x_t
    D = np.concatenate([eye] + [-eye * pr.weights[:, j, None, :] for j in range(J)], axis=2)
    DT = np.concatenate([np.zeros((s, 2, 2))] + [eye * pr.dweights[:, j, None, :] for j in range(J)], axis=2)
    n, xt = pr.normal, pr.tangent
    G = np.einsum("sk,skX->sX", n, D)
    T = np.einsum("sk,skX->sX", xt, D)
    Nd = np.einsum("sk,skX->sX", n, DT)
    L2 = np.sum(xt * xt, axis=1)
    kappa = np.sum(n * pr.second, axis=1)
    m = L2 - pr.gap * kappa
    outer = lambda u, v: u[:, :, None] * v[:, None, :]
    H = (
        -(outer(T, Nd) + outer(Nd, T)) / m[:, None, None]
        - (kappa / (m * L2))[:, None, None] * outer(T, T)
        - (pr.gap / m)[:, None, None] * outer(Nd, Nd)
    )
    if np.any(pr.end_point):
        i = np.flatnonzero(pr.end_point)
        e = p[i] - pr.point[i]
        dist = np.linalg.norm(e, axis=1)
        sign = np.sign(pr.gap[i])
        unit = e / dist[:, None]
        G[i] = sign[:, None] * np.einsum("sk,skX->sX", unit, D[i])
        B = sign[:, None, None] * (np.eye(2)[None] - outer(unit, unit)) / dist[:, None, None]
        H[i] = np.einsum("skX,skl,slY->sXY", D[i], B, D[i])
    return G, H


class _Kept:
    """One state's projection of the slave points, and the gap derivatives of those
    points found so far at that state (each point's once: the residual, the constraint
    rows and the tangent of one iterate ask for overlapping sets of points)."""

    def __init__(self, points: np.ndarray, projection: Projection):
        self.points, self.projection = points, projection
        # per point: dg/dX, its dofs and d2g/dX2, allocated at the first request, and
        # which points have them
        self.G = self.dofs = self.H = None
        self.have_first = np.zeros(len(points), dtype=bool)
        self.have_second = np.zeros(len(points), dtype=bool)


class AugmentedLagrangianContact:
    """Contact of a slave boundary's nodes with a master surface (:class:`SplineSurface`
    or :class:`RigidEllipse`), by an augmented-Lagrangian penalty.

    ``penalty_kPa_per_um`` is eps, ``smoothing_um`` delta, ``weight`` the share of
    the slave's area this pass carries. ``bodies`` lists
    the slave body, then the master's body if it has one: the energy,
    gradient and Hessian take one displacement vector per body.
    """

    def __init__(
        self,
        slave: ElasticBody,
        slave_boundary: str,
        master: SplineSurface | RigidEllipse,
        penalty_kPa_per_um: float,
        smoothing_um: float = 1e-5,
        weight: float = 1.0,
        state_cache: bool = True,
    ):
        self.slave, self.master = slave, master
        # the last PROJECTIONS_KEPT projections kept (True), or each recomputed (False:
        # the reference, the setting solver.state_cache)
        self.projections_kept = PROJECTIONS_KEPT if state_cache else 0
        self.bodies = (slave,) + tuple(master.bodies)
        self.penalty = float(penalty_kPa_per_um)
        self.delta = float(smoothing_um)
        self.slave_edges = slave.mesh.boundaries[slave_boundary].edges
        self.slave_nodes = slave.mesh.boundaries[slave_boundary].nodes
        # ``weight``: the share of the contact this pass carries (1/2 each for two passes,
        # so that together they are as stiff as one)
        self.areas_um2 = weight * tributary_areas(slave.mesh.points_rz, self.slave_edges)[self.slave_nodes]
        # augmented-Lagrangian multipliers (kPa): the pressure carried at zero gap
        self.multipliers_kPa = np.zeros(len(self.slave_nodes))
        self._projections: list = []

    # ---------------------------------------------------------------- geometry
    def slave_points(self, u_slave: np.ndarray) -> np.ndarray:
        """The deformed slave nodes (s, 2), (r, z)."""
        return self.slave.mesh.points_rz[self.slave_nodes] + BodyMesh.to_rz(u_slave)[self.slave_nodes]

    def projected_points(self, u_slave: np.ndarray) -> np.ndarray:
        """The points whose gaps the energy takes: here the slave nodes."""
        return self.slave_points(u_slave)

    def state(self, u_slave: np.ndarray, *u_master: np.ndarray) -> Projection:
        """Closest points and gaps (um) of the slave points (here its nodes)."""
        return self._projected(u_slave, u_master)[1]

    def node_state(self, u_slave: np.ndarray, *u_master: np.ndarray) -> Projection:
        """Closest points and gaps (um) of the slave nodes (the contact profile's points)."""
        return self.state(u_slave, *u_master)

    def _projected(self, u_slave: np.ndarray, u_master) -> tuple[np.ndarray, Projection]:
        """The slave points and their projection on the master. The master's geometry is
        its displacements (a deformable one) or its shape (a rigid one, changed between
        solves), so the last few projections are kept by both: the energy, the gradient
        and the tangent at one state share one projection."""
        entry = self._entry(u_slave, u_master)
        return entry.points, entry.projection

    def _entry(self, u_slave: np.ndarray, u_master) -> "_Kept":
        """The kept projection of this state (computed and kept where it is not)."""
        key = (np.asarray(u_slave).tobytes(),) + tuple(np.asarray(u).tobytes() for u in u_master)
        if not self.master.bodies:  # a rigid master: its shape, changed between solves
            key += (self.master.shape,)
        for cached_key, value in self._projections:
            if cached_key == key:
                return value
        points = self.projected_points(u_slave)
        value = _Kept(points, self.master.project(points, *u_master))
        self._projections = ([(key, value)] + self._projections)[: self.projections_kept]
        return value

    # ---------------------------------------------------------------- penalty ramp
    def ramp(self, g: np.ndarray, order: int) -> np.ndarray:
        """e(g) (order 0, fJ/um^2), e'(g) (1, kPa), e''(g) (2, kPa/um)."""
        eps, delta = self.penalty, self.delta
        deep, soft = g <= -delta, (g > -delta) & (g < delta)
        out = np.zeros_like(g)
        if order == 0:
            out[deep] = 0.5 * eps * g[deep] ** 2 + eps * delta**2 / 6
            out[soft] = eps * (delta - g[soft]) ** 3 / (12 * delta)
        elif order == 1:
            out[deep] = eps * g[deep]
            out[soft] = -eps * (delta - g[soft]) ** 2 / (4 * delta)
        else:
            out[deep] = eps
            out[soft] = eps * (delta - g[soft]) / (2 * delta)
        return out

    def shifted_gap(self, gap: np.ndarray) -> np.ndarray:
        """g - lambda / eps: the gap the penalty ramp sees (augmented Lagrangian)."""
        return gap - self.multipliers_kPa / self.penalty

    def pressure_kPa(self, u_slave, *u_master) -> np.ndarray:
        """Contact pressure at the slave nodes, -e'(g - lambda/eps) (kPa), per reference area."""
        return -self.ramp(self.shifted_gap(self.state(u_slave, *u_master).gap), 1)

    def penetration_um(self, u_slave, *u_master) -> float:
        """The largest overlap, max(0, -min g) (um)."""
        return float(max(0.0, -self.state(u_slave, *u_master).gap.min()))

    def violation_um(self, u_slave, *u_master) -> float:
        """The largest violation of the contact conditions (um): an overlap, or a
        gap at a point that carries pressure (p > 0 needs g = 0)."""
        gap = self.state(u_slave, *u_master).gap
        pressure = -self.ramp(self.shifted_gap(gap), 1)
        loaded_gap = float(gap[pressure > 0].max(initial=0.0))
        return max(0.0, -float(gap.min()), loaded_gap)

    def augmentation(self, assembly, settings) -> Augmentation:
        """The solver's augmentation of this contact inside ``assembly`` (its bodies'
        displacements taken from the stacked state), with ``settings``' tolerance
        (:class:`nucdeform.model.parameters.ContactSettings`)."""
        return joint_augmentation([self], assembly, settings)

    def stiffen(self, factor: float = 2.0) -> None:
        """Raise the penalty eps by ``factor``; the multipliers keep the pressures they carry."""
        self.penalty *= float(factor)

    def augment(self, u_slave, *u_master, relaxation: float = 1.0) -> None:
        """One Uzawa update of the multipliers, lambda <- lambda + w (p - lambda) with
        p = -e'(g - lambda/eps) (w = 1: the plain update); :meth:`undo` reverts it."""
        self._previous_multipliers = self.multipliers_kPa.copy()
        pressure = self.pressure_kPa(u_slave, *u_master)
        self.multipliers_kPa = self.multipliers_kPa + relaxation * (pressure - self.multipliers_kPa)

    def undo(self) -> None:
        """Back to the multipliers before the last update."""
        self.multipliers_kPa = self._previous_multipliers.copy()

    # ---------------------------------------------------------------- energy
    def energy(self, u_slave, *u_master) -> float:
        g = self.shifted_gap(self.state(u_slave, *u_master).gap)
        return float(np.sum(self.areas_um2 * self.ramp(g, 0)))

    def _active(self, u_slave, u_master):
        """Active slaves: shifted gap, dg/dX, d2g/dX2 and the global dofs of X."""
        p, pr = self._projected(u_slave, u_master)
        shifted = self.shifted_gap(pr.gap)
        active = np.flatnonzero(shifted < self.delta)
        sub = Projection(*(getattr(pr, f)[active] for f in Projection.__dataclass_fields__))
        G, H = _gap_derivatives(p[active], sub)
        nodes_s = self.slave_nodes[active]
        ns = self.slave.ndof
        # X in (r, z) order
        columns = [node_dofs(nodes_s, "r"), node_dofs(nodes_s, "z")]
        for j in range(sub.nodes.shape[1]):
            columns += [ns + node_dofs(sub.nodes[:, j], "r"), ns + node_dofs(sub.nodes[:, j], "z")]
        return active, shifted[active], G, H, np.stack(columns, axis=1)

    def _ndof(self) -> int:
        return sum(b.ndof for b in self.bodies)

    def _split(self, vector):
        offsets = np.cumsum([0] + [b.ndof for b in self.bodies])
        return [vector[offsets[i] : offsets[i + 1]] for i in range(len(self.bodies))]

    def gradient(self, u_slave, *u_master) -> list[np.ndarray]:
        active, g, G, _, dofs = self._active(u_slave, u_master)
        coeff = self.areas_um2[active] * self.ramp(g, 1)
        out = np.zeros(self._ndof())
        np.add.at(out, dofs.ravel(), (coeff[:, None] * G).ravel())
        return self._split(out)

    def hessian_triplets(self, u_slave, *u_master) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tangent as (rows, columns, values) in the dofs of ``bodies`` stacked (duplicates
        summed), for the assembly to add without forming blocks."""
        active, g, G, H, dofs = self._active(u_slave, u_master)
        A = self.areas_um2[active]
        K = (A * self.ramp(g, 2))[:, None, None] * G[:, :, None] * G[:, None, :]
        K += (A * self.ramp(g, 1))[:, None, None] * H
        rows = np.broadcast_to(dofs[:, :, None], K.shape).ravel()
        cols = np.broadcast_to(dofs[:, None, :], K.shape).ravel()
        return rows, cols, K.ravel()

    def hessian(self, u_slave, *u_master) -> list[list[sp.spmatrix]]:
        n = self._ndof()
        rows, cols, values = self.hessian_triplets(u_slave, *u_master)
        full = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsr()
        offsets = np.cumsum([0] + [b.ndof for b in self.bodies])
        blocks = range(len(self.bodies))
        return [[full[offsets[i] : offsets[i + 1], offsets[j] : offsets[j + 1]] for j in blocks] for i in blocks]


def contact_augmentations(contacts, assembly, settings) -> list[Augmentation]:
    """The contacts' augmentation loop (:func:`joint_augmentation`), or none where their
    multipliers are exact (``settings.multipliers = "active_set"``): those need none."""
    if settings.multipliers == "active_set":
        return []
    return [joint_augmentation(list(contacts), assembly, settings)]


def joint_augmentation(contacts, assembly, settings) -> Augmentation:
    """One augmentation of several contacts inside ``assembly``: every update moves all
    their multipliers, and the violation is the largest of theirs (so the two passes
    of a two-pass contact both meet ``settings.penetration_tolerance_nm``)."""
    contacts = list(contacts)

    def update(x, relaxation=1.0):
        for contact in contacts:
            contact.augment(*assembly.term_states(contact, x), relaxation=relaxation)

    def each(method):
        return lambda: [getattr(contact, method)() for contact in contacts]

    return Augmentation(
        violation=lambda x: max(c.violation_um(*assembly.term_states(c, x)) for c in contacts),
        update=update,
        tolerance_um=1e-3 * settings.penetration_tolerance_nm,
        max_updates=settings.max_augmentations,
        stiffen=each("stiffen"),
        undo=each("undo"),
    )


def contact_force_nN(contacts, assembly, x: np.ndarray, body: ElasticBody) -> np.ndarray:
    """The total contact force (nN) the ``contacts`` exert on ``body``'s nodes in the
    stacked state ``x``, -dPi_c/du summed over the contacts, in FElupe's dof order
    (2 k: z, 2 k + 1: r of node k)."""
    force = np.zeros(body.ndof)
    for contact in contacts:
        if any(b is body for b in contact.bodies):
            gradients = contact.gradient(*assembly.term_states(contact, x))
            force -= gradients[[b is body for b in contact.bodies].index(True)]
    return force


# the share of an axis edge's middle function that each end takes in the weights'
# basis (Wohlmuth, Popp, Gee and Wall 2012 modify quadratic bases by the same 1/5)
AXIS_EDGE_SHARE = 0.2


def _multiplier_basis(N: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The functions N^_j(xi_q) (e, q, 3) that weigh each slave edge's gaps: the edge's
    shape functions N (3, q), except on an edge with an end on the axis (r = 0 at X[e, 0]
    or X[e, 2], (e, 3, 2) reference (r, z)). There, in the measure 2 pi r ds, the axis
    node's weight int N_end r ds vanishes (exactly, on a straight edge: int_0^1 s (1 - s)
    (1 - 2 s) ds = 0), so its mean gap g~/A is undefined and its constraint empty. Each
    end takes a share AXIS_EDGE_SHARE of the middle function,

        N^_end = N_end + share N_mid,   N^_mid = (1 - 2 share) N_mid,

    which keeps the partition of unity (sum_j g~_j is still the integral of the gap) and
    gives the axis node the weight share x int N_mid r ds > 0."""
    basis = np.broadcast_to(N.T, (len(X), N.shape[1], 3)).copy()
    length = np.linalg.norm(X[:, 2] - X[:, 0], axis=1)
    on_axis = np.minimum(np.abs(X[:, 0, 0]), np.abs(X[:, 2, 0])) < 1e-9 * length
    share = AXIS_EDGE_SHARE * N[1].T
    basis[on_axis, :, 0] += share
    basis[on_axis, :, 2] += share
    basis[on_axis, :, 1] *= 1 - 2 * AXIS_EDGE_SHARE
    return basis


class SegmentContact(AugmentedLagrangianContact):
    """Segment-to-segment (mortar) contact of a slave boundary's surface with a master
    surface: the constraint on each slave node is its *weighted* gap, integrated over the
    slave's quadratic edges, with the same augmented-Lagrangian penalty as
    :class:`AugmentedLagrangianContact`.

    Formulation
    -----------
    With the slave's quadratic shape functions N_j on its surface of revolution, each
    slave node j has the weighted (mortar) gap and its mean,

        g~_j = int_slave N_j g 2 pi R dS ~ sum_q W_jq g(x_q),   gbar_j = g~_j / A_j,
        W_jq = N_j(xi_q) w_q 2 pi R(xi_q) |dX/dxi|(xi_q),       A_j = sum_q W_jq,

    (on an edge with an end on the axis, N_j in a modified basis: :func:`_multiplier_basis`)

    where the sum runs over the Gauss-Legendre points q of the edges around j
    (``points_per_edge`` each), x_q = sum_a N_a(xi_q) x_a the deformed point and g its
    signed closest-point gap to the master (as a node's; A_j is the node's tributary
    area). The energy is the node-wise penalty of the mean weighted gaps,

        Pi_c = sum_j A_j e(gbar_j - lambda_j / eps),

    so there are as many multipliers as slave nodes (the constraints g~_j >= 0 are not
    more than the slave's dofs allow, as a penalty at every Gauss point would be), but the
    gap they constrain is sampled on the surface between the nodes. Since gbar_j is a
    fixed linear combination of the points' gaps, and x_q is linear in its edge's nodes,

        dPi/dX = sum_q c_q dg_q/dX,                    c_q = sum_j e'(gbar_j) W_jq,
        d2Pi/dX2 = sum_j A_j e''(gbar_j) dgbar_j dgbar_j^T + sum_q c_q d2g_q/dX2,

    with dg_q/dx_a = N_a dg/dp and d2g_q/dx_a dx_b = N_a N_b d2g/dp2 (the node's
    derivatives by the chain rule): residual and tangent stay exact. The Uzawa update
    moves lambda_j to the node's pressure -e'(gbar_j - lambda_j / eps).

    Why: a node carries the pressure of its whole tributary area at its own gap, so as the
    master's curvature slides past the slave's nodes the energy rises and falls at the
    node spacing (the path force's ripple), and the master's nodes, unseen, can pierce the
    slave between its nodes (what the second pass of the nodal contact was for).
    """

    def __init__(
        self,
        slave: ElasticBody,
        slave_boundary: str,
        master: SplineSurface | RigidEllipse,
        penalty_kPa_per_um: float,
        smoothing_um: float = 1e-5,
        weight: float = 1.0,
        state_cache: bool = True,
        points_per_edge: int = 4,
        multipliers: str = "augmented",
    ):
        super().__init__(slave, slave_boundary, master, penalty_kPa_per_um, smoothing_um, weight, state_cache)
        if multipliers not in MULTIPLIER_METHODS:
            raise ValueError(f"multipliers must be one of {MULTIPLIER_METHODS}, got {multipliers!r}")
        # "active_set": the multipliers are unknowns of Newton's method
        # (:mod:`nucdeform.mechanics.active_set`), and this term is the Lagrangian's
        # contact part at the current multipliers, -sum_j lambda_j g~_j
        self.multiplier_method = multipliers
        xi, w = np.polynomial.legendre.leggauss(int(points_per_edge))
        N, dN = quadratic_edge_functions(xi)  # (3 nodes, q)
        X = slave.mesh.points_rz[self.slave_edges]  # (e, 3, 2)
        r = np.einsum("ea,aq->eq", X[..., 0], N)
        ds = np.linalg.norm(np.einsum("eak,aq->eqk", X, dN), axis=-1)
        self.shape_functions = N
        # the quadrature points' three slave nodes and their shape functions there
        self.point_nodes = np.repeat(self.slave_edges, len(xi), axis=0)  # (e q, 3) mesh node numbers
        self.point_weights = np.tile(N.T, (len(self.slave_edges), 1))  # (e q, 3)
        point_areas = weight * (2 * np.pi * r * ds * w[None]).ravel()  # (e q,) um^2
        # W (slave nodes x points): N_j(xi_q) times the point's area
        position = np.full(len(slave.mesh.points_rz), -1)
        position[self.slave_nodes] = np.arange(len(self.slave_nodes))  # mesh node -> row of W
        rows = position[self.point_nodes].ravel()
        cols = np.repeat(np.arange(len(point_areas)), 3)
        multiplier_basis = _multiplier_basis(N, X)  # (e, q, 3)
        values = (multiplier_basis.reshape(-1, 3) * point_areas[:, None]).ravel()
        self.mortar_weights = sp.csr_matrix((values, (rows, cols)), shape=(len(self.slave_nodes), len(point_areas)))
        self.areas_um2 = np.asarray(self.mortar_weights.sum(axis=1)).ravel()  # = the nodes' tributary areas
        self._weight_sets: list = []

    def projected_points(self, u_slave: np.ndarray) -> np.ndarray:
        """The deformed quadrature points (e q, 2), (r, z), whose gaps the energy takes."""
        x = self.slave.mesh.points_rz[self.slave_edges] + BodyMesh.to_rz(u_slave)[self.slave_edges]
        return np.einsum("eak,aq->eqk", x, self.shape_functions).reshape(-1, 2)

    def node_state(self, u_slave: np.ndarray, *u_master: np.ndarray) -> Projection:
        """Closest points and gaps (um) of the slave *nodes* (the profile's points)."""
        return self.master.project(self.slave_points(u_slave), *u_master)

    def mean_gap(self, u_slave, *u_master) -> np.ndarray:
        """gbar_j = g~_j / A_j, each slave node's mean weighted gap (um)."""
        return (self.mortar_weights @ self.state(u_slave, *u_master).gap) / self.areas_um2

    def weighted_gap(self, u_slave, *u_master) -> np.ndarray:
        """g~_j = sum_q W_jq g(x_q), each slave node's weighted gap (um^3)."""
        return self.mortar_weights @ self.state(u_slave, *u_master).gap

    def pressure_kPa(self, u_slave, *u_master) -> np.ndarray:
        """The slave nodes' contact pressures (kPa, per reference area): -e'(gbar - lambda/eps),
        or the multipliers themselves where they are exact (``multipliers = "active_set"``)."""
        if self.multiplier_method == "active_set":
            return self.multipliers_kPa.copy()
        return -self.ramp(self.shifted_gap(self.mean_gap(u_slave, *u_master)), 1)

    def penetration_um(self, u_slave, *u_master) -> float:
        """The largest overlap at the quadrature points and the slave's nodes (um)."""
        points = self.state(u_slave, *u_master).gap
        nodes = self.node_state(u_slave, *u_master).gap
        return float(max(0.0, -points.min(), -nodes.min()))

    def violation_um(self, u_slave, *u_master) -> float:
        """The largest violation of the weighted contact conditions (um): a mean weighted
        gap below zero, or above it at a node that carries pressure."""
        gap = self.mean_gap(u_slave, *u_master)
        pressure = self.pressure_kPa(u_slave, *u_master)
        return max(0.0, -float(gap.min()), float(gap[pressure > 0].max(initial=0.0)))

    def energy(self, u_slave, *u_master) -> float:
        if self.multiplier_method == "active_set":
            return -float(self.multipliers_kPa @ self.weighted_gap(u_slave, *u_master))
        g = self.shifted_gap(self.mean_gap(u_slave, *u_master))
        return float(np.sum(self.areas_um2 * self.ramp(g, 0)))

    def _point_derivatives(self, u_slave, u_master, points: np.ndarray, second: bool = True):
        """dg/dX and (with ``second``) d2g/dX2 of the quadrature points ``points`` in their
        local dofs (the edge's three nodes, then the master's), and those dofs' global
        numbers; each point's computed once per kept state."""
        entry = self._entry(u_slave, u_master)
        points = np.asarray(points, dtype=int)
        if len(points) == 0:
            return self._derivatives_at(entry, points, second)
        missing = points[~(entry.have_second if second else entry.have_first)[points]]
        if len(missing):
            G, H, dofs = self._derivatives_at(entry, missing, second)
            if entry.G is None:
                n = len(entry.points)
                entry.G, entry.dofs = np.empty((n, G.shape[1])), np.empty((n, G.shape[1]), dtype=dofs.dtype)
            entry.G[missing], entry.dofs[missing] = G, dofs
            entry.have_first[missing] = True
            if second:
                if entry.H is None:
                    entry.H = np.empty((len(entry.points),) + H.shape[1:])
                entry.H[missing] = H
                entry.have_second[missing] = True
        return entry.G[points], (entry.H[points] if second else None), entry.dofs[points]

    def _derivatives_at(self, entry: "_Kept", points: np.ndarray, second: bool):
        """:meth:`_point_derivatives` of ``points``, computed."""
        p, pr = entry.points, entry.projection
        sub = Projection(*(getattr(pr, f)[points] for f in Projection.__dataclass_fields__))
        G, H = _gap_derivatives(p[points], sub)
        # X = (p, y) -> (x_1, x_2, x_3, y) with p = sum_a N_a x_a: the chain rule block by block
        Na = self.point_weights[points]  # (s, 3)
        s = len(G)
        G = np.concatenate([(Na[:, :, None] * G[:, None, :2]).reshape(s, 6), G[:, 2:]], axis=1)
        if second:
            Hpp, Hpm, Hmm = H[:, :2, :2], H[:, :2, 2:], H[:, 2:, 2:]
            full = np.empty((s, G.shape[1], G.shape[1]))
            pp = Na[:, :, None, None, None] * Na[:, None, None, :, None] * Hpp[:, None, :, None, :]
            full[:, :6, :6] = pp.reshape(s, 6, 6)
            pm = (Na[:, :, None, None] * Hpm[:, None]).reshape(s, 6, Hpm.shape[2])
            full[:, :6, 6:] = pm
            full[:, 6:, :6] = pm.transpose(0, 2, 1)
            full[:, 6:, 6:] = Hmm
            H = full
        nodes = self.point_nodes[points]
        columns = []
        for a in range(3):
            columns += [node_dofs(nodes[:, a], "r"), node_dofs(nodes[:, a], "z")]
        for j in range(sub.nodes.shape[1]):
            columns += [self.slave.ndof + node_dofs(sub.nodes[:, j], "r"),
                        self.slave.ndof + node_dofs(sub.nodes[:, j], "z")]  # fmt: skip
        return G, H, np.stack(columns, axis=1)

    def _active(self, u_slave, u_master, second: bool = True):
        """The active slave nodes, their shifted mean gaps, and every quadrature point that
        one of them weighs: the weights, dg/dX, d2g/dX2 (with ``second``) and global dofs.
        With exact multipliers the nodes that carry one, with e'(gbar) = -lambda (so that
        the sums below are those of -sum_j lambda_j g~_j) and e'' = 0."""
        if self.multiplier_method == "active_set":
            loaded = np.flatnonzero(self.multipliers_kPa != 0)
            points, weights = self._weights_of(loaded)
            G, H, dofs = self._point_derivatives(u_slave, u_master, points, second)
            return loaded, None, weights, G, H, dofs
        shifted = self.shifted_gap(self.mean_gap(u_slave, *u_master))
        active = np.flatnonzero(shifted < self.delta)
        points, weights = self._weights_of(active)  # (active nodes, points)
        G, H, dofs = self._point_derivatives(u_slave, u_master, points, second)
        return active, shifted[active], weights, G, H, dofs

    def _weights_of(self, nodes: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
        """The quadrature points that the slave ``nodes`` weigh, and W restricted to those
        rows and columns; the last few sets kept (an iteration's residual, rows and tangent
        ask for the same ones, and the active set settles)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        key = nodes.tobytes()
        for cached_key, value in self._weight_sets:
            if cached_key == key:
                return value
        weights = self.mortar_weights[nodes]
        points = np.unique(weights.indices)
        value = (points, weights[:, points].tocsr())
        self._weight_sets = ([(key, value)] + self._weight_sets)[:WEIGHT_SETS_KEPT]
        return value

    def _slopes(self, active, g, order: int) -> np.ndarray:
        """e'(gbar) (order 1) or e''(gbar) (order 2) of the ``active`` nodes; with exact
        multipliers -lambda and 0."""
        if self.multiplier_method == "active_set":
            return -self.multipliers_kPa[active] if order == 1 else np.zeros(len(active))
        return self.ramp(g, order)

    def constraint_rows(self, u_slave, u_master, nodes: np.ndarray) -> sp.csr_matrix:
        """dg~_j/dX of the slave ``nodes`` (um^2), rows in the dofs of ``bodies`` stacked."""
        points, weights = self._weights_of(nodes)
        G, _, dofs = self._point_derivatives(u_slave, u_master, points, second=False)
        gradients = sp.csr_matrix(
            (G.ravel(), (np.repeat(np.arange(len(G)), G.shape[1]), dofs.ravel())), shape=(len(G), self._ndof())
        )
        return (weights @ gradients).tocsr()

    def gradient(self, u_slave, *u_master) -> list[np.ndarray]:
        active, g, weights, G, _, dofs = self._active(u_slave, u_master, second=False)
        c = weights.T @ self._slopes(active, g, 1)  # c_q = sum_j e'(gbar_j) W_jq
        out = np.zeros(self._ndof())
        np.add.at(out, dofs.ravel(), (c[:, None] * G).ravel())
        return self._split(out)

    def hessian_triplets(self, u_slave, *u_master) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        active, g, weights, G, H, dofs = self._active(u_slave, u_master)
        c = weights.T @ self._slopes(active, g, 1)
        K = c[:, None, None] * H
        rows = [np.broadcast_to(dofs[:, :, None], K.shape).ravel()]
        cols = [np.broadcast_to(dofs[:, None, :], K.shape).ravel()]
        values = [K.ravel()]
        if self.multiplier_method == "active_set":
            return np.concatenate(rows), np.concatenate(cols), np.concatenate(values)
        # sum_j A_j e''(gbar_j) dgbar_j dgbar_j^T, dgbar_j = sum_q (W_jq / A_j) dg_q/dX
        point_gradients = sp.csr_matrix(
            (G.ravel(), (np.repeat(np.arange(len(G)), G.shape[1]), dofs.ravel())), shape=(len(G), self._ndof())
        )
        A = self.areas_um2[active]
        mean_gradients = sp.diags(1.0 / A) @ weights @ point_gradients
        outer = (mean_gradients.T @ sp.diags(A * self.ramp(g, 2)) @ mean_gradients).tocoo()
        rows.append(outer.row)
        cols.append(outer.col)
        values.append(outer.data)
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(values)
