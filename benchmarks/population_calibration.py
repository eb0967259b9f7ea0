"""Benchmark: is the population fit calibrated, and does it recover a population? (issue 31,
item 4)

Simulation-based calibration (Talts et al. 2018): ``--populations`` synthetic populations are
drawn from the priors (ln E_pop uniform over the surrogate's box, sigma_pop half-normal 0.5,
each cell's ln E_s from the truncated normal, c/a through the surrogate with the measurement
noise and the surrogate's own error), each is fitted, and the rank of the true E_pop and
sigma_pop among 99 thinned posterior draws is counted. A calibrated fit gives uniform ranks
(chi-square p-value over 10 bins) and central intervals that cover at their level.

Recovery: ``--cells`` = 50 cells with c/a noise 0.05 at E_pop = 60 kPa, sigma_pop = 0.3, five
seeds: the error of E_pop's median and whether sigma_pop's 90 % interval holds the truth.

Prints JSON lines; with ``--figure FILE`` draws the rank histograms.

    python benchmarks/population_calibration.py --surrogate DIR [--populations 100] [--cells 30]
"""

import argparse
import json
import math
import multiprocessing
import time
from pathlib import Path

import numpy as np
from scipy.stats import chisquare

from nucdeform.orchestration.population import MODULUS, draw_population, fit_population
from nucdeform.orchestration.surrogate import Surrogate

RANK_DRAWS = 99


def _rank(truth: float, draws: np.ndarray) -> int:
    thinned = draws.ravel()[np.linspace(0, draws.size - 1, RANK_DRAWS).astype(int)]
    return int(np.sum(thinned < truth))


def _one_population(task):
    """Fit population ``index`` drawn from the priors (its own seed): the truth's ranks and
    whether each central interval held it."""
    directory, index, cells, noise, draws, seed = task
    surrogate = Surrogate.load(directory)
    box = surrogate.input_named(MODULUS)
    rng = np.random.default_rng([seed, index])
    mu = rng.uniform(math.log(box.low), math.log(box.high))
    sigma = abs(rng.normal(0.0, 0.5))
    data, _ = draw_population(surrogate, cells, mu, sigma, noise, rng)
    fit = fit_population(data, surrogate, warmup=draws, draws=draws, seed=index)
    out = {"index": index, "converged": fit.converged, "seconds": fit.wall_time_s, "true_log_population_modulus": mu,
           "true_population_log_sd": sigma, "parametrisation": fit.diagnostics["parametrisation"],
           "r_hat_max": fit.diagnostics["r_hat_max"], "ess_min": fit.diagnostics["ess_min"]}  # fmt: skip
    for name, truth in (("log_population_modulus", mu), ("population_log_sd", sigma)):
        samples = fit.samples[name]
        out[name] = {"rank": _rank(truth, samples)}
        for level in (0.5, 0.9):
            lo, hi = np.quantile(samples, [(1 - level) / 2, (1 + level) / 2])
            out[name][str(level)] = bool(lo <= truth <= hi)
        out[name]["posterior_mean"] = float(np.mean(samples))
        out[name]["posterior_sd"] = float(np.std(samples))
    return out


def calibration(directory, populations, cells, noise, draws, seed, workers, details=None):
    start = time.perf_counter()
    tasks = [(str(directory), index, cells, noise, draws, seed) for index in range(populations)]
    # fresh worker processes now and then: JAX keeps what it compiled
    with multiprocessing.get_context("spawn").Pool(workers, maxtasksperchild=25) as pool:
        results = pool.map(_one_population, tasks, chunksize=1)
    wall = time.perf_counter() - start
    if details is not None:
        details.write_text("".join(json.dumps(r) + "\n" for r in results))
    ranks = {}
    for name in ("log_population_modulus", "population_log_sd"):
        ranks[name] = [r[name]["rank"] for r in results]
        counts = np.histogram(ranks[name], bins=10, range=(0, RANK_DRAWS + 1))[0]
        print(json.dumps({"benchmark": "population_calibration", "parameter": name, "populations": populations,
                          "cells": cells, "aspect_ratio_sd": noise, "rank_counts": counts.tolist(),
                          "chi2_p_value": float(chisquare(counts).pvalue),
                          "coverage_50": float(np.mean([r[name]["0.5"] for r in results])),
                          "coverage_90": float(np.mean([r[name]["0.9"] for r in results])),
                          "refused_by_diagnostics": int(sum(not r["converged"] for r in results)),
                          "sampling_s_per_fit": float(np.mean([r["seconds"] for r in results])),
                          "wall_time_s": wall, "workers": workers}), flush=True)  # fmt: skip
    return ranks


def recovery(surrogate, cells, noise, draws, seeds=5):
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        data, _ = draw_population(surrogate, cells, math.log(60.0), 0.3, noise, rng)
        fit = fit_population(data, surrogate, warmup=draws, draws=draws, seed=seed)
        e, s = fit.population_modulus(), fit.population_log_sd()
        print(json.dumps({"benchmark": "population_recovery", "seed": seed, "cells": cells, "aspect_ratio_sd": noise,
                          "true_E_pop_kPa": 60.0, "E_pop_kPa": e, "E_pop_error": e["median"] / 60.0 - 1.0,
                          "true_sigma_pop": 0.3, "sigma_pop": s, "sigma_in_90": s["lo90"] <= 0.3 <= s["hi90"],
                          "converged": fit.converged, "sampling_s": fit.wall_time_s}), flush=True)  # fmt: skip


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--surrogate", type=Path, required=True)
    parser.add_argument("--populations", type=int, default=100)
    parser.add_argument("--cells", type=int, default=30)
    parser.add_argument("--noise", type=float, default=0.05)
    parser.add_argument("--draws", type=int, default=1000, help="warm-up and kept draws per chain")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--figure", type=Path)
    parser.add_argument("--skip-recovery", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--details", type=Path, help="one JSON line per population (truth, ranks, intervals)")
    args = parser.parse_args()
    surrogate = Surrogate.load(args.surrogate)
    if not args.skip_recovery:
        recovery(surrogate, 50, 0.05, args.draws)
    ranks = calibration(
        args.surrogate, args.populations, args.cells, args.noise, args.draws, args.seed, args.workers, args.details
    )
    if args.figure:
        rank_figure(ranks, args.cells, args.noise, args.figure)


def rank_figure(ranks, cells, noise, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    expected = len(next(iter(ranks.values()))) / 10
    for ax, (name, values) in zip(axes, ranks.items()):
        # the band where 95 % of a uniform histogram's bins fall (binomial, +-2 sd)
        ax.axhspan(expected - 2 * math.sqrt(expected), expected + 2 * math.sqrt(expected), color="0.88", zorder=0)
        ax.axhline(expected, color="k", lw=0.8, zorder=1)
        ax.hist(values, bins=10, range=(0, RANK_DRAWS + 1), color="C0", edgecolor="w", zorder=2)
        ax.set_xlabel(f"rank of the true {'E_pop' if 'modulus' in name else 'sigma_pop'} among 99 draws")
    axes[0].set_ylabel("populations")
    fig.suptitle(f"simulation-based calibration: {len(values)} populations of {cells} cells, c/a noise {noise}",
                 fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
