"""Faults lose nothing and leave nothing: a sweep killed by SIGKILL leaves no worker running
and a rerun right after it completes the table; a solve killed mid-run leaves no folder
that loads as a result."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import nucdeform
from nucdeform.validation import ResultFileError

COMMAND = [sys.executable, "-m", "nucdeform.cli"]


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _running(pid: int) -> bool:
    """Alive and not a zombie (a reparented child may wait for a reaper that never comes)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _wait_for(condition, timeout_s: float, step_s: float = 0.1):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(step_s)
    return condition()


def _kill_and_expect_gone(sweep: subprocess.Popen, processes: list[int], timeout_s: float) -> None:
    """SIGKILL the sweep, as a scheduler would, and expect ``processes`` to exit within the timeout."""
    os.kill(sweep.pid, signal.SIGKILL)
    sweep.wait()
    left = _wait_for(lambda: not any(_running(p) for p in processes), timeout_s)
    assert left, f"processes {[p for p in processes if _running(p)]} still run after their sweep was killed"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc (Linux)")
def test_a_killed_sweep_leaves_no_worker_and_a_rerun_completes_it(tmp_path):
    out = tmp_path / "sweep"
    argv = COMMAND + ["sweep", "--grid", "nucleus.youngs_modulus_kPa=40,50,60,70,80,90", "--set", "mesh.size_um=0.6",
                      "--workers", "2", "--out", str(out)]  # fmt: skip
    sweep = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        workers = _wait_for(lambda: [p for p in _children(sweep.pid) if _running(p)][:2], 60.0)
        assert len(workers) >= 1, "the sweep started no pool worker"
        # let the workers get into their solves, then kill the parent as a scheduler would
        _wait_for(lambda: list((out / "points").glob(".*.partial-*")) if (out / "points").exists() else [], 30.0)
        _kill_and_expect_gone(sweep, workers, 5.0)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    rerun = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    with open(out / "sweep.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert sorted(float(r["nucleus.youngs_modulus_kPa"]) for r in rows) == [40.0, 50.0, 60.0, 70.0, 80.0, 90.0]
    assert all(r["status"] == "converged" for r in rows)
    assert not list((out / "points").glob(".*"))  # no partial point left behind


def test_a_killed_solve_leaves_no_folder_that_loads_as_a_result(tmp_path):
    out = tmp_path / "solve"
    solve = subprocess.Popen(COMMAND + ["solve", "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        # killed once the growth path is under way (its progress line), before it can finish
        assert solve.stderr.read(40)
        os.kill(solve.pid, signal.SIGKILL)
        solve.wait()
    finally:
        if solve.poll() is None:
            solve.kill()
        solve.stderr.close()
    with pytest.raises(ResultFileError):
        nucdeform.load(out)
    rerun = subprocess.run(COMMAND + ["solve", "--set", "mesh.size_um=0.6", "--out", str(out)], capture_output=True)
    assert rerun.returncode == 0, rerun.stderr
    assert nucdeform.load(out).converged and not list(tmp_path.glob(".solve.partial-*"))


def _descendants(pid: int) -> list[int]:
    out, queue = [], [pid]
    while queue:
        children = _children(queue.pop())
        out += children
        queue += children
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc (Linux)")
def test_a_sweep_after_jax_is_loaded_runs_its_pool_from_a_forkserver_and_leaves_no_worker_when_killed(tmp_path):
    pytest.importorskip("jax")
    # a session that fitted a population (JAX's threads running) and then sweeps: a forked pool
    # could deadlock on a lock a JAX thread held, so the workers come from a forkserver
    out = tmp_path / "sweep"
    script = ("import sys, jax, jax.numpy as jnp; jnp.ones(3).block_until_ready(); from nucdeform.cli import main; "
              "sys.exit(main(sys.argv[1:]))")  # fmt: skip
    argv = [sys.executable, "-c", script, "sweep", "--grid", "nucleus.youngs_modulus_kPa=40,50,60,70,80,90", "--set",
            "mesh.size_um=0.6", "--workers", "2", "--out", str(out)]  # fmt: skip
    sweep = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: list((out / "points").glob(".*.partial-*")) if (out / "points").exists() else [], 90.0)
        family = [p for p in _descendants(sweep.pid) if _running(p)]
        # the workers are the forkserver's children, not the sweep's
        assert len(family) > len(_children(sweep.pid)), "the pool's workers were forked from the sweep itself"
        _kill_and_expect_gone(sweep, family, 10.0)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    rerun = subprocess.run(COMMAND + argv[3:], capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    with open(out / "sweep.csv", newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 6
