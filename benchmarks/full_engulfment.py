"""Benchmark: the default full-engulfment case, next to the same case with a stiff
plain penalty (no augmentation, as this package's first version had), and next
to one sparse factorisation of the same system (the floor of any Newton
iteration). Prints JSON lines.

    python benchmarks/full_engulfment.py [--set name=value ...]
"""

import argparse
import json
import time

import qdldl
import scipy.sparse as sp
from linear_solvers import timed  # benchmarks/ is on the path when run as a script

from nucdeform.mechanics.linear import SaddleSolver
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

STIFF_PLAIN_PENALTY = {
    "contact.penalty_kPa_per_um": 1e4,
    "contact.max_augmentations": 0,
    "contact.penetration_tolerance_nm": 1e3,
}


def run(label, params):
    start = time.perf_counter()
    result = run_full_engulfment(params)
    wall = time.perf_counter() - start
    s, q = result.solve, result.quantities
    print(
        json.dumps(
            {
                "benchmark": "full_engulfment",
                "contact": label,
                "converged": s.converged,
                "mesh_size_um": params.mesh.size_um,
                "dofs": s.dofs,
                "steps": s.steps,
                "step_cuts": s.step_cuts,
                "newton_iterations": s.total_newton_iterations,
                "augmentations": s.augmentations,
                "wall_time_s": round(wall, 2),
                "aspect_ratio": q.get("aspect_ratio"),
                "actin_thickness_at_contact_nm": q.get("actin_thickness_at_contact_nm"),
                "max_penetration_nm": q.get("max_penetration_nm"),
            }
        ),
        flush=True,
    )
    return result, wall


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    overrides = dict(s.split("=", 1) for s in args.set)
    params = Parameters().with_values(overrides)
    result, wall = run("augmented_lagrangian", params)
    run("plain_penalty_1e4", Parameters().with_values({**overrides, **STIFF_PLAIN_PENALTY}))
    # one assembly and one factorisation of the converged system, the saddle system Newton
    # solves: the factorisation from scratch, and refactorised (as while the pattern holds)
    problem, x = result.model.problem, result.solve.x
    t0 = time.perf_counter()
    K = problem.assembly.hessian(x, problem.free_dofs)
    t_assembly = time.perf_counter() - t0
    upper = SaddleSolver().upper_triangle(sp.csr_matrix(K), sp.csr_matrix(problem.constraint_matrix()))
    ldl, t_factor = timed(lambda: qdldl.Solver(upper, upper=True), 5)
    _, t_refactor = timed(lambda: ldl.update(upper, upper=True), 5)
    print(
        json.dumps(
            {
                "benchmark": "one_iteration_parts",
                "dofs_free": int(K.shape[0]),
                "tangent_assembly_s": round(t_assembly, 4),
                "ldl_factorisation_s": round(t_factor, 4),
                "ldl_refactorisation_s": round(t_refactor, 4),
                "wall_time_over_factorisation": round(wall / t_factor, 1),
                "newton_iterations": result.solve.total_newton_iterations,
            }
        )
    )


if __name__ == "__main__":
    main()
