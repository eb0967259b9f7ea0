"""Benchmark: two versions of the code side by side in one run, through the command line
that users run. Each workload is run by the version before, then by this one (the
source tree this script sits in), one after the other, each in its own processes; the
wall time of each is printed with the ratio (only where both runs converged or
completed), one JSON line per workload.

    python benchmarks/versions.py [--before eb648e2] [--only solve,path] [--repeat 3] [--after-set NAME=VALUE ...]
                                  [--before-set NAME=VALUE ...]

``--before`` is a git revision of this repository (default: eb648e2, the last commit
before issue 15's speed work, with the same model: two contact passes), checked out into
a temporary clone, or the path of another source tree. The workloads (issue 15's
targets):

- ``solve``: ``nucdeform solve``, the paper's case: the wall time (median of
  ``--repeat``), and from result.json whether it converged, the solver's own time and
  its Newton iterations;
- ``segregated``: ``nucdeform solve --set method=segregated``, the paper's point;
- ``path``: ``nucdeform path --no-fields``, the default engulfment path (and whether it
  completed, its positions and f_max);
- ``push_in``: the same with ``path.direction = push_in``, the path ``nucdeform kinetics``
  follows;
- ``indent``: ``nucdeform indent``, the default indentation curve (whether it completed,
  its maximum force and Newton iterations);
- ``sweep``: ``nucdeform sweep``, the Fig 5 grid (8 x 4), 2 workers, warm-started;
- ``reproduce``: ``nucdeform reproduce`` (the paper's every figure and table);
- ``tests``: each version's own default test suite, ``python -m pytest -q``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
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
    "push_in": ["path", "--no-fields", "--set", "path.direction=push_in"],
    "indent": ["indent"],
    "sweep": ["sweep", *FIG5, "--workers", "2", "--warm-start"],
    "reproduce": ["reproduce"],
    "tests": None,  # the version's own suite
}
REPEATED = {"solve"}  # short enough to take the median of --repeat runs


def _run(tree: Path, workload: str, out: Path, sets: list[str] = ()) -> tuple[float, str]:
    """Wall time (s) and printed output of one run of ``workload`` by the source tree
    ``tree``, with ``sets`` (NAME=VALUE) added to its command; raises where it fails."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MPLBACKEND="Agg")
    if workload == "tests":
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    else:
        sets = [arg for item in sets for arg in ("--set", item)]
        command = [sys.executable, "-m", "nucdeform.cli", *WORKLOADS[workload], *sets, "--out", str(out)]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        tail = (done.stdout + done.stderr).strip().splitlines()[-5:]
        raise RuntimeError(f"{workload} by {tree} exited {done.returncode}: " + " | ".join(tail))
    return wall, done.stdout + done.stderr


def _outcome(workload: str, out: Path, printed: str) -> dict:
    """What a run reached (a time means nothing for a run that stopped early): from
    result.json, a solve's convergence, its solver's time and iterations, a path's
    completion, positions and f_max; from reproduce's log, its sweeps' failed points (it
    exits 0 with them). The sweep exits non-zero where a point fails."""
    if workload == "reproduce":
        return {"failed_points": sum(int(n) for n in re.findall(r"(\d+) failed", printed))}
    if workload not in ("solve", "segregated", "path", "push_in", "indent"):
        return {}
    result = json.loads((out / "result.json").read_text())
    if workload == "indent":
        reached = {k: result.get(k) for k in ("completed", "max_force_nN")}
        reached["newton_iterations"] = result["solver"]["newton_iterations"]
        return reached
    if workload in ("path", "push_in"):
        reached = {k: result.get(k) for k in ("completed", "positions", "f_max_nN")}
        reached["newton_iterations"] = result.get("solver", {}).get("newton_iterations")
        return reached
    reached = {"converged": result["converged"]}
    if workload == "solve":
        solver = result["solver"]
        reached.update(solver_s=solver["wall_time_s"], newton_iterations=solver["newton_iterations"])
    return reached


def _measure(tree: Path, workload: str, repeat: int, sets: list[str] = ()) -> dict:
    walls, outcomes = [], []
    for _ in range(repeat if workload in REPEATED else 1):
        with tempfile.TemporaryDirectory() as scratch:
            out = Path(scratch) / "out"
            wall, printed = _run(tree, workload, out, sets)
            walls.append(wall)
            outcomes.append(_outcome(workload, out, printed))
    result = {"wall_s": round(statistics.median(walls), 2), "walls_s": [round(w, 2) for w in walls]}
    for key, first in outcomes[0].items():
        values = [o[key] for o in outcomes]
        result[key] = statistics.median(values) if isinstance(first, float) else first
        if not isinstance(first, float) and any(v != first for v in values):
            result[key] = values  # the repeats reached different outcomes: all of them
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
    parser.add_argument(
        "--after-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a setting for this version's runs only (its new options against the old defaults)",
    )
    parser.add_argument(
        "--before-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a setting for the version before's runs only (an option both versions have)",
    )
    args = parser.parse_args()
    chosen = args.only.split(",")
    unknown = sorted(set(chosen) - set(WORKLOADS))
    if unknown:
        parser.error(f"unknown workloads {unknown}; choose from {sorted(WORKLOADS)}")
    with tempfile.TemporaryDirectory() as scratch:
        before = _tree(args.before, Path(scratch))
        for workload in chosen:
            line = {"benchmark": "versions", "workload": workload, "before": args.before,
                    "before_settings": args.before_set, "after_settings": args.after_set}  # fmt: skip
            for label, tree, sets in (("before", before, args.before_set), ("after", HERE, args.after_set)):
                try:
                    line[label] = _measure(tree, workload, args.repeat, sets)
                except RuntimeError as error:
                    line[label] = {"failed": str(error)}
            runs = (line["before"], line["after"])
            reached = all(
                run.get("converged", True) and run.get("completed", True) and not run.get("failed_points")
                for run in runs
            )
            if "wall_s" in line["before"] and "wall_s" in line["after"] and reached:
                line["speed_up"] = round(line["before"]["wall_s"] / line["after"]["wall_s"], 2)
            print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
