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
from ..validation import ComputationError, InputFileError, ParameterError
from .assays import ASSAYS_BY_NAME
from .fitting import chi2 as observation_chi2
from .fitting import direct_model
from .protocol import copy_folder, data_frame, record_fields

__all__ = ["ASSAYS", "FITTABLE", "JOINT_DATA", "AssayData", "AssayFit", "JointFit", "read_assay_data", "fit_assay",
           "fit_joint", "check_fittable"]  # fmt: skip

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


# the settings a fit of an assay's curve may take (``--fit NAME``): the quantity its value
# is reported as, and how it is searched (log: over [min_kPa, max_kPa]; linear: over its range)
FITTABLE = {
    "nucleus.youngs_modulus_kPa": ("youngs_modulus_kPa", "log"),
    "nucleus.core_youngs_modulus_kPa": ("core_youngs_modulus_kPa", "log"),
    "nucleus.interior_bulk_modulus_kPa": ("interior_bulk_modulus_kPa", "log"),
    "nucleus.poisson_ratio": ("poisson_ratio", "linear"),
}
# nu_s is searched over this range: the compressible range short of the incompressible limit
# that the shell's neo-Hookean law approaches only with a stiffening bulk modulus
POISSON_SEARCH = (0.0, 0.49)
DEFAULT_FIT = "nucleus.youngs_modulus_kPa"


def check_fittable(parameters: Parameters, parameter: str) -> None:
    """Refuse, by name, a setting an assay's fit cannot take, or one the cell does not read
    (a core's modulus without a solid interior, a fluid's bulk modulus without a
    compressible fluid)."""
    if parameter not in FITTABLE:
        raise ParameterError(f"--fit {parameter!r}: an assay's curve fits one of {tuple(FITTABLE)}")
    interior = parameters.nucleus.interior
    if parameter == "nucleus.core_youngs_modulus_kPa" and interior != "solid":
        raise ParameterError(f"--fit {parameter}: the nucleus's interior is {interior!r}; a core's modulus is fitted "
                             "with --set nucleus.interior=solid")  # fmt: skip
    if parameter == "nucleus.interior_bulk_modulus_kPa" and (
        interior != "fluid" or math.isinf(parameters.nucleus.interior_bulk_modulus_kPa)
    ):
        raise ParameterError(f"--fit {parameter}: a fluid's bulk modulus is fitted with --set nucleus.interior=fluid "
                             "and a finite nucleus.interior_bulk_modulus_kPa (its starting value)")  # fmt: skip


@dataclass
class AssayFit(_FitResult):
    """A setting (``parameter``, by default E_s) fitted to an assay's curve: its value, its
    interval (None without sds), chi2, the residuals at the data's points and the model's
    curve at the fit. The cell's other settings are ``parameters``' (E_s among them when
    another is fitted)."""

    assay: str
    parameter: str
    value: float
    interval: tuple[float, float] | None
    chi2: float
    residuals: list[float]
    data: dict
    model: dict
    message: str
    parameters: Parameters
    trials: list[dict] = field(default_factory=list)
    directory: Path | None = field(default=None, repr=False, compare=False)

    @property
    def youngs_modulus_kPa(self) -> float:
        """E_s: the fitted one, or the cell's where another setting was fitted."""
        return self.value if self.parameter == DEFAULT_FIT else self.parameters.nucleus.youngs_modulus_kPa

    @property
    def interval_kPa(self) -> tuple[float, float] | None:
        """E_s's interval (None where E_s was not fitted, or without sds)."""
        return self.interval if self.parameter == DEFAULT_FIT else None

    @property
    def quantities(self) -> Quantities:
        return Quantities({FITTABLE[self.parameter][0]: self.value})

    def to_dataframe(self):
        """The data with the model at the fit and the residuals."""
        x_name, y_name, _ = ASSAYS[self.assay]
        rows = [{x_name: x, y_name: y, "model": m, "residual": r}
                for x, y, m, r in zip(self.data["x"], self.data["y"], self.data["model"], self.residuals)]  # fmt: skip
        return data_frame(rows)

    def plot(self, ax=None):
        """The data (with their sds) against the model's curve at the fit."""
        x_name, y_name, _ = ASSAYS[self.assay]
        label = f"model, {self.parameter} = {self.value:.3g}"
        return data_and_model_figure(self.data, self.model, x_name, y_name, label, ax=ax, title=self.message[:80])

    def to_dict(self) -> dict:
        interval = None if self.interval is None else list(self.interval)
        return {"assay": self.assay, "parameter": self.parameter, "value": self.value, "interval": interval,
                "youngs_modulus_kPa": self.youngs_modulus_kPa,
                "interval_kPa": None if self.interval_kPa is None else list(self.interval_kPa), "chi2": self.chi2,
                "residuals": self.residuals, "data": self.data, "model": self.model, "message": self.message,
                "trials": self.trials}  # fmt: skip

    @classmethod
    def load(cls, directory: str | Path) -> "AssayFit":
        directory, data = cls._read(directory)
        with record_fields(directory / "fit.json"):
            # a fit.json of E_s alone (before --fit) has no parameter, value or interval
            parameter = data.get("parameter", DEFAULT_FIT)
            value = data.get("value", data["youngs_modulus_kPa"])
            interval = data.get("interval", data["interval_kPa"])
            return cls(data["assay"], parameter, float(value), None if interval is None else tuple(interval),
                       float(data["chi2"]), list(data["residuals"]), data["data"], data["model"], data["message"],
                       Parameters.from_dict(data["parameters"]), list(data.get("trials", [])), directory)  # fmt: skip


def fit_assay(parameters: Parameters, data: AssayData, min_kPa: float = 10.0, max_kPa: float = 200.0,
              parameter: str = DEFAULT_FIT) -> AssayFit:  # fmt: skip
    """Fit ``parameter`` (E_s by default; :data:`FITTABLE`) to the measured curve (module
    docstring): a modulus over log [min_kPa, max_kPa], nu_s over :data:`POISSON_SEARCH`."""
    check_fittable(parameters, parameter)
    if not 0 < min_kPa < max_kPa:
        raise InputFileError(f"the search range {min_kPa!r}-{max_kPa!r} kPa must be 0 < min < max")
    weights = np.ones_like(data.y) if data.sd is None else 1.0 / data.sd
    trials: list[dict] = []
    logarithmic = FITTABLE[parameter][1] == "log"
    value_of = math.exp if logarithmic else float

    def chi2(searched: float) -> float:
        value = value_of(searched)
        x, y, curve = model_curve(parameters.with_values({parameter: value}), data)
        if x is None:
            trials.append({"value": value, "chi2": None, "message": curve.message})
            return math.inf
        misfit = float(np.sum(((data.y - CubicSpline(x, y)(data.x)) * weights) ** 2))
        trials.append({"value": value, "chi2": misfit})
        return misfit

    low, high = (math.log(min_kPa), math.log(max_kPa)) if logarithmic else POISSON_SEARCH
    best, best_chi2, interval = _minimise(chi2, low, high, value_of)
    where = f"{min_kPa:g}-{max_kPa:g} kPa" if logarithmic else f"{low:g}-{high:g}"
    if not math.isfinite(best_chi2):
        raise ComputationError(f"no {parameter} in {where} gives a {data.assay} curve over the data's range: "
                               f"{trials[-1]['message']}")  # fmt: skip
    at_edge = _at_edge(best, low, high)
    if data.sd is None:
        interval = None  # unweighted: chi2's unit rise means nothing
    value = value_of(best)
    x, y, curve = model_curve(parameters.with_values({parameter: value}), data)
    model_at_data = CubicSpline(x, y)(data.x)
    message = (f"{parameter} = {value:.4g} fitted to {len(data.x)} points of a {data.assay} curve"
               + (f", at the edge of the search range {where}: widen it" if at_edge else ""))  # fmt: skip
    record = {"x": data.x.tolist(), "y": data.y.tolist(), "model": model_at_data.tolist(), "source": data.source}
    if data.sd is not None:
        record["sd"] = data.sd.tolist()
    return AssayFit(data.assay, parameter, value, interval, best_chi2, (data.y - model_at_data).tolist(), record,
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


def _at_edge(searched: float, low: float, high: float) -> bool:
    """The fit sits on an end of its search range (log E_s, or nu_s, within EDGE of it)."""
    return min(searched - low, high - searched) < EDGE


Interval = tuple[float, float] | None


def _minimise(
    misfit, low: float, high: float, value_of: Callable[[float], float] = math.exp
) -> tuple[float, float, Interval]:
    """The searched variable (log E_s) of the least chi2 in [low, high], that chi2, and the
    interval (``value_of`` it: kPa) where it rises by 1 (None at an edge of the range)."""
    found = minimize_scalar(lambda v: min(misfit(v), 1e300), bounds=(low, high), method="bounded",
                            options={"xatol": 1e-4})  # fmt: skip
    best = float(found.x)
    least = misfit(best)
    if not math.isfinite(least) or _at_edge(best, low, high):
        return best, least, None
    edges = []
    for end in (low, high):
        rise = lambda v: min(misfit(v), 1e300) - least - 1.0  # noqa: E731
        edges.append(value_of(brentq(rise, best, end, xtol=1e-4)) if rise(end) > 0 else math.nan)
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
