"""Fitting the shell's modulus to an assay's measured curve (``nucdeform fit --assay NAME
--data FILE.csv``).

The data are the columns the assay writes: indentation ``depth_um``, ``force_nN`` (and
optionally ``force_sd_nN``); aspiration ``pressure_kPa``, ``aspirated_length_um`` (and
``aspirated_length_sd_um``); transit ``nucleus_position_um``, ``force_nN`` (and
``force_sd_nN``). At each trial E_s the assay's curve is computed over the data's range
(the other settings as given) and interpolated at the data's points; the fit minimises

    chi2(E_s) = sum_i ((y_i - f(x_i; E_s)) / s_i)^2

over log E_s in [min, max] (bounded Brent), s_i the data's standard deviations (1
without them: least squares, and no interval). The interval is where chi2 rises by 1
from its minimum (68 %, one parameter). A trial whose curve does not reach the data's
range (the nucleus drawn in, an instability) is infeasible there and says so.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq, minimize_scalar

from ..io.figures import data_and_model_figure, fits_figure, save_figure
from ..io.files import read_json, staged_folder
from ..io.result_files import write_record
from ..model.parameters import Parameters
from ..model.quantities import Quantities
from ..validation import ComputationError, InputFileError
from .assays import ASSAYS_BY_NAME
from .fitting import chi2 as observation_chi2
from .fitting import direct_model
from .protocol import copy_folder, data_frame, record_fields

__all__ = ["ASSAYS", "JOINT_DATA", "AssayData", "AssayFit", "JointFit", "read_assay_data", "fit_assay", "fit_joint"]

# each assay: its curve's x and y columns and the sd column of measured data
ASSAYS = {name: (assay.x, assay.y, assay.sd) for name, assay in ASSAYS_BY_NAME.items()}
# the model's curve has at least this many points over the data's range
MODEL_POINTS = 10
# a fitted log E_s this close to an end of the search range is at its edge (Brent's xatol
# is 1e-4): the minimum may lie beyond it, and no interval is given
EDGE = 1e-3


@dataclass
class AssayData:
    """A measured curve: x, y and, where given, the sd of y."""

    assay: str
    x: np.ndarray
    y: np.ndarray
    sd: np.ndarray | None
    source: str = ""


def read_assay_data(file: str | Path, assay: str) -> AssayData:
    """The assay's columns from a CSV, checked: at least 2 rows of finite numbers, x
    increasing (and positive for indentation and aspiration), sd > 0 where given."""
    if assay not in ASSAYS:
        raise InputFileError(f"--assay {assay!r}: one of {tuple(ASSAYS)}")
    file = Path(file)
    x_name, y_name, sd_name = ASSAYS[assay]
    try:
        with open(file, newline="") as handle:
            rows = list(csv.DictReader(handle))
    except (OSError, UnicodeDecodeError) as error:
        raise InputFileError(f"--data {file}: cannot be read as a CSV table ({error})") from None
    columns = set(rows[0]) if rows else set()
    missing = [c for c in (x_name, y_name) if c not in columns]
    if missing:
        raise InputFileError(f"--data {file}: a {assay} curve needs the columns {x_name}, {y_name} "
                             f"(optionally {sd_name}); missing {missing}")  # fmt: skip
    if len(rows) < 2:
        raise InputFileError(f"--data {file}: {len(rows)} row(s); a curve needs at least 2")

    def number(row, k, name):
        try:
            value = float(row[name])
        except (TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            raise InputFileError(f"--data {file}: row {k + 1} has {name} = {row[name]!r}, not a finite number")
        return value

    x = np.array([number(r, k, x_name) for k, r in enumerate(rows)])
    y = np.array([number(r, k, y_name) for k, r in enumerate(rows)])
    sd = np.array([number(r, k, sd_name) for k, r in enumerate(rows)]) if sd_name in columns else None
    if np.any(np.diff(x) <= 0):
        raise InputFileError(f"--data {file}: {x_name} must increase from row to row")
    if assay != "transit" and x[0] <= 0:
        raise InputFileError(f"--data {file}: {x_name} must be > 0 (the curve starts from the unloaded state)")
    if sd is not None and np.any(sd <= 0):
        raise InputFileError(f"--data {file}: {sd_name} must be > 0 in every row")
    return AssayData(assay, x, y, sd, str(file))


def _curve_range(parameters: Parameters, data: AssayData) -> Parameters:
    """The parameters whose assay curve covers the data's range: at the data's own points
    where they are equally spaced from the unloaded state (no interpolation), else at
    ``MODEL_POINTS`` or more."""
    n = len(data.x)
    equal = np.allclose(data.x, data.x[0] * np.arange(1, n + 1), rtol=1e-9, atol=0.0)
    points = n if equal else max(MODEL_POINTS, n)
    if data.assay == "indentation":
        return parameters.with_values({"indenter.max_depth_um": float(data.x[-1]), "indenter.points": points})
    if data.assay == "aspiration":
        return parameters.with_values({"pipette.max_pressure_kPa": float(data.x[-1]), "pipette.points": points})
    return parameters


def model_curve(parameters: Parameters, data: AssayData):
    """The assay's curve at ``parameters`` over the data's range: (x, y, the curve), or
    (None, None, curve) where it does not reach the data's last x."""
    curve = ASSAYS_BY_NAME[data.assay].run(_curve_range(parameters, data))
    x_name, y_name, _ = ASSAYS[data.assay]
    if not curve.points:
        return None, None, curve
    x, y = curve.column(x_name), curve.column(y_name)
    if x[-1] < data.x[-1] - 1e-9 or (data.assay == "transit" and x[0] > data.x[0] + 1e-9):
        return None, None, curve
    if data.assay == "aspiration":  # from the unloaded state: its resting length
        x, y = np.concatenate([[0.0], x]), np.concatenate([[curve.resting_length_um], y])
    elif data.assay == "indentation":
        x, y = np.concatenate([[0.0], x]), np.concatenate([[0.0], y])
    return x, y, curve


class _FitResult:
    """What the assays' fits share: the protocol's members (a fit that cannot be made
    raises, so one that exists converged) and their folder, fit.json and fit.png."""

    @property
    def converged(self) -> bool:
        return True  # a fit that cannot be made raises

    @property
    def events(self) -> tuple:
        return ()

    @property
    def quantities(self) -> Quantities:
        return Quantities({"youngs_modulus_kPa": self.youngs_modulus_kPa})

    def save(self, directory: str | Path, figure: bool = True) -> Path:
        """fit.json and fit.png, atomically; a loaded fit is copied unchanged."""
        if self.directory is not None:
            return copy_folder(self.directory, directory)
        with staged_folder(directory) as staging:
            write_record(staging / "fit.json", self.parameters, self.to_dict())
            if figure:
                save_figure(self.plot(), staging / "fit.png")
        return Path(directory)

    @staticmethod
    def _read(directory: str | Path) -> tuple[Path, dict]:
        directory = Path(directory)
        return directory, read_json(directory / "fit.json", "fit record")


@dataclass
class AssayFit(_FitResult):
    """E_s fitted to an assay's curve: the value, its interval (None without sds), chi2,
    the residuals at the data's points and the model's curve at the fit."""

    assay: str
    youngs_modulus_kPa: float
    interval_kPa: tuple[float, float] | None
    chi2: float
    residuals: list[float]
    data: dict
    model: dict
    message: str
    parameters: Parameters
    trials: list[dict] = field(default_factory=list)
    directory: Path | None = field(default=None, repr=False, compare=False)

    def to_dataframe(self):
        """The data with the model at the fit and the residuals."""
        x_name, y_name, _ = ASSAYS[self.assay]
        rows = [{x_name: x, y_name: y, "model": m, "residual": r}
                for x, y, m, r in zip(self.data["x"], self.data["y"], self.data["model"], self.residuals)]  # fmt: skip
        return data_frame(rows)

    def plot(self, ax=None):
        """The data (with their sds) against the model's curve at the fit."""
        x_name, y_name, _ = ASSAYS[self.assay]
        label = f"model, E_s = {self.youngs_modulus_kPa:.3g} kPa"
        return data_and_model_figure(self.data, self.model, x_name, y_name, label, ax=ax, title=self.message[:80])

    def to_dict(self) -> dict:
        return {"assay": self.assay, "youngs_modulus_kPa": self.youngs_modulus_kPa,
                "interval_kPa": None if self.interval_kPa is None else list(self.interval_kPa), "chi2": self.chi2,
                "residuals": self.residuals, "data": self.data, "model": self.model, "message": self.message,
                "trials": self.trials}  # fmt: skip

    @classmethod
    def load(cls, directory: str | Path) -> "AssayFit":
        directory, data = cls._read(directory)
        with record_fields(directory / "fit.json"):
            interval = data["interval_kPa"]
            return cls(data["assay"], float(data["youngs_modulus_kPa"]), None if interval is None else tuple(interval),
                       float(data["chi2"]), list(data["residuals"]), data["data"], data["model"], data["message"],
                       Parameters.from_dict(data["parameters"]), list(data.get("trials", [])), directory)  # fmt: skip


def fit_assay(parameters: Parameters, data: AssayData, min_kPa: float = 10.0, max_kPa: float = 200.0) -> AssayFit:
    """Fit E_s (``nucleus.youngs_modulus_kPa``) to the measured curve (module docstring)."""
    if not 0 < min_kPa < max_kPa:
        raise InputFileError(f"the search range {min_kPa!r}-{max_kPa!r} kPa must be 0 < min < max")
    weights = np.ones_like(data.y) if data.sd is None else 1.0 / data.sd
    trials: list[dict] = []

    def chi2(log_modulus: float) -> float:
        modulus = math.exp(log_modulus)
        x, y, curve = model_curve(parameters.with_values({"nucleus.youngs_modulus_kPa": modulus}), data)
        if x is None:
            trials.append({"youngs_modulus_kPa": modulus, "chi2": None, "message": curve.message})
            return math.inf
        value = float(np.sum(((data.y - CubicSpline(x, y)(data.x)) * weights) ** 2))
        trials.append({"youngs_modulus_kPa": modulus, "chi2": value})
        return value

    low, high = math.log(min_kPa), math.log(max_kPa)
    best, best_chi2, interval = _minimise(chi2, low, high)
    if not math.isfinite(best_chi2):
        raise ComputationError(f"no modulus in {min_kPa:g}-{max_kPa:g} kPa gives a {data.assay} curve over the "
                               f"data's range: {trials[-1]['message']}")  # fmt: skip
    at_edge = _at_edge(best, low, high)
    if data.sd is None:
        interval = None  # unweighted: chi2's unit rise means nothing
    x, y, curve = model_curve(parameters.with_values({"nucleus.youngs_modulus_kPa": math.exp(best)}), data)
    model_at_data = CubicSpline(x, y)(data.x)
    modulus = math.exp(best)
    message = (f"E_s = {modulus:.4g} kPa fitted to {len(data.x)} points of a {data.assay} curve"
               + (", at the edge of the search range: widen it" if at_edge else ""))  # fmt: skip
    record = {"x": data.x.tolist(), "y": data.y.tolist(), "model": model_at_data.tolist(), "source": data.source}
    if data.sd is not None:
        record["sd"] = data.sd.tolist()
    return AssayFit(data.assay, modulus, interval, best_chi2, (data.y - model_at_data).tolist(), record,
                    {"x": x.tolist(), "y": y.tolist()}, message, parameters, trials)  # fmt: skip


# --------------------------------------------------------------------------- joint fits
# the data a joint fit takes, by name: an assay's curve, or the engulfment's c/a
JOINT_DATA = tuple(ASSAYS) + ("engulfment",)


def _misfit(parameters: Parameters, name: str, data) -> Callable[[float], tuple[float, int, str]]:
    """chi2 of one data set against the model at E_s (log): (chi2, points, why not) where
    an assay's curve does not reach the data's range the chi2 is inf."""
    if name == "engulfment":
        model = direct_model(parameters)

        def engulfment(log_modulus: float):
            try:
                quantities = model(math.exp(log_modulus))
            except (ValueError, RuntimeError) as error:
                return math.inf, 1, str(error)
            return observation_chi2(data, quantities), 1 + (data.thickness_nm is not None), ""

        return engulfment

    def curve(log_modulus: float):
        x, y, computed = model_curve(parameters.with_values({"nucleus.youngs_modulus_kPa": math.exp(log_modulus)}),
                                     data)  # fmt: skip
        if x is None:
            return math.inf, len(data.x), computed.message
        return float(np.sum(((data.y - CubicSpline(x, y)(data.x)) / data.sd) ** 2)), len(data.x), ""

    return curve


def _at_edge(log_modulus: float, low: float, high: float) -> bool:
    """The fit sits on an end of its search range (log E_s within EDGE of it)."""
    return min(log_modulus - low, high - log_modulus) < EDGE


def _minimise(misfit, low: float, high: float) -> tuple[float, float, tuple[float, float] | None]:
    """The log E_s of the least chi2 in [low, high], that chi2, and the interval (kPa) where
    it rises by 1 (None at an edge of the range)."""
    found = minimize_scalar(lambda v: min(misfit(v), 1e300), bounds=(low, high), method="bounded",
                            options={"xatol": 1e-4})  # fmt: skip
    best = float(found.x)
    least = misfit(best)
    if not math.isfinite(least) or _at_edge(best, low, high):
        return best, least, None
    edges = []
    for end in (low, high):
        rise = lambda v: min(misfit(v), 1e300) - least - 1.0  # noqa: E731
        edges.append(math.exp(brentq(rise, best, end, xtol=1e-4)) if rise(end) > 0 else math.nan)
    return best, least, tuple(sorted(edges))


@dataclass
class JointFit(_FitResult):
    """One E_s fitted to several data sets at once (assays' curves, the engulfment's c/a),
    with each data set's misfit at it and each one's own best fit beside it: where the
    assays contradict each other, their own fits disagree and their misfits at the joint
    one are large."""

    youngs_modulus_kPa: float
    interval_kPa: tuple[float, float] | None
    chi2: float
    parts: list[dict]
    message: str
    parameters: Parameters
    directory: Path | None = field(default=None, repr=False, compare=False)

    def to_dataframe(self):
        """One row per data set: its points, its chi2 at the joint fit, its own E_s."""
        return data_frame(self.parts)

    def plot(self, ax=None):
        """Each data set's own E_s (with its interval) against the joint one."""
        return fits_figure(self.parts, self.youngs_modulus_kPa, self.interval_kPa, ax=ax, title=self.message[:80])

    def to_dict(self) -> dict:
        return {"joint": True, "youngs_modulus_kPa": self.youngs_modulus_kPa,
                "interval_kPa": None if self.interval_kPa is None else list(self.interval_kPa), "chi2": self.chi2,
                "parts": self.parts, "message": self.message}  # fmt: skip

    @classmethod
    def load(cls, directory: str | Path) -> "JointFit":
        directory, data = cls._read(directory)
        with record_fields(directory / "fit.json"):
            interval = data["interval_kPa"]
            return cls(float(data["youngs_modulus_kPa"]), None if interval is None else tuple(interval),
                       float(data["chi2"]), list(data["parts"]), data["message"],
                       Parameters.from_dict(data["parameters"]), directory)  # fmt: skip


def fit_joint(parameters: Parameters, datasets: list[tuple[str, object]], min_kPa: float = 10.0,
              max_kPa: float = 200.0) -> JointFit:  # fmt: skip
    """One E_s for every data set (``(name, data)``: an assay's :class:`AssayData` with sds,
    or ``("engulfment", Observation)`` with an sd), chi2 summed; and each set's own fit."""
    if not 0 < min_kPa < max_kPa:
        raise InputFileError(f"the search range {min_kPa!r}-{max_kPa!r} kPa must be 0 < min < max")
    if len(datasets) < 2:
        raise InputFileError("a joint fit takes two or more data sets (--data NAME=FILE, repeated)")
    for name, data in datasets:
        if name not in JOINT_DATA:
            raise InputFileError(f"--data {name}=...: the data a joint fit takes are {JOINT_DATA}")
        unweighted = data.aspect_ratio_sd <= 0 if name == "engulfment" else data.sd is None
        if unweighted:
            raise InputFileError(f"--data {name}={getattr(data, 'source', '')}: a joint fit weighs each data set by "
                                 "its standard deviations; give them (force_sd_nN, aspirated_length_sd_um, "
                                 "aspect_ratio_sd)")  # fmt: skip
    misfits = [_misfit(parameters, name, data) for name, data in datasets]
    low, high = math.log(min_kPa), math.log(max_kPa)

    def total(log_modulus: float) -> float:
        return float(sum(m(log_modulus)[0] for m in misfits))

    best, least, interval = _minimise(total, low, high)
    if not math.isfinite(least):
        raise ComputationError(f"no modulus in {min_kPa:g}-{max_kPa:g} kPa fits every data set")
    parts = []
    for (name, data), misfit in zip(datasets, misfits):
        own, own_chi2, own_interval = _minimise(lambda v, m=misfit: m(v)[0], low, high)
        at_joint, points, why = misfit(best)
        parts.append({"data": name, "source": getattr(data, "source", ""), "points": points,
                      "chi2_at_joint": at_joint, "own_youngs_modulus_kPa": math.exp(own), "own_chi2": own_chi2,
                      "own_interval_kPa": None if own_interval is None else list(own_interval)})  # fmt: skip
    modulus = math.exp(best)
    worst = max(parts, key=lambda p: p["chi2_at_joint"] / p["points"])
    message = (f"E_s = {modulus:.4g} kPa fitted jointly to {len(parts)} data sets (chi2 {least:.3g}); the worst "
               f"fitted, {worst['data']}, has chi2 {worst['chi2_at_joint']:.3g} over {worst['points']} points, its "
               f"own fit {worst['own_youngs_modulus_kPa']:.4g} kPa")  # fmt: skip
    return JointFit(modulus, interval, least, parts, message, parameters)
