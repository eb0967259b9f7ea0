"""Fitting E_s: back to the modulus a model shape came from; sweep tables; per-cell data."""

import csv
import json

import numpy as np
import pytest

from nucdeform.cli import main
from nucdeform.model.parameters import ParameterError, Parameters
from nucdeform.orchestration.fitting import DirectModel, Observation, SweepTable, fit_modulus, read_observations


def _write_sweep(directory, moduli, ratio, thickness):
    """A sweep's folder as nucdeform sweep writes it (sweep.json, sweep.csv), of known curves."""
    directory.mkdir(parents=True, exist_ok=True)
    grids = [{"name": "nucleus.youngs_modulus_kPa", "values": [float(E) for E in moduli]},
             {"name": "nucleus.poisson_ratio", "values": [0.3]}]  # fmt: skip
    description = {"grids": grids, "base_parameters": Parameters().to_json_dict(), "follow_path": False, "keys": []}
    (directory / "sweep.json").write_text(json.dumps(description))
    with open(directory / "sweep.csv", "w", newline="") as handle:
        writer = csv.DictWriter(
            handle,
            fieldnames=[
                "nucleus.youngs_modulus_kPa",
                "nucleus.poisson_ratio",
                "status",
                "aspect_ratio",
                "actin_thickness_at_contact_nm",
            ],
        )
        writer.writeheader()
        for E in moduli:
            writer.writerow(
                {
                    "nucleus.youngs_modulus_kPa": E,
                    "nucleus.poisson_ratio": 0.3,
                    "status": "converged",
                    "aspect_ratio": ratio(E),
                    "actin_thickness_at_contact_nm": thickness(E),
                }
            )


def test_fit_from_a_sweep_table_finds_the_root_of_a_known_curve(tmp_path):
    # c/a = 4 (E/25)^(-1/2): exactly linear in log E after the log, so interpolation is exact
    ratio = lambda E: 4.0 - np.log(E / 25.0)
    _write_sweep(tmp_path, np.geomspace(25, 400, 6), ratio, lambda E: 600 - 100 * np.log(E / 25.0))
    table = SweepTable(tmp_path, 0.3)
    best, interval, _ = fit_modulus(Observation(2.0, 0.2), table, table.bounds)
    assert best == pytest.approx(25.0 * np.exp(2.0), rel=1e-4)
    assert interval[0] == pytest.approx(25.0 * np.exp(1.8), rel=1e-4)
    assert interval[1] == pytest.approx(25.0 * np.exp(2.2), rel=1e-4)


def test_joint_fit_with_the_thickness_minimises_chi2(tmp_path):
    ratio = lambda E: 4.0 - np.log(E / 25.0)
    thickness = lambda E: 600 - 100 * np.log(E / 25.0)
    _write_sweep(tmp_path, np.geomspace(25, 400, 11), ratio, thickness)
    table = SweepTable(tmp_path, 0.3)
    # both observations point at log(E/25) = 2 (c/a = 2, thickness = 400 nm)
    best, interval, message = fit_modulus(Observation(2.0, 0.2, 400.0, 20.0), table, table.bounds)
    assert best == pytest.approx(25.0 * np.exp(2.0), rel=1e-3)
    # chi2 = 2 (u/0.2)^2 with u = log(E/25) - 2: chi2 = 1 at u = +-0.2/sqrt(2)
    assert interval[0] == pytest.approx(25.0 * np.exp(2.0 - 0.2 / np.sqrt(2)), rel=2e-3)
    assert interval[1] == pytest.approx(25.0 * np.exp(2.0 + 0.2 / np.sqrt(2)), rel=2e-3)
    assert "chi2" in message


def test_direct_fit_recovers_the_modulus_its_observation_came_from():
    base = Parameters().with_values({"mesh.size_um": 0.6})
    model = DirectModel(base)
    observed = model(70.0)["aspect_ratio"]
    best, interval, _ = fit_modulus(Observation(observed, 0.0), model, (45.0, 100.0), tolerance_kPa=0.05)
    assert best == pytest.approx(70.0, abs=0.5)
    assert interval == (best, best)


def test_per_cell_data_are_summarised(tmp_path):
    file = tmp_path / "cells.csv"
    file.write_text("aspect_ratio,thickness_nm\n1.8,400\n2.0,420\n2.2,410\n")
    obs = read_observations(file)
    assert obs.aspect_ratio == pytest.approx(2.0) and obs.aspect_ratio_sd == pytest.approx(0.2)
    assert obs.thickness_nm == pytest.approx(410.0) and obs.thickness_sd_nm == pytest.approx(10.0)
    assert obs.cells == 3
    (tmp_path / "bad.csv").write_text("ratio\n2.0\n")
    with pytest.raises(ParameterError, match="aspect_ratio"):
        read_observations(tmp_path / "bad.csv")


def test_fit_command_reports_an_unreachable_observation(tmp_path, capsys):
    ratio = lambda E: 4.0 - np.log(E / 25.0)
    _write_sweep(tmp_path / "s", np.geomspace(25, 400, 6), ratio, lambda E: 500.0)
    assert main(["fit", "--aspect-ratio", "9.0", "--from-sweep", str(tmp_path / "s")]) == 1
    assert "does not reach" in capsys.readouterr().err
    assert (
        main(
            [
                "fit",
                "--aspect-ratio",
                "2.0",
                "--aspect-ratio-sd",
                "0.2",
                "--from-sweep",
                str(tmp_path / "s"),
                "--out",
                str(tmp_path / "f"),
            ]
        )
        == 0
    )
    data = json.loads((tmp_path / "f" / "fit.json").read_text())
    assert data["youngs_modulus_kPa"] == pytest.approx(25.0 * np.exp(2.0), rel=1e-4)
    assert main(["fit", "--data", str(tmp_path / "missing.csv")]) == 2


def test_poisson_range_reports_whether_the_data_identify_nu(tmp_path, capsys):
    # a sweep whose thickness depends on nu_s and c/a does not: only the joint fit can tell nu_s
    rows = []
    for nu in (0.1, 0.2, 0.3, 0.4):
        for E in np.geomspace(25, 400, 9):
            rows.append(
                {
                    "nucleus.youngs_modulus_kPa": E,
                    "nucleus.poisson_ratio": nu,
                    "status": "converged",
                    "aspect_ratio": 4.0 - np.log(E / 25.0),
                    "actin_thickness_at_contact_nm": 600 - 100 * np.log(E / 25.0) + 4000 * (nu - 0.2) ** 2,
                }
            )
    _write_sweep(tmp_path / "s", np.geomspace(25, 400, 9), lambda E: 0.0, lambda E: 0.0)  # its sweep.json
    with open(tmp_path / "s" / "sweep.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    args = [
        "fit",
        "--aspect-ratio",
        "2.0",
        "--aspect-ratio-sd",
        "0.05",
        "--from-sweep",
        str(tmp_path / "s"),
        "--poisson-range",
        "0.1:0.4:4",
        "--out",
        str(tmp_path / "f"),
    ]
    assert main(args + ["--thickness-nm", "400", "--thickness-sd-nm", "1"]) == 0
    assert "the data identify nu_s" in capsys.readouterr().out
    fitted = json.loads((tmp_path / "f" / "fit.json").read_text())
    assert fitted["best"]["poisson_ratio"] == pytest.approx(0.2)
    assert fitted["best"]["youngs_modulus_kPa"] == pytest.approx(25.0 * np.exp(2.0), rel=2e-3)
    assert (tmp_path / "f" / "likelihood.png").stat().st_size > 0
    assert main(args) == 0
    assert "do not identify nu_s" in capsys.readouterr().out


@pytest.mark.slow
def test_segregated_fit_recovers_the_modulus_of_its_own_shape():
    from nucdeform.orchestration.fitting import SegregatedDirectModel

    base = Parameters().with_values(
        {
            "mesh.size_um": 0.6,
            "method": "segregated",
            "segregated.equatorial_semiaxis_min_um": 1.5,
            "segregated.equatorial_semiaxis_max_um": 2.3,
            "segregated.grid_points": 5,
        }
    )
    model = SegregatedDirectModel(base)
    observed = model(70.0)["aspect_ratio"]
    best, _, _ = fit_modulus(Observation(observed, 0.0), model, (50.0, 100.0), tolerance_kPa=0.2)
    # the segregated c/a(E_s) is piecewise smooth (its minimum over a is refined to 5 nm), so 2 kPa
    assert best == pytest.approx(70.0, abs=2.0)


def test_a_model_without_results_at_the_soft_end_narrows_the_range_and_says_so():
    # like the segregated method, which has no contact ellipsoid for very soft shells
    def model(E):
        if E < 25.0:
            raise RuntimeError(f"no equilibrium at {E:g} kPa")
        return {"aspect_ratio": 2.0 * (60.0 / E) ** 0.5, "actin_thickness_at_contact_nm": 500.0}

    best, interval, message = fit_modulus(Observation(2.0, 0.2), model, (10.0, 200.0))
    assert best == pytest.approx(60.0, rel=1e-3)
    assert interval[0] == pytest.approx(60.0 / 1.1**2, rel=1e-3)
    assert "no model result at E_s = 10-21.1 kPa: the range narrowed to 30.8-200 kPa" in message
    with pytest.raises(RuntimeError):
        fit_modulus(Observation(2.0, 0.2), lambda E: (_ for _ in ()).throw(RuntimeError("never")), (10.0, 200.0))


def test_a_fit_without_a_standard_deviation_reports_no_interval_rather_than_one_of_zero_width(tmp_path, capsys):
    _write_sweep(tmp_path / "s", np.geomspace(25, 400, 6), lambda E: 4.0 - np.log(E / 25.0), lambda E: 500.0)
    args = ["fit", "--aspect-ratio", "2.0", "--from-sweep", str(tmp_path / "s"), "--out", str(tmp_path / "f")]
    assert main(args) == 0
    assert "no interval" in capsys.readouterr().out
    fitted = json.loads((tmp_path / "f" / "fit.json").read_text())
    assert fitted["interval_kPa"] is None and fitted["youngs_modulus_kPa"] == pytest.approx(25 * np.exp(2), rel=1e-4)
    assert fitted["parameters"]["nucleus"]["poisson_ratio"] == 0.3 and "nucdeform" in fitted["versions"]
