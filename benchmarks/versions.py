"""Benchmark: two versions of the code side by side in one run, through the command line
that users run. Each workload is run by the version before, then by this one (the
source tree this script sits in), one after the other, each in its own processes; the
wall time of each is printed with the ratio, one JSON line per workload.

    python benchmarks/versions.py [--before eb648e2] [--only solve,path] [--repeat 3]

``--before`` is a git revision of this repository (default: eb648e2, the last commit
before issue 15's speed work, with the same model: two contact passes), checked out into
a temporary clone, or the path of another source tree. The workloads (issue 15's
targets):

- ``solve``: ``nucdeform solve``, the paper's case: the wall time (median of
  ``--repeat``) and the solver's own time and Newton iterations from result.json;
- ``segregated``: ``nucdeform solve --set method=segregated``, the paper's point;
- ``path``: ``nucdeform path --no-fields``, the default engulfment path;
- ``sweep``: ``nucdeform sweep``, the Fig 5 grid (8 x 4), 2 workers, warm-started;
- ``reproduce``: ``nucdeform reproduce`` (the paper's every figure and table);
- ``tests``: each version's own default test suite, ``python -m pytest -q``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
FIG5 = ["--grid", "nucleus.youngs_modulus_kPa=25:150:8", "--grid", "nucleus.poisson_ratio=0.1,0.2,0.3,0.45"]
WORKLOADS = {
    "solve": ["solve"],
    "segregated": ["solve", "--set", "method=segregated"],
    "path": ["path", "--no-fields"],
    "sweep": ["sweep", *FIG5, "--workers", "2", "--warm-start"],
    "reproduce": ["reproduce"],
    "tests": None,  # the version's own suite
}
REPEATED = {"solve"}  # short enough to take the median of --repeat runs


def _run(tree: Path, workload: str, out: Path) -> float:
    """Wall time (s) of one run of ``workload`` by the source tree ``tree``; raises where it fails."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MPLBACKEND="Agg")
    if workload == "tests":
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    else:
        command = [sys.executable, "-m", "nucdeform.cli", *WORKLOADS[workload], "--out", str(out)]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        tail = (done.stdout + done.stderr).strip().splitlines()[-5:]
        raise RuntimeError(f"{workload} by {tree} exited {done.returncode}: " + " | ".join(tail))
    return wall


def _solver(out: Path) -> dict:
    """The solver's time and iterations from a solve's result.json."""
    solver = json.loads((out / "result.json").read_text())["solver"]
    return {"solver_s": solver["wall_time_s"], "newton_iterations": solver["newton_iterations"]}


def _measure(tree: Path, workload: str, repeat: int) -> dict:
    walls, extra = [], {}
    for _ in range(repeat if workload in REPEATED else 1):
        with tempfile.TemporaryDirectory() as scratch:
            out = Path(scratch) / "out"
            walls.append(_run(tree, workload, out))
            if workload == "solve":
                extra = {k: extra.get(k, []) + [v] for k, v in _solver(out).items()}
    result = {"wall_s": round(statistics.median(walls), 2), "walls_s": [round(w, 2) for w in walls]}
    result.update({k: statistics.median(v) for k, v in extra.items()})
    return result


def _tree(before: str, scratch: Path) -> Path:
    """The source tree of ``before``: a path as it is, a revision checked out into a clone."""
    if Path(before).is_dir():
        return Path(before).resolve()
    clone = scratch / "before"
    subprocess.run(["git", "clone", "-q", str(HERE), str(clone)], check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "-q", before], check=True)
    return clone


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--before", default="eb648e2")
    parser.add_argument("--only", default=",".join(WORKLOADS))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    chosen = args.only.split(",")
    unknown = sorted(set(chosen) - set(WORKLOADS))
    if unknown:
        parser.error(f"unknown workloads {unknown}; choose from {sorted(WORKLOADS)}")
    with tempfile.TemporaryDirectory() as scratch:
        before = _tree(args.before, Path(scratch))
        for workload in chosen:
            line = {"benchmark": "versions", "workload": workload, "before": args.before}
            for label, tree in (("before", before), ("after", HERE)):
                try:
                    line[label] = _measure(tree, workload, args.repeat)
                except RuntimeError as error:
                    line[label] = {"failed": str(error)}
            if "wall_s" in line["before"] and "wall_s" in line["after"]:
                line["speed_up"] = round(line["before"]["wall_s"] / line["after"]["wall_s"], 2)
            print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
