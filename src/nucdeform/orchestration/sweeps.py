"""Parameter sweeps that survive faults, locally or on a Dask cluster.

A sweep is the cartesian product of grids over any parameters
(``name=start:stop:count`` linear, or ``name=v1,v2,...``), on top of fixed
overrides. Each point is keyed by a hash of its *full* parameters (and of
what is run: the method, and whether the engulfment path is followed), and
lives in its own folder ``points/<key>/`` with its ``result.json``.

Fault tolerance
---------------
- A point is written into a temporary folder ``points/.<key>.partial-<pid>``
  and renamed to ``points/<key>`` only when complete (rename is atomic on
  one file system): a folder ``points/<key>`` with a ``result.json`` is a
  finished point, anything else is unfinished. A sweep killed at any moment
  (SIGKILL included) and rerun skips the finished points, deletes the
  partial folders and runs the rest: no finished point is lost or run twice.
- A point whose solve fails (or raises) is finished too, with status
  ``failed`` and the reason; rerunning skips it unless ``retry_failed``.
  A coupled point whose growth path meets an instability (the thin shell
  wrinkling or its cap buckling, :func:`nucdeform.mechanics.solver.relax_past_limit`)
  has status ``instability``, with where it happened in the reason; one whose
  nucleus grows longer than the tube (an incompressible interior at a small E_s)
  has status ``does_not_fit``.
- A killed sweep leaves no worker behind: each pool worker exits as soon as
  its parent is gone (:func:`_exit_with_parent`), so a rerun right after a
  kill races with nothing.
- A folder holding a different sweep is refused (naming what differs) unless
  ``overwrite``; the same sweep is resumed.
- ``sweep.csv`` (and ``sweep.parquet`` when pandas and pyarrow are
  installed) is rebuilt from the point folders at the end of every run: one
  row per point, units in the column names, a ``status`` column.

Execution
---------
``workers = 1`` runs in this process; ``workers > 1`` on a process pool;
``scheduler = "tcp://host:port"`` on a Dask distributed cluster through its
``concurrent.futures`` executor (``Client(address).get_executor()``); a task
lost with its worker is rerun by Dask on another worker. The points are
independent (each solves from scratch), so the results do not depend on
where or in which order they ran.

Warm starts (``warm_start``, coupled method, no path): points that differ
only in E_s form a chain, run in one task in increasing E_s, each continued
from the previous equilibrium by moving E_s along the load factor
(:func:`nucdeform.model.engulfment.continue_full_engulfment`); 3-4x fewer Newton
iterations per point, the same answer to the contact tolerance (measured:
c/a within 1e-4, thickness within 0.1 nm of a cold solve). A continuation
that fails is redone from scratch.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import logging
import multiprocessing
import os
import shutil
import sys
import threading
import time
import traceback
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..io.figures import curve_figure
from ..io.files import check_output_folder, read_json, write_json
from ..io.result_files import write_record
from ..model.engulfment import continue_full_engulfment
from ..model.parameters import ASSAY_SECTIONS, ParameterError, Parameters
from ..model.quantities import PATH_SUMMARY, SWEEP_COLUMNS, Quantities, finite_or_none
from ..validation import ResultFileError
from .assays import assay_named
from .engulfment import engulfment_result, run_full_engulfment, run_segregated
from .path import run_engulfment_path
from .protocol import copy_folder, data_frame, record_fields

__all__ = [
    "SweepError",
    "parse_grid",
    "sweep_points",
    "point_key",
    "run_point",
    "run_sweep",
    "SweepSummary",
    "collect_rows",
    "run_chain",
    "check_workers",
]

log = logging.getLogger(__name__)


class SweepError(ParameterError):
    """A grid specification that cannot be run (raised before anything runs)."""


# --------------------------------------------------------------------------- grids
def parse_grid(spec: str) -> tuple[str, list[Any]]:
    """``name=start:stop:count`` (count values, linearly spaced, ends included) or
    ``name=v1,v2,...``. Values are checked against the parameter when the points
    are built (:func:`sweep_points`)."""
    if "=" not in spec:
        raise SweepError(f"--grid expects name=start:stop:count or name=v1,v2,..., got {spec!r}")
    name, _, values = (part.strip() for part in spec.partition("="))
    if name not in Parameters.names():
        raise SweepError(f"--grid {spec!r}: unknown parameter {name!r}; known: {', '.join(Parameters.names())}")
    if not values:
        raise SweepError(f"--grid {spec!r}: no values")
    if ":" in values:
        parts = values.split(":")
        if len(parts) != 3:
            raise SweepError(f"--grid {spec!r}: a linear grid is start:stop:count")
        try:
            start, stop = float(parts[0]), float(parts[1])
            count = int(parts[2])
        except ValueError:
            raise SweepError(f"--grid {spec!r}: start and stop must be numbers and count an integer") from None
        if count < 1:
            raise SweepError(f"--grid {spec!r}: count must be >= 1, got {count}")
        return name, [float(v) for v in np.linspace(start, stop, count)]
    items = [v.strip() for v in values.split(",")]
    if any(not v for v in items):
        raise SweepError(f"--grid {spec!r}: an empty value in the list")
    return name, items


def sweep_points(base: Parameters, grids: Sequence[tuple[str, list[Any]]], assay: str | None = None,
                 design: Sequence[dict[str, Any]] | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """The cartesian product of the grids, or the points of a ``design`` (a list of
    name -> value, e.g. a surrogate's training and validation points, where two
    parameters move together), each point validated (a bad value is an error here,
    before anything runs) for the engulfment or, given, the ``assay``."""
    if design is not None and grids:
        raise SweepError("a sweep runs either grids or a design of points, not both")
    names = [name for name, _ in grids] if design is None else list(_design_names(design))
    if design is None and len(set(names)) != len(names):
        raise SweepError(f"a parameter appears in more than one --grid: {names}")
    unknown = [name for name in names if name not in Parameters.names()]
    if unknown:
        raise SweepError(f"unknown parameter(s) {unknown}; known: {', '.join(Parameters.names())}")
    section = None if assay is None else assay_named(assay).section
    for name in names:
        read = name.split(".")[0]
        if read in ASSAY_SECTIONS and read != section:
            # every point would be the same curve: a silent copy, not a sweep
            runs = "the engulfment" if assay is None else f"the {assay}"
            raise SweepError(f"--grid {name}: this sweep solves {runs}, which does not read [{read}] (the "
                             f"{read} of another assay; --assay NAME sweeps an assay)")  # fmt: skip
    points = (
        [dict(zip(names, combo)) for combo in itertools.product(*(values for _, values in grids))]
        if design is None else [dict(point) for point in design]
    )  # fmt: skip
    for point in points:
        try:
            parameters = base.with_values(point)
            if section is None:
                parameters.check_method()
            else:
                parameters.check_assay(section)
        except (ParameterError, TypeError) as error:
            raise SweepError(f"grid point {point}: {error}") from None
    return points


def _design_names(design: Sequence[dict[str, Any]]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(name for point in design for name in point))


def point_key(parameters: Parameters, follow_path: bool, assay: str | None = None) -> str:
    """A hash of everything that defines a point's result (an engulfment's key unchanged
    by the assays' coming, so that its sweeps resume)."""
    text = parameters.to_toml() + f"\nfollow_path = {bool(follow_path)}\n"
    if assay is not None:
        text += f"assay = {assay}\n"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- one point
def run_point(parameters_dict: dict, grid_values: dict, directory: str, key: str, follow_path: bool,
              assay: str | None = None) -> dict:  # fmt: skip
    """Solve one point (the engulfment, or the ``assay``'s curve) and write it atomically
    to ``directory/<key>``; returns its record.

    Top level (picklable), so that process pools and Dask workers can run it.
    """
    return _solve_point(parameters_dict, grid_values, directory, key, follow_path, assay=assay)[0]


def run_chain(jobs: list[tuple[dict, dict, str, str]]) -> list[dict]:
    """Points that differ only in E_s, in order: the first solved from scratch, each
    next one continued from the previous equilibrium (E_s moved along the load
    factor); a continuation that fails is redone from scratch. Each point is
    written as soon as it is solved."""
    records, warm = [], None
    for parameters_dict, grid_values, directory, key in jobs:
        record, state = _solve_point(parameters_dict, grid_values, directory, key, False, warm)
        if warm is not None and record["status"] != "converged":
            record, state = _solve_point(parameters_dict, grid_values, directory, key, False, None)
        warm = state
        records.append(record)
    return records


def _engulfment_point(params: Parameters, warm, follow_path: bool, partial: Path) -> tuple[str, str, dict, Any]:
    """The engulfment at one point (continued from ``warm``, a neighbour's model and state,
    where given), saved, with its path where asked: status, reason, quantities, and the
    state a chain continues from."""
    if params.method == "segregated":
        result = run_segregated(params)
    elif warm is not None:
        result = _continued(params, *warm)
    else:
        result = run_full_engulfment(params)
    converged, state = result.converged, None
    if converged:
        result.save(partial, fields=True, figure=False)
        if params.method == "coupled":
            state = (result.model, result.solve.x)
    quantities = dict(result.quantities) if converged else {}
    # an instability, or a nucleus grown longer than the tube, is the model's answer for
    # that cell, not a failure of the solve: its kind is the point's status
    stop = None if converged else result.instability
    status = "converged" if converged else (stop.kind.value if stop is not None else "failed")
    if converged and follow_path:
        path = run_engulfment_path(params)
        path.save(partial / "path", fields=False)
        quantities.update({k: path.summary.get(k) for k in PATH_SUMMARY})
        quantities["path_completed"] = path.completed
        quantities["path_stop_reason"] = path.stop_reason
    return status, "" if converged else result.message, quantities, state


def _assay_point(params: Parameters, assay: str, partial: Path) -> tuple[str, str, dict]:
    """An assay's curve at one point, saved: its status
    (:attr:`~nucdeform.orchestration.assay_curves.AssayCurve.status`), the reason it
    stopped short and its summary."""
    curve = assay_named(assay).run(params)
    if curve.converged:
        curve.save(partial, figure=False)
    return curve.status, "" if curve.completed else curve.message, dict(curve.quantities)


def _solve_point(parameters_dict, grid_values, directory, key, follow_path, warm=None, assay=None):
    points = Path(directory)
    final = points / key
    partial = points / f".{key}.partial-{os.getpid()}"
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    start = time.perf_counter()
    params = Parameters.from_dict(parameters_dict)
    record: dict[str, Any] = {
        "key": key,
        "grid": grid_values,
        "parameters": parameters_dict,
        "warm_started": warm is not None,
    }
    if assay is not None:
        record["assay"] = assay
    state = None
    try:
        if assay is not None:
            status, reason, quantities = _assay_point(params, assay, partial)
        else:
            status, reason, quantities, state = _engulfment_point(params, warm, follow_path, partial)
    except Exception as error:  # a point that raises is recorded as failed, with its reason
        status, reason, quantities, state = "failed", f"{type(error).__name__}: {error}", {}, None
        record["traceback"] = traceback.format_exc()
    record.update(
        {
            "status": status,
            "reason": reason,
            "wall_time_s": round(time.perf_counter() - start, 3),
            "quantities": {k: finite_or_none(v) for k, v in quantities.items()},
        }
    )
    write_json(partial / "point.json", record)
    if final.exists():  # finished meanwhile elsewhere (a retried task): keep the first
        shutil.rmtree(partial, ignore_errors=True)
    else:
        os.replace(partial, final)
    return record, state


def _continued(params: Parameters, model, x):
    return engulfment_result(params, model, continue_full_engulfment(model, x, params))


def _finished(points: Path) -> dict[str, dict]:
    out = {}
    if not points.exists():
        return out
    for folder in points.iterdir():
        if folder.name.startswith("."):
            continue
        file = folder / "point.json"
        if file.exists():
            try:
                out[folder.name] = read_json(file, "sweep point")
            except ResultFileError:
                continue  # cannot happen with the rename, but never trust a file blindly
    return out


# --------------------------------------------------------------------------- the sweep
@dataclass
class SweepSummary:
    """A sweep's outcome: its points (``total``; ``done`` in this run, ``skipped`` as
    finished before, ``failed``, and those ``stopped`` by an instability or a nucleus
    longer than the tube, by status), its table (``rows``, ``table``: sweep.csv), its
    folder and base ``parameters`` (the result protocol: :mod:`.protocol`)."""

    total: int
    done: int = 0
    skipped: int = 0
    failed: int = 0
    wall_time_s: float = 0.0
    table: Path | None = None
    rows: list[dict] = field(default_factory=list)
    # points whose answer is an instability or a nucleus longer than the tube, by status
    stopped: dict[str, int] = field(default_factory=dict)
    directory: Path | None = None
    parameters: Parameters | None = None
    grid_names: tuple[str, ...] = ()
    # the assay each point ran (None: the engulfment)
    assay: str | None = None

    @property
    def converged(self) -> bool:
        """Every point has an answer: converged, or stopped by the model (an instability, a
        nucleus longer than the tube); a failed point (a numerical failure, a crash) is none."""
        statuses = [row["status"] for row in self.rows]
        return len(statuses) == self.total and "failed" not in statuses

    @property
    def message(self) -> str:
        return self.line()

    @property
    def events(self) -> tuple:
        return ()  # each point's events are in its own folder (points/KEY/result.json)

    @property
    def quantities(self) -> Quantities:
        return Quantities()  # its numbers are its table, one row per point

    def to_dataframe(self):
        """sweep.csv's table: one row per finished point."""
        return data_frame(self.rows)

    def plot(self, ax=None):
        """c/a (an assay's headline number) against the first grid's parameter, over the
        converged points."""
        converged = [row for row in self.rows if row["status"] == "converged"]
        y = "aspect_ratio" if self.assay is None else assay_named(self.assay).headline
        return curve_figure(converged, self.grid_names[0], (y,), ax=ax, title=self.line())

    def save(self, directory: str | Path) -> Path:
        """The sweep's folder (sweep.json, sweep.csv, its points) copied, atomically."""
        if self.directory is None:
            raise ResultFileError("this sweep has no folder to save from", Path("."))
        return copy_folder(self.directory, directory)

    @classmethod
    def load(cls, directory: str | Path) -> "SweepSummary":
        """A sweep's folder read back: its description and every finished point."""
        directory = Path(directory)
        held = read_json(directory / "sweep.json", "sweep description")
        with record_fields(directory / "sweep.json"):
            grid_names = tuple(grid["name"] for grid in held["grids"])
            if "design" in held:
                grid_names = _design_names(held["design"])
            keys = list(held["keys"])
            parameters = Parameters.from_dict(held["base_parameters"])
            assay = held.get("assay")
        rows = collect_rows(directory, grid_names, keys)
        stopped: dict[str, int] = {}
        for row in rows:
            if row["status"] not in ("converged", "failed"):
                stopped[row["status"]] = stopped.get(row["status"], 0) + 1
        failed = sum(row["status"] == "failed" for row in rows)
        table = directory / "sweep.csv"
        return cls(len(keys), 0, len(rows), failed, 0.0, table if table.exists() else None, rows, stopped,
                   directory, parameters, grid_names, assay)  # fmt: skip

    def line(self) -> str:
        stopped = "".join(f", {n} {status}" for status, n in sorted(self.stopped.items()))
        return (
            f"{self.total} points: {self.done} run, {self.skipped} already finished (skipped), "
            f"{self.failed} failed{stopped}; {self.wall_time_s:.1f} s"
        )


def collect_rows(directory: Path, grid_names: Sequence[str], keys: Sequence[str] | None = None) -> list[dict]:
    """One row per finished point (in ``keys`` order when given)."""
    finished = _finished(Path(directory) / "points")
    keys = list(finished) if keys is None else [k for k in keys if k in finished]
    rows = []
    for key in keys:
        record = finished[key]
        row = {name: record["grid"].get(name) for name in grid_names}
        row.update(
            {"key": key, "status": record["status"], "reason": record["reason"], "wall_time_s": record["wall_time_s"]}
        )
        if "assay" in record:  # an assay's summary (its numbers are all the point reports)
            row.update(record["quantities"])
        else:
            row.update({k: record["quantities"].get(k) for k in SWEEP_COLUMNS})
        for k in PATH_SUMMARY + ("path_completed", "path_stop_reason"):
            if k in record["quantities"]:
                row[k] = record["quantities"][k]
        rows.append(row)
    return rows


def _write_table(directory: Path, rows: list[dict]) -> Path:
    table = directory / "sweep.csv"
    columns = list(dict.fromkeys(k for row in rows for k in row))
    temporary = directory / ".sweep.csv.partial"
    with open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
    os.replace(temporary, table)
    try:
        import pandas  # noqa: F401

        frame = pandas.DataFrame(rows, columns=columns)
        frame.to_parquet(directory / "sweep.parquet")
    except Exception:  # pandas or pyarrow missing: CSV only
        pass
    return table


def run_sweep(
    base: Parameters,
    grids: Sequence[tuple[str, list[Any]]],
    directory: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    follow_path: bool = False,
    retry_failed: bool = False,
    on_point: Callable[[dict, int, int], None] | None = None,
    executor: Executor | None = None,
    warm_start: bool = False,
    overwrite: bool = False,
    assay: str | None = None,
    design: Sequence[dict[str, Any]] | None = None,
) -> SweepSummary:
    """Run (or resume) a sweep; see the module docstring. ``assay``: each point runs that
    assay's curve (``indentation``, ``aspiration``, ``transit``) instead of the engulfment.
    ``design``: these points (name -> value each) instead of the grids' product.
    A folder that holds another sweep (other grids, base parameters, path setting or
    assay) is refused, naming the difference, unless ``overwrite``: then that sweep's
    points and tables are removed first."""
    if assay is not None and follow_path:
        raise SweepError("--path follows the engulfment path; an assay's sweep runs its curve at each point")
    start = time.perf_counter()
    directory = Path(directory)
    points_dir = directory / "points"
    jobs = [(point, base.with_values(point)) for point in sweep_points(base, grids, assay, design)]
    jobs = [(point, params, point_key(params, follow_path, assay)) for point, params in jobs]
    keys = [key for _, _, key in jobs]
    if len(set(keys)) != len(keys):
        raise SweepError("two grid points have the same full parameters (a grid repeats a value)")
    check_workers(workers)
    description = {
        "grids": [{"name": n, "values": v} for n, v in grids],
        "base_parameters": base.to_json_dict(),
        "follow_path": follow_path,
        "keys": keys,
    }
    if assay is not None:
        description["assay"] = assay
    if design is not None:
        description["design"] = [dict(point) for point in design]
    check_output_folder(directory)
    _claim_folder(directory, description, overwrite)
    points_dir.mkdir(parents=True, exist_ok=True)
    for stale in points_dir.glob(".*.partial-*"):  # left by a killed run: redone below
        shutil.rmtree(stale, ignore_errors=True)
    grid_names = tuple(name for name, _ in grids) if design is None else _design_names(design)
    summary = SweepSummary(total=len(jobs), directory=directory, parameters=base, grid_names=grid_names,
                           assay=assay)  # fmt: skip
    todo = _points_to_run(jobs, _finished(points_dir), points_dir, retry_failed, summary)
    write_record(directory / "sweep.json", base, description)

    def account(record: dict) -> None:
        summary.done += 1
        if record["status"] == "failed":
            summary.failed += 1
        elif record["status"] != "converged":
            summary.stopped[record["status"]] = summary.stopped.get(record["status"], 0) + 1
        if on_point is not None:
            on_point(record, summary.done, len(todo))

    chained = warm_start and base.method == "coupled" and not follow_path and assay is None
    tasks = _chained_tasks(todo, points_dir) if chained else [
        (run_point, (params.to_json_dict(), point, str(points_dir), key, follow_path, assay))
        for point, params, key in todo
    ]  # fmt: skip
    if tasks:
        _execute(tasks, account, workers, scheduler, executor)
    summary.rows = collect_rows(directory, grid_names, keys)
    summary.table = _write_table(directory, summary.rows)
    summary.wall_time_s = time.perf_counter() - start
    return summary


def _points_to_run(jobs: list[tuple], finished: dict, points_dir: Path, retry_failed: bool,
                   summary: SweepSummary) -> list[tuple]:  # fmt: skip
    """The jobs still to run: those without a finished point, and with ``retry_failed`` the
    failed ones (their folders removed); the others are counted as skipped."""
    todo = []
    for point, params, key in jobs:
        record = finished.get(key)
        if record is not None and (record["status"] == "converged" or not retry_failed):
            summary.skipped += 1
            continue
        if record is not None:
            shutil.rmtree(points_dir / key, ignore_errors=True)
        todo.append((point, params, key))
    return todo


def _chained_tasks(todo: list[tuple], points_dir: Path) -> list[tuple]:
    """Warm-started chains along E_s: the points that differ only in E_s, in increasing E_s,
    one task each."""
    chains: dict[str, list] = {}
    for point, params, key in todo:
        rest = params.with_values({"nucleus.youngs_modulus_kPa": 1.0})
        chains.setdefault(rest.to_toml(), []).append((params.nucleus.youngs_modulus_kPa, point, params, key))
    return [
        (run_chain, ([(p.to_json_dict(), point, str(points_dir), key)
                      for _, point, p, key in sorted(chain, key=lambda item: item[0])],))
        for chain in chains.values()
    ]  # fmt: skip


def _execute(tasks: list[tuple], account: Callable[[dict], None], workers: int | None, scheduler: str | None,
             executor: Executor | None) -> None:  # fmt: skip
    """The tasks on the given executor, a Dask scheduler, serially (one worker) or on a
    process pool whose workers exit with the sweep (:func:`_exit_with_parent`)."""
    if executor is not None:
        _run_on(executor, tasks, account)
    elif scheduler:
        from distributed import Client

        with Client(scheduler) as client:
            _run_on(client.get_executor(pure=False), tasks, account)
    elif (workers or os.cpu_count() or 1) <= 1:
        for function, args in tasks:
            _account_all(function(*args), account)
    else:
        pool = ProcessPoolExecutor(max_workers=workers or os.cpu_count(), initializer=_exit_with_parent,
                                   initargs=(os.getpid(),), mp_context=pool_context())  # fmt: skip
        with pool:
            _run_on(pool, tasks, account)


def pool_context():
    """The process pool's start method: fork (the workers start at once), unless JAX is
    loaded in this process (a population fit earlier in the session). JAX runs threads, and
    a fork copies their locks held, which can deadlock the workers. Then they start from a
    fresh server process instead (forkserver), each importing nucdeform anew (~1 s)."""
    return multiprocessing.get_context("forkserver" if "jax" in sys.modules else None)


def check_workers(workers: Any, name: str = "workers") -> None:
    """Refuse a number of local worker processes that is not an integer >= 1 (None: every core)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(
            f"{name} = {workers!r} is not allowed: it must be an integer >= 1 (leave it out for every core)"
        )


def _claim_folder(directory: Path, description: dict, overwrite: bool) -> None:
    """Refuse a folder that holds a different sweep (unless ``overwrite``: its points and
    tables are removed); the same sweep is resumed."""
    file = directory / "sweep.json"
    if not file.exists():
        return
    held = read_json(file, "sweep description")

    def same(key: str) -> bool:
        if not isinstance(held, dict):
            return False
        if key == "base_parameters":  # as parameters: a setting added since, at its default, is no difference
            try:
                return Parameters.from_dict(held.get(key) or {}) == Parameters.from_dict(description[key])
            except ParameterError:
                return False
        return held.get(key) == json.loads(json.dumps(description.get(key)))

    differences = [
        what
        for what, key in (
            ("the grids", "grids"),
            ("the base parameters", "base_parameters"),
            ("the engulfment path (--path)", "follow_path"),
            ("the assay (--assay)", "assay"),
            ("the design's points", "design"),
        )  # fmt: skip
        if not same(key)
    ]
    if not differences:
        return
    if not overwrite:
        detail = ""
        if isinstance(held, dict) and "grids" in differences[0]:
            old = "; ".join(f"{g['name']} = {g['values']}" for g in held.get("grids", []) if isinstance(g, dict))
            new = "; ".join(f"{g['name']} = {g['values']}" for g in description["grids"])
            detail = f" (it holds {old}; this run asks for {new})"
        elif isinstance(held, dict) and "base" in differences[0]:
            base = Parameters.from_dict(held["base_parameters"])
            asked = Parameters.from_dict(description["base_parameters"])
            changed = [n for n in Parameters.names() if base.get(n) != asked.get(n)]
            detail = " (" + ", ".join(f"{n}: {base.get(n)!r} there, {asked.get(n)!r} here" for n in changed) + ")"
        raise SweepError(
            f"{directory} holds a different sweep: {', '.join(differences)} differ{detail}. Choose another --out, "
            "rerun the same sweep to resume it, or give --overwrite to replace it"
        )
    log.warning("--overwrite: removing the sweep in %s (%s differ)", directory, ", ".join(differences))
    shutil.rmtree(directory / "points", ignore_errors=True)
    for name in ("sweep.csv", "sweep.parquet", "sweep.json"):
        (directory / name).unlink(missing_ok=True)


def _exit_with_parent(parent_pid: int) -> None:
    """A pool worker's initializer: the worker exits as soon as the sweep that started it
    is gone (killed, even by SIGKILL, which runs no clean-up of the parent's), so that no
    worker goes on writing into a folder a rerun may already be using. A thread polls the
    parent's pid twice a second; os._exit ends the worker at once, whatever it runs. A
    worker started by a forkserver (:func:`pool_context`) has the server as its parent, so
    the sweep's own pid is watched too."""
    first = os.getppid()

    def watch() -> None:
        while True:
            if os.getppid() != first or not _alive(parent_pid):
                os._exit(1)
            time.sleep(0.5)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _account_all(result, account: Callable[[dict], None]) -> None:
    for record in result if isinstance(result, list) else [result]:
        account(record)


def _run_on(executor: Executor, tasks: list[tuple], account: Callable[[dict], None]) -> None:
    futures = [executor.submit(function, *args) for function, args in tasks]
    for future in as_completed(futures):
        _account_all(future.result(), account)
