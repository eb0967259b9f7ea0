"""Benchmark: the paper's Fig 5 grid (8 values of E_s from 25 to 150 kPa x 4 values of
nu_s) at the default resolution, with 1 and 2 workers, cold (every point from
scratch) and warm-started (chains along E_s). Prints one JSON line per run (wall
time, points, failed) and the speed-ups.

    python benchmarks/sweep.py [--set name=value ...] [--workers 1,2]
"""

import argparse
import json
import tempfile

from nucdeform.model.parameters import Parameters
from nucdeform.studies.sweeps import parse_grid, run_sweep

GRIDS = ["nucleus.youngs_modulus_kPa=25:150:8", "nucleus.poisson_ratio=0.1,0.2,0.3,0.45"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--workers", default="1,2")
    args = parser.parse_args()
    base = Parameters().with_values(dict(s.split("=", 1) for s in args.set))
    grids = [parse_grid(spec) for spec in GRIDS]
    walls = {}
    for warm in (False, True):
        for workers in (int(w) for w in args.workers.split(",")):
            with tempfile.TemporaryDirectory() as out:
                summary = run_sweep(base, grids, out, workers=workers, warm_start=warm)
            walls[(workers, warm)] = summary.wall_time_s
            print(
                json.dumps(
                    {
                        "benchmark": "sweep_fig5_grid",
                        "workers": workers,
                        "start": "warm" if warm else "cold",
                        "points": summary.total,
                        "failed": summary.failed,
                        "wall_time_s": round(summary.wall_time_s, 1),
                    }
                ),
                flush=True,
            )
    reference = walls.get((1, False))
    if reference:
        print(
            json.dumps(
                {
                    "benchmark": "sweep_speedup_vs_1_worker_cold",
                    **{
                        f"{w}_workers_{'warm' if m else 'cold'}": round(reference / t, 2) for (w, m), t in walls.items()
                    },
                }
            )
        )


if __name__ == "__main__":
    main()
