"""Benchmark: the coupled full-engulfment solve over the box of plausible cells.

A seeded, scrambled Sobol sample (scipy.stats.qmc) of cells from the box of
issue 13, every one solved with the default settings, beside the paper's
case in the same process:

- nucleus outer radius 2.0-4.0 um, shell thickness 0.05-0.4 um;
- tube inner radius 0.2-0.6 x the nucleus's outer radius, wall 0.3-1.5 um,
  length max(12 um, 4.4 x the nucleus's outer radius);
- actin E 2-30 kPa, nu 0.2-0.45; shell E_s 10-300 kPa (log-uniform),
  nu_s 0.05-0.45.

Prints one JSON line per cell (its parameters, status: converged,
instability or failed, the reason, wall time, Newton iterations) and a
summary line (counts, median and worst time, and their ratios to the
paper's case).

    python benchmarks/robustness.py [--cells 64] [--seed 13] [--workers 1] [--set NAME=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

from scipy.stats import qmc

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

NAMES = (
    "nucleus.outer_radius_um",
    "shell_thickness_um",
    "tube_radius_ratio",
    "actin.thickness_um",
    "actin.youngs_modulus_kPa",
    "actin.poisson_ratio",
    "nucleus.youngs_modulus_kPa",
    "nucleus.poisson_ratio",
)


def cell(u) -> dict[str, float]:
    """The cell at a point u of the unit cube (8 coordinates), as dotted parameter values."""
    outer = 2.0 + 2.0 * u[0]
    thickness = 0.05 + 0.35 * u[1]
    return {
        "nucleus.outer_radius_um": outer,
        "nucleus.inner_radius_um": outer - thickness,
        "actin.inner_radius_um": (0.2 + 0.4 * u[2]) * outer,
        "actin.thickness_um": 0.3 + 1.2 * u[3],
        "actin.length_um": max(12.0, 4.4 * outer),
        "actin.youngs_modulus_kPa": 2.0 + 28.0 * u[4],
        "actin.poisson_ratio": 0.2 + 0.25 * u[5],
        "nucleus.youngs_modulus_kPa": 10.0 * 30.0 ** u[6],
        "nucleus.poisson_ratio": 0.05 + 0.4 * u[7],
    }


def cells(count: int, seed: int) -> list[dict[str, float]]:
    sampler = qmc.Sobol(d=len(NAMES), scramble=True, seed=seed)
    return [{k: round(v, 4) for k, v in cell(u).items()} for u in sampler.random(count)]


def solve(index: int, values: dict[str, float], settings: dict[str, str] | None = None) -> dict:
    params = Parameters().with_values({**(settings or {}), **values})
    start = time.perf_counter()
    result = run_full_engulfment(params)
    wall = time.perf_counter() - start
    s = result.solve
    status = "converged" if s.converged else ("instability" if s.instability else "failed")
    return {
        "benchmark": "robustness",
        "cell": index,
        **values,
        "status": status,
        "reason": "" if s.converged else s.message,
        "wall_time_s": round(wall, 2),
        "newton_iterations": s.total_newton_iterations + s.failed_newton_iterations,
        "newton_iterations_converged_steps": s.total_newton_iterations,
        "dofs": s.dofs,
        "snaps": len(s.snaps),
        "aspect_ratio": result.quantities.get("aspect_ratio"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=64, help="number of cells (a power of 2 keeps Sobol balanced)")
    parser.add_argument("--seed", type=int, default=13)
    parser.add_argument("--workers", type=int, default=1, help="cells solved at once (1: times undisturbed)")
    parser.add_argument("--set", action="append", default=[], help="NAME=VALUE for every cell (e.g. the contact's)")
    args = parser.parse_args()
    settings = dict(item.split("=", 1) for item in args.set)
    paper = solve(-1, {}, settings)
    paper["benchmark"] = "robustness_paper_case"
    print(json.dumps(paper), flush=True)
    sample = cells(args.cells, args.seed)
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(solve, range(len(sample)), sample, [settings] * len(sample)):
            print(json.dumps(row), flush=True)
            rows.append(row)
    times = [r["wall_time_s"] for r in rows]
    median, worst = statistics.median(times), max(times)
    print(
        json.dumps(
            {
                "benchmark": "robustness_summary",
                "cells": len(rows),
                "seed": args.seed,
                "workers": args.workers,
                "settings": settings,
                **{
                    status: sum(r["status"] == status for r in rows)
                    for status in ("converged", "instability", "failed")
                },
                "with_snaps_passed": sum(r["snaps"] > 0 for r in rows),
                "paper_case_s": paper["wall_time_s"],
                "median_s": median,
                "worst_s": worst,
                "median_over_paper": round(median / paper["wall_time_s"], 2),
                "worst_over_paper": round(worst / paper["wall_time_s"], 2),
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    main()
