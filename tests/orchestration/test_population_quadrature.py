"""The population posterior by quadrature: against a closed form where one exists, under
refinement, calibrated over many populations, and the sampler's reference."""

import math

import numpy as np
import pytest
from scipy.stats import norm

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.population import PopulationData, draw_population
from nucdeform.orchestration.population_quadrature import quadrature_posterior
from nucdeform.orchestration.surrogate import fit_surrogate, make_input, surrogate_design

MODULUS = "nucleus.youngs_modulus_kPa"
MU, SIGMA = "log_population_modulus", "population_log_sd"
SMALL = {"modulus_nodes": 241, "mean_nodes": 300, "sd_nodes": 100}


def _surrogate(law):
    inputs = [make_input(MODULUS, 10, 300, 8)]
    training, held = surrogate_design(inputs, Parameters(), 8)
    rows = lambda points: [{**p, "aspect_ratio": law(p[MODULUS])} for p in points]
    return fit_surrogate(inputs, Parameters(), rows(training), rows(held), outputs=("aspect_ratio",))


@pytest.fixture(scope="module")
def linear():
    return _surrogate(lambda E: 1.5 - 0.4 * math.log(E / 60.0))


@pytest.fixture(scope="module")
def power():
    return _surrogate(lambda E: 1.0 + 2.5 * (E / 10.0) ** -0.35)


def _population(surrogate, mu, sigma, cells, seed, noise=0.05):
    data, _ = draw_population(surrogate, cells, mu, sigma, noise, np.random.default_rng(seed))
    return data


def test_a_linear_surrogate_has_the_closed_form_posterior(linear):
    # c/a linear in ln E_i (slope b) and the box far from the data: y_i ~ N(a + b mu, b^2 sigma^2 + s^2)
    # with the moduli integrated out by hand; that 2-D posterior on its own fine grid is the reference
    assert linear.fits["aspect_ratio"].model_error < 1e-9
    data = _population(linear, math.log(55.0), 0.2, 30, seed=3)
    exact = quadrature_posterior(data, linear)
    mu, sigma = np.linspace(3.2, 4.8, 1601), np.linspace(1e-4, 0.8, 1600)
    M, S = np.meshgrid(mu, sigma, indexing="ij")
    a, b = 1.5 + 0.4 * math.log(60.0), -0.4
    log_p = norm.logpdf(S, 0, 0.5) + sum(
        norm.logpdf(y, a + b * M, np.sqrt(b**2 * S**2 + 0.05**2)) for y in data.aspect_ratio
    )
    p = np.exp(log_p - log_p.max())
    p /= p.sum()
    for name, grid, weights in ((MU, mu, p.sum(1)), (SIGMA, sigma, p.sum(0))):
        mean = np.sum(grid * weights)
        sd = math.sqrt(np.sum(weights * (grid - mean) ** 2))
        assert exact.mean(name) == pytest.approx(mean, abs=0.02 * sd), name
        assert exact.sd(name) == pytest.approx(sd, rel=0.02), name


@pytest.mark.parametrize("sigma", [0.002, 0.3, 1.0])
def test_the_posterior_holds_under_refinement_down_to_a_spread_under_the_node_spacing(power, sigma):
    # sigma 0.002 is a quarter of the modulus nodes' spacing, where the truncated normal's
    # density sampled at the nodes would swing by orders of magnitude as E_pop moves between them
    data = _population(power, math.log(40.0), sigma, 30, seed=5)
    coarse = quadrature_posterior(data, power, **SMALL)
    fine = quadrature_posterior(data, power)  # twice SMALL's nodes and more
    for name in (MU, SIGMA):
        assert coarse.mean(name) == pytest.approx(fine.mean(name), abs=0.05 * fine.sd(name)), name
        assert coarse.sd(name) == pytest.approx(fine.sd(name), rel=0.05), name


def test_the_quadrature_is_calibrated_over_many_populations(power):
    # drawn from the priors: the truth's posterior cdf is uniform, so its central intervals
    # cover at their levels (binomial sd over 300 populations: 2.9 % at 50 %, 1.7 % at 90 %)
    rng = np.random.default_rng(8)
    lo, hi = math.log(10.0), math.log(300.0)
    cdf = {MU: [], SIGMA: []}
    for _ in range(300):
        mu, sigma = rng.uniform(lo, hi), abs(rng.normal(0.0, 0.5))
        data, _ = draw_population(power, 10, mu, sigma, 0.05, rng)
        exact = quadrature_posterior(data, power, **SMALL)
        cdf[MU].append(exact.cdf(MU, mu))
        cdf[SIGMA].append(exact.cdf(SIGMA, sigma))
    for name, values in cdf.items():
        values = np.array(values)
        assert 0.42 <= np.mean(np.abs(values - 0.5) <= 0.25) <= 0.58, name
        assert 0.85 <= np.mean(np.abs(values - 0.5) <= 0.45) <= 0.95, name


def test_each_cell_is_integrated_in_its_own_geometry():
    radius = "nucleus.outer_radius_um"
    inputs = [make_input(MODULUS, 10, 300, 8), make_input(radius, 2.4, 3.2, 4)]
    training, held = surrogate_design(inputs, Parameters(), 8)
    law = lambda p: 1.0 + 2.5 * (p[MODULUS] / 10.0) ** -0.35 * (p[radius] / 2.8) ** 0.8
    surrogate = fit_surrogate(inputs, Parameters(), [{**p, "aspect_ratio": law(p)} for p in training],
                              [{**p, "aspect_ratio": law(p)} for p in held], outputs=("aspect_ratio",))  # fmt: skip
    rng = np.random.default_rng(2)
    radii = rng.uniform(2.4, 2.6, 30)  # all smaller than the base cell (2.8 um)
    data, _ = draw_population(surrogate, 30, math.log(50.0), 0.2, 0.05, rng, geometry={radius: radii})
    right = quadrature_posterior(data, surrogate, **SMALL)
    # the same c/a read as if every cell had the base radius: another answer
    base = PopulationData(data.aspect_ratio, data.aspect_ratio_sd, data.width_nm, data.width_sd_nm, {},
                          data.labels)  # fmt: skip
    wrong = quadrature_posterior(base, surrogate, **SMALL)
    assert abs(right.mean(MU) - math.log(50.0)) < 3 * right.sd(MU)
    assert abs(wrong.mean(MU) - right.mean(MU)) > 2 * right.sd(MU)


@pytest.mark.slow
def test_the_sampler_finds_the_quadratures_posterior(power):
    pytest.importorskip("numpyro")
    from nucdeform.orchestration.population import fit_population

    # NUTS and the quadrature share only the surrogate; with ~2000 effective draws the sampler's
    # Monte Carlo error is ~0.03 sd in the mean and ~2 % in the sd
    for mu, sigma, seed in ((math.log(60.0), 0.3, 11), (math.log(150.0), 0.05, 12)):
        data = _population(power, mu, sigma, 30, seed)
        fit = fit_population(data, power, seed=seed)
        assert fit.converged, fit.message
        exact = quadrature_posterior(data, power)
        for name in (MU, SIGMA):
            samples = fit.samples[name]
            assert np.mean(samples) == pytest.approx(exact.mean(name), abs=0.15 * exact.sd(name)), (seed, name)
            assert np.std(samples) == pytest.approx(exact.sd(name), rel=0.1), (seed, name)
