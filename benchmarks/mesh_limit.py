"""Benchmark: where a mesh stops resolving a cell, and what a fine mesh costs.

The mesh guards of :mod:`nucdeform.model.parameters` come from here:

1. ``MAX_SIZE_FRACTION``: for cells spanning the box of plausible cells
   (README, "Any cell"), the full engulfment is solved with element sizes
   f x L_min (L_min = min(nucleus outer radius, tube inner radius, wall)),
   f = 2, 1, 0.5, against f = 0.25; printed: the relative change of c/a, the
   wall thickness at contact and the total energy.
2. ``SECONDS_PER_DOF`` and ``MEBIBYTES_PER_DOF``: the paper's cell at 0.3,
   0.15, 0.075 and 0.05 um, each in a fresh process (its own peak memory).

Prints JSON lines.

    python benchmarks/mesh_limit.py [--costs-only | --limits-only]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

from nucdeform.model import parameters as parameters_module
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

CELLS = {
    "paper": {},
    "small_narrow_thin_wall": {
        "nucleus.outer_radius_um": 2.0,
        "nucleus.inner_radius_um": 1.8,
        "actin.inner_radius_um": 0.6,
        "actin.thickness_um": 0.3,
        "nucleus.youngs_modulus_kPa": 100.0,
    },
    "large_wide_thick_wall": {
        "nucleus.outer_radius_um": 4.0,
        "nucleus.inner_radius_um": 3.8,
        "actin.inner_radius_um": 2.0,
        "actin.thickness_um": 1.5,
        "actin.length_um": 17.6,
        "nucleus.youngs_modulus_kPa": 30.0,
    },
}
FRACTIONS = (2.0, 1.0, 0.5)
REFERENCE_FRACTION = 0.25
KEYS = ("aspect_ratio", "actin_thickness_at_contact_nm", "energy_total_fJ")


def limits() -> None:
    parameters_module.MAX_SIZE_FRACTION = 10.0  # this study measures past the guard
    for name, values in CELLS.items():
        base = Parameters().with_values(values)
        length, which = base.smallest_length_um()
        results = {}
        for fraction in FRACTIONS + (REFERENCE_FRACTION,):
            params = base.with_values({"mesh.size_um": fraction * length})
            start = time.perf_counter()
            result = run_full_engulfment(params)
            results[fraction] = (result, time.perf_counter() - start)
        reference = results[REFERENCE_FRACTION][0].quantities
        for fraction in FRACTIONS:
            result, wall = results[fraction]
            row = {
                "benchmark": "mesh_limit",
                "cell": name,
                "smallest_length_um": length,
                "smallest": which,
                "fraction": fraction,
                "mesh_size_um": fraction * length,
                "dofs": result.solve.dofs,
                "converged": result.converged,
                "wall_time_s": round(wall, 2),
            }
            if result.converged and results[REFERENCE_FRACTION][0].converged:
                for key in KEYS:
                    row[f"{key}_relative_change"] = abs(result.quantities[key] / reference[key] - 1)
            print(json.dumps(row), flush=True)


def cost(size_um: float) -> None:
    """One solve of the paper's cell in this process: dofs, wall time, peak memory."""
    params = Parameters().with_values({"mesh.size_um": size_um, "mesh.max_dofs": 10**8})
    start = time.perf_counter()
    result = run_full_engulfment(params)
    wall = time.perf_counter() - start
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "benchmark": "mesh_cost",
                "mesh_size_um": size_um,
                "dofs": result.solve.dofs,
                "estimated_dofs": parameters_module.estimated_dofs(params.nucleus, params.actin, params.mesh),
                "converged": result.converged,
                "newton_iterations": result.solve.total_newton_iterations,
                "wall_time_s": round(wall, 2),
                "seconds_per_dof": wall / result.solve.dofs,
                "peak_memory_MiB": round(peak_mib, 1),
                "MiB_per_dof": peak_mib / result.solve.dofs,
            }
        ),
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--costs-only", action="store_true")
    parser.add_argument("--limits-only", action="store_true")
    parser.add_argument("--cost-of", type=float, help=argparse.SUPPRESS)  # one cost, in a child process
    args = parser.parse_args()
    if args.cost_of:
        return cost(args.cost_of)
    if not args.costs_only:
        limits()
    if not args.limits_only:
        for size in (0.3, 0.15, 0.075, 0.05):
            subprocess.run([sys.executable, __file__, "--cost-of", str(size)], check=True)


if __name__ == "__main__":
    main()
