"""Benchmark: the paper's case solved with each of the solver's speed-ups switched off and
on, in one process, side by side. Prints JSON lines: wall time of the solve, Newton
iterations, factorisations and closest-point projections, and the quantities (which must
agree to the solver's tolerance).

    python benchmarks/solver_speed.py [--set name=value ...] [--repeat 3]

The switches are settings: the bodies' assembly (``solver.assembly``: FElupe's SolidBody
or the vectorised one), each state's deformation gradient and contact projections kept for
its energy, residual and tangent (``solver.state_cache``; false: FElupe's field extraction
and a new projection at every call), and the factorisation of the Newton systems
(``solver.linear_solver``: SuperLU's LU, or QDLDL's LDL^T with its symbolic analysis
reused). (Before this release the projections and F were two switches; to compare with the
releases before, benchmarks/versions.py runs their commits side by side.) In every row:
SuperLU's minimum-degree ordering on A^T + A, the saddle matrix built from the tangent's
arrays, the bodies' tangents scattered into their fixed pattern, their tangent slots found
at once, the closest-point Newton started from the chord's projection and run on the
quintic (p - x) . x_t of each cubic span, and the saddle's upper-triangle layout kept
while the patterns hold; with the vectorised assembly also F by one batched product from
the element dofs and the stress by its five active components. (The orderings and the
scipy-built saddle of earlier releases are compared by benchmarks/linear_solvers.py and
benchmarks/versions.py.)
"""

import argparse
import json
import statistics
import time

import scipy.sparse.linalg as spla

from nucdeform.mechanics import contact
from nucdeform.mechanics.linear import SaddleSolver
from nucdeform.mechanics.problem import Assembly
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

# (solver.assembly, solver.state_cache, solver.linear_solver)
VARIANTS = {
    "before (FElupe's F and assembly, nothing kept, SuperLU)": ("felupe", False, "superlu"),
    "state kept only": ("felupe", True, "superlu"),
    "vectorised assembly only": ("vectorised", False, "superlu"),
    "session 7 (both, SuperLU)": ("vectorised", True, "superlu"),
    "now (and QDLDL's LDL^T)": ("vectorised", True, "ldl"),
}  # fmt: skip


def counted(module, name):
    """Wrap module.name to count its calls; returns the counter (a one-item list)."""
    original, calls = getattr(module, name), [0]

    def wrapper(*args, **kwargs):
        calls[0] += 1
        return original(*args, **kwargs)

    setattr(module, name, wrapper)
    return calls, original


def median_wall(run, repeat, counters=()):
    """The median wall time (s) of ``repeat`` calls of ``run()``, each with the
    ``counters`` (from :func:`counted`) zeroed before it, and the last call's result."""
    times = []
    for _ in range(repeat):
        for counter in counters:
            counter[0] = 0
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def timed(owner, name, seconds):
    """Wrap owner.name to add its wall time to seconds[name] (outermost calls only)."""
    original, depth = getattr(owner, name), [0]

    def wrapper(*args, **kwargs):
        depth[0] += 1
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            depth[0] -= 1
            if depth[0] == 0:
                seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - start

    setattr(owner, name, wrapper)
    return original


def time_split(params):
    """One solve of the default variant with its parts timed: the tangent's assembly, the
    factorisations (with their solves), the energies (the line search's), the residuals,
    and the closest-point projections inside them; ms per Newton iteration."""
    seconds = {}
    parts = [(Assembly, "hessian"), (SaddleSolver, "solve"), (Assembly, "energy"),
             (Assembly, "gradient_and_internal_force"), (contact.SplineSurface, "project")]  # fmt: skip
    originals = [(owner, name, timed(owner, name, seconds)) for owner, name in parts]
    start = time.perf_counter()
    result = run_full_engulfment(params)
    wall = time.perf_counter() - start
    for owner, name, original in originals:
        setattr(owner, name, original)
    iterations = result.solve.total_newton_iterations
    per_iteration = {f"{name}_ms": round(1e3 * t / iterations, 2) for name, t in seconds.items()}
    return {"benchmark": "solver_time_split", "solve_s": round(wall, 3), "newton_iterations": iterations,
            "ms_per_iteration": round(1e3 * wall / iterations, 2), **per_iteration,
            "note": "project_ms is inside energy_ms, hessian_ms and the residual's"}  # fmt: skip


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    params = Parameters().with_values(dict(item.split("=", 1) for item in args.set))
    run_full_engulfment(params.with_values({"mesh.size_um": 0.6}))  # imports and caches warm
    factorisations, _ = counted(SaddleSolver, "solve")  # one factorisation each, LU or LDL^T
    lu_factorisations, _ = counted(spla, "splu")  # with LDL^T: where it fell back to SuperLU
    projections, _ = counted(contact.SplineSurface, "project")
    for label, (assembly, state_cache, factorisation) in VARIANTS.items():
        variant = params.with_values(
            {"solver.assembly": assembly, "solver.state_cache": state_cache, "solver.linear_solver": factorisation}
        )
        counters = (factorisations, lu_factorisations, projections)
        wall, result = median_wall(lambda v=variant: run_full_engulfment(v), args.repeat, counters)
        q = result.quantities
        print(json.dumps({"benchmark": "solver_speed", "variant": label, "converged": result.converged,
                          "solve_s": round(wall, 3), "repeat": args.repeat,
                          "newton_iterations": result.solve.total_newton_iterations,
                          "factorisations": factorisations[0], "superlu_factorisations": lu_factorisations[0],
                          "projections": projections[0],
                          "dofs": result.solve.dofs, "aspect_ratio": q.get("aspect_ratio"),
                          "actin_thickness_at_contact_nm": q.get("actin_thickness_at_contact_nm"),
                          "indirect_force_nN": q.get("indirect_force_nN")}))  # fmt: skip
    print(json.dumps(time_split(params)))


if __name__ == "__main__":
    main()
