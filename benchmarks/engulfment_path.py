"""Benchmark: the default engulfment path (pull-out, far-pole hold, steps of
path.step_um) at the default resolution. Prints one JSON line: positions, where
and why it stopped, Newton iterations and wall time.

    python benchmarks/engulfment_path.py [--set name=value ...]
"""
import argparse
import json
import time

from nucdeform.parameters import Parameters
from nucdeform.path import run_engulfment_path


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    params = Parameters().with_values(dict(s.split("=", 1) for s in args.set))
    start = time.perf_counter()
    path = run_engulfment_path(params)
    wall = time.perf_counter() - start
    print(json.dumps({"benchmark": "engulfment_path", "direction": params.path.direction,
                      "step_um": params.path.step_um, "positions": len(path.points), "completed": path.completed,
                      "stop_reason": path.stop_reason, "newton_iterations": path.newton_iterations,
                      "wall_time_s": round(wall, 2), "seconds_per_position": round(wall / max(1, len(path.points)), 2),
                      "f_max_nN": path.summary.get("f_max_nN"), "indirect_force_nN": path.summary.get("indirect_force_nN"),
                      "dofs": path.model.assembly.ndof}))


if __name__ == "__main__":
    main()
