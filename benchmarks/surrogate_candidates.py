"""Benchmark: which surrogate of c/a(E_s) needs the fewest solves? (issue 31, item 1, in one
dimension)

A sweep of the paper's cell over E_s (log-spaced, 10-300 kPa; ``--sweep DIR`` reuses one
that ``nucdeform sweep`` or this script wrote) is split into training points, evenly spaced
in log E_s, and the held-out rest. Three candidates learn c/a from the training points, in
log E_s:

- ``spline``: the not-a-knot cubic spline through them (scipy);
- ``polynomial``: the least-squares polynomial of degree min(n - 1, 5);
- ``gaussian_process``: a squared-exponential Gaussian process (constant mean, its length,
  amplitude and a small noise by the marginal likelihood), its posterior mean.

Prints one JSON line per candidate and number of training solves: the held-out points'
largest and rms relative error of c/a, and for the Gaussian process the share of held-out
points within its own 1 sd.

With ``--figure FILE`` it draws the held-out rms error against the number of training
solves for the three candidates, beside the forward model's own roughness (the rms
departure of the 41 solves from a smooth fit through all of them).

    python benchmarks/surrogate_candidates.py [--sweep DIR] [--points 41] [--mesh-um 0.3] [--figure FILE]
"""

import argparse
import csv
import json
import math
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize

from nucdeform import api


def _rows(directory: Path) -> tuple[np.ndarray, np.ndarray]:
    with open(directory / "sweep.csv", newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["status"] == "converged"]
    modulus = np.array([float(r["nucleus.youngs_modulus_kPa"]) for r in rows])
    ratio = np.array([float(r["aspect_ratio"]) for r in rows])
    order = np.argsort(modulus)
    return modulus[order], ratio[order]


def _gaussian_process(x, y, x_new):
    """The posterior mean and sd at ``x_new`` of a squared-exponential GP fitted to (x, y)."""
    mean = float(np.mean(y))
    centred = y - mean

    def kernel(a, b, length, amplitude):
        return amplitude**2 * np.exp(-0.5 * ((a[:, None] - b[None, :]) / length) ** 2)

    def negative_log_likelihood(log_theta):
        length, amplitude, noise = np.exp(log_theta)
        k = kernel(x, x, length, amplitude) + (noise**2 + 1e-12) * np.eye(len(x))
        try:
            factor = np.linalg.cholesky(k)
        except np.linalg.LinAlgError:
            return 1e10
        alpha = np.linalg.solve(factor.T, np.linalg.solve(factor, centred))
        return 0.5 * centred @ alpha + np.sum(np.log(np.diag(factor)))

    span = float(np.ptp(x))
    best = min((minimize(negative_log_likelihood, [math.log(span * f), math.log(np.std(y) + 1e-6), math.log(1e-4)],
                         method="Nelder-Mead", options={"maxiter": 2000, "xatol": 1e-6, "fatol": 1e-10})
                for f in (0.2, 0.5, 1.0)), key=lambda r: r.fun)  # fmt: skip
    length, amplitude, noise = np.exp(best.x)
    k = kernel(x, x, length, amplitude) + (noise**2 + 1e-12) * np.eye(len(x))
    k_new = kernel(x_new, x, length, amplitude)
    weights = np.linalg.solve(k, k_new.T)
    variance = amplitude**2 - np.sum(k_new * weights.T, axis=1)
    return mean + weights.T @ centred, np.sqrt(np.clip(variance, 0.0, None))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sweep", type=Path, help="a finished sweep over nucleus.youngs_modulus_kPa (its sweep.csv)")
    parser.add_argument("--points", type=int, default=41)
    parser.add_argument("--mesh-um", type=float, default=0.3)
    parser.add_argument("--figure", type=Path)
    args = parser.parse_args()
    directory = args.sweep
    if directory is None:
        directory = Path(tempfile.mkdtemp(prefix="nucdeform-surrogate-"))
        values = [float(v) for v in np.round(np.geomspace(10.0, 300.0, args.points), 4)]
        api.sweep({"nucleus.youngs_modulus_kPa": values}, directory, mesh__size_um=args.mesh_um)
    modulus, ratio = _rows(directory)
    x = np.log(modulus)
    curves: dict[str, list[tuple[int, float]]] = {}
    for n in [n for n in (4, 6, 8, 11, 14, 21) if n <= len(x) - 3]:  # some points held out at every size
        train = np.unique(np.round(np.linspace(0, len(x) - 1, n)).astype(int))
        held = np.setdiff1d(np.arange(len(x)), train)
        predictions = {
            "spline": (CubicSpline(x[train], ratio[train])(x[held]), None),
            "polynomial": (np.polyval(np.polyfit(x[train], ratio[train], min(len(train) - 1, 5)), x[held]), None),
            "gaussian_process": _gaussian_process(x[train], ratio[train], x[held]),
        }
        for name, (predicted, sd) in predictions.items():
            error = predicted / ratio[held] - 1.0
            out = {"benchmark": "surrogate_candidates", "candidate": name, "training_solves": int(len(train)),
                   "held_out": int(len(held)), "max_relative_error": float(np.max(np.abs(error))),
                   "rms_relative_error": float(np.sqrt(np.mean(error**2)))}  # fmt: skip
            if sd is not None:
                out["within_own_1sd"] = float(np.mean(np.abs(predicted - ratio[held]) <= sd))
            print(json.dumps(out))
            curves.setdefault(name, []).append((out["training_solves"], out["rms_relative_error"]))
    # the model's own roughness: the solves about the degree-5 least-squares fit through all of them
    smooth = np.polyval(np.polyfit(x, ratio, 5), x)
    roughness = float(np.sqrt(np.mean((ratio / smooth - 1.0) ** 2)))
    print(json.dumps({"benchmark": "surrogate_candidates", "forward_model_roughness_rms": roughness}))
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.6))
        for name, points in curves.items():
            ax.plot(*zip(*points), "o-", label=name.replace("_", " "))
        ax.axhline(roughness, color="k", lw=0.8, ls="--", label="the forward model's own roughness")
        ax.set_yscale("log")
        ax.set_xlabel("training solves (log-spaced in E_s, 10-300 kPa)")
        ax.set_ylabel("held-out rms relative error of c/a")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.figure, dpi=130)


if __name__ == "__main__":
    main()
