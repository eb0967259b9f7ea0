"""Axisymmetric hyperelastic bodies: energy, residual and consistent tangent.

A body is a mesh (:mod:`nucdeform.mechanics.geometry`) and a material
(:mod:`nucdeform.mechanics.materials`). Its internal energy is

    W(u) = int_A psi(F) 2 pi R dA,

with the axisymmetric deformation gradient (FElupe's ``FieldAxisymmetric``,
components ordered z, r, theta)

    F = [[1 + du_z/dZ, du_z/dR, 0],
         [du_r/dZ, 1 + du_r/dR, 0],
         [0, 0, 1 + u_r / R]],

which is MODEL.md's F with the first two rows and columns swapped. The
residual dW/du and the tangent d^2W/du^2 are FElupe's assembled forms of the
same integral (2 pi R included). Displacements are flat arrays in FElupe
order: node by node (u_z, u_r), in um.
"""

from __future__ import annotations

import felupe as fem
import numpy as np
import scipy.sparse as sp

from .geometry import BodyMesh
from .materials import GrownMaterial, NeoHookean, deformation_determinant
from .settings import SolverSettings

__all__ = ["ElasticBody"]


class ElasticBody:
    """One deformable body, with optional diagonal growth F_g at its quadrature points.

    Two of the solver's ``settings`` apply here: ``assembly``, how residuals and
    tangents are assembled, ``"vectorised"`` (this class's, over the elements at once) or
    ``"felupe"`` (FElupe's SolidBody: the same integrals, the reference the tests and
    benchmarks/solver_speed.py compare with); and ``state_cache``, F computed from the
    shape functions and kept for the state's next use (True), or FElupe's field
    extraction at every call (False, the reference).
    """

    def __init__(self, mesh: BodyMesh, material: NeoHookean, settings: SolverSettings | None = None):
        settings = SolverSettings() if settings is None else settings
        self.mesh = mesh
        self.material = material
        self.assembly = settings.assembly
        self.state_cache = settings.state_cache
        self.felupe_mesh = fem.Mesh(mesh.felupe_points, mesh.cells, "quad9")
        self.region = fem.RegionBiQuadraticQuad(self.felupe_mesh)
        self.displacement = fem.FieldAxisymmetric(self.region, dim=2)
        self.field = fem.FieldContainer([self.displacement])
        self.umat = GrownMaterial(material, np.ones((3, *self.region.dV.shape)))
        self.solid = fem.SolidBody(self.umat, self.field)
        # 2 pi R dA at each quadrature point (um^3)
        self.volume_weights = 2.0 * np.pi * self.displacement.radius * self.region.dV
        # shape-function derivatives at the element's own nodes (9, 9, 2), for the
        # inversion check at the nodes (quadratic elements can fold at an edge while
        # det F stays positive at every Gauss point)
        element = fem.BiQuadraticQuad()
        self._node_gradients = np.array([element.gradient(point) for point in element.points])
        # (9 points x 2 directions, 9 nodes): the Jacobians of all elements as one matrix product
        self._node_gradient_matrix = self._node_gradients.transpose(0, 2, 1).reshape(-1, self._node_gradients.shape[1])
        self._reference_node_jacobians = self._node_jacobians(mesh.felupe_points)
        self._strain_operator = self._virtual_deformation_gradients()
        # the last state's F: the energy, residual and tangent of one state share it
        self._last_state: tuple[bytes, np.ndarray] | None = None
        self._strain_operator_batched = np.ascontiguousarray(self._strain_operator.transpose(3, 2, 0, 1))
        # (c, 5 q, 18): the active components of F at an element's points from its dofs
        cells = self._strain_operator.shape[-1]
        self._strain_operator_stacked = np.ascontiguousarray(
            self._strain_operator.transpose(3, 0, 2, 1).reshape(cells, -1, self._strain_operator.shape[1])
        )
        dofs = (2 * mesh.cells[:, :, None] + np.arange(2)).reshape(len(mesh.cells), -1)  # (c, 18): (z, r) per node
        self._element_dofs = dofs
        # the tangent's sparsity, once: each element entry's place in the CSR data
        rows = np.broadcast_to(dofs[:, :, None], dofs.shape + (dofs.shape[1],)).ravel()
        cols = np.broadcast_to(dofs[:, None, :], dofs.shape + (dofs.shape[1],)).ravel()
        pattern = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(self.ndof, self.ndof))
        pattern.sort_indices()
        self._tangent_indptr, self._tangent_indices = pattern.indptr, pattern.indices
        # CSR position of (row, col): the rank of its key row * ndof + col among the
        # pattern's keys, which ascend in CSR order (rows, then sorted columns)
        keys = np.repeat(np.arange(self.ndof), np.diff(pattern.indptr)) * self.ndof + pattern.indices
        self._tangent_slots = np.searchsorted(keys, rows * self.ndof + cols)

    # the components of F that an axisymmetric displacement changes, (row, column) in (z, r, theta)
    _ACTIVE = ((0, 0), (0, 1), (1, 0), (1, 1), (2, 2))

    def _virtual_deformation_gradients(self) -> np.ndarray:
        """B[i, e, q, c]: the change of active component i of F at quadrature point q of
        element c per unit displacement of element dof e (node a, direction z or r):
        dF_kJ = dN_a/dX_J for a displacement along k, and dF_tt = N_a / R for one along r."""
        dhdX = self.region.dhdX  # (9 nodes, 2: d/dZ, d/dR, q, c)
        h = self.region.h[..., 0]  # (9 nodes, q)
        nodes, _, q, c = dhdX.shape
        B = np.zeros((len(self._ACTIVE), nodes, 2, q, c))
        B[0, :, 0] = dhdX[:, 0]  # F_zZ from u_z
        B[1, :, 0] = dhdX[:, 1]  # F_zR from u_z
        B[2, :, 1] = dhdX[:, 0]  # F_rZ from u_r
        B[3, :, 1] = dhdX[:, 1]  # F_rR from u_r
        B[4, :, 1] = h[:, :, None] / self.displacement.radius  # F_tt = 1 + u_r / R
        return B.reshape(len(self._ACTIVE), 2 * nodes, q, c)

    # ------------------------------------------------------------------ sizes
    @property
    def ndof(self) -> int:
        return 2 * self.mesh.npoints

    @property
    def quadrature_radius_um(self) -> np.ndarray:
        return self.displacement.radius

    @property
    def nodal_volumes_um3(self) -> np.ndarray:
        """int N_a 2 pi R dA per node (um^3): the volume each node stands for (all > 0
        for these elements), summing to the body's volume."""
        h = self.region.h[..., 0]  # (9 nodes, q)
        local = np.einsum("aq,qc->ca", h, self.volume_weights)
        volumes = np.zeros(self.mesh.npoints)
        np.add.at(volumes, self.mesh.cells.ravel(), local.ravel())
        return volumes

    def set_material(self, material: NeoHookean) -> None:
        """Replace the material (a continuation in the moduli)."""
        self.material = material
        self.umat.material = material
        self.umat.elastic = material.felupe()

    def set_growth(self, growth: np.ndarray) -> None:
        """Diagonal growth (g_zz, g_rr, g_tt) of shape (3, q, c)."""
        self.umat.growth = np.asarray(growth, dtype=float)

    # ------------------------------------------------------------------ kinematics
    def _load(self, u: np.ndarray) -> None:
        self.displacement.values[:] = np.asarray(u, dtype=float).reshape(-1, 2)

    def deformation_gradient(self, u: np.ndarray) -> np.ndarray:
        """F at the quadrature points, shape (3, 3, q, c), FElupe order (z, r, theta):
        F = I + du/dX in the r-z plane, F_tt = 1 + u_r / R (equal to FElupe's
        ``FieldAxisymmetric`` gradient, tested). Read-only: the last state's is kept."""
        u = np.asarray(u, dtype=float)
        if not self.state_cache:
            self._load(u)
            return self.field.extract()[0]
        key = u.tobytes()
        if self._last_state is not None and self._last_state[0] == key:
            return self._last_state[1]
        # the active components from the element dofs by one batched product (an einsum
        # over the nodes is slower: benchmarks/solver_speed.py times the assembly)
        cells, points = self.volume_weights.shape[1], self.volume_weights.shape[0]
        active = (self._strain_operator_stacked @ u[self._element_dofs][:, :, None]).reshape(cells, -1, points)
        active = active.transpose(1, 2, 0)  # (5, q, c)
        F = np.zeros((3, 3, points, cells))
        for (i, J), component in zip(self._ACTIVE, active):
            F[i, J] = component
        F[0, 0] += 1.0
        F[1, 1] += 1.0
        F[2, 2] += 1.0
        F.flags.writeable = False
        self._last_state = (key, F)
        return F

    def _node_jacobians(self, points_zr: np.ndarray) -> np.ndarray:
        """det d(z, r)/d(xi, eta) at the 9 nodes of every element, shape (cells, 9)."""
        x = points_zr[self.mesh.cells]  # (c, 9 nodes, 2)
        points = self._node_gradients.shape[0]
        J = (self._node_gradient_matrix @ x).reshape(len(x), points, 2, 2).transpose(0, 1, 3, 2)  # (c, p, j, k)
        return J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]

    def min_jacobian(self, u: np.ndarray) -> float:
        """Smallest det F over the quadrature points and, in the r-z plane, over the
        elements' nodes (elastic part; growth has det > 0)."""
        at_gauss = float(deformation_determinant(self.deformation_gradient(u)).min())
        deformed = self.mesh.felupe_points + np.asarray(u, dtype=float).reshape(-1, 2)
        at_nodes = float((self._node_jacobians(deformed) / self._reference_node_jacobians).min())
        return min(at_gauss, at_nodes)

    # ------------------------------------------------------------------ energy
    def energy_density(self, u: np.ndarray) -> np.ndarray:
        """psi per unit stress-free volume (kPa) at the quadrature points; inf where det F <= 0."""
        F = self.deformation_gradient(u)
        return self.umat.material.strain_energy_density(self.umat.elastic_deformation(F))

    def energy(self, u: np.ndarray) -> float:
        """Internal energy W(u) in fJ; +inf if any det F <= 0 (at a Gauss point or an
        element's node), so that a line search never accepts a folded element."""
        F = self.deformation_gradient(u)
        psi = self.umat.strain_energy_density(F)
        deformed = self.mesh.felupe_points + np.asarray(u, dtype=float).reshape(-1, 2)
        if np.any(self._node_jacobians(deformed) <= 0.0):
            return np.inf
        return float(np.sum(psi * self.volume_weights))

    def gradient(self, u: np.ndarray) -> np.ndarray:
        """Residual dW/du (nN), flat, FElupe order: r_e = int P : dF/du_e 2 pi R dA, with the
        stress P from the material (FElupe's neo-Hookean, grown) and dF/du_e the element's
        virtual deformation gradients (vectorised over the elements; equal to FElupe's own
        assembly, tested)."""
        if self.assembly == "felupe":
            return self.felupe_gradient(u)
        stress = self.umat.gradient_components(self.deformation_gradient(u), self._ACTIVE) * self.volume_weights
        local = np.einsum("ieqc,iqc->ce", self._strain_operator, stress)
        out = np.zeros(self.ndof)
        np.add.at(out, self._element_dofs.ravel(), local.ravel())
        return out

    def hessian(self, u: np.ndarray) -> sp.csr_matrix:
        """Consistent tangent d^2W/du^2 (nN/um), sparse: K_ef = int dF/du_e : A : dF/du_f
        2 pi R dA with A = dP/dF (vectorised over the elements; equal to FElupe's own
        assembly, tested)."""
        if self.assembly == "felupe":
            return self.felupe_hessian(u)
        return sp.csr_matrix(
            (self.tangent_data(u), self._tangent_indices, self._tangent_indptr), shape=(self.ndof, self.ndof)
        )

    def tangent_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """The tangent's fixed CSR pattern (indptr, indices), sorted within each row."""
        return self._tangent_indptr, self._tangent_indices

    def tangent_data(self, u: np.ndarray) -> np.ndarray:
        """The tangent's values in :meth:`tangent_pattern`'s order."""
        if self.assembly == "felupe":
            rows = np.repeat(np.arange(self.ndof), np.diff(self._tangent_indptr))
            return np.asarray(self.felupe_hessian(u)[rows, self._tangent_indices]).ravel()
        A5 = self.umat.hessian_components(self.deformation_gradient(u), self._ACTIVE) * self.volume_weights
        Bt = self._strain_operator_batched  # (c, q, 5, 18)
        AB = np.matmul(A5.transpose(3, 2, 0, 1), Bt)  # (c, q, 5, 18)
        cells, dofs = Bt.shape[0], Bt.shape[-1]
        local = np.matmul(Bt.reshape(cells, -1, dofs).transpose(0, 2, 1), AB.reshape(cells, -1, dofs))  # (c, 18, 18)
        return np.bincount(self._tangent_slots, weights=local.ravel(), minlength=len(self._tangent_indices))

    def felupe_gradient(self, u: np.ndarray) -> np.ndarray:
        """The residual by FElupe's own assembly (the reference :meth:`gradient` is tested against)."""
        self._load(u)
        return np.asarray(self.solid.assemble.vector(self.field).todense()).ravel()

    def felupe_hessian(self, u: np.ndarray) -> sp.csr_matrix:
        """The tangent by FElupe's own assembly (the reference :meth:`hessian` is tested against)."""
        self._load(u)
        return self.solid.assemble.matrix(self.field).tocsr()

    # ------------------------------------------------------------------ stresses
    def cauchy_stress(self, u: np.ndarray) -> np.ndarray:
        """Cauchy stress (kPa) at the quadrature points, (3, 3, q, c), order (z, r, theta)."""
        F = self.deformation_gradient(u)
        P = self.umat.gradient([F, np.zeros(0)])[0]
        return np.einsum("iJ...,kJ...->ik...", P, F) / deformation_determinant(F)

    def project_to_nodes(self, values: np.ndarray) -> np.ndarray:
        """Least-squares projection of quadrature values (..., q, c) to the nodes."""
        return fem.project(values, self.region)

    def deformed_points_rz(self, u: np.ndarray) -> np.ndarray:
        """Deformed node coordinates (r, z), um."""
        return self.mesh.points_rz + BodyMesh.to_rz(u)
