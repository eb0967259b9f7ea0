"""The population fit: it recovers the population it was given, refuses chains that have not
mixed, reads the cells' table strictly, and writes what the issue lists."""

import csv
import json
import math

import numpy as np
import pytest

pytest.importorskip("numpyro")

from nucdeform.cli import main
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.population import (
    PopulationFit,
    data_box,
    draw_population,
    fit_population,
    read_population,
)
from nucdeform.orchestration.surrogate import fit_surrogate, make_input, surrogate_design
from nucdeform.validation import ParameterError

MODULUS, RADIUS = "nucleus.youngs_modulus_kPa", "nucleus.outer_radius_um"
# r_hat <= 1.01 over every cell's modulus needs chains of this length
FULL = {"chains": 4, "warmup": 1000, "draws": 1000}


def power_law(E, R):
    return 1.0 + 2.5 * (E / 10.0) ** -0.35 * (R / 2.8) ** 0.8


@pytest.fixture(scope="module")
def surrogate():
    inputs = [make_input(MODULUS, 10, 300, 8), make_input(RADIUS, 2.4, 3.2, 4)]
    training, held = surrogate_design(inputs, Parameters(), 16)
    rows = lambda points: [{**p, "aspect_ratio": power_law(p[MODULUS], p[RADIUS])} for p in points]
    return fit_surrogate(inputs, Parameters(), rows(training), rows(held), outputs=("aspect_ratio",))


def write_cells(path, data, radius=None, extra=None):
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["label", "aspect_ratio", "area_um2"] + ([RADIUS] if radius is not None else []))
        for i, ratio in enumerate(data.aspect_ratio):
            writer.writerow([f"cell{i}", f"{ratio:.5f}", "20.0"] + ([f"{radius[i]:.4f}"] if radius is not None else []))
    return path


@pytest.mark.slow
def test_a_population_is_recovered_with_each_cell_in_its_own_geometry(surrogate, tmp_path):
    # the truth is what the population was drawn from, through the analytic law itself
    rng = np.random.default_rng(7)
    radius = rng.uniform(2.5, 3.1, 50)
    data, truth = draw_population(surrogate, 50, math.log(60.0), 0.3, 0.05, rng, geometry={RADIUS: radius})
    cells = read_population(write_cells(tmp_path / "cells.csv", data, radius), surrogate, aspect_ratio_sd=0.05)
    assert np.allclose(cells.geometry[RADIUS], radius, atol=1e-4)
    fit = fit_population(cells, surrogate, **FULL)
    assert fit.converged, fit.message
    e, s = fit.population_modulus(), fit.population_log_sd()
    assert e["median"] == pytest.approx(60.0, rel=0.10)
    assert s["lo90"] <= 0.3 <= s["hi90"]
    # each cell's interval holds its true modulus for most cells (90 % intervals)
    moduli = fit.cell_moduli()
    inside = np.mean([m["lo90"] <= math.exp(t) <= m["hi90"] for m, t in zip(moduli, truth)])
    assert inside >= 0.75


def test_chains_that_have_not_mixed_are_no_result(surrogate, tmp_path):
    rng = np.random.default_rng(1)
    data, _ = draw_population(surrogate, 20, math.log(60.0), 0.2, 0.05, rng)
    fit = fit_population(data, surrogate, chains=2, warmup=10, draws=10, parametrisation="centred")
    assert not fit.converged
    assert "have not converged" in fit.message and "ess_min" in fit.message
    fit.save(tmp_path / "out")
    record = json.loads((tmp_path / "out" / "population.json").read_text())
    assert record["converged"] is False and record["diagnostics"]["problems"]
    assert not (tmp_path / "out" / "posterior.png").exists()


@pytest.mark.parametrize(
    "settings, match",
    [
        ({"chains": 1}, "chains = 1 must be an integer >= 2"),
        ({"draws": 5}, "draws = 5"),
        ({"warmup": 2.5}, "warmup = 2.5"),
    ],
)
def test_a_sampler_that_cannot_show_convergence_is_refused_before_it_runs(surrogate, settings, match):
    rng = np.random.default_rng(2)
    data, _ = draw_population(surrogate, 10, math.log(60.0), 0.2, 0.05, rng)
    with pytest.raises(ParameterError, match=match):
        fit_population(data, surrogate, **settings)


def test_the_outputs_hold_what_the_issue_lists(surrogate, tmp_path):
    rng = np.random.default_rng(3)
    data, _ = draw_population(surrogate, 20, math.log(40.0), 0.3, 0.05, rng)
    path = write_cells(tmp_path / "cells.csv", data)
    status = main(["fit", "--population", str(path), "--aspect-ratio-sd", "0.05", "--surrogate",
                   str(surrogate.save(tmp_path / "s")), "--out", str(tmp_path / "o")])  # fmt: skip
    assert status == 0
    record = json.loads((tmp_path / "o" / "population.json").read_text())
    for key in ("population_youngs_modulus_kPa", "population_log_sd"):
        assert set(record[key]) == {"median", "lo90", "hi90"}
        assert record[key]["lo90"] < record[key]["median"] < record[key]["hi90"]
    assert [c["label"] for c in record["cells"]] == [f"cell{i}" for i in range(20)]
    assert set(record["diagnostics"]) >= {"r_hat_max", "ess_min", "divergences"}
    assert record["surrogate"]["training_points"] == 32 and "aspect_ratio" in record["surrogate"]["validation_error"]
    assert "parameters" in record and "versions" in record
    for name in ("posterior.nc", "posterior.png", "cells.png", "predictive.png"):
        assert (tmp_path / "o" / name).is_file()
    again = PopulationFit.load(tmp_path / "o")
    assert again.population_modulus() == pytest.approx(record["population_youngs_modulus_kPa"])
    assert again.predictive.shape == (4, 1000)


@pytest.mark.parametrize(
    "header, row, match",
    [
        (["label", "area"], ["a", "1"], "expected an 'aspect_ratio' column"),
        (["aspect_ratio"], ["2.0"], "--aspect-ratio-sd"),
        (["aspect_ratio", "aspect_ratio_sd"], ["-1", "0.05"], "line 2: aspect_ratio"),
        (["aspect_ratio", "aspect_ratio_sd"], ["2.0", "0"], "aspect_ratio_sd = 0.0 must be > 0"),
        (["aspect_ratio", "aspect_ratio_sd"], ["two", "0.05"], "is not a number"),
        (["aspect_ratio", "aspect_ratio_sd", RADIUS], ["2.0", "0.05", "4.0"], "outside the surrogate's box"),
        (["aspect_ratio", "aspect_ratio_sd", "actin.length_um"], ["2.0", "0.05", "10"], "does not span"),
        (["aspect_ratio", "aspect_ratio_sd", MODULUS], ["2.0", "0.05", "10"], "what the fit infers"),
        (["aspect_ratio", "aspect_ratio_sd", "width_nm"], ["2.0", "0.05", "300"], "come together"),
    ],
)
def test_a_bad_table_is_refused_naming_the_line_or_column(surrogate, tmp_path, header, row, match):
    path = tmp_path / "cells.csv"
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerow(row)
        writer.writerow(row)
    with pytest.raises(ParameterError, match=match):
        read_population(path, surrogate)


def test_widths_need_a_surrogate_that_learnt_them(surrogate, tmp_path):
    path = tmp_path / "cells.csv"
    path.write_text("aspect_ratio,aspect_ratio_sd,width_nm,width_sd_nm\n2.0,0.05,300,30\n2.1,0.05,310,30\n")
    with pytest.raises(ParameterError, match="no actin thickness"):
        read_population(path, surrogate)


def test_the_data_box_covers_the_data(tmp_path):
    path = tmp_path / "cells.csv"
    path.write_text(f"aspect_ratio,{RADIUS}\n2.0,2.6\n2.1,3.0\n")
    box = {i.name: i for i in data_box(path)}
    assert set(box) == {MODULUS, RADIUS}
    assert box[RADIUS].low < 2.6 and box[RADIUS].high > 3.0 and box[MODULUS].log
