"""Result objects: fields in (r, z), plots into given axes, files written and read back."""

import importlib.util
import math

import numpy as np
import pytest

import nucdeform
from nucdeform.validation import ResultFileError

COARSE = {"mesh.size_um": 0.6}


@pytest.fixture(scope="module")
def coarse_result():
    result = nucdeform.solve(overrides=COARSE)
    assert result.converged, result.message  # no test below may pass on an unconverged solve
    return result


def test_fields_are_in_r_z_order_on_the_shell_and_its_deformed_shape_gives_the_semiaxes(coarse_result):
    params = coarse_result.parameters
    nucleus = coarse_result.fields("nucleus")
    # reference points of the shell: r >= 0 and their distance from the centre between R_i and R_o
    middle = 0.5 * params.actin.length_um
    radius = np.hypot(nucleus.points_um[:, 0], nucleus.points_um[:, 1] - middle)
    assert nucleus.points_um[:, 0].min() >= -1e-12
    assert radius.min() == pytest.approx(params.nucleus.inner_radius_um, abs=1e-9)
    assert radius.max() == pytest.approx(params.nucleus.outer_radius_um, abs=1e-9)
    # the deformed shell's radial and axial extents are the semiaxes the analysis reports
    q = coarse_result.quantities
    assert nucleus.deformed_um[:, 0].max() == pytest.approx(q.equatorial_semiaxis_um, rel=1e-9)
    z = nucleus.deformed_um[:, 1]
    assert 0.5 * (z.max() - z.min()) == pytest.approx(q.polar_semiaxis_um, rel=1e-9)
    assert nucleus.cells.shape[1] == 9 and nucleus["stress_tt_kPa"].shape == (len(nucleus.points_um),)
    assert [f.body for f in coarse_result.fields()] == ["nucleus", "actin"]
    with pytest.raises(KeyError, match="bodies are nucleus, actin"):
        coarse_result.fields("bead")


def test_a_saved_result_loads_back_with_the_same_quantities_and_fields(coarse_result, tmp_path):
    coarse_result.save(tmp_path)
    loaded = nucdeform.load(tmp_path)
    assert loaded.converged and loaded.method == "coupled"
    assert loaded.parameters == coarse_result.parameters
    for name, value in coarse_result.quantities.items():
        assert loaded.quantities[name] == pytest.approx(value, rel=1e-12) or math.isnan(value)
    for live, read in zip(coarse_result.fields(), loaded.fields()):
        assert read.body == live.body
        np.testing.assert_allclose(read.points_um, live.points_um, atol=1e-12)
        np.testing.assert_allclose(read.displacement_um, live.displacement_um, atol=1e-12)
        assert read.names() == live.names()
    with pytest.raises(ResultFileError, match="does not exist"):
        nucdeform.load(tmp_path / "absent")


def test_plot_draws_into_the_given_axes_and_returns_its_figure(coarse_result):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert coarse_result.plot(ax=ax) is fig
    # what is drawn is the deformed cross-section, mirrored about the axis: its radial extent is
    # the tube's deformed outer radius on both sides, and the nucleus's equator lies within it
    drawn = np.vstack([c.get_datalim(ax.transData).get_points() for c in ax.collections])
    r_min, r_max = drawn[:, 0].min(), drawn[:, 0].max()
    tube = coarse_result.fields("actin").deformed_um
    assert r_max == pytest.approx(tube[:, 0].max(), rel=1e-6) and r_min == pytest.approx(-r_max, rel=1e-6)
    assert coarse_result.quantities.equatorial_semiaxis_um < r_max
    plt.close(fig)
    new = coarse_result.plot()
    assert new is not fig
    plt.close(new)


@pytest.mark.skipif(importlib.util.find_spec("pandas") is None, reason="pandas is optional")
def test_to_dataframe_lists_every_quantity_with_its_unit(coarse_result):
    frame = coarse_result.to_dataframe()
    assert set(frame.index) == set(coarse_result.quantities)
    assert frame.loc["energy_total_fJ", "unit"] == "fJ"


def test_to_dataframe_without_pandas_says_how_to_get_it(coarse_result, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("no pandas here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match="pip install pandas"):
        coarse_result.to_dataframe()


def test_the_solver_s_message_states_the_counts_result_json_reports(coarse_result, tmp_path):
    import json
    import re

    coarse_result.save(tmp_path)
    solver = json.loads((tmp_path / "result.json").read_text())["solver"]
    numbers = re.search(
        r"(\d+) load steps and (\d+) contact augmentations \((\d+) steps\), (\d+) Newton iterations", solver["message"]
    )
    assert numbers, solver["message"]
    load_steps, augmentations, steps, iterations = map(int, numbers.groups())
    assert steps == solver["steps"] == load_steps + augmentations and augmentations == solver["augmentations"]
    assert (
        iterations
        == solver["newton_iterations"]
        == sum(solver["newton_iterations_per_step"]) + solver["initial_newton_iterations"]
    )


def test_a_loaded_result_saves_again_unchanged_and_keeps_its_events(coarse_result, tmp_path):
    coarse_result.save(tmp_path / "first")
    loaded = nucdeform.load(tmp_path / "first")
    assert loaded.scenario == "full_engulfment" and loaded.events == coarse_result.events
    loaded.save(tmp_path / "again")
    for file in (tmp_path / "first").iterdir():
        assert (tmp_path / "again" / file.name).read_bytes() == file.read_bytes(), file.name
    assert nucdeform.load(tmp_path / "again").quantities.aspect_ratio == coarse_result.quantities.aspect_ratio


def test_a_path_folder_loads_as_its_own_scenario_with_its_summary_and_snaps(tmp_path):
    import json

    from nucdeform.mechanics.events import EventKind

    rows = [{"z_nuc_um": float(z), "direct_force_nN": 1.0 + z, "equatorial_semiaxis_um": 2.8, "polar_semiaxis_um": 2.8}
            for z in range(3)]  # fmt: skip
    snap = {"kind": "snap", "message": "snap-through", "z_before_um": 0.5, "z_after_um": 1.0, "largest_jump_um": 0.3}
    record = {"scenario": "engulfment_path", "converged": True, "stop_reason": "the nucleus left the tube",
              "path": rows, "snaps": [snap], "f_max_nN": 3.0}  # fmt: skip
    record["parameters"] = nucdeform.Parameters().to_json_dict()
    (tmp_path / "result.json").write_text(json.dumps(record))
    loaded = nucdeform.load(tmp_path)
    assert loaded.scenario == "engulfment_path" and loaded.quantities["f_max_nN"] == 3.0
    assert loaded.message == "the nucleus left the tube"
    (event,) = loaded.events
    assert event.kind is EventKind.SNAP and event.largest_jump_um == 0.3 and event.details["z_after_um"] == 1.0
    assert event.to_dict() | {"iterations": 0, "indefinite_iterations": 0} == event.to_dict()
