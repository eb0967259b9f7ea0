"""Benchmark: the default engulfment path (pull-out, near-pole hold, steps of
path.step_um, instabilities jumped) at the default resolution, side by side in
this process with session 2's set-up (far-pole hold, stop at the first
instability). Prints one JSON line per run: positions, snaps, where and why it
stopped, f_max, Newton iterations and wall time. Target: >= 40 positions in
<= 60 s on 2 cores.

    python benchmarks/engulfment_path.py [--set name=value ...]
"""

import argparse
import json
import time

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.path import run_engulfment_path

RUNS = {"default": {}, "far_pole_stop": {"path.hold": "far_pole", "path.on_instability": "stop"}}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    overrides = dict(s.split("=", 1) for s in args.set)
    for name, extra in RUNS.items():
        params = Parameters().with_values({**overrides, **extra})
        start = time.perf_counter()
        path = run_engulfment_path(params)
        wall = time.perf_counter() - start
        print(
            json.dumps(
                {
                    "benchmark": "engulfment_path",
                    "run": name,
                    "hold": params.path.hold,
                    "on_instability": params.path.on_instability,
                    "step_um": params.path.step_um,
                    "positions": len(path.points),
                    "completed": path.completed,
                    "snaps": [
                        {k: round(v, 3) if isinstance(v, float) else v for k, v in s.items()} for s in path.snaps
                    ],
                    "stop_reason": path.stop_reason[:200],
                    "newton_iterations": path.newton_iterations,
                    "wall_time_s": round(wall, 2),
                    "seconds_per_position": round(wall / max(1, len(path.points)), 2),
                    "f_max_nN": path.summary.get("f_max_nN"),
                    "z_at_f_max_um": path.summary.get("z_at_f_max_um"),
                    "indirect_force_nN": path.summary.get("indirect_force_nN"),
                    "dofs": path.model.assembly.ndof,
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
