"""Benchmark: the linear solvers for one Newton step of the paper's case, side by side
on the same matrix (the tangent at the converged state with the hold's constraint, the
saddle system the solver factorises). Prints JSON lines: factorisation time (median of
``--repeat``), fill (nnz of L + U) and the relative residual of the solve.

    python benchmarks/linear_solvers.py [--set name=value ...] [--repeat 20]

Candidates installable with pip on this machine: SuperLU (scipy) with each of its column
orderings; scipy's spsolve (UMFPACK when scikit-umfpack is installed, else SuperLU); QDLDL's
LDL^T (``qdldl``, the solver's default: from scratch, and refactorised with its symbolic
analysis kept, as Newton's method does while the pattern holds); and, when installed,
MKL PARDISO (``pypardiso``, a 230 MB MKL wheel). scikit-sparse (CHOLMOD) and scikit-umfpack
have no wheel on this machine's index.
"""

import argparse
import json
import statistics
import time

import numpy as np
import qdldl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from nucdeform.mechanics.linear import SaddleSolver
from nucdeform.model.engulfment import solve_full_engulfment
from nucdeform.model.parameters import Parameters


def timed(factorise, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = factorise()
        times.append(time.perf_counter() - start)
    return out, statistics.median(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    params = Parameters().with_values(dict(item.split("=", 1) for item in args.set))
    model, solved = solve_full_engulfment(params)
    problem = model.problem
    K = problem.assembly.hessian(solved.x, problem.free_dofs)
    C = problem.constraint_matrix()
    A = sp.bmat([[K, C.T], [C, None]], format="csc")
    b = np.random.default_rng(0).normal(size=A.shape[0])
    base = {"benchmark": "linear_solvers", "dofs": A.shape[0], "nnz": A.nnz}
    for ordering in ("MMD_AT_PLUS_A", "COLAMD", "MMD_ATA", "NATURAL"):
        lu, seconds = timed(lambda o=ordering: spla.splu(A, permc_spec=o), args.repeat)
        residual = np.linalg.norm(A @ lu.solve(b) - b) / np.linalg.norm(b)
        print(json.dumps({**base, "solver": f"superlu_{ordering.lower()}", "factorisation_ms": round(1e3 * seconds, 3),
                          "fill_nnz": int(lu.L.nnz + lu.U.nnz), "relative_residual": float(residual)}))  # fmt: skip
    x, seconds = timed(lambda: spla.spsolve(A, b), max(3, args.repeat // 4))
    residual = np.linalg.norm(A @ x - b) / np.linalg.norm(b)
    print(json.dumps({**base, "solver": "spsolve (factorise and solve)", "factorisation_ms": round(1e3 * seconds, 3),
                      "relative_residual": float(residual)}))  # fmt: skip
    upper = SaddleSolver().upper_triangle(sp.csr_matrix(K), sp.csr_matrix(C))
    ldl, seconds = timed(lambda: qdldl.Solver(upper, upper=True), args.repeat)
    _, refactorised = timed(lambda: ldl.update(upper, upper=True), args.repeat)
    residual = np.linalg.norm(A @ ldl.solve(b) - b) / np.linalg.norm(b)
    print(json.dumps({**base, "solver": "qdldl LDL^T (AMD)", "factorisation_ms": round(1e3 * seconds, 3),
                      "refactorisation_ms": round(1e3 * refactorised, 3),
                      "fill_nnz": int(ldl.factors()[0].nnz), "relative_residual": float(residual)}))  # fmt: skip
    try:
        import pypardiso
    except ImportError:
        return
    pardiso = pypardiso.PyPardisoSolver(mtype=11)  # real nonsymmetric: the saddle's zero block needs pivoting
    csr = A.tocsr()
    _, seconds = timed(lambda: pardiso.factorize(csr), args.repeat)
    residual = np.linalg.norm(A @ pardiso.solve(csr, b) - b) / np.linalg.norm(b)
    print(json.dumps({**base, "solver": "pypardiso (MKL PARDISO)", "factorisation_ms": round(1e3 * seconds, 3),
                      "relative_residual": float(residual)}))  # fmt: skip


if __name__ == "__main__":
    main()
