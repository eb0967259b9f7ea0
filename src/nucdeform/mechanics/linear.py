"""The Newton systems' linear algebra: [K C^T; C 0] [dx; lam] = [rhs; c_rhs] by a sparse
direct factorisation, the saddle system of a constrained Newton step (plain K dx = rhs
without constraints).

:class:`SaddleSolver` is an object that a solve owns and passes down (no state is kept
in the module): its ``factorisation`` is ``"ldl"``, QDLDL's LDL^T of the regularised
saddle matrix (AMD-ordered, its symbolic analysis and the matrix's layout reused while
the pattern holds), refined against the true matrix to round-off, with SuperLU's LU in
its place where it meets a zero pivot or its solution stays above round-off; or ``"superlu"``,
SuperLU's LU with partial pivoting alone. It counts its factorisations.
"""

from __future__ import annotations

import numpy as np
import qdldl
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .settings import LINEAR_SOLVERS as FACTORISATIONS

__all__ = ["SaddleSolver", "ConstraintProjector", "FACTORISATIONS", "ORDERING"]
# SuperLU's column ordering: minimum degree on the structure of A^T + A, the ordering for a
# structurally symmetric matrix (the tangent, and its saddle with the constraints); on
# the paper's case it has less fill and factorises faster than the default COLAMD
# (benchmarks/linear_solvers.py)
ORDERING = "MMD_AT_PLUS_A"
# LDL^T does not pivot, and the saddle's constraint block is zero: a constraint on a few
# dofs, ordered before them, is a zero pivot. So the factorised matrix has -delta_i on that
# block, delta_i = this share of the constraint's Jacobi estimate of its Schur complement,
# sum_j C_ij^2 / K_jj (quasi-definite: factorisable in any order where K is positive
# definite); iterative refinement against the true matrix removes the regularisation's
# O(delta) error, each step by about that share
LDL_REGULARISATION = 1e-8
LDL_REFINEMENTS = 3
# a solve is at round-off when its residual is this share of the right-hand side's, or
# when its normwise backward error ||r|| / (||A|| ||x|| + ||b||) (inf-norms) is below
# LDL_BACKWARD_ERROR: it then solves exactly a matrix within that share of the true one, as
# well as a pivoted LU does (SuperLU reaches 1e-16 to 1e-15). The residual alone is not
# enough: an ill-conditioned tangent (elements of a few nm beside 0.3 um ones, a nearly
# incompressible solid) leaves even an exact factorisation's residual at 1e-9 of b's,
# where the backward error is 4e-17. One still above both after the refinements (or a zero
# pivot) is done by SuperLU instead
LDL_RESIDUAL = 1e-10
LDL_BACKWARD_ERROR = 1e-14


class SaddleSolver:
    """Solves the Newton systems of one solve (or of a sequence of solves that share a
    pattern, as the engulfment path's moves), keeping what can be reused between them.

    Examples
    --------
    2 dx1 + lam = 2, 4 dx2 + lam = 4 under dx1 + dx2 = 0: dx = (-1/3, 1/3), lam = 8/3

    >>> K = sp.csr_matrix(np.array([[2.0, 0.0], [0.0, 4.0]]))
    >>> dx, lam = SaddleSolver().solve(K, np.array([2.0, 4.0]), sp.csr_matrix([[1.0, 1.0]]), np.array([0.0]))
    >>> np.round(3 * dx, 12).tolist(), np.round(3 * lam, 12).tolist()
    ([-1.0, 1.0], [8.0])
    """

    def __init__(self, factorisation: str = "ldl"):
        if factorisation not in FACTORISATIONS:
            raise ValueError(f"factorisation {factorisation!r}: one of {FACTORISATIONS}")
        self.factorisation = factorisation
        self.factorisations = 0  # systems solved
        self.superlu_factorisations = 0  # of which by SuperLU (with LDL^T: where it could not)
        self._layout = None  # (the patterns of K and C, their _SaddleLayout)
        self._last = None  # (the upper triangle's indptr and indices, its QDLDL factorisation)
        self._constraints = None  # (the constraint matrix's key, its columns)

    def constraint_projector(self, C: sp.spmatrix) -> "ConstraintProjector":
        """The least-squares multipliers of C's rows (:class:`ConstraintProjector`), kept
        while C is the same: a bonded core has hundreds of ties, and they do not change
        along a path."""
        C = sp.csr_matrix(C)
        key = (C.shape, C.indptr.tobytes(), C.indices.tobytes(), C.data.tobytes())
        if self._constraints is None or self._constraints[0] != key:
            self._constraints = (key, ConstraintProjector(C))
        return self._constraints[1]

    def solve(self, K_ff: sp.spmatrix, rhs: np.ndarray, C: sp.spmatrix | None, c_rhs: np.ndarray | None):
        """(dx, lam) of [K C^T; C 0] [dx; lam] = [rhs; c_rhs] (K dx = rhs where C is None)."""
        self.factorisations += 1
        K = sp.csr_matrix(K_ff)
        K.sort_indices()
        C = None if C is None or C.shape[0] == 0 else sp.csr_matrix(C)
        b = rhs if C is None else np.concatenate([rhs, c_rhs])
        sol = self._ldl_solve(K, C, b) if self.factorisation == "ldl" else None
        if sol is None:
            self.superlu_factorisations += 1
            A = K.tocsc() if C is None else _saddle_matrix(K, C)
            sol = spla.splu(A, permc_spec=ORDERING).solve(b)
        n = K.shape[0]
        return sol[:n], sol[n:]

    def negative_pivots(self, K_ff: sp.spmatrix, C: sp.spmatrix | None) -> int | None:
        """The number of negative eigenvalues of [K C^T; C 0], by Sylvester's law of inertia
        from the signs of LDL^T's D (the zero block regularised by a 1e-8 share, which keeps
        the inertia where C has full rank); None where LDL^T meets a zero pivot. With C of
        full rank m, K is positive definite on C's null space (a stable constrained
        equilibrium) exactly where the count is m (Gould 1985)."""
        K = sp.csr_matrix(K_ff)
        K.sort_indices()
        C = None if C is None or C.shape[0] == 0 else sp.csr_matrix(C)
        try:
            factors = self._factorisation(self.upper_triangle(K, C)).factors()
        except RuntimeError:
            return None
        return int(np.sum(factors[1] < 0))

    def _factorisation(self, upper: sp.csc_matrix):
        """QDLDL's LDL^T of ``upper``, the last one refactorised where the pattern is the
        same (its ordering and symbolic analysis kept: a converged Newton step's stability
        test factorises the pattern of its last iteration); raises RuntimeError at a zero
        pivot, and then keeps none."""
        last = self._last
        try:
            if last is not None and np.array_equal(last[0], upper.indptr) and np.array_equal(last[1], upper.indices):
                last[2].update(upper, upper=True)
                return last[2]
            self._last = None
            solver = qdldl.Solver(upper, upper=True)
        except RuntimeError:
            self._last = None
            raise
        self._last = (upper.indptr, upper.indices, solver)
        return solver

    def _ldl_solve(self, K: sp.csr_matrix, C: sp.csr_matrix | None, b: np.ndarray) -> np.ndarray | None:
        """By QDLDL's LDL^T of the regularised matrix and iterative refinement, refactorising
        the last factorisation when the pattern is the same; None where it meets a zero
        pivot or its residual is not at round-off."""
        upper = self.upper_triangle(K, C)
        try:
            solver = self._factorisation(upper)
        except RuntimeError:  # a zero pivot: the factorisation is not kept
            return None
        target = LDL_RESIDUAL * np.linalg.norm(b)
        matrix_norm = None  # only where the residual alone does not settle it
        x = np.zeros_like(b)
        residual = b
        for _ in range(1 + LDL_REFINEMENTS):
            x = x + solver.solve(residual)
            if not np.all(np.isfinite(x)):
                return None
            residual = b - _saddle_product(K, C, x)
            if np.linalg.norm(residual) <= target:
                return x
            matrix_norm = _saddle_norm(K, C) if matrix_norm is None else matrix_norm
            scale = matrix_norm * np.linalg.norm(x, np.inf) + np.linalg.norm(b, np.inf)
            if np.linalg.norm(residual, np.inf) <= LDL_BACKWARD_ERROR * scale:
                return x
        return None

    def upper_triangle(self, K: sp.csr_matrix, C: sp.csr_matrix | None) -> sp.csc_matrix:
        """The upper triangle of [K C^T; C -diag(delta)] in CSC with every diagonal entry
        stored: QDLDL's input (delta: LDL_REGULARISATION). Its layout (where each of K's and
        C's entries goes) is kept while their patterns hold: within a Newton iteration (the
        Levenberg-Marquardt shifts, the refinements) and across the iterations whose contact
        pattern is unchanged."""
        pattern = (K.indptr, K.indices) + (() if C is None else (C.indptr, C.indices))
        kept = self._layout
        if kept is None or len(kept[0]) != len(pattern) or not all(map(np.array_equal, kept[0], pattern)):
            kept = (tuple(a.copy() for a in pattern), _SaddleLayout(K, C))
            self._layout = kept
        return kept[1].fill(K, C)


def _saddle_norm(K: sp.csr_matrix, C: sp.csr_matrix | None) -> float:
    """The inf-norm (largest absolute row sum) of [K C^T; C 0]."""
    rows = np.asarray(abs(K).sum(axis=1)).ravel()
    if C is None:
        return float(rows.max())
    magnitude = abs(C)
    rows = rows + np.asarray(magnitude.sum(axis=0)).ravel()
    return float(max(rows.max(), np.asarray(magnitude.sum(axis=1)).max()))


def _saddle_product(K: sp.csr_matrix, C: sp.csr_matrix | None, x: np.ndarray) -> np.ndarray:
    """[K C^T; C 0] x."""
    if C is None:
        return K @ x
    n = K.shape[0]
    return np.concatenate([K @ x[:n] + C.T @ x[n:], C @ x[:n]])


class _SaddleLayout:
    """Where :meth:`SaddleSolver.upper_triangle` puts K's and C's entries. K's CSR arrays (sorted)
    are those of K^T = K in CSC; each column's diagonal is its last entry, and C's row i is
    column n + i above its diagonal -delta_i."""

    def __init__(self, K: sp.csr_matrix, C: sp.csr_matrix | None):
        n = self.n = K.shape[0]
        column = np.repeat(np.arange(n), np.diff(K.indptr))
        self.strict = K.indices < column
        counts = np.bincount(column[self.strict], minlength=n) + 1
        m, c_counts = (0, np.zeros(0, dtype=int)) if C is None else (C.shape[0], np.diff(C.indptr) + 1)
        self.m = m
        self.indptr = np.concatenate([[0], np.cumsum(np.concatenate([counts, c_counts]))])
        strict_start = np.concatenate([[0], np.cumsum(counts - 1)])
        strict_column = column[self.strict]
        self.at = np.arange(len(strict_column)) - strict_start[strict_column] + self.indptr[strict_column]
        self.indices = np.empty(self.indptr[-1], dtype=np.int32)
        self.indices[self.at] = K.indices[self.strict]
        self.diagonal = self.indptr[1 : n + 1] - 1
        self.indices[self.diagonal] = np.arange(n)
        if C is not None:
            self.c_column = np.repeat(np.arange(m), np.diff(C.indptr))
            self.c_at = self.indptr[n + self.c_column] + np.arange(C.nnz) - C.indptr[self.c_column]
            self.indices[self.c_at] = C.indices
            self.regularised = self.indptr[n + 1 :] - 1
            self.indices[self.regularised] = n + np.arange(m)

    def fill(self, K: sp.csr_matrix, C: sp.csr_matrix | None) -> sp.csc_matrix:
        data = np.empty(self.indptr[-1])
        data[self.at] = K.data[self.strict]
        k_diagonal = K.diagonal()
        data[self.diagonal] = k_diagonal
        if C is not None:
            data[self.c_at] = C.data
            stiffness = np.abs(k_diagonal[C.indices])
            schur = np.bincount(
                self.c_column, weights=C.data**2 / np.where(stiffness > 0, stiffness, 1.0), minlength=self.m
            )
            data[self.regularised] = -LDL_REGULARISATION * schur
        size = self.n + self.m
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(size, size))


def _saddle_matrix(K: sp.spmatrix, C: sp.spmatrix) -> sp.csc_matrix:
    """[K C^T; C 0] in CSC, built from K's CSR arrays, which are those of K^T = K in CSC
    (the tangent of an energy is symmetric): each column of K gets C's entries of that
    column appended below, and C's rows follow as the last columns."""
    K = sp.csr_matrix(K)
    K.sort_indices()
    Cc, Cr = sp.csc_matrix(C), sp.csr_matrix(C)
    Cc.sort_indices()
    Cr.sort_indices()
    n, m = K.shape[0], C.shape[0]
    nnz_k, nnz_c = K.nnz, Cc.nnz
    data = np.empty(nnz_k + 2 * nnz_c)
    indices = np.empty(nnz_k + 2 * nnz_c, dtype=np.int64)
    column_k = np.repeat(np.arange(n), np.diff(K.indptr))
    column_c = np.repeat(np.arange(n), np.diff(Cc.indptr))
    at_k = np.arange(nnz_k) + Cc.indptr[column_k]
    at_c = K.indptr[column_c + 1] + np.arange(nnz_c)
    data[at_k], indices[at_k] = K.data, K.indices
    data[at_c], indices[at_c] = Cc.data, n + Cc.indices
    top = nnz_k + nnz_c
    data[top:], indices[top:] = Cr.data, Cr.indices
    indptr = np.concatenate([K.indptr + Cc.indptr, top + Cr.indptr[1:]])
    return sp.csc_matrix((data, indices, indptr), shape=(n + m, n + m))


class ConstraintProjector:
    """The multipliers lam that best balance a residual g by the constraints' forces,
    argmin ||g - C^T lam||, from the normal equations (C C^T) lam = C g: C is sparse (a
    core's ties have two entries each, a hold one row), so C C^T is small and sparse and
    its Cholesky factor is kept. Where the constraints are dependent (C C^T singular) the
    least squares of the dense C^T take its place (the minimum-norm multipliers; the same
    projection). The normal equations square C's condition number, which for these rows
    (+-1 ties on distinct dofs, a hold's positive weights) is of order one."""

    def __init__(self, C: sp.csr_matrix):
        self.C = C
        self.CT = C.T.tocsr()
        self._dense = None
        try:
            self._factor = sla.cho_factor((C @ self.CT).toarray())
        except np.linalg.LinAlgError:
            self._factor = None
            self._dense = self.CT.toarray()

    def multipliers(self, g: np.ndarray) -> np.ndarray:
        if self._factor is not None:
            return sla.cho_solve(self._factor, self.C @ g)
        return np.linalg.lstsq(self._dense, g, rcond=None)[0]

    def project(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(g - C^T lam, lam): the residual the constraints cannot balance, and lam."""
        lam = self.multipliers(g)
        return g - self.CT @ lam, lam
