"""Frictionless contact in axisymmetry: a penalty on the signed gap.

Formulation (node-to-segment, one pass)
---------------------------------------
Slave points are the nodes s of the nucleus's outer surface, each with the
tributary area of the surface of revolution in the reference state,

    A_s = int N_s 2 pi R dS   (um^2, positive for quadratic edges).

The master is the tube's inner surface with its quadratic edges, a curve
that is smooth inside each edge (straight segments would put a kink in the
gap at every node and make Newton's method cycle). The signed gap g_s is the
distance from the slave point p to its closest point x(xi) on the nearest
master edge, positive on the lumen side: with n = rot90(x_xi)/|x_xi|,

    g = n . (p - x(xi)),   (p - x(xi)) . x_xi(xi) = 0,
    dg/dp = n,  dg/dx_a = -N_a(xi) n,

and the second derivatives in :meth:`PenaltyContact._active_derivatives`.
Beyond an edge's end the nearest point is a node v and g = +-|p - v|.
The contact energy and the contact pressure (kPa) are

    Pi_c = sum_s A_s e(g_s),     p_s = -e'(g_s),

with a penalty ramp made twice differentiable over a width delta (so that
Newton's method does not cycle when a node enters or leaves contact):

    e(g) = eps/2 g^2 + eps delta^2 / 6        g <= -delta,
    e(g) = eps (delta - g)^3 / (12 delta)     -delta < g < delta,
    e(g) = 0                                  g >= delta,

i.e. p = eps (-g) for g <= -delta, the plain penalty with ``eps`` in kPa/um;
the penetration is about p / eps. Residual
and tangent are the exact first and second derivatives of Pi_c for a fixed
choice of nearest segment (the choice changes only where the two candidates
give the same gap). Action equals reaction by construction: Pi_c depends
only on differences of positions, so its forces on the two bodies sum to zero.

A rigid analytic surface (an ellipse r^2/a^2 + (z-z0)^2/c^2 = 1) is in
:class:`RigidEllipseContact`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .bodies import ElasticBody
from .geometry import BodyMesh
from .loads import EdgeQuadrature

__all__ = ["PenaltyContact", "tributary_areas", "ContactState"]

_ROT = np.array([[0.0, -1.0], [1.0, 0.0]])  # rot90 in (r, z): (a, b) -> (-b, a)


def _shape(xi: np.ndarray):
    """Quadratic edge shape functions (start, middle, end) and their first and second
    derivatives at xi in [-1, 1]; each of shape xi.shape + (3,)."""
    N = np.stack([xi * (xi - 1) / 2, 1 - xi**2, xi * (xi + 1) / 2], axis=-1)
    dN = np.stack([xi - 0.5, -2 * xi, xi + 0.5], axis=-1)
    ddN = np.broadcast_to(np.array([1.0, -2.0, 1.0]), xi.shape + (3,))
    return N, dN, ddN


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


class ContactState:
    """Gaps and nearest features of every slave node, for one configuration."""

    def __init__(self, gap, segment, xi, vertex_region):
        self.gap = gap
        self.segment = segment
        self.xi = xi
        self.vertex_region = vertex_region


class PenaltyContact:
    """Penalty contact of a slave surface (nucleus outer) on a master surface (tube inner).

    ``penalty_kPa_per_um`` is eps; ``master_normal_sign`` = +1 when rot90 of the
    master chain's direction points to the side where the slave is allowed
    (the tube's inner chain runs along +z, rot90 gives -r: the lumen).
    """

    def __init__(self, slave: ElasticBody, slave_boundary: str, master: ElasticBody, master_boundary: str,
                 penalty_kPa_per_um: float, smoothing_um: float = 1e-3, master_normal_sign: float = 1.0):
        self.slave, self.master = slave, master
        self.delta = float(smoothing_um)
        self.bodies = (slave, master)
        self.penalty = float(penalty_kPa_per_um)
        self.sign = float(master_normal_sign)
        s_edges = slave.mesh.boundaries[slave_boundary].edges
        self.slave_nodes = slave.mesh.boundaries[slave_boundary].nodes
        self.areas_um2 = tributary_areas(slave.mesh.points_rz, s_edges)[self.slave_nodes]
        self.master_edges = master.mesh.boundaries[master_boundary].edges  # quadratic (start, mid, end)

    # ---------------------------------------------------------------- geometry
    def _positions(self, u_slave, u_master):
        p = self.slave.mesh.points_rz[self.slave_nodes] + BodyMesh.to_rz(u_slave)[self.slave_nodes]
        xm = self.master.mesh.points_rz + BodyMesh.to_rz(u_master)
        return p, xm[self.master_edges]  # (s, 2), (m, 3, 2)

    def state(self, u_slave: np.ndarray, u_master: np.ndarray) -> ContactState:
        """Closest points on the quadratic master edges (Newton on xi, clamped to [-1, 1])."""
        p, xe = self._positions(u_slave, u_master)
        # start from the projection on the chord
        a, b = xe[:, 0], xe[:, 2]
        chord = b - a
        xi = 2 * np.einsum("smk,mk->sm", p[:, None] - a[None], chord) / np.einsum("mk,mk->m", chord, chord) - 1
        xi = np.clip(xi, -1.0, 1.0)
        for _ in range(8):
            N, dN, ddN = _shape(xi)
            x = np.einsum("sma,mak->smk", N, xe)
            dx = np.einsum("sma,mak->smk", dN, xe)
            ddx = np.einsum("sma,mak->smk", ddN, xe)
            rho = p[:, None] - x
            f = np.einsum("smk,smk->sm", rho, dx)
            df = -np.einsum("smk,smk->sm", dx, dx) + np.einsum("smk,smk->sm", rho, ddx)
            step = np.where(df < 0, -f / np.where(df < 0, df, -1.0), 0.0)
            xi = np.clip(xi + step, -1.0, 1.0)
        N, dN, _ = _shape(xi)
        x = np.einsum("sma,mak->smk", N, xe)
        dist = np.linalg.norm(p[:, None] - x, axis=-1)
        k = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        xi_k = xi[rows, k]
        N, dN, _ = _shape(xi_k[:, None])
        x_k = np.einsum("sa,sak->sk", N[:, 0], xe[k])
        dx_k = np.einsum("sa,sak->sk", dN[:, 0], xe[k])
        n_k = self.sign * (dx_k @ _ROT.T) / np.linalg.norm(dx_k, axis=1)[:, None]
        gap_line = np.einsum("sk,sk->s", n_k, p - x_k)
        vertex_region = np.abs(xi_k) >= 1.0
        gap = np.where(vertex_region, np.sign(gap_line) * dist[rows, k], gap_line)
        return ContactState(gap, k, xi_k, vertex_region)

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

    def pressure_kPa(self, u_slave, u_master) -> np.ndarray:
        """Contact pressure at the slave nodes, -e'(g) (kPa)."""
        return -self.ramp(self.state(u_slave, u_master).gap, 1)

    # ---------------------------------------------------------------- energy
    def energy(self, u_slave, u_master) -> float:
        g = self.state(u_slave, u_master).gap
        return float(np.sum(self.areas_um2 * self.ramp(g, 0)))

    def _active_derivatives(self, u_slave, u_master):
        """For active slaves: gap, dg/dX and d2g/dX2 with X = (p, x_0, x_1, x_2) in (r, z), dofs.

        On an edge interior (closest point at xi), with x_xi, x_xixi the curve's
        derivatives, L = |x_xi|, kappa = n . x_xixi, m = L^2 - g kappa,
        T = [x_xi; -N_a x_xi], Nd = [0; N_a' n]:

            dg/dX = [n; -N_a n],
            d2g/dX2 = -(T Nd^T + Nd T^T)/m - kappa/(m L^2) T T^T - g/m Nd Nd^T

        (implicit differentiation of the closest-point condition). At an edge
        end the nearest point is a node v: g = +-|p - v|.
        """
        st = self.state(u_slave, u_master)
        active = np.flatnonzero(st.gap < self.delta)
        p, xe_all = self._positions(u_slave, u_master)
        edge = st.segment[active]
        xe = xe_all[edge]  # (s, 3, 2)
        pa, g, xi = p[active], st.gap[active], st.xi[active]
        n_act = len(active)
        G = np.zeros((n_act, 8))
        H = np.zeros((n_act, 8, 8))
        line = ~st.vertex_region[active]
        if np.any(line):
            i = np.flatnonzero(line)
            N, dN, ddN = (v[:, 0] for v in _shape(xi[i][:, None]))
            dx = np.einsum("sa,sak->sk", dN, xe[i])
            ddx = np.einsum("sa,sak->sk", ddN, xe[i])
            L = np.linalg.norm(dx, axis=1)
            n = self.sign * (dx @ _ROT.T) / L[:, None]
            kappa = np.einsum("sk,sk->s", n, ddx)
            gi = g[i]
            m = L**2 - gi * kappa
            T = np.concatenate([dx, -(N[:, :, None] * dx[:, None, :]).reshape(-1, 6)], axis=1)
            Nd = np.concatenate([np.zeros((len(i), 2)), (dN[:, :, None] * n[:, None, :]).reshape(-1, 6)], axis=1)
            G[i] = np.concatenate([n, -(N[:, :, None] * n[:, None, :]).reshape(-1, 6)], axis=1)
            outer = lambda u, v: u[:, :, None] * v[:, None, :]
            H[i] = (-(outer(T, Nd) + outer(Nd, T)) / m[:, None, None]
                    - (kappa / (m * L**2))[:, None, None] * outer(T, T)
                    - (gi / m)[:, None, None] * outer(Nd, Nd))
        if np.any(~line):
            i = np.flatnonzero(~line)
            which = np.where(xi[i] > 0, 2, 0)  # local node of the edge end
            v = xe[i, which]
            e = pa[i] - v
            dist = np.linalg.norm(e, axis=1)
            s = np.sign(g[i])
            unit = e / dist[:, None]
            block = s[:, None, None] * (np.eye(2)[None] - unit[:, :, None] * unit[:, None, :]) / dist[:, None, None]
            for k, (row, w) in enumerate(zip(i, which)):
                cols = slice(2 + 2 * w, 4 + 2 * w)
                G[row, 0:2] = s[k] * unit[k]
                G[row, cols] = -s[k] * unit[k]
                H[row, 0:2, 0:2] = block[k]
                H[row, cols, cols] = block[k]
                H[row, 0:2, cols] = -block[k]
                H[row, cols, 0:2] = -block[k]
        ns = self.slave.ndof
        node_s = self.slave_nodes[active]
        node_m = self.master_edges[edge]
        dofs = np.stack([2 * node_s + 1, 2 * node_s,
                         ns + 2 * node_m[:, 0] + 1, ns + 2 * node_m[:, 0],
                         ns + 2 * node_m[:, 1] + 1, ns + 2 * node_m[:, 1],
                         ns + 2 * node_m[:, 2] + 1, ns + 2 * node_m[:, 2]], axis=1)
        return active, g, G, H, dofs

    def gradient(self, u_slave, u_master) -> list[np.ndarray]:
        active, g, G, _, dofs = self._active_derivatives(u_slave, u_master)
        coeff = self.areas_um2[active] * self.ramp(g, 1)
        out = np.zeros(self.slave.ndof + self.master.ndof)
        np.add.at(out, dofs.ravel(), (coeff[:, None] * G).ravel())
        return [out[: self.slave.ndof], out[self.slave.ndof:]]

    def hessian(self, u_slave, u_master) -> list[list[sp.spmatrix]]:
        active, g, G, H, dofs = self._active_derivatives(u_slave, u_master)
        A = self.areas_um2[active]
        K = (A * self.ramp(g, 2))[:, None, None] * G[:, :, None] * G[:, None, :] \
            + (A * self.ramp(g, 1))[:, None, None] * H
        n = self.slave.ndof + self.master.ndof
        rows = np.broadcast_to(dofs[:, :, None], K.shape).ravel()
        cols = np.broadcast_to(dofs[:, None, :], K.shape).ravel()
        full = sp.coo_matrix((K.ravel(), (rows, cols)), shape=(n, n)).tocsr()
        ns = self.slave.ndof
        return [[full[:ns, :ns], full[:ns, ns:]], [full[ns:, :ns], full[ns:, ns:]]]
