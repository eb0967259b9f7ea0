"""Follower pressure on a boundary, as a conservative potential.

A pressure p acting on a surface of revolution that, with the axis and with
planes z = const whose points do not move axially, bounds a volume V, does
the work p dV. Its potential is

    Pi = -p V  (pressure from the enclosed side, e.g. an inflated cavity),
    Pi = +p V  (pressure from outside, e.g. external compression),

with, along the boundary's generating curve (r(s), z(s)) in the deformed state,

    V = s_ref * int pi r^2 dz

(s_ref = +-1 makes V positive in the reference state). On a quadratic edge
with shape functions N_a(xi), r = N_a r_a, z = N_a z_a:

    dV/dr_a = s int 2 pi r N_a z' dxi,            dV/dz_a = s int pi r^2 N_a' dxi,
    d2V/dr_a dr_b = s int 2 pi N_a N_b z' dxi,     d2V/dr_a dz_b = s int 2 pi r N_a N_b' dxi,
    d2V/dz_a dz_b = 0.

The integrand is a polynomial of degree 5 in xi: 3-point Gauss is exact, so
the residual and tangent are exact derivatives of the potential (a follower
load with a symmetric tangent, since the load is conservative).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .bodies import ElasticBody
from .geometry import BodyMesh, Boundary, EdgeQuadrature, node_dofs, quadratic_edge_functions

__all__ = ["FollowerPressure", "EnclosedVolume", "enclosed_volume", "Suction", "smoothstep"]


def _volume_terms(x_rz_edges: np.ndarray):
    """r, z' at the Gauss points of each edge; x_rz_edges has shape (edges, 3, 2)."""
    r = np.einsum("ea,aq->eq", x_rz_edges[..., 0], EdgeQuadrature.N)
    dz = np.einsum("ea,aq->eq", x_rz_edges[..., 1], EdgeQuadrature.dN)
    return r, dz


def enclosed_volume(points_rz: np.ndarray, boundary: Boundary) -> float:
    """Signed int pi r^2 dz along the boundary's chain, um^3 (positive when z grows)."""
    r, dz = _volume_terms(points_rz[boundary.edges])
    return float(np.sum(np.pi * r**2 * dz * EdgeQuadrature.weights))


class EnclosedVolume:
    """The volume V(u) (um^3) a named boundary of a body encloses with the axis, with its
    derivatives in the body's dofs (FElupe order); V > 0 in the reference state.

    For a chain from pole to pole (both ends on the axis) this is exactly the volume of
    the deformed cavity it bounds, whatever the body's axial position."""

    def __init__(self, body: ElasticBody, boundary: str):
        self.body = body
        self.boundary = body.mesh.boundaries[boundary]
        reference = enclosed_volume(body.mesh.points_rz, self.boundary)
        self.orientation = 1.0 if reference >= 0 else -1.0
        self.reference_um3 = abs(reference)
        edges = self.boundary.edges
        self.dof_r = node_dofs(edges, "r")
        self.dof_z = node_dofs(edges, "z")
        nodes = self.boundary.nodes
        self.dofs = np.stack([node_dofs(nodes, "z"), node_dofs(nodes, "r")], axis=1).ravel()  # per node (z, r)

    def _terms(self, u: np.ndarray):
        x = self.body.mesh.points_rz + BodyMesh.to_rz(u)
        return _volume_terms(x[self.boundary.edges])

    def value(self, u: np.ndarray) -> float:
        r, dz = self._terms(u)
        return self.orientation * float(np.sum(np.pi * r**2 * dz * EdgeQuadrature.weights))

    def gradient(self, u: np.ndarray) -> np.ndarray:
        """dV/du (um^2), flat, the body's dofs."""
        r, dz = self._terms(u)
        w, s = EdgeQuadrature.weights, self.orientation
        d_r = s * np.einsum("eq,aq,eq,q->ea", 2 * np.pi * r, EdgeQuadrature.N, dz, w)
        d_z = s * np.einsum("eq,aq,q->ea", np.pi * r**2, EdgeQuadrature.dN, w)
        g = np.zeros(self.body.ndof)
        np.add.at(g, self.dof_r.ravel(), d_r.ravel())
        np.add.at(g, self.dof_z.ravel(), d_z.ravel())
        return g

    def hessian_triplets(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """d2V/du2 (um) as (rows, cols, values) in the body's dofs (duplicates summed)."""
        r, dz = self._terms(u)
        N, dN, w, s = EdgeQuadrature.N, EdgeQuadrature.dN, EdgeQuadrature.weights, self.orientation
        k_rr = s * np.einsum("aq,bq,eq,q->eab", 2 * np.pi * N, N, dz, w)
        k_rz = s * np.einsum("aq,bq,eq,q->eab", 2 * np.pi * N, dN, r, w)
        rows = [self.dof_r[:, :, None], self.dof_r[:, :, None], self.dof_z[:, :, None]]
        cols = [self.dof_r[:, None, :], self.dof_z[:, None, :], self.dof_r[:, None, :]]
        vals = [k_rr, k_rz, np.transpose(k_rz, (0, 2, 1))]
        I = np.concatenate([np.broadcast_to(rw, v.shape).ravel() for rw, v in zip(rows, vals)])
        J = np.concatenate([np.broadcast_to(cl, v.shape).ravel() for cl, v in zip(cols, vals)])
        return I, J, np.concatenate([v.ravel() for v in vals])

    def hessian(self, u: np.ndarray) -> sp.csr_matrix:
        I, J, V = self.hessian_triplets(u)
        n = self.body.ndof
        return sp.coo_matrix((V, (I, J)), shape=(n, n)).tocsr()


class FollowerPressure:
    """Pressure ``pressure_kPa`` (times ``scale``) on a named boundary of a body."""

    def __init__(self, body: ElasticBody, boundary: str, pressure_kPa: float, side: str = "inside"):
        if side not in ("inside", "outside"):
            raise ValueError(f"side must be 'inside' or 'outside', got {side!r}")
        self.body = body
        self.enclosed = EnclosedVolume(body, boundary)
        self.boundary = self.enclosed.boundary
        self.pressure_kPa = float(pressure_kPa)
        self.scale = 1.0
        self.bodies = (body,)
        # potential = sign * p * V; pressure from inside does work +p dV
        self.sign = -1.0 if side == "inside" else 1.0

    @property
    def pressure(self) -> float:
        return self.scale * self.pressure_kPa

    def volume(self, u: np.ndarray) -> float:
        """Enclosed volume (um^3) in the deformed state, positive."""
        return self.enclosed.value(u)

    def energy(self, u: np.ndarray) -> float:
        return self.sign * self.pressure * self.volume(u)

    def gradient(self, u: np.ndarray) -> list[np.ndarray]:
        return [self.sign * self.pressure * self.enclosed.gradient(u)]

    def hessian(self, u: np.ndarray) -> list[list[sp.spmatrix]]:
        return [[self.sign * self.pressure * self.enclosed.hessian(u)]]


def smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The C2 step 6u^5 - 15u^4 + 10u^3 on [0, 1] (0 below, 1 above) and its first two
    derivatives in u."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2), 30 * u**2 * (1 - u) ** 2, 60 * u * (1 - u) * (1 - 2 * u)


def _smooth_ramp(u: np.ndarray) -> np.ndarray:
    """The integral of :func:`smoothstep` from 0: max(0, u - 1/2) rounded over [0, 1]."""
    inside = np.clip(u, 0.0, 1.0)
    return inside**4 * (inside**2 - 3 * inside + 2.5) + np.maximum(u - 1.0, 0.0)


class Suction:
    """A pressure difference ``pressure_kPa`` (times ``scale``) that sucks a body into a
    pipette: it pulls on the part of the body's boundary inside the bore, the cylinder
    r < ``bore_radius_um`` beyond the mouth plane z = ``mouth_z_um``.

    The load is conservative: its potential is -dP V_in, V_in the volume of the body inside
    that fixed region. Its variation is int n . du dA over the body's surface inside the
    region only (the region's own walls do not move), which is the suction on the surface
    inside the pipette: a follower load, decided by the deformed positions at every Newton
    iteration, its net axial force dP pi R_p^2 once the body fills the bore at the mouth.
    Along the boundary's generating curve,

        V_in = s int pi m(r)^2 H(z) G(r) dz,

    m(r) = min(r, R_p) (the cross-section within the bore), H the step across the mouth
    plane, rounded (C2) over ``mouth_width_um`` (default ``edge_width_um``), and G a step
    down across ``wall_limit_um`` (None: no such cut). The radial edges are rounded over
    ``edge_width_um``, so that the load's derivatives are continuous as the surface slides
    through them. The edges' integrals use ``points_per_edge`` Gauss points; the residual
    and tangent are the exact derivatives of that sum (a symmetric tangent).

    Varied, V_in gives a pressure dP H(z) (m^2 G)'(r) / (2 r) normal to the surface: the
    load acts only where m^2 G changes with r. With G = 1 that is the surface inside the
    bore's cylinder and nothing beside it, wherever the body bulges; where the surface
    crosses H's band outside the cylinder, it carries nothing. So the net axial pull is
    exactly dP pi R_p^2 when the whole surface inside the cylinder lies beyond H's band,
    which is then free to be wide (resolved by the Gauss points of coarse elements) and far
    from the mouth: see :func:`~nucdeform.orchestration.aspiration.build_aspiration`."""

    def __init__(self, body: ElasticBody, boundary: str, pressure_kPa: float, mouth_z_um: float, bore_radius_um: float,
                 wall_limit_um: float | None, edge_width_um: float, points_per_edge: int = 8,
                 mouth_width_um: float | None = None):  # fmt: skip
        self.body = body
        self.bodies = (body,)
        self.boundary = body.mesh.boundaries[boundary]
        self.pressure_kPa, self.scale = float(pressure_kPa), 1.0
        self.mouth_z_um, self.bore_radius_um = float(mouth_z_um), float(bore_radius_um)
        self.wall_limit_um = None if wall_limit_um is None else float(wall_limit_um)
        self.edge_width_um = float(edge_width_um)
        self.mouth_width_um = self.edge_width_um if mouth_width_um is None else float(mouth_width_um)
        self.orientation = 1.0 if enclosed_volume(body.mesh.points_rz, self.boundary) >= 0 else -1.0
        xi, self.weights = np.polynomial.legendre.leggauss(int(points_per_edge))
        self.N, self.dN = quadratic_edge_functions(xi)
        edges = self.boundary.edges
        self.dof_r, self.dof_z = node_dofs(edges, "r"), node_dofs(edges, "z")

    @property
    def pressure(self) -> float:
        return self.scale * self.pressure_kPa

    def _integrand(self, u: np.ndarray):
        """At the Gauss points: r, z', H and its z-derivatives, q = m^2 G and its r-derivatives."""
        x = (self.body.mesh.points_rz + BodyMesh.to_rz(u))[self.boundary.edges]
        r = np.einsum("ea,aq->eq", x[..., 0], self.N)
        z = np.einsum("ea,aq->eq", x[..., 1], self.N)
        dz = np.einsum("ea,aq->eq", x[..., 1], self.dN)
        width = self.edge_width_um
        band = self.mouth_width_um
        H, H1, H2 = smoothstep((z - self.mouth_z_um) / band + 0.5)
        u_bore = (r - self.bore_radius_um) / width + 0.5
        beyond, beyond1, _ = smoothstep(u_bore)
        m = r - width * _smooth_ramp(u_bore)
        m1, m2 = 1.0 - beyond, -beyond1 / width
        if self.wall_limit_um is None:
            G, G1, G2 = 1.0, 0.0, 0.0
        else:
            step, step1, step2 = smoothstep((r - self.wall_limit_um) / width + 0.5)
            G, G1, G2 = 1.0 - step, -step1 / width, -step2 / width**2
        q = m**2 * G
        q1 = 2 * m * m1 * G + m**2 * G1
        q2 = 2 * (m1**2 + m * m2) * G + 4 * m * m1 * G1 + m**2 * G2
        return dz, H, H1 / band, H2 / band**2, q, q1, q2

    def volume(self, u: np.ndarray) -> float:
        """V_in (um^3): the body's volume inside the bore beyond the mouth plane."""
        dz, H, _, _, q, _, _ = self._integrand(u)
        return self.orientation * float(np.sum(np.pi * q * H * dz * self.weights))

    def energy(self, u: np.ndarray) -> float:
        return -self.pressure * self.volume(u)

    def gradient(self, u: np.ndarray) -> list[np.ndarray]:
        dz, H, H1, _, q, q1, _ = self._integrand(u)
        w = self.orientation * np.pi * self.weights
        g = np.zeros(self.body.ndof)
        np.add.at(g, self.dof_r.ravel(), np.einsum("eq,aq,q->ea", q1 * H * dz, self.N, w).ravel())
        d_z = np.einsum("eq,aq,q->ea", q * H1 * dz, self.N, w) + np.einsum("eq,aq,q->ea", q * H, self.dN, w)
        np.add.at(g, self.dof_z.ravel(), d_z.ravel())
        return [-self.pressure * g]

    def hessian(self, u: np.ndarray) -> list[list[sp.spmatrix]]:
        dz, H, H1, H2, q, q1, q2 = self._integrand(u)
        w = self.orientation * np.pi * self.weights
        N, dN = self.N, self.dN

        def block(f, A, B):
            return np.einsum("eq,aq,bq,q->eab", f, A, B, w)

        k_rr = block(q2 * H * dz, N, N)
        k_rz = block(q1 * H1 * dz, N, N) + block(q1 * H, N, dN)
        k_zz = block(q * H2 * dz, N, N) + block(q * H1, N, dN) + block(q * H1, dN, N)
        rows = [self.dof_r[:, :, None], self.dof_r[:, :, None], self.dof_z[:, :, None], self.dof_z[:, :, None]]
        cols = [self.dof_r[:, None, :], self.dof_z[:, None, :], self.dof_r[:, None, :], self.dof_z[:, None, :]]
        vals = [k_rr, k_rz, np.transpose(k_rz, (0, 2, 1)), k_zz]
        I = np.concatenate([np.broadcast_to(rw, v.shape).ravel() for rw, v in zip(rows, vals)])
        J = np.concatenate([np.broadcast_to(cl, v.shape).ravel() for cl, v in zip(cols, vals)])
        V = -self.pressure * np.concatenate([v.ravel() for v in vals])
        n = self.body.ndof
        return [[sp.coo_matrix((V, (I, J)), shape=(n, n)).tocsr()]]
