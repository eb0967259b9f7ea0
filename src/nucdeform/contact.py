"""Frictionless contact in axisymmetry: a penalty on the signed gap.

Formulation (node-to-segment, one pass)
---------------------------------------
Slave points are the nodes s of the nucleus's outer surface, each with the
tributary area of the surface of revolution in the reference state,

    A_s = int N_s 2 pi R dS   (um^2, positive for quadratic edges).

The master is the tube's inner surface, as the chain of straight segments
through its nodes (each quadratic edge gives two). The signed gap g_s is the
distance from the slave point to the nearest master segment, positive on the
lumen side: for a segment x1 -> x2 with d = x2 - x1, l = |d|, t = d / l,
n = rot90(t) and xi = (p - x1).t / l in [0, 1],

    g = n . (p - x1),
    dg/dp = n,  dg/dx1 = -(1 - xi) n,  dg/dx2 = -xi n,
    d2g/dq dd = (Rot - n t^T) / l,
    d2g/dd2 = xi/l (t n^T + n t^T) - g (I - t t^T) / l^2        (q = p - x1);

beyond a segment's end the nearest point is a node v and g = +-|p - v| with
its own exact derivatives (the two cases meet with a continuous gradient).
The contact energy and the contact pressure (kPa) are

    Pi_c = eps/2 sum_s A_s <-g_s>^2,     p_s = eps <-g_s>,

with the penalty ``eps`` in kPa/um; the penetration is p_s / eps. Residual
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
                 penalty_kPa_per_um: float, master_normal_sign: float = 1.0):
        self.slave, self.master = slave, master
        self.bodies = (slave, master)
        self.penalty = float(penalty_kPa_per_um)
        self.sign = float(master_normal_sign)
        s_edges = slave.mesh.boundaries[slave_boundary].edges
        self.slave_nodes = slave.mesh.boundaries[slave_boundary].nodes
        self.areas_um2 = tributary_areas(slave.mesh.points_rz, s_edges)[self.slave_nodes]
        m_edges = master.mesh.boundaries[master_boundary].edges
        chain = np.concatenate([m_edges[:, :2].ravel(), m_edges[-1:, 2]])
        self.master_nodes = chain
        self.segments = np.stack([chain[:-1], chain[1:]], axis=1)  # master node ids

    # ---------------------------------------------------------------- geometry
    def _positions(self, u_slave, u_master):
        p = self.slave.mesh.points_rz[self.slave_nodes] + BodyMesh.to_rz(u_slave)[self.slave_nodes]
        xm = self.master.mesh.points_rz + BodyMesh.to_rz(u_master)
        return p, xm

    def state(self, u_slave: np.ndarray, u_master: np.ndarray) -> ContactState:
        p, xm = self._positions(u_slave, u_master)
        x1, x2 = xm[self.segments[:, 0]], xm[self.segments[:, 1]]
        d = x2 - x1
        l2 = np.einsum("mk,mk->m", d, d)
        q = p[:, None, :] - x1[None, :, :]  # (s, m, 2)
        xi = np.einsum("smk,mk->sm", q, d) / l2
        xi_c = np.clip(xi, 0.0, 1.0)
        nearest = x1[None] + xi_c[..., None] * d[None]
        dist = np.linalg.norm(p[:, None, :] - nearest, axis=-1)
        k = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        xi_k = xi[rows, k]
        d_k, l_k = d[k], np.sqrt(l2[k])
        n_k = self.sign * (d_k @ _ROT.T) / l_k[:, None]
        q_k = q[rows, k]
        gap_line = np.einsum("sk,sk->s", n_k, q_k)
        vertex_region = (xi_k < 0.0) | (xi_k > 1.0)
        vertex_dist = dist[rows, k]
        gap = np.where(vertex_region, np.sign(gap_line) * vertex_dist, gap_line)
        return ContactState(gap, k, xi_k, vertex_region)

    def pressure_kPa(self, u_slave, u_master) -> np.ndarray:
        """Contact pressure at the slave nodes, eps <-g> (kPa)."""
        return self.penalty * np.maximum(-self.state(u_slave, u_master).gap, 0.0)

    # ---------------------------------------------------------------- energy
    def energy(self, u_slave, u_master) -> float:
        g = self.state(u_slave, u_master).gap
        return float(0.5 * self.penalty * np.sum(self.areas_um2 * np.minimum(g, 0.0) ** 2))

    def _active_derivatives(self, u_slave, u_master):
        """For active slaves: gap, dg/dX (6 per slave: p, x1, x2 in (r, z)), d2g (6x6), dofs."""
        st = self.state(u_slave, u_master)
        active = np.flatnonzero(st.gap < 0.0)
        p, xm = self._positions(u_slave, u_master)
        seg = self.segments[st.segment[active]]
        pa, x1, x2 = p[active], xm[seg[:, 0]], xm[seg[:, 1]]
        n_act = len(active)
        G = np.zeros((n_act, 6))
        H = np.zeros((n_act, 6, 6))
        g = st.gap[active]
        line = ~st.vertex_region[active]
        # --- segment interior
        if np.any(line):
            i = np.flatnonzero(line)
            d = x2[i] - x1[i]
            l = np.linalg.norm(d, axis=1)
            t = d / l[:, None]
            n = self.sign * t @ _ROT.T
            xi = st.xi[active][i]
            gi = g[i]
            G[i, 0:2] = n
            G[i, 2:4] = -(1 - xi)[:, None] * n
            G[i, 4:6] = -xi[:, None] * n
            # Hessian in (q, d): H_qq = 0, H_qd, H_dd
            Hqd = (self.sign * _ROT[None] - n[:, :, None] * t[:, None, :]) / l[:, None, None]
            eye = np.eye(2)[None]
            tt = t[:, :, None] * t[:, None, :]
            Hdd = (xi / l)[:, None, None] * (t[:, :, None] * n[:, None, :] + n[:, :, None] * t[:, None, :]) \
                - (gi / l**2)[:, None, None] * (eye - tt)
            # q = p - x1, d = x2 - x1  ->  J maps (p, x1, x2) to (q, d)
            Jq = np.array([[1, 0, -1, 0, 0, 0], [0, 1, 0, -1, 0, 0]], dtype=float)
            Jd = np.array([[0, 0, -1, 0, 1, 0], [0, 0, 0, -1, 0, 1]], dtype=float)
            Hfull = (np.einsum("ai,sab,bj->sij", Jq, Hqd, Jd) + np.einsum("ai,sab,bj->sij", Jd, Hqd.transpose(0, 2, 1), Jq)
                     + np.einsum("ai,sab,bj->sij", Jd, Hdd, Jd))
            H[i] = Hfull
        # --- nearest point is a master node (vertex region)
        if np.any(~line):
            i = np.flatnonzero(~line)
            xi = st.xi[active][i]
            which = np.where(xi > 1.0, 2, 1)  # x2 or x1
            v = np.where((which == 2)[:, None], x2[i], x1[i])
            e = pa[i] - v
            dist = np.linalg.norm(e, axis=1)
            s = np.sign(g[i])
            unit = e / dist[:, None]
            block = s[:, None, None] * (np.eye(2)[None] - unit[:, :, None] * unit[:, None, :]) / dist[:, None, None]
            for k, (row, w) in enumerate(zip(i, which)):
                cols = slice(2 * w, 2 * w + 2)
                G[row, 0:2] = s[k] * unit[k]
                G[row, cols] = -s[k] * unit[k]
                H[row, 0:2, 0:2] = block[k]
                H[row, cols, cols] = block[k]
                H[row, 0:2, cols] = -block[k]
                H[row, cols, 0:2] = -block[k]
        # global dof indices in the (slave, master) stacked local system; (r, z) -> FElupe (2n+1, 2n)
        ns = self.slave.ndof
        node_s = self.slave_nodes[active]
        dofs = np.stack([2 * node_s + 1, 2 * node_s,
                         ns + 2 * seg[:, 0] + 1, ns + 2 * seg[:, 0],
                         ns + 2 * seg[:, 1] + 1, ns + 2 * seg[:, 1]], axis=1)
        return active, g, G, H, dofs

    def gradient(self, u_slave, u_master) -> list[np.ndarray]:
        active, g, G, _, dofs = self._active_derivatives(u_slave, u_master)
        coeff = self.penalty * self.areas_um2[active] * g
        out = np.zeros(self.slave.ndof + self.master.ndof)
        np.add.at(out, dofs.ravel(), (coeff[:, None] * G).ravel())
        return [out[: self.slave.ndof], out[self.slave.ndof:]]

    def hessian(self, u_slave, u_master) -> list[list[sp.spmatrix]]:
        active, g, G, H, dofs = self._active_derivatives(u_slave, u_master)
        w = self.penalty * self.areas_um2[active]
        K = w[:, None, None] * (G[:, :, None] * G[:, None, :] + g[:, None, None] * H)
        n = self.slave.ndof + self.master.ndof
        rows = np.broadcast_to(dofs[:, :, None], K.shape).ravel()
        cols = np.broadcast_to(dofs[:, None, :], K.shape).ravel()
        full = sp.coo_matrix((K.ravel(), (rows, cols)), shape=(n, n)).tocsr()
        ns = self.slave.ndof
        return [[full[:ns, :ns], full[:ns, ns:]], [full[ns:, :ns], full[ns:, ns:]]]
