"""The surrogate: polynomials that reproduce what they can represent exactly, converge on
smooth functions under refinement of the grid, keep the shell's thickness when the radius
moves, read back what they wrote, and are checked on solves of the model they never saw."""

import json
import math

import numpy as np
import pytest

from nucdeform.cli import main
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.surrogate import (
    Surrogate,
    fit_polynomial,
    fit_surrogate,
    make_input,
    parse_box,
    surrogate_design,
)
from nucdeform.orchestration.sweeps import SweepError, sweep_points
from nucdeform.validation import ParameterError, ResultFileError

MODULUS, POISSON, RADIUS = "nucleus.youngs_modulus_kPa", "nucleus.poisson_ratio", "nucleus.outer_radius_um"


def power_law(E, R=2.8):
    # smooth in ln E as c/a(E_s) is, but no polynomial: the fit can only approach it
    return 1.0 + 2.5 * (E / 10.0) ** -0.35 * (R / 2.8) ** 0.8


def analytic_surrogate(counts=(8, 4), validation=24, function=power_law) -> Surrogate:
    inputs = [make_input(MODULUS, 10, 300, counts[0]), make_input(RADIUS, 2.4, 3.2, counts[1])]
    training, held = surrogate_design(inputs, Parameters(), validation, seed=3)
    rows = lambda points: [{**p, "aspect_ratio": function(p[MODULUS], p[RADIUS])} for p in points]
    return fit_surrogate(inputs, Parameters(), rows(training), rows(held), outputs=("aspect_ratio",))


def test_a_polynomial_within_the_basis_is_reproduced_to_round_off():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (30, 2))
    y = 0.3 + 1.2 * x[:, 0] - 0.7 * x[:, 0] ** 2 * x[:, 1] + 0.1 * x[:, 1] ** 3
    fit = fit_polynomial("y", x, y, caps=(4, 4))
    assert fit.leave_one_out_rms < 1e-10
    new = rng.uniform(-1, 1, (5, 2))
    expected = 0.3 + 1.2 * new[:, 0] - 0.7 * new[:, 0] ** 2 * new[:, 1] + 0.1 * new[:, 1] ** 3
    assert np.allclose(fit.evaluate([new[:, 0], new[:, 1]]), expected, atol=1e-10)


def test_the_held_out_error_falls_as_the_grid_is_refined():
    errors = [analytic_surrogate((n, 4)).fits["aspect_ratio"].validation_rms for n in (3, 5, 8)]
    assert errors[0] > 3 * errors[1] > 3 * errors[2]
    assert errors[2] < 1e-3 * power_law(60.0)  # far below any microscope's c/a noise


def test_the_validation_error_is_measured_at_points_the_fit_did_not_see():
    surrogate = analytic_surrogate()
    for row in surrogate.validation_rows:
        predicted = float(surrogate.predict("aspect_ratio", row))
        largest = surrogate.fits["aspect_ratio"].validation_max
        assert abs(predicted - power_law(row[MODULUS], row[RADIUS])) <= largest * (1 + 1e-6)
    train = {(r[MODULUS], r[RADIUS]) for r in surrogate.training_rows}
    assert not train & {(r[MODULUS], r[RADIUS]) for r in surrogate.validation_rows}


def test_the_radius_moves_with_the_shell_thickness_held():
    base = Parameters()
    thickness = base.nucleus.outer_radius_um - base.nucleus.inner_radius_um
    training, validation = surrogate_design([make_input(MODULUS, 10, 300, 3), make_input(RADIUS, 2.4, 3.2, 3)], base, 8)
    assert len(training) == 9 and len(validation) == 8
    for point in training + validation:
        assert point["nucleus.outer_radius_um"] - point["nucleus.inner_radius_um"] == pytest.approx(thickness, abs=1e-5)
        assert 10 <= point[MODULUS] <= 300 and 2.4 <= point[RADIUS] <= 3.2
    # every point is a valid cell (validated the way a sweep validates)
    assert len(sweep_points(base, (), design=training + validation)) == 17


def test_moduli_are_spaced_in_their_logarithm():
    grid = make_input(MODULUS, 10, 1000, 3).grid()
    assert np.allclose(grid, [10, 100, 1000])
    assert np.allclose(make_input(POISSON, 0.1, 0.4, 4).grid(), [0.1, 0.2, 0.3, 0.4])


def test_the_surrogate_reads_back_what_it_wrote(tmp_path):
    surrogate = analytic_surrogate()
    surrogate.save(tmp_path / "s")
    again = Surrogate.load(tmp_path / "s")
    values = {MODULUS: np.array([12.0, 60.0, 250.0]), RADIUS: np.array([2.5, 2.8, 3.1])}
    assert np.array_equal(again.predict("aspect_ratio", values), surrogate.predict("aspect_ratio", values))
    assert again.fits["aspect_ratio"].validation_rms == surrogate.fits["aspect_ratio"].validation_rms
    record = json.loads((tmp_path / "s" / "surrogate.json").read_text())
    record["outputs"]["aspect_ratio"]["exponents"] = [[0]] * len(record["outputs"]["aspect_ratio"]["coefficients"])
    (tmp_path / "s" / "surrogate.json").write_text(json.dumps(record))
    with pytest.raises(ResultFileError, match="inputs"):
        Surrogate.load(tmp_path / "s")
    with pytest.raises(ResultFileError, match="no surrogate"):
        Surrogate.load(tmp_path)


@pytest.mark.parametrize(
    "specs, match",
    [
        (["nucleus.poisson_ratio=0.1:0.4:3"], "needs nucleus.youngs_modulus_kPa"),
        (["nucleus.youngs_modulus_kPa=10:300"], "name=low:high:count"),
        (["nucleus.youngs_modulus_kPa=10:300:1"], "count must be >= 2"),
        (["nucleus.youngs_modulus_kPa=0:300:4"], "must be > 0 kPa"),
        (["nucleus.youngs_modulus_kPa=300:10:4"], "finite low < high"),
        (["nucleus.youngs_modulus_kPa=10:300:4", "nucleus.size=1:2:3"], "unknown parameter"),
        (["nucleus.youngs_modulus_kPa=10:300:4", "nucleus.outer_radius_um=2.4:3:3", "nucleus.inner_radius_um=2:2.5:3"],
         "outer radius only"),
    ],
)  # fmt: skip
def test_a_bad_box_is_refused_before_anything_runs(specs, match):
    with pytest.raises(SweepError, match=match):
        parse_box(specs)


def test_a_box_with_an_impossible_cell_names_it_before_solving(tmp_path, capsys):
    # an inner radius of 2.7 um and an outer radius down to 2.0 um: the shell would have no thickness
    status = main(["surrogate", "build", "--box", "nucleus.youngs_modulus_kPa=10:300:3", "--box",
                   "nucleus.poisson_ratio=0.1:0.6:3", "--out", str(tmp_path / "s")])  # fmt: skip
    assert status != 0
    assert "nucleus.poisson_ratio" in capsys.readouterr().err
    assert not (tmp_path / "s" / "sweep" / "points").exists()


def test_the_model_it_learns_is_the_model_solved(tmp_path):
    # a surrogate built from solves (coarse mesh) predicts a solve it never saw within its own held-out error
    import nucdeform

    coarse = {"mesh.size_um": 0.5}
    surrogate = nucdeform.surrogate({MODULUS: (20.0, 200.0, 5)}, tmp_path / "s", validation_points=3,
                                    overrides=coarse, workers=1)  # fmt: skip
    assert len(surrogate.training_rows) == 5 and len(surrogate.validation_rows) == 3
    fit = surrogate.fits["aspect_ratio"]
    result = nucdeform.solve(overrides={**coarse, MODULUS: 45.0})
    assert result.converged, result.message
    predicted = float(surrogate.predict("aspect_ratio", {MODULUS: 45.0}))
    assert abs(predicted - result.quantities.aspect_ratio) <= 3 * max(fit.validation_max, 1e-3)
    # the sweep underneath resumes: a second build solves nothing again
    again = nucdeform.surrogate({MODULUS: (20.0, 200.0, 5)}, tmp_path / "s", validation_points=3,
                                overrides=coarse, workers=1)  # fmt: skip
    assert again.fits["aspect_ratio"].coefficients.tolist() == fit.coefficients.tolist()
    assert math.isfinite(surrogate.fits["actin_thickness_at_contact_nm"].validation_rms)


def test_a_design_point_that_is_no_cell_is_named():
    with pytest.raises(SweepError, match="grid point"):
        sweep_points(Parameters(), (), design=[{MODULUS: 60.0}, {MODULUS: -1.0}])
    with pytest.raises(SweepError, match="either grids or a design"):
        sweep_points(Parameters(), [(MODULUS, [1.0])], design=[{MODULUS: 60.0}])
    with pytest.raises((SweepError, ParameterError), match="unknown parameter"):
        sweep_points(Parameters(), (), design=[{"nucleus.colour": 1.0}])
