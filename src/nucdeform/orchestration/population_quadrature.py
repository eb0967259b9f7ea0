"""The population model's posterior by direct quadrature: a reference for the sampler.

With nu_s not fitted, the hierarchical model of ``population`` has two population
parameters, and each cell's modulus enters only its own likelihood. So the posterior of
(mu, sigma) = (ln E_pop, sigma_pop) is a product of one-dimensional integrals::

    p(mu, sigma | y)  oc  p(sigma) * prod_i  int TN(x; mu, sigma, [lo, hi]) L_i(x) dx

with L_i(x) the likelihood of cell i's observations (c/a, its width, an assay's number)
at ln E_i = x through the surrogate, with the cell's own geometry. mu is uniform over
[lo, hi], so it adds nothing. The integrals are evaluated on a grid of x, mu and sigma.

The truncated normal is integrated by bins: its weight on the grid node x_j is the
probability of the bin around it, Phi((x_(j+1/2) - mu) / sigma) - Phi((x_(j-1/2) - mu)
/ sigma), over the truncation's own normaliser. Sampling the density at the nodes
instead fails for sigma under about the node spacing: the sum then swings between 0 and
several times the integral as mu moves between nodes. With 30 cells, the product turns
that into spurious peaks of 10^13 (measured). The binned weights sum to one for every
(mu, sigma), and as sigma -> 0 they fall on the node nearest mu, as the delta function
they tend to does.

NUTS and this quadrature share no code but the surrogate's polynomial. Their agreement
is the test of the sampler.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr
from scipy.stats import norm

from .population import MODULUS, PopulationData, PopulationPriors
from .surrogate import Surrogate

__all__ = ["QuadraturePosterior", "quadrature_posterior"]


@dataclass(frozen=True)
class QuadraturePosterior:
    """The marginal posteriors of ln E_pop and sigma_pop on their grids (probabilities
    that sum to one)."""

    log_population_modulus: np.ndarray
    log_population_modulus_weights: np.ndarray
    population_log_sd: np.ndarray
    population_log_sd_weights: np.ndarray

    def _grid(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        return getattr(self, name), getattr(self, name + "_weights")

    def mean(self, name: str) -> float:
        grid, weights = self._grid(name)
        return float(np.sum(grid * weights))

    def sd(self, name: str) -> float:
        grid, weights = self._grid(name)
        return float(np.sqrt(np.sum(weights * (grid - self.mean(name)) ** 2)))

    def cdf(self, name: str, value: float) -> float:
        """P(name < value), each node's weight taken as spread over its half-steps."""
        grid, weights = self._grid(name)
        return float(np.interp(value, grid, np.cumsum(weights) - weights / 2, left=0.0, right=1.0))

    def quantile(self, name: str, level: float) -> float:
        grid, weights = self._grid(name)
        return float(np.interp(level, np.cumsum(weights) - weights / 2, grid))


@functools.lru_cache(maxsize=2)
def _bin_weights(low, high, modulus_nodes, mean_nodes, sd_nodes, sd_range):
    """The truncated normal's weight on each modulus node, for each (mu, sigma) node (the
    same for every population on one box: a calibration's thousands reuse it)."""
    x = np.linspace(low, high, modulus_nodes)
    edges = np.concatenate([[low], (x[1:] + x[:-1]) / 2, [high]])
    mean, sd = np.linspace(low, high, mean_nodes), np.geomspace(*sd_range, sd_nodes)
    weights = np.diff(ndtr((edges[None, None, :] - mean[:, None, None]) / sd[None, :, None]), axis=2)
    weights /= weights.sum(axis=2, keepdims=True)
    return mean, sd, weights.reshape(-1, modulus_nodes)


def quadrature_posterior(data: PopulationData, surrogate: Surrogate, priors: PopulationPriors | None = None,
                         modulus_nodes: int = 481, mean_nodes: int = 800, sd_nodes: int = 160,
                         sd_range: tuple[float, float] = (1e-4, 3.0)) -> QuadraturePosterior:  # fmt: skip
    """The posterior of ``data`` (module docstring) with nu_s at the surrogate's cell.
    sigma_pop's nodes are geometric over ``sd_range``: the posterior's width in sigma_pop
    scales with sigma_pop itself."""
    priors = PopulationPriors() if priors is None else priors
    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)
    x = np.linspace(low, high, modulus_nodes)
    log_likelihood = np.zeros((data.cells, modulus_nodes))
    values = {MODULUS: np.exp(x)[None, :], **{n: np.asarray(v)[:, None] for n, v in data.geometry.items()}}
    for output, observed, sds, cells in data.observations():
        predicted = np.broadcast_to(np.asarray(surrogate.predict(output, values)), log_likelihood.shape)[cells]
        scale = np.sqrt(sds**2 + surrogate.fits[output].model_error ** 2)[:, None]
        log_likelihood[cells] += norm.logpdf(observed[:, None], predicted, scale)
    mean, sd, weights = _bin_weights(low, high, modulus_nodes, mean_nodes, sd_nodes, tuple(sd_range))
    grid_mean, grid_sd = np.meshgrid(mean, sd, indexing="ij")
    # each cell's likelihood scaled by its largest value: the bins' sums stay representable
    top = log_likelihood.max(axis=1, keepdims=True)
    per_cell = weights @ np.exp(log_likelihood - top).T
    log_posterior = np.log(np.clip(per_cell, 1e-300, None)).sum(axis=1).reshape(grid_mean.shape)
    log_posterior += norm.logpdf(grid_sd, 0.0, priors.sigma_scale) + np.log(np.gradient(sd))[None, :]
    joint = np.exp(log_posterior - log_posterior.max())
    joint /= joint.sum()
    return QuadraturePosterior(mean, joint.sum(axis=1), sd, joint.sum(axis=0))
