"""Fitting E_s to an assay's measured curve: a curve made at one modulus is fitted back
to it from another; bad data are named."""

import csv

import numpy as np
import pytest

import nucdeform
from nucdeform.cli import main
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.assay_fit import AssayData, AssayFit, fit_assay, read_assay_data
from nucdeform.orchestration.indentation import run_indentation
from nucdeform.validation import InputFileError, ParameterError

COARSE = {"mesh.size_um": 0.6, "mesh.pole_size_um": 0.05, "indenter.shape": "flat"}


def _write(path, columns, rows):
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        writer.writerows(rows)
    return path


def _measured(tmp_path, modulus_kPa, sd_share=None):
    """An indentation curve computed at ``modulus_kPa``, written as a measurement."""
    curve = run_indentation(Parameters().with_values({**COARSE, "nucleus.youngs_modulus_kPa": modulus_kPa,
                                                      "indenter.max_depth_um": 0.3, "indenter.points": 3}))  # fmt: skip
    columns = ["depth_um", "force_nN"] + (["force_sd_nN"] if sd_share else [])
    rows = [[p.load, p.values["force_nN"]] + ([sd_share * p.values["force_nN"]] if sd_share else [])
            for p in curve.points]  # fmt: skip
    return _write(tmp_path / "curve.csv", columns, rows)


def test_a_curve_made_at_one_modulus_is_fitted_back_to_it(tmp_path):
    data = read_assay_data(_measured(tmp_path, 40.0), "indentation")
    fitted = fit_assay(Parameters().with_values(COARSE), data, 20.0, 80.0)  # from the default 60 kPa's cell
    assert fitted.youngs_modulus_kPa == pytest.approx(40.0, rel=2e-3)
    assert fitted.interval_kPa is None  # no sds: least squares
    assert max(abs(r) for r in fitted.residuals) < 1e-3 * max(data.y)


@pytest.mark.slow
def test_a_fit_with_sds_has_an_interval_around_the_truth_and_loads_back(tmp_path):
    data = read_assay_data(_measured(tmp_path, 40.0, sd_share=0.05), "indentation")
    fitted = fit_assay(Parameters().with_values(COARSE), data, 20.0, 80.0)
    low, high = fitted.interval_kPa
    assert low < 40.0 < high
    fitted.save(tmp_path / "fit")
    loaded = nucdeform.load(tmp_path / "fit")
    assert isinstance(loaded, AssayFit) and loaded.youngs_modulus_kPa == pytest.approx(fitted.youngs_modulus_kPa)


BAD = [(["depth_um"], [[0.1], [0.2]], "force_nN"), (["depth_um", "force_nN"], [[0.1, 1.0]], "at least 2"),
       (["depth_um", "force_nN"], [[0.2, 1.0], [0.1, 2.0]], "increase"),
       (["depth_um", "force_nN"], [[0.1, 1.0], [0.2, "x"]], "row 2"),
       (["depth_um", "force_nN", "force_sd_nN"], [[0.1, 1.0, 0.0], [0.2, 2.0, 0.1]], "force_sd_nN")]  # fmt: skip


@pytest.mark.parametrize("columns, rows, message", BAD)
def test_bad_assay_data_are_named(tmp_path, columns, rows, message):
    with pytest.raises(InputFileError, match=message):
        read_assay_data(_write(tmp_path / "bad.csv", columns, rows), "indentation")


def test_the_fit_command_refuses_an_assay_without_one_data_file(capsys):
    assert main(["fit", "--assay", "indentation"]) == 2
    assert "one --data" in capsys.readouterr().err


def test_the_fit_command_refuses_another_setting_without_an_assay_or_one_the_cell_does_not_read(tmp_path, capsys):
    assert main(["fit", "--fit", "nucleus.poisson_ratio", "--aspect-ratio", "2"]) == 2
    assert "--assay" in capsys.readouterr().err
    data = _write(tmp_path / "c.csv", ["depth_um", "force_nN"], [[0.1, 0.01], [0.2, 0.03]])
    assert main(["fit", "--assay", "indentation", "--data", str(data), "--fit", "nucleus.core_youngs_modulus_kPa"]) == 2
    assert "interior=solid" in capsys.readouterr().err


@pytest.mark.slow
def test_a_joint_fit_shows_where_two_assays_contradict_each_other(tmp_path):
    # the same cell pressed by a plate (its curve made at 30 kPa) and aspirated (made at
    # 60 kPa): each own fit finds its own modulus, the joint one lies between, and both
    # data sets misfit it by far more than their own fits
    from nucdeform.orchestration.aspiration import run_aspiration
    from nucdeform.orchestration.assay_fit import fit_joint

    pressed = _measured(tmp_path, 30.0, sd_share=0.02)
    made = {**COARSE, "nucleus.youngs_modulus_kPa": 60.0, "pipette.max_pressure_kPa": 1.0, "pipette.points": 2}
    sucked = run_aspiration(Parameters().with_values(made))
    rows = [[p.load, p.values["aspirated_length_um"], 0.002] for p in sucked.points]
    file = _write(tmp_path / "sucked.csv", ["pressure_kPa", "aspirated_length_um", "aspirated_length_sd_um"], rows)
    datasets = [("indentation", read_assay_data(pressed, "indentation")),
                ("aspiration", read_assay_data(file, "aspiration"))]  # fmt: skip
    joint = fit_joint(Parameters().with_values({**COARSE, "pipette.max_pressure_kPa": 1.0}), datasets, 10.0, 200.0)
    own = {p["data"]: p["own_youngs_modulus_kPa"] for p in joint.parts}
    assert own["indentation"] == pytest.approx(30.0, rel=0.01) and own["aspiration"] == pytest.approx(60.0, rel=0.01)
    assert 30.0 < joint.youngs_modulus_kPa < 60.0
    for part in joint.parts:
        assert part["chi2_at_joint"] > 10 * part["points"] and part["own_chi2"] < 1e-2
    joint.save(tmp_path / "joint")
    assert nucdeform.load(tmp_path / "joint").youngs_modulus_kPa == pytest.approx(joint.youngs_modulus_kPa)


def test_a_joint_fit_takes_named_data_with_their_sds(tmp_path):
    from nucdeform.orchestration.assay_fit import fit_joint

    data = read_assay_data(_write(tmp_path / "c.csv", ["depth_um", "force_nN"], [[0.1, 1.0], [0.2, 2.0]]),
                           "indentation")  # fmt: skip
    with pytest.raises(InputFileError, match="standard deviations"):
        fit_joint(Parameters(), [("indentation", data), ("indentation", data)])
    with pytest.raises(InputFileError, match="two or more"):
        fit_joint(Parameters(), [("indentation", data)])
    assert main(["fit", "--data", "indentation=", "--data", "aspiration=x.csv"]) == 2


@pytest.mark.parametrize(
    "interior, parameter, message",
    [({}, "nucleus.core_youngs_modulus_kPa", "interior=solid"),
     ({"nucleus.interior": "fluid"}, "nucleus.interior_bulk_modulus_kPa", "finite"),
     ({}, "nucleus.thickness_um", "fits one of")],
)  # fmt: skip
def test_a_setting_the_cell_does_not_read_is_not_fitted(tmp_path, interior, parameter, message):
    data = AssayData("indentation", np.array([0.1, 0.2]), np.array([0.01, 0.03]), None)
    with pytest.raises(ParameterError, match=message):
        fit_assay(Parameters().with_values({**COARSE, **interior}), data, parameter=parameter)


def test_the_shell_s_poisson_ratio_is_fitted_back_from_a_curve_made_at_it(tmp_path):
    curve = run_indentation(Parameters().with_values({**COARSE, "nucleus.poisson_ratio": 0.4,
                                                      "indenter.max_depth_um": 0.3, "indenter.points": 3}))  # fmt: skip
    path = _write(tmp_path / "nu.csv", ["depth_um", "force_nN"], [[p.load, p.values["force_nN"]] for p in curve.points])
    fitted = fit_assay(Parameters().with_values(COARSE), read_assay_data(path, "indentation"),
                       parameter="nucleus.poisson_ratio")  # fmt: skip
    assert fitted.value == pytest.approx(0.4, abs=2e-3)
    assert fitted.youngs_modulus_kPa == 60.0 and fitted.interval_kPa is None  # E_s held at the cell's
    assert dict(fitted.quantities) == {"poisson_ratio": fitted.value}


@pytest.mark.slow
def test_a_core_s_modulus_is_fitted_back_from_a_curve_made_at_it(tmp_path):
    cored = {**COARSE, "nucleus.interior": "solid", "indenter.max_depth_um": 0.3, "indenter.points": 3}
    curve = run_indentation(Parameters().with_values({**cored, "nucleus.core_youngs_modulus_kPa": 0.5}))
    rows = [[p.load, p.values["force_nN"], 0.02 * p.values["force_nN"]] for p in curve.points]
    path = _write(tmp_path / "core.csv", ["depth_um", "force_nN", "force_sd_nN"], rows)
    fitted = fit_assay(Parameters().with_values({**cored, "nucleus.core_youngs_modulus_kPa": 2.0}),
                       read_assay_data(path, "indentation"), 0.1, 5.0, "nucleus.core_youngs_modulus_kPa")  # fmt: skip
    assert fitted.value == pytest.approx(0.5, rel=5e-3)
    low, high = fitted.interval
    assert low < 0.5 < high
    fitted.save(tmp_path / "fit")
    loaded = nucdeform.load(tmp_path / "fit")
    assert loaded.parameter == "nucleus.core_youngs_modulus_kPa" and loaded.value == pytest.approx(fitted.value)
