"""Benchmark: NumPyro or PyMC for the population fit? (issue 31, item 2)

The same hierarchical model (centred: ln E_pop uniform over the surrogate's box, sigma_pop
half-normal 0.5, ln E_i truncated normal, c/a through the surrogate's polynomial) on the same
synthetic population, sampled by each with NUTS, 4 chains of 1000 + 1000 draws, target
acceptance 0.9. Prints one JSON line per library and run: the wall time (the first run
includes compiling the model, the second reuses it where the library can), the smallest
bulk effective sample size and the largest r_hat, and their ratio (effective samples per
second). Both in this process, one after the other.

    python benchmarks/population_samplers.py --surrogate DIR [--cells 50] [--runs 2]
"""

import argparse
import json
import math
import time
from pathlib import Path

import arviz as az
import numpy as np

from nucdeform.orchestration.population import MODULUS, draw_population, sample_population
from nucdeform.orchestration.surrogate import Surrogate

NAMES = ["log_population_modulus", "population_log_sd", "log_modulus"]


def summary(idata):
    r_hat = az.rhat(idata, var_names=NAMES)
    ess = az.ess(idata, var_names=NAMES, method="bulk")
    return (float(max(np.nanmax(np.asarray(r_hat[n])) for n in NAMES)),
            float(min(np.nanmin(np.asarray(ess[n])) for n in NAMES)))  # fmt: skip


def numpyro_run(data, surrogate, seed):
    start = time.perf_counter()
    grouped, _, _ = sample_population(data, surrogate, seed=seed, parametrisation="centred")
    return time.perf_counter() - start, az.from_dict(posterior=grouped)


class _PyTensor:
    """The few array functions the surrogate's polynomial uses, from PyTensor."""

    def __init__(self, pt):
        self.asarray, self.stack, self.log = pt.as_tensor_variable, pt.stack, pt.log


def pymc_run(data, surrogate, seed):
    import pymc as pm
    import pytensor.tensor as pt

    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)
    scale = np.sqrt(data.aspect_ratio_sd**2 + surrogate.fits["aspect_ratio"].model_error ** 2)
    start = time.perf_counter()
    with pm.Model():
        mu = pm.Uniform("log_population_modulus", low, high)
        sigma = pm.HalfNormal("population_log_sd", 0.5)
        log_modulus = pm.TruncatedNormal("log_modulus", mu, sigma, lower=low, upper=high, shape=data.cells)
        values = {MODULUS: pt.exp(log_modulus), **{n: pt.as_tensor(v) for n, v in data.geometry.items()}}
        predicted = surrogate.predict("aspect_ratio", values, xp=_PyTensor(pt))
        pm.Normal("aspect_ratio", predicted, scale, observed=data.aspect_ratio)
        idata = pm.sample(1000, tune=1000, chains=4, cores=2, target_accept=0.9, random_seed=seed,
                          progressbar=False, compute_convergence_checks=False)  # fmt: skip
    return time.perf_counter() - start, idata


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--surrogate", type=Path, required=True)
    parser.add_argument("--cells", type=int, default=50)
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--pymc-only", action="store_true")
    args = parser.parse_args()
    surrogate = Surrogate.load(args.surrogate)
    data, _ = draw_population(surrogate, args.cells, math.log(60.0), 0.3, 0.05, np.random.default_rng(0))
    libraries = (("numpyro", numpyro_run), ("pymc", pymc_run))
    for library, run in libraries[1:] if args.pymc_only else libraries:
        for index in range(args.runs):
            seconds, idata = run(data, surrogate, index)
            r_hat, ess = summary(idata)
            print(json.dumps({"benchmark": "population_samplers", "library": library, "run": index + 1,
                              "cells": args.cells, "wall_time_s": seconds, "r_hat_max": r_hat, "ess_min": ess,
                              "ess_per_s": ess / seconds}), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
