"""Sweeps: grids, the same table serial / process pool / Dask, surviving SIGKILL and a lost
Dask worker, failed points recorded, bad grids refused before anything runs."""

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from nucdeform.cli import main
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.sweeps import SweepError, parse_grid, run_sweep, sweep_points

BASE = Parameters().with_values({"mesh.size_um": 0.6})
GRID = [("nucleus.youngs_modulus_kPa", ["40", "70"]), ("nucleus.poisson_ratio", ["0.2", "0.35"])]
COMPARED = ("aspect_ratio", "actin_thickness_at_contact_nm", "energy_total_fJ")


def _table(directory):
    with open(Path(directory) / "sweep.csv") as handle:
        return {row["key"]: row for row in csv.DictReader(handle)}


def _assert_same_table(first, second, rel=1e-9):
    a, b = _table(first), _table(second)
    assert a.keys() == b.keys()
    for key in a:
        for column in COMPARED:
            assert float(b[key][column]) == pytest.approx(float(a[key][column]), rel=rel)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("nucleus.youngs_modulus_kPa", "expects name="),
        ("nucleus.bogus=1,2", "unknown parameter"),
        ("nucleus.youngs_modulus_kPa=1:2", "start:stop:count"),
        ("nucleus.youngs_modulus_kPa=10:20:0", "count must be >= 1"),
        ("nucleus.youngs_modulus_kPa=a:b:3", "must be numbers"),
        ("nucleus.youngs_modulus_kPa=10,,20", "empty value"),
    ],
)
def test_bad_grid_specifications_are_refused(spec, message):
    with pytest.raises(SweepError, match=message):
        parse_grid(spec)


def test_a_bad_value_in_a_grid_is_refused_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SweepError, match="poisson_ratio"):
        sweep_points(BASE, [parse_grid("nucleus.poisson_ratio=0.3,0.6")])
    code = main(["sweep", "--grid", "nucleus.poisson_ratio=0.3,0.6", "--out", str(tmp_path / "s")])
    assert code == 2 and "poisson_ratio" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_linear_grid_has_count_values_including_the_ends():
    name, values = parse_grid("nucleus.youngs_modulus_kPa=25:150:6")
    assert name == "nucleus.youngs_modulus_kPa" and values == pytest.approx([25, 50, 75, 100, 125, 150])


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    summary = run_sweep(BASE, GRID, out, workers=1)
    assert summary.done == 4 and summary.failed == 0
    return out


def test_process_pool_gives_the_serial_table(serial, tmp_path):
    summary = run_sweep(BASE, GRID, tmp_path, workers=2)
    assert summary.failed == 0
    _assert_same_table(serial, tmp_path)


def test_dask_local_cluster_gives_the_serial_table_and_survives_a_lost_worker(serial, tmp_path):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        finished = {}

        def sweep():
            finished["summary"] = run_sweep(BASE, GRID, tmp_path, scheduler=cluster.scheduler_address)

        thread = threading.Thread(target=sweep)
        thread.start()
        with Client(cluster.scheduler_address) as client:
            deadline = time.time() + 60
            while time.time() < deadline and not list((tmp_path / "points").glob(".*.partial-*")):
                time.sleep(0.05)  # until a point is being computed
            victim = list(client.scheduler_info()["workers"])[0]
            try:
                client.run(os._exit, 1, workers=[victim])  # the worker dies mid-task
            except Exception:  # the connection to the dying worker closes under the call
                pass
        thread.join(timeout=300)
        assert not thread.is_alive()
    summary = finished["summary"]
    assert summary.failed == 0 and len(summary.rows) == 4
    _assert_same_table(serial, tmp_path)


def test_a_sweep_killed_with_sigkill_resumes_without_losing_or_repeating_a_point(serial, tmp_path):
    out = tmp_path / "killed"
    command = [
        sys.executable,
        "-m",
        "nucdeform.cli",
        "sweep",
        "--out",
        str(out),
        "--workers",
        "2",
        "--set",
        "mesh.size_um=0.6",
    ]
    for name, values in GRID:
        command += ["--grid", f"{name}={','.join(values)}"]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    done = []
    while time.time() < deadline and not done:
        # a point is written in a hidden ".<key>.partial-<pid>" folder and renamed when whole:
        # only the renamed ones are done (pathlib's glob matches the hidden ones too)
        points = (out / "points").glob("*/point.json") if (out / "points").exists() else []
        done = [p for p in points if not p.parent.name.startswith(".")]
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert done, "no point finished before the kill"
    first = done[0]
    stamp = first.stat().st_mtime_ns
    summary = run_sweep(BASE, GRID, out, workers=2)
    assert summary.skipped >= 1 and summary.skipped + summary.done == 4
    assert first.stat().st_mtime_ns == stamp  # a finished point is not redone
    folders = [p for p in (out / "points").iterdir()]
    assert len(folders) == 4 and not [p for p in folders if p.name.startswith(".")]
    assert _table(out).keys() == _table(serial).keys()


def test_a_failed_point_is_recorded_and_the_others_survive(tmp_path):
    grid = [("nucleus.youngs_modulus_kPa", ["60"]), ("solver.max_newton_iterations", ["1", "40"])]
    summary = run_sweep(BASE, grid, tmp_path, workers=1)
    assert summary.done == 2 and summary.failed == 1
    rows = {row["solver.max_newton_iterations"]: row for row in _table(tmp_path).values()}
    assert rows["40"]["status"] == "converged" and float(rows["40"]["aspect_ratio"]) > 1.5
    assert rows["1"]["status"] == "failed" and "Newton" in rows["1"]["reason"]
    again = run_sweep(BASE, grid, tmp_path, workers=1)
    assert again.skipped == 2 and again.done == 0  # failed points are not rerun ...
    retried = run_sweep(BASE, grid, tmp_path, workers=1, retry_failed=True)
    assert retried.done == 1 and retried.skipped == 1  # ... unless asked
    record = json.loads(
        next(
            p for p in (tmp_path / "points").glob("*/point.json") if json.loads(p.read_text())["status"] == "failed"
        ).read_text()
    )
    assert record["grid"]["solver.max_newton_iterations"] == "1"


def test_warm_started_sweep_gives_the_cold_answer_to_the_contact_tolerance(serial, tmp_path):
    summary = run_sweep(BASE, GRID, tmp_path, workers=1, warm_start=True)
    assert summary.failed == 0 and summary.done == 4
    records = [json.loads(p.read_text()) for p in (tmp_path / "points").glob("*/point.json")]
    assert sum(r["warm_started"] for r in records) == 2  # one chain per nu_s, E_s 40 -> 70
    a, b = _table(serial), _table(tmp_path)
    for key in a:
        assert float(b[key]["aspect_ratio"]) == pytest.approx(float(a[key]["aspect_ratio"]), rel=1e-3)
        assert float(b[key]["actin_thickness_at_contact_nm"]) == pytest.approx(
            float(a[key]["actin_thickness_at_contact_nm"]), abs=0.5
        )


def test_sweep_with_the_path_records_its_force_summary(tmp_path):
    base = BASE.with_values({"path.step_um": 0.7})
    summary = run_sweep(base, [("nucleus.youngs_modulus_kPa", ["60"])], tmp_path, workers=1, follow_path=True)
    assert summary.failed == 0
    (row,) = _table(tmp_path).values()
    assert np.isfinite(float(row["f_max_nN"])) and 0.0 < float(row["z_at_f_max_um"]) <= 6.0
    assert row["path_completed"] in ("True", "False") and row["path_stop_reason"]
    folder = next(p for p in (tmp_path / "points").iterdir())
    assert (folder / "path" / "path.csv").exists() and (folder / "nucleus.vtu").exists()


def test_a_sweep_over_interiors_reports_each_and_a_nucleus_longer_than_the_tube(tmp_path):
    summary = run_sweep(
        Parameters().with_values({"mesh.size_um": 0.6}),
        [parse_grid("nucleus.interior=empty,fluid"), parse_grid("nucleus.youngs_modulus_kPa=10,60")],
        tmp_path / "interiors",
        workers=1,
    )
    rows = {(r["nucleus.interior"], float(r["nucleus.youngs_modulus_kPa"])): r for r in summary.rows}
    assert rows[("empty", 60.0)]["status"] == rows[("fluid", 60.0)]["status"] == "converged"
    assert float(rows[("fluid", 60.0)]["nucleus_volume_ratio"]) == pytest.approx(1.0, abs=1e-8)
    assert float(rows[("empty", 60.0)]["interior_pressure_kPa"]) == 0.0
    # an incompressible nucleus on a soft shell elongates past the tube's ends: the model's
    # answer for that cell, said as such, not a failure
    misfit = rows[("fluid", 10.0)]
    assert misfit["status"] == "does_not_fit" and "longer than the 12 um tube" in misfit["reason"]
    assert summary.failed == 0 and summary.stopped == {"does_not_fit": 1}
    assert "1 does_not_fit" in summary.line()


def test_a_different_sweep_into_a_sweep_s_folder_is_refused_the_same_resumes_and_overwrite_replaces(serial, tmp_path):
    import shutil

    folder = tmp_path / "s"
    shutil.copytree(serial, folder)
    before = (folder / "sweep.csv").read_text()
    other = [("nucleus.youngs_modulus_kPa", ["45"])]
    with pytest.raises(SweepError, match="the grids differ"):
        run_sweep(BASE, other, folder, workers=1)
    with pytest.raises(SweepError, match="actin.youngs_modulus_kPa"):
        run_sweep(BASE.with_values({"actin.youngs_modulus_kPa": 12.0}), GRID, folder, workers=1)
    assert (folder / "sweep.csv").read_text() == before  # the first table is not lost
    resumed = run_sweep(BASE, GRID, folder, workers=1)
    assert resumed.skipped == 4 and resumed.done == 0
    replaced = run_sweep(BASE, other, folder, workers=1, overwrite=True)
    assert replaced.done == 1 and len(list((folder / "points").iterdir())) == 1
    assert len(_table(folder)) == 1


@pytest.mark.parametrize("workers", [0, -2, 1.5, True])
def test_a_sweep_on_no_workers_is_refused(workers, tmp_path):
    with pytest.raises(SweepError, match="workers"):
        run_sweep(BASE, GRID, tmp_path / "s", workers=workers)
    assert not (tmp_path / "s").exists()


def test_a_sweep_of_an_earlier_release_without_a_setting_added_since_is_the_same_sweep(tmp_path):
    from nucdeform.orchestration.sweeps import _claim_folder

    description = {"grids": [{"name": "nucleus.youngs_modulus_kPa", "values": ["40"]}],
                   "base_parameters": BASE.to_json_dict(), "follow_path": False, "keys": []}  # fmt: skip
    earlier = json.loads(json.dumps(description))
    del earlier["base_parameters"]["solver"]["linear_solver"]  # a setting this release added, at its default
    (tmp_path / "sweep.json").write_text(json.dumps(earlier))
    _claim_folder(tmp_path, description, overwrite=False)  # the same sweep: resumed, not refused
    changed = json.loads(json.dumps(description))
    changed["base_parameters"]["solver"]["linear_solver"] = "superlu"
    with pytest.raises(SweepError, match="solver.linear_solver"):
        _claim_folder(tmp_path, changed, overwrite=False)


@pytest.mark.parametrize("name", ["indenter.radius_um", "pipette.inner_radius_um", "channel.radius_um"])
def test_a_grid_over_an_assays_tool_is_refused_not_run_as_copies(name):
    # the sweep solves the engulfment: every point would be the same solve under another label
    with pytest.raises(SweepError, match=name.replace(".", r"\.")):
        sweep_points(Parameters(), [(name, [1.0, 1.2])])


def test_an_engulfment_sweep_keeps_its_point_keys_beside_the_assays():
    # the assays' key is its own; an engulfment sweep of an earlier release resumes unchanged
    from nucdeform.orchestration.sweeps import point_key

    base = Parameters()
    assert point_key(base, False) == point_key(base, False, None)
    assert len({point_key(base, False), point_key(base, False, "indentation"), point_key(base, False, "transit")}) == 3


@pytest.mark.parametrize("name", ["pipette.inner_radius_um", "channel.radius_um"])
def test_an_assay_sweep_refuses_another_assays_tool(name):
    with pytest.raises(SweepError, match="another assay"):
        sweep_points(Parameters(), [(name, [1.0, 1.2])], "indentation")


def test_an_assay_sweep_refuses_a_depth_beyond_the_nucleus_before_anything_runs():
    with pytest.raises(SweepError, match="indenter.max_depth_um"):
        sweep_points(Parameters(), [("indenter.max_depth_um", [0.5, 50.0])], "indentation")


def test_an_assay_sweep_runs_each_point_s_curve_as_a_direct_run_does_and_resumes(tmp_path):
    from nucdeform.orchestration.indentation import run_indentation

    base = Parameters().with_values({"mesh.size_um": 0.6, "mesh.pole_size_um": 0.04, "indenter.points": 3,
                                     "indenter.max_depth_um": 0.3})  # fmt: skip
    grids = [("indenter.shape", ["sphere", "flat"])]
    with pytest.raises(SweepError, match="--path"):
        run_sweep(base, grids, tmp_path / "path", workers=1, follow_path=True, assay="indentation")
    summary = run_sweep(base, grids, tmp_path / "s", workers=1, assay="indentation")
    assert summary.converged and summary.done == 2
    rows = {row["indenter.shape"]: row for row in summary.rows}
    for shape, row in rows.items():
        direct = run_indentation(base.with_values({"indenter.shape": shape}))
        assert row["max_force_nN"] == pytest.approx(direct.summary["max_force_nN"], rel=1e-9)
        assert row["hertz_modulus_kPa"] == pytest.approx(direct.summary["hertz_modulus_kPa"], rel=1e-9)
    # a plate presses a wider cap than a 2.5 um probe to the same depth: the larger force
    assert rows["flat"]["max_force_nN"] > rows["sphere"]["max_force_nN"]
    with open(tmp_path / "s" / "sweep.csv") as handle:
        assert "max_force_nN" in next(csv.reader(handle))
    again = run_sweep(base, grids, tmp_path / "s", workers=1, assay="indentation")
    assert again.skipped == 2 and again.done == 0
    one = [("nucleus.youngs_modulus_kPa", [60.0])]
    run_sweep(base, one, tmp_path / "one", workers=1, assay="indentation")
    with pytest.raises(SweepError, match="the assay"):  # another assay's sweep in its folder
        run_sweep(base, one, tmp_path / "one", workers=1, assay="transit")
