"""Benchmark: is the population fit calibrated, and does it recover a population? (issue 31,
item 4)

Simulation-based calibration (Talts et al. 2018): ``--populations`` synthetic populations are
drawn from the priors (ln E_pop uniform over the surrogate's box, sigma_pop half-normal 0.5,
each cell's ln E_s from the truncated normal, c/a through the surrogate with the measurement
noise and the surrogate's own error), each is fitted, and the rank of the true E_pop and
sigma_pop among 99 thinned posterior draws is counted. A calibrated fit gives uniform ranks
(chi-square p-value over 10 bins) and central intervals that cover at their level.

The same populations' exact posteriors by quadrature
(``orchestration.population_quadrature``, no sampler) give the sampler's reference: for
each population fitted, NUTS's mean of ln E_pop against the quadrature's (in the
posterior's sd) and the ratio of their sds. ``--quadrature N`` also runs the calibration
by quadrature alone on N populations (the first ones the same as the sampler's), about
0.3 s each: enough populations that a coverage of 0.90 is told from 0.88.

Recovery: 50 cells with c/a noise 0.05 at E_pop = 60 kPa, sigma_pop = 0.3, five
seeds: the error of E_pop's median and whether sigma_pop's 90 % interval holds the truth.

Prints JSON lines; with ``--figure FILE`` draws the rank histograms.

    python benchmarks/population_calibration.py --surrogate DIR [--populations 100] [--cells 30]
        [--quadrature 2000]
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
from nucdeform.orchestration.population_quadrature import quadrature_posterior
from nucdeform.orchestration.surrogate import Surrogate

RANK_DRAWS = 99


def _rank(truth: float, draws: np.ndarray) -> int:
    thinned = draws.ravel()[np.linspace(0, draws.size - 1, RANK_DRAWS).astype(int)]
    return int(np.sum(thinned < truth))


NAMES = ("log_population_modulus", "population_log_sd")


def _draw(surrogate, cells, noise, seed, index):
    """Population ``index`` from the priors (its own seed): its ln E_pop, sigma_pop and data."""
    box = surrogate.input_named(MODULUS)
    rng = np.random.default_rng([seed, index])
    mu = rng.uniform(math.log(box.low), math.log(box.high))
    sigma = abs(rng.normal(0.0, 0.5))
    data, _ = draw_population(surrogate, cells, mu, sigma, noise, rng)
    return mu, sigma, data


def _one_population(task):
    """Fit population ``index``: the truth's ranks, whether each central interval held it,
    and the quadrature's mean and sd beside the sampler's."""
    directory, index, cells, noise, draws, seed = task
    surrogate = Surrogate.load(directory)
    mu, sigma, data = _draw(surrogate, cells, noise, seed, index)
    fit = fit_population(data, surrogate, warmup=draws, draws=draws, seed=index)
    exact = quadrature_posterior(data, surrogate)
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
        out[name]["quadrature_mean"] = exact.mean(name)
        out[name]["quadrature_sd"] = exact.sd(name)
    return out


def _coverage(inside) -> dict:
    """The fraction covered and its binomial sd."""
    rate = float(np.mean(inside))
    return {"rate": rate, "sd": math.sqrt(rate * (1 - rate) / len(inside))}


def quadrature_calibration(surrogate, populations, cells, noise, seed):
    """The calibration by quadrature alone: the truth's posterior cdf in each population."""
    start = time.perf_counter()
    cdf = {name: [] for name in NAMES}
    for index in range(populations):
        mu, sigma, data = _draw(surrogate, cells, noise, seed, index)
        exact = quadrature_posterior(data, surrogate)
        for name, truth in zip(NAMES, (mu, sigma)):
            cdf[name].append(exact.cdf(name, truth))
    for name, values in cdf.items():
        values = np.array(values)
        counts = np.histogram(values, bins=10, range=(0, 1))[0]
        print(json.dumps({"benchmark": "population_calibration_quadrature", "parameter": name,
                          "populations": populations, "cells": cells, "aspect_ratio_sd": noise, "seed": seed,
                          "rank_counts": counts.tolist(), "chi2_p_value": float(chisquare(counts).pvalue),
                          "coverage_50": _coverage(np.abs(values - 0.5) <= 0.25),
                          "coverage_90": _coverage(np.abs(values - 0.5) <= 0.45),
                          "wall_time_s": time.perf_counter() - start}), flush=True)  # fmt: skip
    return cdf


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
    for name in NAMES:
        ranks[name] = [r[name]["rank"] for r in results]
        shift = [
            abs(r[name]["posterior_mean"] - r[name]["quadrature_mean"]) / r[name]["quadrature_sd"] for r in results
        ]
        sd_ratio = [r[name]["posterior_sd"] / r[name]["quadrature_sd"] for r in results]
        counts = np.histogram(ranks[name], bins=10, range=(0, RANK_DRAWS + 1))[0]
        print(json.dumps({"benchmark": "population_calibration", "parameter": name, "populations": populations,
                          "cells": cells, "aspect_ratio_sd": noise, "rank_counts": counts.tolist(),
                          "chi2_p_value": float(chisquare(counts).pvalue),
                          "coverage_50": _coverage([r[name]["0.5"] for r in results]),
                          "coverage_90": _coverage([r[name]["0.9"] for r in results]),
                          "sampler_against_quadrature": {
                              "mean_shift_in_sd": {"median": float(np.median(shift)), "max": float(np.max(shift))},
                              "sd_ratio": {"min": float(np.min(sd_ratio)), "median": float(np.median(sd_ratio)),
                                           "max": float(np.max(sd_ratio))}},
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
    parser.add_argument("--quadrature", type=int, default=0, help="populations calibrated by quadrature alone")
    parser.add_argument("--ranks-from", type=Path, help="the figure's sampler ranks from an earlier run's --details")
    args = parser.parse_args()
    surrogate = Surrogate.load(args.surrogate)
    cdf = (
        quadrature_calibration(surrogate, args.quadrature, args.cells, args.noise, args.seed) if args.quadrature else {}
    )
    if not args.skip_recovery:
        recovery(surrogate, 50, 0.05, args.draws)
    ranks = {}
    if args.ranks_from:
        earlier = [json.loads(line) for line in args.ranks_from.read_text().splitlines() if line.strip()]
        ranks = {name: [r[name]["rank"] for r in earlier] for name in NAMES}
    elif args.populations:
        ranks = calibration(args.surrogate, args.populations, args.cells, args.noise, args.draws, args.seed,
                            args.workers, args.details)  # fmt: skip
    if args.figure:
        rank_figure(ranks, cdf, args.cells, args.noise, args.figure)


def rank_figure(ranks, cdf, cells, noise, path):
    """The sampler's rank histograms (top) and the quadrature's cdf at the truth (below)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(r, "NUTS", (0, RANK_DRAWS + 1), "rank of the true {} among 99 draws") for r in (ranks,) if r]
    rows += [(c, "quadrature", (0, 1), "posterior cdf at the true {}") for c in (cdf,) if c]
    fig, axes = plt.subplots(len(rows), 2, figsize=(8, 3.0 * len(rows)), squeeze=False)
    for row, (values_by_name, method, span, label) in zip(axes, rows):
        count = len(next(iter(values_by_name.values())))
        expected = count / 10
        for ax, (name, values) in zip(row, values_by_name.items()):
            # the band where 95 % of a uniform histogram's bins fall (binomial, +-2 sd)
            ax.axhspan(expected - 2 * math.sqrt(expected), expected + 2 * math.sqrt(expected), color="0.88", zorder=0)
            ax.axhline(expected, color="k", lw=0.8, zorder=1)
            ax.hist(values, bins=10, range=span, color="C0" if method == "NUTS" else "C2", edgecolor="w", zorder=2)
            ax.set_xlabel(label.format("E_pop" if "modulus" in name else "sigma_pop"))
        row[0].set_ylabel(f"populations ({method}, {count})")
    fig.suptitle(f"simulation-based calibration: populations of {cells} cells, c/a noise {noise}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
