"""Benchmark: the default full-engulfment case under mesh refinement. Prints one
JSON line per mesh size (dofs, wall time, c/a, minimal thickness, energy) and
the relative changes against the finest mesh.

    python benchmarks/mesh_convergence.py [--sizes 0.6,0.3,0.2,0.15,0.1] [--set name=value ...]
"""

import argparse
import json

from nucdeform.io.results import run_full_engulfment
from nucdeform.model.parameters import Parameters

KEYS = ("aspect_ratio", "aspect_ratio_fit", "actin_thickness_at_contact_nm", "energy_total_fJ")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="0.6,0.3,0.2,0.15,0.1")
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    overrides = dict(s.split("=", 1) for s in args.set)
    rows = []
    for size in sorted((float(v) for v in args.sizes.split(",")), reverse=True):
        result = run_full_engulfment(Parameters().with_values({**overrides, "mesh.size_um": size}))
        row = {
            "benchmark": "mesh_convergence",
            "mesh_size_um": size,
            "converged": result.converged,
            "dofs": result.solve.dofs,
            "wall_time_s": round(result.solve.wall_time_s, 2),
            "newton_iterations": result.solve.total_newton_iterations,
            **{k: result.quantities.get(k) for k in KEYS},
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    finest = rows[-1]
    if finest["converged"]:
        for row in rows:
            if row["converged"]:
                print(
                    json.dumps(
                        {
                            "benchmark": "mesh_convergence_change_vs_finest",
                            "mesh_size_um": row["mesh_size_um"],
                            **{k + "_rel": (row[k] - finest[k]) / finest[k] for k in KEYS},
                        }
                    )
                )


if __name__ == "__main__":
    main()
