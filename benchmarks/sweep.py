"""Benchmark: the paper's Fig 5 grid (8 values of E_s from 25 to 150 kPa x 4 values of
nu_s) at the default resolution, with 1 and 2 workers, cold (every point from
scratch) and warm-started (chains along E_s), in local processes and, with ``--dask``, on
a Dask LocalCluster of as many single-threaded worker processes (cold). Prints one JSON
line per run (wall time, time per point, points, failed) and the speed-ups.

    python benchmarks/sweep.py [--set name=value ...] [--workers 1,2] [--dask]
"""

import argparse
import json
import tempfile

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.sweeps import parse_grid, run_sweep

GRIDS = ["nucleus.youngs_modulus_kPa=25:150:8", "nucleus.poisson_ratio=0.1,0.2,0.3,0.45"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--dask", action="store_true", help="also on a Dask LocalCluster")
    args = parser.parse_args()
    base = Parameters().with_values(dict(s.split("=", 1) for s in args.set))
    grids = [parse_grid(spec) for spec in GRIDS]
    walls = {}
    counts = [int(w) for w in args.workers.split(",")]
    runs = [("processes", workers, warm) for warm in (False, True) for workers in counts]
    runs += [("dask_local_cluster", workers, False) for workers in counts] if args.dask else []
    for pool, workers, warm in runs:
        with tempfile.TemporaryDirectory() as out:
            if pool == "processes":
                summary = run_sweep(base, grids, out, workers=workers, warm_start=warm)
            else:
                summary = _on_local_cluster(base, grids, out, workers)
        if pool == "processes":
            walls[(workers, warm)] = summary.wall_time_s
        print(
            json.dumps(
                {
                    "benchmark": "sweep_fig5_grid",
                    "pool": pool,
                    "workers": workers,
                    "start": "warm" if warm else "cold",
                    "points": summary.total,
                    "failed": summary.failed,
                    "wall_time_s": round(summary.wall_time_s, 1),
                    "time_per_point_s": round(summary.wall_time_s / summary.total, 2),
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


def _on_local_cluster(base, grids, out, workers):
    """The sweep on a Dask LocalCluster (the wall time is the sweep's, without the cluster's start-up)."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        return run_sweep(base, grids, out, executor=client.get_executor())


if __name__ == "__main__":
    main()
