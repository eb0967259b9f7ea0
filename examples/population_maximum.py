"""What does the paper's maximum of ~2:1 among ~55 cells say about the population?

The paper fitted E_s to the *largest* aspect ratio it observed, ~2:1 over n = 50-60 cells
(Figs S3, S4): one modulus for all cells. If the cells' moduli differ (ln E_s ~ Normal(ln
E_pop, sigma_pop)), the largest c/a of 55 cells belongs to the softest of them, and a
maximum of 2.0 is consistent with a line of (E_pop, sigma_pop): the stiffer the typical
cell, the wider the spread must be. This example learns c/a(E_s) at the paper's cell (a
surrogate from 8 solves, checked on 8 more), simulates the largest c/a among 55 cells over
a grid of (E_pop, sigma_pop), prints the E_pop whose median maximum is 2.0 at each
sigma_pop, and draws the map.

    python examples/population_maximum.py [OUT_DIR] [--surrogate DIR] [--noise 0.05] [--cells 55]
"""

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import nucdeform
from nucdeform.orchestration.population import maximum_aspect_ratio

OBSERVED_MAXIMUM = 2.0


def modulus_for_maximum(surrogate, sigma, cells, noise, target=OBSERVED_MAXIMUM, populations=4000):
    """E_pop (kPa) whose median largest c/a among ``cells`` is ``target`` (bisection in ln
    E_pop; the same random numbers at every step, so the median is monotone in E_pop)."""
    box = surrogate.input_named("nucleus.youngs_modulus_kPa")
    low, high = math.log(box.low), math.log(box.high)
    median = lambda mu: float(np.median(maximum_aspect_ratio(surrogate, mu, sigma, cells, noise, populations)))
    if not median(low) >= target >= median(high):
        return math.nan  # no E_pop in the box gives it
    for _ in range(40):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if median(mid) > target else (low, mid)
    return math.exp(0.5 * (low + high))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", nargs="?", default="population-maximum", type=Path)
    parser.add_argument("--surrogate", type=Path, help="a surrogate over E_s (default: built here at the paper's cell)")
    parser.add_argument("--noise", type=float, default=0.05, help="sd of a measured c/a (default 0.05)")
    parser.add_argument("--cells", type=int, default=55)
    parser.add_argument("--mesh-um", type=float, default=0.3)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.surrogate is None:
        surrogate = nucdeform.surrogate({"nucleus.youngs_modulus_kPa": (10.0, 300.0, 8)}, args.out / "surrogate",
                                        validation_points=8, mesh__size_um=args.mesh_um)  # fmt: skip
    else:
        surrogate = nucdeform.Surrogate.load(args.surrogate)
    single = modulus_for_maximum(surrogate, 0.0, args.cells, 0.0)  # the paper's reading: every cell alike, no noise
    print(json.dumps({"sigma_pop": 0.0, "noise": 0.0, "E_pop_kPa": single,
                      "meaning": "one modulus for every cell, c/a exact: the paper's single fit"}))  # fmt: skip
    rows = []
    for sigma in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5):
        e_pop = modulus_for_maximum(surrogate, sigma, args.cells, args.noise)
        typical = float(surrogate.predict("aspect_ratio", {"nucleus.youngs_modulus_kPa": e_pop})) if e_pop > 0 else None
        rows.append({"sigma_pop": sigma, "E_pop_kPa": e_pop, "E_pop_over_single_fit": e_pop / single,
                     "typical_cell_aspect_ratio": typical})  # fmt: skip
        print(json.dumps({**rows[-1], "noise": args.noise, "cells": args.cells}))
    # the map: median largest c/a over (E_pop, sigma_pop)
    moduli = np.geomspace(30.0, 300.0, 25)
    sigmas = np.linspace(0.0, 0.6, 25)
    median = np.array([[np.median(maximum_aspect_ratio(surrogate, math.log(e), s, args.cells, args.noise, 1000))
                        for e in moduli] for s in sigmas])  # fmt: skip
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    image = ax.contourf(moduli, sigmas, median, levels=np.linspace(1.6, 2.6, 21), cmap="viridis", extend="both")
    ax.contour(moduli, sigmas, median, levels=[1.9, 2.0, 2.1], colors=["w", "r", "w"], linewidths=[0.8, 1.5, 0.8])
    ax.plot([single], [0.0], "r*", ms=12, clip_on=False, label=f"the paper's single fit ({single:.0f} kPa)")
    ax.set_xscale("log")
    ax.set_xticks([30, 50, 100, 200, 300], ["30", "50", "100", "200", "300"])
    ax.minorticks_off()
    ax.set_xlabel("E_pop, the population's median E_s (kPa)")
    ax.set_ylabel("sigma_pop, sd of ln E_s between cells")
    ax.set_title(f"median largest c/a of {args.cells} cells (red: 2.0; white: 1.9, 2.1)", fontsize=9)
    fig.colorbar(image, ax=ax, label="largest c/a")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out / "population_maximum.png", dpi=130)
    print(f"figure: {args.out / 'population_maximum.png'}")


if __name__ == "__main__":
    main()
