"""Every figure function draws into the axes it is given and returns their figure; none
switches the backend (a notebook keeps its own)."""

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from nucdeform.io import figures  # noqa: E402


def _curve_point(a, energy):
    return SimpleNamespace(equatorial_semiaxis_um=a, energy_total_fJ=energy, converged=True)


def _sweep_rows():
    rows = []
    for nu in (0.1, 0.3):
        for E in (30.0, 60.0, 120.0):
            rows.append({"nucleus.poisson_ratio": nu, "nucleus.youngs_modulus_kPa": E, "status": "converged",
                         "equatorial_semiaxis_um": 1.5 + E / 600, "polar_semiaxis_um": 3.5 - E / 100,
                         "f_max_nN": 10 + E / 10, "indirect_force_nN": 8 + E / 20, "area_per_filament_nm2": 500.0,
                         "path_completed": True})  # fmt: skip
    return rows


CASES = {
    "energy_curves_figure": lambda ax: figures.energy_curves_figure(
        {50.0: [_curve_point(a, (a - 1.7) ** 2) for a in np.linspace(1.5, 2.0, 5)]}, ax=ax
    ),
    "likelihood_figure": lambda ax: figures.likelihood_figure(
        {"youngs_moduli_kPa": [30.0, 60.0, 90.0], "poisson_ratios": [0.3], "chi2": [[4.0, 0.1, 2.0]]}, ax=ax
    ),
    "figS8_figure": lambda ax: figures.figS8_figure(_sweep_rows()[3:], ax=ax, best_fit_kPa=55.0),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_figure_draws_into_the_given_axes(name):
    before = matplotlib.get_backend()
    fig, ax = plt.subplots()
    assert CASES[name](ax) is fig
    assert ax.lines or ax.collections
    assert matplotlib.get_backend() == before
    plt.close(fig)


def test_fig5_draws_into_two_given_axes_and_marks_the_observed_ratio():
    fig, (left, right) = plt.subplots(1, 2)
    assert figures.fig5_figure(_sweep_rows(), ax=(left, right), observed_aspect_ratio=2.0) is fig
    assert len(left.lines) == 4  # a and c for each nu_s
    observed = [line for line in right.lines if np.allclose(line.get_ydata(), 2.0)]
    assert len(observed) == 1
    plt.close(fig)


def test_save_figure_writes_the_file_and_closes_the_figure(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = figures.save_figure(fig, tmp_path / "line.png")
    assert path.stat().st_size > 1000
    assert not plt.fignum_exists(fig.number)
