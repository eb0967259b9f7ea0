"""Benchmark: the default full-engulfment case under mesh refinement. Prints one
JSON line per mesh size (dofs, wall time, c/a, minimal thickness, energy), the
relative changes against the finest mesh, and the cost's growth with the work:
the exponent p of solve time ~ dofs^p (least squares in log-log), with the time
per Newton iteration's exponent beside it. ``--figure`` draws time against dofs.

    python benchmarks/mesh_convergence.py [--sizes 0.6,0.3,0.2,0.15,0.1] [--set name=value ...]
                                          [--figure docs/figures/mesh_scaling.png]
"""

import argparse
import json

import numpy as np

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

KEYS = ("aspect_ratio", "aspect_ratio_fit", "actin_thickness_at_contact_nm", "energy_total_fJ")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="0.6,0.3,0.2,0.15,0.1")
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--figure", help="a log-log figure of the solve time against the dofs")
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
            "seconds_per_iteration": round(result.solve.wall_time_s / max(result.solve.total_newton_iterations, 1), 4),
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
    scaling(rows, args.figure)


def scaling(rows, figure_path=None):
    """The exponents of solve time and time per iteration against the dofs."""
    done = [r for r in rows if r["converged"]]
    if len(done) < 2:
        return
    dofs = np.array([r["dofs"] for r in done], dtype=float)
    total = np.array([r["wall_time_s"] for r in done])
    per_iteration = np.array([r["seconds_per_iteration"] for r in done])
    exponent = float(np.polyfit(np.log(dofs), np.log(total), 1)[0])
    exponent_iteration = float(np.polyfit(np.log(dofs), np.log(per_iteration), 1)[0])
    print(json.dumps({"benchmark": "mesh_scaling", "dofs": dofs.astype(int).tolist(),
                      "solve_time_exponent": round(exponent, 3),
                      "time_per_iteration_exponent": round(exponent_iteration, 3)}))  # fmt: skip
    if figure_path:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 4))
        ax.loglog(dofs, total, "o-", label=f"solve, ~ dofs^{exponent:.2f}")
        ax.loglog(
            dofs, per_iteration * 100, "s--", label=f"100 x time per Newton iteration, ~ dofs^{exponent_iteration:.2f}"
        )
        for r in done:
            ax.annotate(f"{r['mesh_size_um']:g} um", (r["dofs"], r["wall_time_s"]), fontsize=7)
        ax.set_xlabel("degrees of freedom")
        ax.set_ylabel("time (s)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(figure_path, dpi=130)


if __name__ == "__main__":
    main()
