"""A kinetics run: the push-in path (computed, or read from a path folder), the time
course under the chosen law, the minimal filament density, and the files."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.figures import kinetics_figure, kinetics_fit_figure, save_figure
from ..io.files import staged_folder
from ..io.result_files import read_result_folder, write_record, write_result_files
from ..kinetics.fit import KineticsFit, aspect_ratio_course, fit_movie
from ..kinetics.laws import ForceVelocity
from ..kinetics.trajectory import ForceProfile, Trajectory, minimal_filament_density, trajectory
from ..model.parameters import Parameters
from ..model.quantities import KINETICS_COLUMNS, QUANTITIES, Quantities
from ..validation import ComputationError, InputFileError, ParameterError, ResultFileError
from .path import EngulfmentPath, run_engulfment_path
from .protocol import data_frame
from .results import SavedKinetics

__all__ = [
    "KineticsResult",
    "MovieFit",
    "fit_to_movie",
    "read_movie_track",
    "profile_from_path",
    "profile_from_folder",
    "fixed_by_path",
    "run_kinetics",
]


def profile_from_path(path: EngulfmentPath) -> ForceProfile:
    """The force profile of a computed push-in path."""
    snaps = [snap.to_dict() for snap in path.snaps]
    return ForceProfile.from_path_record(path.rows(), snaps, path.direction, path.parameters.actin.base_area_um2)


PROFILE_COLUMNS = ("z_nuc_um", "direct_force_nN", "equatorial_semiaxis_um", "polar_semiaxis_um")


def profile_from_folder(directory: str | Path) -> tuple[ForceProfile, Parameters]:
    """The force profile and the parameters of a path folder (``nucdeform path --out``),
    checked: a push-in path's result.json with at least two positions of finite numbers."""
    directory = Path(directory)
    file = directory / "result.json"
    hint = "it takes a folder written by nucdeform path --set path.direction=push_in --out DIR"
    data = read_result_folder(directory, "engulfment_path", "--path-from", hint)
    rows = data["path"]
    if len(rows) < 2:
        raise ResultFileError(f"{file}: the path has {len(rows)} position(s); the kinetics needs at least two", file)
    for k, row in enumerate(rows):
        for column in PROFILE_COLUMNS:
            value = row.get(column) if isinstance(row, dict) else None
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ResultFileError(f"{file}: position {k} has {column} = {value!r}, not a finite number", file)
    if data.get("direction") != "push_in":
        raise ResultFileError(
            f"--path-from {directory} is a {data.get('direction')!r} path: the kinetics follows a push-in path "
            "(nucdeform path --set path.direction=push_in); the branches of the two directions differ at their "
            "snaps",
            file,
        )
    parameters = Parameters.from_dict(data["parameters"])
    profile = ForceProfile.from_path_record(
        rows, data.get("snaps", []), data["direction"], parameters.actin.base_area_um2
    )
    return profile, parameters


def fixed_by_path(parameters: Parameters, path_parameters: Parameters) -> list[str]:
    """The parameters (outside [kinetics]) in which ``parameters`` differ from those of the
    path they would read: the cell, its mesh and the path are fixed by the path."""
    return [
        name
        for name in Parameters.names()
        if not name.startswith("kinetics.") and parameters.get(name) != path_parameters.get(name)
    ]


@dataclass
class MovieFit:
    """v0 and rho_a (:class:`~nucdeform.kinetics.fit.KineticsFit`) fitted to one track of a
    movie's c/a(t), with the fitted law's c/a on a fine grid of the movie's times."""

    track: str
    movie: str
    times_s: list[float]
    aspect_ratios: list[float]
    fit: KineticsFit
    curve_times_s: np.ndarray
    curve_aspect_ratios: np.ndarray

    def to_dict(self) -> dict:
        return {"track": self.track, "movie": self.movie, **self.fit.to_dict()}


@dataclass
class KineticsResult:
    """The time course of one cell under ``parameters.kinetics``, with the minimal
    filament density that engulfs within ``kinetics.observation_time_s``."""

    parameters: Parameters
    profile: ForceProfile
    course: Trajectory
    minimal_density_per_nm2: float | None
    source: str
    path_summary: dict = field(default_factory=dict)
    movie_fit: MovieFit | None = None  # set by fit_to_movie: written as fit.json and fit.png

    @property
    def converged(self) -> bool:
        return True  # a time course integrated along converged positions; a failure raises

    @property
    def message(self) -> str:
        course = self.course
        if course.stalled:
            return f"stalled at z = {course.stall_position_um:.3f} um: the load reaches the layer's stall force"
        return f"fully engulfed at t = {course.time_to_full_engulfment_s:.4g} s"

    @property
    def events(self) -> tuple:
        """None of its own: the path's snaps are the time course's jumps (``course.jump_times_s``)."""
        return ()

    @property
    def quantities(self) -> Quantities:
        """The run's numbers (time to full engulfment, stall, minimal density, filaments)."""
        record = self.to_dict()
        numbers = {k: v for k, v in record.items() if k in QUANTITIES and not isinstance(v, (bool, list, dict, str))}
        return Quantities({k: math.nan if v is None else float(v) for k, v in numbers.items()})

    def to_dataframe(self):
        """kinetics.csv's table: the time course."""
        return data_frame(self.course.rows(), KINETICS_COLUMNS)

    def plot(self, ax=None):
        """z(t), f(t) and c/a(t) (:func:`~nucdeform.io.figures.kinetics_figure`; ``ax``: three axes)."""
        return kinetics_figure(self.course, ax=ax)

    @staticmethod
    def load(directory: str | Path) -> SavedKinetics:
        """A kinetics run's folder read back (:class:`~nucdeform.orchestration.results.SavedKinetics`)."""
        return SavedKinetics.load(directory)

    def to_dict(self) -> dict:
        law = self.course.law
        return {
            "scenario": "kinetics",
            "source": self.source,
            "time_to_full_engulfment_s": self.course.time_to_full_engulfment_s,
            "stalled": self.course.stalled,
            "stall_position_um": self.course.stall_position_um,
            "min_filament_density_per_nm2": self.minimal_density_per_nm2,
            "filament_count": law.filaments,
            "ratchet_force_nN": law.ratchet_force_nN if law.law == "ratchet" else None,
            "stall_force_nN": law.stall_force_nN if law.law == "linear" else None,
            "snap_times_s": self.course.jump_times_s,
            "kinetics": self.parameters.to_json_dict()["kinetics"],
            "assumption": "quasi-static: the state at time t is the equilibrium at z(t) along the push-in path",
            **({"path": self.path_summary} if self.path_summary else {}),
        }

    def save(self, directory: str | Path, figure: bool = True) -> Path:
        """kinetics.csv, result.json, parameters.toml and kinetics.png and, with a fit to a
        movie, fit.json and fit.png; written atomically."""
        with staged_folder(directory) as staging:
            self._write(staging, figure)
        return Path(directory)

    def _write(self, directory: Path, figure: bool) -> None:
        with open(directory / "kinetics.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=KINETICS_COLUMNS)
            writer.writeheader()
            for row in self.course.rows():
                writer.writerow({k: f"{row[k]:.10g}" for k in KINETICS_COLUMNS})
        write_result_files(directory, self.parameters, self.to_dict())
        if figure:
            save_figure(kinetics_figure(self.course), directory / "kinetics.png")
        movie = self.movie_fit
        if movie is not None:
            write_record(directory / "fit.json", self.parameters, movie.to_dict())
            if figure:
                curve = kinetics_fit_figure(movie.times_s, movie.aspect_ratios, movie.curve_times_s,
                                            movie.curve_aspect_ratios, title=f"track {movie.track}")  # fmt: skip
                save_figure(curve, directory / "fit.png")


def fit_to_movie(
    result: KineticsResult,
    times_s,
    aspect_ratios,
    track: str = "all",
    movie: str = "",
    fix: str | None = None,
) -> MovieFit:
    """Fit v0 and rho_a (``fix``: "velocity" or "density" holds one at its setting) to a
    measured c/a(t) along ``result``'s push-in path (:func:`~nucdeform.kinetics.fit.fit_movie`),
    attach it to ``result`` (saved with it) and return it."""
    if fix not in (None, "velocity", "density"):
        raise ParameterError(f"fix = {fix!r} is not allowed: it must be None, 'velocity' or 'density'")
    k = result.parameters.kinetics
    times, ratios = np.asarray(times_s, dtype=float), np.asarray(aspect_ratios, dtype=float)
    fitted = fit_movie(result.profile, k, times, ratios, fix_free_velocity=fix == "velocity",
                       fix_filament_density=fix == "density")  # fmt: skip
    best = ForceVelocity.from_settings(
        k,
        result.profile.base_area_um2,
        free_velocity_um_per_s=fitted.free_velocity_um_per_s,
        filament_density_per_nm2=fitted.filament_density_per_nm2,
    )
    dense = np.linspace(times.min(), times.max(), 400)
    curve = aspect_ratio_course(result.profile, best, dense, fitted.contact_time_s)
    result.movie_fit = MovieFit(track, movie, list(times), list(ratios), fitted, dense, curve)
    return result.movie_fit


def run_kinetics(
    parameters: Parameters | None,
    path_from: str | Path | None = None,
    on_point: Callable | None = None,
) -> KineticsResult:
    """The kinetics of ``parameters``' cell: its push-in path (computed with
    ``parameters.path``, direction push_in; or read from ``path_from``), then the time
    course under ``parameters.kinetics``.

    With ``path_from``, the cell, its mesh and the path are the path folder's: ``parameters``
    (None: the folder's own) may differ from them only in [kinetics], and a
    :class:`~nucdeform.validation.ParameterError` names any other difference, so that no
    setting is silently ignored. Build them on the folder's with
    ``profile_from_folder(DIR)[1].with_values({...})``."""
    summary: dict = {}
    if path_from is not None:
        profile, path_parameters = profile_from_folder(path_from)
        if parameters is None:
            parameters = path_parameters
        differ = fixed_by_path(parameters, path_parameters)
        if differ:
            shown = ", ".join(f"{n} = {parameters.get(n)!r} (the path's: {path_parameters.get(n)!r})" for n in differ)
            raise ParameterError(
                f"--path-from {path_from} fixes the cell, its mesh and the path; this run sets {shown}. Only the "
                "[kinetics] settings apply to a path read from a folder: compute the path anew for another cell"
            )
        source = f"path read from {path_from}"
    else:
        parameters = parameters.with_values({"path.direction": "push_in"})
        path = run_engulfment_path(parameters, on_point=on_point)
        if not path.completed:
            raise ComputationError(f"the push-in path did not reach full engulfment: {path.stop_reason}")
        profile = profile_from_path(path)
        source = "push-in path computed for this run"
        summary = dict(path.summary)
    settings = parameters.kinetics
    law = ForceVelocity.from_settings(settings, profile.base_area_um2)
    course = trajectory(profile, law)
    minimal = minimal_filament_density(profile, settings, settings.observation_time_s)
    return KineticsResult(parameters, profile, course, minimal, source, summary)


def read_movie_track(file: str | Path, track: str | None) -> tuple[list[float], list[float], str]:
    """time_s and aspect_ratio of one track of a ``measure nuclei`` table (``track``: its
    track_id; None where the table holds one track), sorted by time, and the track's id.
    Raises :class:`~nucdeform.validation.InputFileError` or
    :class:`~nucdeform.validation.ParameterError` naming the file, column or track."""
    path = Path(file)
    if not path.is_file():
        raise InputFileError(f"--fit-to {file} " + ("is a folder" if path.is_dir() else "does not exist"), path)
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except (UnicodeDecodeError, csv.Error) as error:
        raise InputFileError(f"--fit-to {file} is not a CSV table ({error})", path) from None
    missing = [c for c in ("time_s", "aspect_ratio") if not rows or c not in rows[0]]
    if missing:
        raise InputFileError(
            f"--fit-to {file}: no column {', '.join(missing)} (a table from nucdeform measure nuclei on a time-lapse)",
            path,
        )
    if "track_id" in rows[0]:
        tracks = sorted({r["track_id"] for r in rows})
        if track is None and len(tracks) > 1:
            raise ParameterError(
                f"--fit-to {file} holds {len(tracks)} tracks ({', '.join(tracks)}): choose one with --track"
            )
        track = track if track is not None else tracks[0]
        if track not in tracks:
            raise ParameterError(f"--track {track!r} is not in {file}; its tracks: {', '.join(tracks)}")
        rows = [r for r in rows if r["track_id"] == track]
    try:
        series = sorted((float(r["time_s"]), float(r["aspect_ratio"])) for r in rows)
    except (TypeError, ValueError):
        raise InputFileError(f"--fit-to {file}: time_s and aspect_ratio must be numbers in every row", path) from None
    if not all(math.isfinite(t) and math.isfinite(c) for t, c in series) or len(series) < 3:
        raise InputFileError(f"--fit-to {file}: needs at least 3 rows of finite time_s and aspect_ratio", path)
    return [t for t, _ in series], [c for _, c in series], track or "all"
