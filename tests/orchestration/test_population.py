"""The population fit: it recovers the population it was given, refuses chains that have not
mixed, reads the cells' table strictly, and writes what the issue lists."""

import csv
import json
import math
from pathlib import Path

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
    maximum_aspect_ratio,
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


def thickness_law(E, R):
    return 300.0 * (E / 60.0) ** 0.3 * (R / 2.8) ** -0.5


@pytest.fixture(scope="module")
def surrogate_with_width():
    inputs = [make_input(MODULUS, 10, 300, 8)]
    training, held = surrogate_design(inputs, Parameters(), 16)
    rows = lambda points: [
        {
            **p,
            "aspect_ratio": power_law(p[MODULUS], 2.8),
            "actin_thickness_at_contact_nm": thickness_law(p[MODULUS], 2.8),
        }
        for p in points
    ]
    return fit_surrogate(inputs, Parameters(), rows(training), rows(held))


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


def test_the_largest_of_a_population_follows_the_order_statistics_of_its_softest_cell(surrogate):
    # noise-free: the largest c/a of n cells is c/a at the smallest E_s, whose median is
    # exp(mu - sigma z) with Phi(z) = 0.5 ** (1 / n), z the median of the largest of n normals
    from scipy.stats import norm

    n, mu, sigma = 55, math.log(80.0), 0.3
    largest = maximum_aspect_ratio(surrogate, mu, sigma, n, aspect_ratio_sd=1e-9, populations=20000, seed=4)
    z = norm.ppf(0.5 ** (1 / n))
    expected = power_law(math.exp(mu - sigma * z), surrogate.base_value(RADIUS))
    assert np.median(largest) == pytest.approx(expected, rel=2e-3)
    # one modulus for all: the largest is every cell's c/a
    alike = maximum_aspect_ratio(surrogate, mu, 0.0, n, aspect_ratio_sd=1e-9, populations=10)
    assert np.allclose(alike, power_law(80.0, 2.8), rtol=1e-4)
    with pytest.raises(ParameterError, match="population_log_sd"):
        maximum_aspect_ratio(surrogate, mu, -0.1, n, 0.05)


def test_the_command_needs_an_output_folder_and_a_table(tmp_path, capsys):
    assert main(["fit", "--population", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o")]) != 0
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "c.csv").write_text("aspect_ratio\n2.0\n2.1\n")
    assert main(["fit", "--population", str(tmp_path / "c.csv")]) != 0
    assert "--out DIR" in capsys.readouterr().err


@pytest.mark.slow
def test_without_a_surrogate_the_fit_builds_one_over_the_data(tmp_path):
    # the cells' c/a from direct solves at known moduli: the fit's E_pop lands among them
    import nucdeform

    coarse = {"mesh.size_um": 0.5}
    moduli = [40.0, 50.0, 60.0, 75.0, 90.0]
    solves = [nucdeform.solve(overrides={**coarse, MODULUS: e}) for e in moduli]
    assert all(solve.converged for solve in solves)
    ratios = [solve.quantities.aspect_ratio for solve in solves]
    path = tmp_path / "cells.csv"
    path.write_text("aspect_ratio\n" + "".join(f"{r:.5f}\n" for r in ratios * 4))
    status = main(["fit", "--population", str(path), "--aspect-ratio-sd", "0.02", "--set", "mesh.size_um=0.5",
                   "--out", str(tmp_path / "o")])  # fmt: skip
    assert status == 0
    record = json.loads((tmp_path / "o" / "population.json").read_text())
    assert record["surrogate"]["training_points"] == 8
    e = record["population_youngs_modulus_kPa"]
    geometric_mean = math.exp(np.mean(np.log(moduli)))
    assert e["lo90"] <= geometric_mean <= e["hi90"]
    assert (tmp_path / "o" / "surrogate" / "surrogate.json").is_file()


@pytest.mark.slow
def test_widths_add_what_they_know(surrogate_with_width, tmp_path):
    # the same cells with and without their widths: the widths narrow E_pop's interval
    rng = np.random.default_rng(11)
    data, truth = draw_population(surrogate_with_width, 25, math.log(60.0), 0.2, 0.1, rng)
    widths = thickness_law(np.exp(truth), 2.8) + rng.normal(0.0, 10.0, 25)
    path = tmp_path / "cells.csv"
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["aspect_ratio", "aspect_ratio_sd", "width_nm", "width_sd_nm"])
        for ratio, width in zip(data.aspect_ratio, widths):
            writer.writerow([f"{ratio:.5f}", "0.1", f"{width:.2f}", "10"])
    with_width = read_population(path, surrogate_with_width)
    assert with_width.has_width
    shapes_only = read_population(write_cells(tmp_path / "shapes.csv", data), surrogate_with_width, 0.1)
    spans = []
    for cells in (shapes_only, with_width):
        fit = fit_population(cells, surrogate_with_width)
        assert fit.converged, fit.message
        e = fit.population_modulus()
        assert e["lo90"] <= 60.0 * 1.15 and e["hi90"] >= 60.0 / 1.15
        spans.append(math.log(e["hi90"] / e["lo90"]))
    assert spans[1] < 0.8 * spans[0]


@pytest.mark.slow
def test_a_small_calibration_covers_at_its_levels(surrogate):
    # simulation-based calibration in little: 30 populations from the priors; the 90 %
    # intervals of E_pop and sigma_pop hold the truth about 90 % of the time (binomial sd 5.5 %)
    rng = np.random.default_rng(21)
    box = surrogate.input_named(MODULUS)
    hits = {"log_population_modulus": 0, "population_log_sd": 0}
    for index in range(30):
        mu = rng.uniform(math.log(box.low), math.log(box.high))
        sigma = abs(rng.normal(0.0, 0.5))
        data, _ = draw_population(surrogate, 20, mu, sigma, 0.05, rng)
        fit = fit_population(data, surrogate, warmup=500, draws=500, seed=index)
        for name, truth in (("log_population_modulus", mu), ("population_log_sd", sigma)):
            lo, hi = np.quantile(fit.samples[name], [0.05, 0.95])
            hits[name] += lo <= truth <= hi
    for name, count in hits.items():
        assert 22 <= count <= 30, (name, count)


@pytest.mark.slow
def test_a_shared_poisson_ratio_is_fitted_where_the_data_tell_it(tmp_path):
    # c/a and the width depend on nu_s differently, so together they identify it
    poisson = "nucleus.poisson_ratio"
    inputs = [make_input(MODULUS, 10, 300, 8), make_input(poisson, 0.1, 0.45, 4)]
    training, held = surrogate_design(inputs, Parameters(), 16)

    def law(E, nu):
        return {"aspect_ratio": power_law(E, 2.8) * (1 + 0.8 * (nu - 0.3)),
                "actin_thickness_at_contact_nm": thickness_law(E, 2.8) * (1 - 1.5 * (nu - 0.3))}  # fmt: skip

    rows = lambda points: [{**p, **law(p[MODULUS], p[poisson])} for p in points]
    surrogate = fit_surrogate(inputs, Parameters(), rows(training), rows(held))
    rng = np.random.default_rng(5)
    moduli = np.exp(rng.normal(math.log(60.0), 0.2, 40))
    observed = law(moduli, 0.3)
    path = tmp_path / "cells.csv"
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["aspect_ratio", "aspect_ratio_sd", "width_nm", "width_sd_nm"])
        for ratio, width in zip(observed["aspect_ratio"], observed["actin_thickness_at_contact_nm"]):
            writer.writerow([f"{ratio + rng.normal(0, 0.02):.5f}", "0.02", f"{width + rng.normal(0, 5):.2f}", "5"])
    # a parameter shared by every cell mixes slower: longer chains (the default 1000 gave r_hat 1.011)
    fit = fit_population(read_population(path, surrogate), surrogate, fit_poisson_ratio=True, draws=3000)
    assert fit.converged, fit.message
    nu = fit.record()["population_poisson_ratio"]
    assert nu["lo90"] <= 0.3 <= nu["hi90"] and nu["hi90"] - nu["lo90"] < 0.15


def test_the_table_measure_writes_is_read_as_it_is(surrogate, tmp_path):
    pytest.importorskip("skimage")
    field = Path(__file__).resolve().parents[1] / "data" / "annotated" / "dsb2018_field.tif"
    assert main(["measure", "nuclei", str(field), "--pixel-size-um", "0.3", "--out", str(tmp_path / "m")]) == 0
    table = tmp_path / "m" / "nuclei.csv"
    with open(table, newline="") as handle:
        rows = list(csv.DictReader(handle))
    cells = read_population(table, surrogate, aspect_ratio_sd=0.05)
    assert cells.cells == len(rows) > 50
    assert np.allclose(cells.aspect_ratio, [float(r["aspect_ratio"]) for r in rows])
    # the nuclei are numbered per image: the labels name the image too, and none repeats
    assert len(set(cells.labels)) == cells.cells and all("dsb2018_field" in label for label in cells.labels)
    assert np.all(cells.geometry[RADIUS] == 2.8)  # no geometry column: the base cell's radius


def test_a_cell_other_than_the_surrogates_is_refused(surrogate, tmp_path, capsys):
    # the surrogate was solved at nu_s = 0.3: a fit asked at 0.4 would be relabelled, not fitted
    (tmp_path / "c.csv").write_text("aspect_ratio\n2.0\n2.1\n")
    status = main(["fit", "--population", str(tmp_path / "c.csv"), "--aspect-ratio-sd", "0.05", "--surrogate",
                   str(surrogate.save(tmp_path / "s")), "--set", "nucleus.poisson_ratio=0.4", "--out",
                   str(tmp_path / "o")])  # fmt: skip
    assert status != 0
    assert "nucleus.poisson_ratio" in capsys.readouterr().err
    assert not (tmp_path / "o" / "population.json").exists()


def test_without_settings_the_fit_takes_the_surrogates_cell(surrogate, tmp_path):
    # a surrogate solved on a coarse mesh is used as it is: nothing given differs from it
    coarse = fit_surrogate(surrogate.inputs, Parameters().with_values({"mesh.size_um": 0.5}), surrogate.training_rows,
                           surrogate.validation_rows, outputs=("aspect_ratio",))  # fmt: skip
    rng = np.random.default_rng(3)
    data, _ = draw_population(coarse, 20, math.log(40.0), 0.3, 0.05, rng)
    path = write_cells(tmp_path / "cells.csv", data)
    argv = ["fit", "--population", str(path), "--aspect-ratio-sd", "0.05", "--surrogate",
            str(coarse.save(tmp_path / "s")), "--out", str(tmp_path / "o")]  # fmt: skip
    assert main(argv) == 0


# --------------------------------------------------------------------------- an assay's number as the observable
def force_law(E):
    return 0.02 * E  # nN: the force at the largest depth grows with the modulus


@pytest.fixture(scope="module")
def indentation_surrogate():
    inputs = [make_input(MODULUS, 10, 300, 8)]
    training, held = surrogate_design(inputs, Parameters(), 8)
    rows = lambda points: [{**p, "max_force_nN": force_law(p[MODULUS]), "aspect_ratio": power_law(p[MODULUS], 2.8)}
                           for p in points]  # fmt: skip
    return fit_surrogate(inputs, Parameters(), rows(training), rows(held), outputs=("max_force_nN", "aspect_ratio"))


def test_an_assays_number_is_a_column_and_its_sd(indentation_surrogate, tmp_path):
    from nucdeform.orchestration.population_quadrature import quadrature_posterior

    data, truth = draw_population(indentation_surrogate, 40, math.log(60.0), 0.3, 0.1, np.random.default_rng(4),
                                  output="max_force_nN")  # fmt: skip
    path = tmp_path / "forces.csv"
    values, sds = data.extra["max_force_nN"]
    path.write_text("label,max_force_nN,max_force_sd_nN\n" + "".join(
        f"cell{i},{v:.5f},{s}\n" for i, (v, s) in enumerate(zip(values, sds))))  # fmt: skip
    read = read_population(path, indentation_surrogate)
    assert np.isnan(read.aspect_ratio).all()
    np.testing.assert_allclose(read.extra["max_force_nN"][0], values, atol=1e-5)
    fit = fit_population(read, indentation_surrogate, seed=1)
    assert fit.converged, fit.message
    exact = quadrature_posterior(read, indentation_surrogate)
    name = "log_population_modulus"
    assert np.mean(fit.samples[name]) == pytest.approx(exact.mean(name), abs=0.15 * exact.sd(name))
    # a force of noise 0.1 nN on ~1.2 nN pins each cell's modulus to ~8 %: E_pop found (3 sd: a
    # 90 % interval misses one time in ten by design)
    assert abs(exact.mean(name) - math.log(60.0)) < 3 * exact.sd(name)
    fit.save(tmp_path / "out")
    held = json.loads((tmp_path / "out" / "population.json").read_text())
    assert held["cells"][0]["max_force_nN"] == pytest.approx(values[0], abs=1e-5)
    assert held["cells"][0]["aspect_ratio"] is None
    assert PopulationFit.load(tmp_path / "out").predictive_output == "max_force_nN"


def test_cells_measured_by_different_observables_are_one_population(indentation_surrogate, tmp_path):
    from nucdeform.orchestration.population_quadrature import quadrature_posterior

    rng = np.random.default_rng(6)
    forces, _ = draw_population(indentation_surrogate, 20, math.log(60.0), 0.2, 0.1, rng, output="max_force_nN")
    ratios, _ = draw_population(indentation_surrogate, 20, math.log(60.0), 0.2, 0.05, rng)
    path = tmp_path / "cells.csv"
    lines = ["label,aspect_ratio,aspect_ratio_sd,max_force_nN,max_force_sd_nN"]
    lines += [f"f{i},,,{v:.5f},0.1" for i, v in enumerate(forces.extra["max_force_nN"][0])]
    lines += [f"r{i},{v:.5f},0.05,," for i, v in enumerate(ratios.aspect_ratio)]
    path.write_text("\n".join(lines) + "\n")
    both = read_population(path, indentation_surrogate)
    assert [o for o, *_ in both.observations()] == ["aspect_ratio", "max_force_nN"]
    name = "log_population_modulus"
    joint = quadrature_posterior(both, indentation_surrogate)
    apart = [quadrature_posterior(d, indentation_surrogate) for d in (forces, ratios)]
    # the cells inform E_pop together: the joint posterior is narrower than either's alone
    assert joint.sd(name) < min(a.sd(name) for a in apart)


@pytest.mark.parametrize(
    "text, match",
    [
        ("label,max_force_nN\na,1.2\nb,1.3\n", "come together"),
        ("label,max_force_nN,max_force_sd_nN\na,1.2,0.1\nb,,\n", "line 3: the cell has none of max_force_nN"),
        ("label,max_force_nN,max_force_sd_nN\na,1.2,0\nb,1.3,0.1\n", "max_force_sd_nN = 0.0 must be > 0"),
        ("label,entry_force_nN,entry_force_sd_nN\na,12,1\nb,13,1\n", "surrogate build --assay transit"),
    ],
)
def test_an_observable_is_read_with_its_sd_and_only_where_the_surrogate_learnt_it(
    indentation_surrogate, tmp_path, text, match
):
    path = tmp_path / "cells.csv"
    path.write_text(text)
    with pytest.raises(ParameterError, match=match):
        read_population(path, indentation_surrogate)


def test_a_table_of_two_scenarios_is_not_given_one_surrogate(tmp_path):
    from nucdeform.orchestration.population import data_assay

    path = tmp_path / "cells.csv"
    path.write_text("aspect_ratio,aspect_ratio_sd,max_force_nN,max_force_sd_nN\n2.0,0.05,1.0,0.1\n")
    with pytest.raises(ParameterError, match="engulfment, indentation"):
        data_assay(path)
    path.write_text("max_aspirated_length_um,max_aspirated_length_sd_um\n1.0,0.1\n")
    assert data_assay(path) == "aspiration"


@pytest.mark.slow
def test_a_population_pressed_by_a_probe_is_fitted_on_the_indentation_surrogate(tmp_path):
    from nucdeform.orchestration.indentation import run_indentation
    from nucdeform.orchestration.surrogate import Surrogate

    settings = ["--set", "indenter.points=6", "--set", "indenter.max_depth_um=0.5"]
    where = tmp_path / "surrogate"
    assert main(["surrogate", "build", "--assay", "indentation", "--box", f"{MODULUS}=10:300:6",
                 "--validation-points", "3", "--workers", "2", "--out", str(where), *settings]) == 0  # fmt: skip
    surrogate = Surrogate.load(where)
    assert surrogate.assay == "indentation" and list(surrogate.fits) == ["max_force_nN"]
    # an independent curve at a modulus off the grid: the surrogate within 3x its held-out error
    direct = run_indentation(Parameters().with_values({"indenter.points": 6, "indenter.max_depth_um": 0.5,
                                                       MODULUS: 45.0}))  # fmt: skip
    assert direct.completed, direct.message
    predicted = float(surrogate.predict("max_force_nN", {MODULUS: 45.0}))
    error = surrogate.fits["max_force_nN"].model_error
    assert abs(predicted - direct.summary["max_force_nN"]) <= max(3 * error, 1e-3 * predicted)
    data, _ = draw_population(surrogate, 30, math.log(40.0), 0.25, 0.05 * predicted, np.random.default_rng(9),
                              output="max_force_nN")  # fmt: skip
    cells = tmp_path / "forces.csv"
    values, sds = data.extra["max_force_nN"]
    cells.write_text("label,max_force_nN,max_force_sd_nN\n" + "".join(
        f"c{i},{v:.6f},{s:.6f}\n" for i, (v, s) in enumerate(zip(values, sds))))  # fmt: skip
    out = tmp_path / "fit"
    assert main(["fit", "--population", str(cells), "--surrogate", str(where), "--out", str(out), *settings]) == 0
    held = json.loads((out / "population.json").read_text())
    e = held["population_youngs_modulus_kPa"]
    assert e["lo90"] < 40.0 * 1.25 and e["hi90"] > 40.0 / 1.25
    assert (out / "predictive.png").is_file()
