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
from .geometry import BodyMesh, Boundary, EdgeQuadrature, node_dofs

__all__ = ["FollowerPressure", "EnclosedVolume", "enclosed_volume"]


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
