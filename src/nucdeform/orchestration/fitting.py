"""Fitting the nuclear shell's Young's modulus to observed shapes.

The observation is an aspect ratio c/a (mean and standard deviation), and
optionally the actin wall's thickness at contact (nm). At a fixed Poisson
ratio the model's c/a(E_s) decreases monotonically with E_s (tested over
10-200 kPa), so:

- aspect ratio alone: E_s is the root of c/a(E_s) = observed, and its
  interval the roots at observed +- one standard deviation (the model's c/a
  is exact to solver tolerance; the spread is the observation's);
- aspect ratio and thickness: E_s minimises
  chi2(E_s) = ((c/a - obs)/sd)^2 + ((thickness - obs)/sd)^2, and its
  interval is where chi2 <= min + 1 (a 68 % interval for one parameter).

Model values come from direct solves (coupled: each a continuation in E_s
from the nearest solve already made, :func:`nucdeform.model.engulfment.continue_full_engulfment`;
segregated: :class:`SegregatedDirectModel`, with the parameters' ``method``)
or from a finished sweep's table (``sweep.csv``), interpolated linearly in
log E_s. Per-cell data (a CSV with an ``aspect_ratio`` column and optionally
``thickness_nm``, e.g. from ``nucdeform measure``) are summarised by their
mean and standard deviation.
"""

from __future__ import annotations

import csv
import dataclasses
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..io.figures import curve_figure, likelihood_figure, save_figure
from ..io.files import read_json, staged_folder
from ..io.result_files import write_record
from ..model.analysis import analyse
from ..model.engulfment import continue_full_engulfment, solve_full_engulfment
from ..model.parameters import ParameterError, Parameters
from ..model.quantities import Quantities
from ..model.segregated import SegregatedModel
from ..validation import ComputationError, ParameterTypeError, ResultFileError
from .engulfment import run_segregated
from .protocol import copy_folder, data_frame, record_fields

__all__ = [
    "Observation",
    "DirectModel",
    "SegregatedDirectModel",
    "SweepTable",
    "direct_model",
    "fit_modulus",
    "read_observations",
    "chi2",
    "fit_over_poisson_ratios",
    "FitResult",
    "fit_observation",
    "PoissonRangeFit",
    "fit_poisson_range",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Observation:
    """What was measured: c/a (mean, sd) and optionally the wall thickness (nm)."""

    aspect_ratio: float
    aspect_ratio_sd: float = 0.0
    thickness_nm: float | None = None
    thickness_sd_nm: float | None = None
    cells: int | None = None

    def __post_init__(self) -> None:
        for name in ("aspect_ratio", "aspect_ratio_sd", "thickness_nm", "thickness_sd_nm"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise ParameterTypeError(f"the observed {name} must be a number, got {value!r}")
            if value is not None and not math.isfinite(value):
                label = {"aspect_ratio": "aspect_ratio (c/a)", "aspect_ratio_sd": "aspect_ratio_sd (of c/a)"}
                raise ParameterError(
                    f"the observed {label.get(name, name)} = {value!r} is not allowed: it must be a finite number"
                )
        if not self.aspect_ratio > 1:
            # the tube squeezes the nucleus radially: c/a > 1 at every modulus (-> 1 as E_s -> inf)
            raise ParameterError(
                f"the observed aspect ratio c/a = {self.aspect_ratio!r} is impossible in this model: it must be > 1. "
                "The tube squeezes the nucleus radially, so its polar semiaxis c (along the tube) exceeds its "
                "equatorial semiaxis a at every modulus, and c/a -> 1 only as E_s -> infinity; a value below 1 "
                "usually means the two axes were swapped"
            )
        if self.aspect_ratio_sd < 0:
            raise ParameterError(f"the aspect ratio's standard deviation must be >= 0, got {self.aspect_ratio_sd!r}")
        if self.thickness_nm is not None:
            if not self.thickness_nm > 0 or not (self.thickness_sd_nm or 0) > 0:
                raise ParameterError(
                    "a thickness fit needs thickness_nm > 0 and thickness_sd_nm > 0, got "
                    f"{self.thickness_nm!r} +- {self.thickness_sd_nm!r}"
                )
            if not self.aspect_ratio_sd > 0:
                raise ParameterError("a joint fit with the thickness needs aspect_ratio_sd > 0")


def read_observations(*paths: str | Path) -> Observation:
    """Per-cell measurements from one or more CSVs (``nucdeform measure`` writes them).

    Aspect ratios from the files with an ``aspect_ratio`` column (one row per
    cell), thicknesses from those with a ``width_nm`` column (the layer's width
    fitted through the PSF, ``measure thickness --psf-sigma-um``), else a
    ``thickness_nm`` one (the FWHM; one row per line); a FWHM row flagged
    ``below_diffraction_limit = true`` is not a resolved width and is left out.
    Which column was used is logged. Summarised by mean and sample standard
    deviation."""
    ratios, thickness, skipped = [], [], 0
    for path in map(Path, paths):
        if not path.exists():
            raise ParameterError(f"data file {path} does not exist")
        with open(path, newline="") as handle:
            rows = list(csv.DictReader(handle))
        if not rows or not {"aspect_ratio", "thickness_nm"} & set(rows[0]):
            raise ParameterError(
                f"{path}: expected a CSV with an 'aspect_ratio' column (one row per cell) "
                "and/or a 'thickness_nm' column"
            )
        fitted = "width_nm" in rows[0] and any((r.get("width_nm") or "").strip() for r in rows)
        if "width_nm" in rows[0] or "thickness_nm" in rows[0]:
            log.warning(
                "%s: the thickness from the %s column", path,
                "width_nm (fitted through the PSF)" if fitted else "thickness_nm (the FWHM)",
            )  # fmt: skip
        for number, row in enumerate(rows, start=2):
            try:
                if (row.get("aspect_ratio") or "").strip():
                    ratios.append(float(row["aspect_ratio"]))
                if fitted and (row.get("width_nm") or "").strip():
                    thickness.append(float(row["width_nm"]))
                elif not fitted and (row.get("thickness_nm") or "").strip():
                    if (row.get("below_diffraction_limit") or "").strip().lower() == "true":
                        skipped += 1
                    else:
                        thickness.append(float(row["thickness_nm"]))
            except ValueError as error:
                raise ParameterError(f"{path}, line {number}: {error}") from None
    if skipped:
        log.warning("%d thickness row(s) below the diffraction limit left out", skipped)
    if not ratios:
        raise ParameterError(f"no aspect ratio in {', '.join(map(str, paths))}: a fit needs an 'aspect_ratio' column")
    ratios_array = np.array(ratios)
    sd = float(ratios_array.std(ddof=1)) if len(ratios) > 1 else 0.0
    if len(thickness) > 1:
        return Observation(
            float(ratios_array.mean()), sd, float(np.mean(thickness)), float(np.std(thickness, ddof=1)), len(ratios)
        )
    if thickness:
        log.warning("one thickness measurement has no spread: the fit uses the aspect ratio alone")
    return Observation(float(ratios_array.mean()), sd, cells=len(ratios))


class DirectModel:
    """c/a and the thickness at E_s by direct solves, each continued from the nearest one."""

    def __init__(self, base: Parameters):
        self.base = base
        self.solved: dict[float, dict] = {}
        self._states: dict[float, tuple] = {}

    def __call__(self, modulus_kPa: float) -> dict:
        E = float(modulus_kPa)
        if E in self.solved:
            return self.solved[E]

        params = self.base.with_values({"nucleus.youngs_modulus_kPa": E})
        result = None
        if self._states:
            nearest = min(self._states, key=lambda e: abs(math.log(e / E)))
            model, x = self._states.pop(nearest)
            result = continue_full_engulfment(model, x, params)
            if not result.converged:
                log.info("continuation %g -> %g kPa failed (%s); solving from scratch", nearest, E, result.message)
                result = None
        if result is None:
            model, result = solve_full_engulfment(params)
        if not result.converged:
            raise ComputationError(f"the full-engulfment solve at E_s = {E:g} kPa did not converge: {result.message}")
        q = analyse(model, result)[0]
        self._states[E] = (model, result.x)
        self.solved[E] = q
        return q


class SegregatedDirectModel:
    """c/a and the thickness at E_s by the paper's segregated method; one
    :class:`nucdeform.model.segregated.SegregatedModel` serves every E_s (its shell
    solves scale with E_s, its tube solves do not depend on it)."""

    def __init__(self, base: Parameters):
        self.base = base
        self.model = SegregatedModel(base)
        self.solved: dict[float, dict] = {}

    def __call__(self, modulus_kPa: float) -> dict:
        E = float(modulus_kPa)
        if E not in self.solved:
            result = run_segregated(self.base.with_values({"nucleus.youngs_modulus_kPa": E}), model=self.model)
            if not result.converged:
                raise ComputationError(
                    f"the segregated method at E_s = {E:g} kPa found no equilibrium: {result.equilibrium.message}"
                )
            self.solved[E] = result.quantities
        return self.solved[E]


def direct_model(parameters: Parameters) -> "DirectModel | SegregatedDirectModel":
    """The forward model E_s -> quantities by direct solves, by the parameters' method: the
    one place the fit dispatches on it."""
    return SegregatedDirectModel(parameters) if parameters.method == "segregated" else DirectModel(parameters)


class SweepTable:
    """c/a and the thickness interpolated (linearly in log E_s) from a sweep's table at one nu_s.

    The sweep must hold the cell being fitted: ``poisson_ratio`` among its converged
    points' nu_s (a grid column, or its base parameters' value) and, where
    ``parameters`` is given, every other parameter equal to the sweep's (its grid
    columns aside): otherwise a :class:`~nucdeform.validation.ParameterError` names
    what the sweep holds, so that no answer is relabelled as another cell's."""

    def __init__(self, directory: str | Path, poisson_ratio: float, parameters: Parameters | None = None):
        directory = Path(directory)
        table = directory / "sweep.csv"
        if not table.exists():
            raise ResultFileError(f"{table} does not exist: run `nucdeform sweep --out {directory}` first", table)
        base = self.base_parameters(directory)
        description = read_json(directory / "sweep.json", "sweep description")
        try:
            grid_names = [g["name"] for g in description["grids"]]
        except (KeyError, TypeError) as error:
            raise ResultFileError(f"{directory / 'sweep.json'} is not a sweep's description ({error})") from None
        try:
            with open(table, newline="", encoding="utf-8") as handle:
                rows = [r for r in csv.DictReader(handle) if r.get("status") == "converged"]
        except (UnicodeDecodeError, csv.Error) as error:
            raise ResultFileError(f"{table} is not a sweep's CSV table ({error})", table) from None
        if not rows or "nucleus.youngs_modulus_kPa" not in rows[0]:
            raise ResultFileError(f"{table}: a sweep over nucleus.youngs_modulus_kPa is needed", table)
        if parameters is not None:
            fixed = [n for n in Parameters.names() if n not in grid_names and n != "nucleus.poisson_ratio"]
            differ = [n for n in fixed if base.get(n) != parameters.get(n)]
            if differ:
                shown = ", ".join(f"{n} = {parameters.get(n)!r} (the sweep's: {base.get(n)!r})" for n in differ)
                raise ParameterError(
                    f"the sweep in {directory} was not run for this cell: {shown}. Fit with the sweep's "
                    "parameters, or run a sweep of this cell"
                )
        held = self.poisson_ratios(directory)
        if not any(abs(nu - poisson_ratio) < 1e-9 for nu in held):
            raise ParameterError(
                f"nucleus.poisson_ratio = {poisson_ratio!r} is not in the sweep {directory}: its converged points "
                f"hold nu_s = {', '.join(f'{nu:g}' for nu in held) or 'none'}. Fit at one of those, or sweep "
                "this nu_s (an answer at another nu_s would be relabelled, not computed)"
            )
        if "nucleus.poisson_ratio" in rows[0]:
            rows = [r for r in rows if abs(float(r["nucleus.poisson_ratio"]) - poisson_ratio) < 1e-9]
        if len(rows) < 2:
            raise ResultFileError(f"{table}: fewer than two converged points at nu_s = {poisson_ratio:g}", table)
        rows.sort(key=lambda r: float(r["nucleus.youngs_modulus_kPa"]))
        try:
            self.moduli = np.array([float(r["nucleus.youngs_modulus_kPa"]) for r in rows])
            self.aspect = np.array([float(r["aspect_ratio"]) for r in rows])
            self.thickness = np.array([float(r["actin_thickness_at_contact_nm"]) for r in rows])
        except (KeyError, ValueError) as error:
            raise ResultFileError(f"{table}: a converged row without a number ({error})", table) from None
        if not (np.all(np.isfinite(self.moduli)) and np.all(self.moduli > 0) and np.all(np.isfinite(self.aspect))):
            raise ResultFileError(f"{table}: non-finite E_s or c/a in a converged row", table)

    @staticmethod
    def base_parameters(directory: str | Path) -> Parameters:
        """The parameters the sweep in ``directory`` ran on (its grids aside): what a fit
        from it starts from, its own overrides applied on top."""
        file = Path(directory) / "sweep.json"
        description = read_json(file, "sweep description")
        try:
            return Parameters.from_dict(description["base_parameters"])
        except (KeyError, TypeError, ParameterError) as error:
            raise ResultFileError(f"{file} is not a sweep's description ({error})", file) from None

    @staticmethod
    def poisson_ratios(directory: str | Path) -> list[float]:
        """The distinct nu_s of a sweep's converged points: its grid's, or its base's."""
        directory = Path(directory)
        with open(directory / "sweep.csv", newline="", encoding="utf-8") as handle:
            rows = [r for r in csv.DictReader(handle) if r.get("status") == "converged"]
        if rows and "nucleus.poisson_ratio" in rows[0]:
            return sorted({float(r["nucleus.poisson_ratio"]) for r in rows})
        if not rows:
            return []
        return [SweepTable.base_parameters(directory).nucleus.poisson_ratio]

    @property
    def bounds(self) -> tuple[float, float]:
        return float(self.moduli[0]), float(self.moduli[-1])

    def __call__(self, modulus_kPa: float) -> dict:
        logE = np.log(self.moduli)
        x = math.log(modulus_kPa)
        return {
            "aspect_ratio": float(np.interp(x, logE, self.aspect)),
            "actin_thickness_at_contact_nm": float(np.interp(x, logE, self.thickness)),
        }


def _usable_bounds(model: Callable[[float], dict], low: float, high: float, steps: int = 6) -> tuple[float, float, str]:
    """The range of E_s narrowed, in steps of (high/low)^(1/8) from either end, to where
    the model has a result (the segregated method has none for very soft shells: no
    contact ellipsoid fits in the tube); a note saying so, or "" if it was not narrowed."""
    factor = (high / low) ** (1.0 / 8.0)
    ends, notes = [low, high], []
    for side, sign in ((0, 1.0), (1, -1.0)):
        for attempt in range(steps + 1):
            try:
                model(ends[side])
                break
            except RuntimeError as error:
                if attempt == steps or ends[0] * factor >= ends[1] / factor:
                    raise
                log.info("no model result at E_s = %g kPa (%s); narrowing the range", ends[side], error)
                failed = ends[side]
                ends[side] *= factor**sign
        if ends[side] != (low, high)[side]:
            edge = (low, high)[side]
            notes.append(
                f"no model result at E_s = {edge:.3g}-{failed:.3g} kPa: the range narrowed to "
                + (f"{ends[0]:.3g}-{high:.3g} kPa" if side == 0 else f"{ends[0]:.3g}-{ends[1]:.3g} kPa")
            )
    return ends[0], ends[1], "; ".join(notes)


def fit_modulus(
    observation: Observation,
    model: Callable[[float], dict],
    bounds_kPa: tuple[float, float],
    tolerance_kPa: float = 0.1,
) -> tuple[float, tuple[float, float], str]:
    """E_s (kPa), its interval, and a message; see the module docstring.

    Where the model has no result at an end of ``bounds_kPa`` (a RuntimeError),
    the range is narrowed until it has, and the message says so."""
    low, high, narrowed = _usable_bounds(model, *bounds_kPa)
    suffix = f" ({narrowed})" if narrowed else ""
    ratio = lambda E: model(E)["aspect_ratio"]

    def root(target: float) -> float:
        f = lambda logE: ratio(math.exp(logE)) - target
        a, b = math.log(low), math.log(high)
        fa, fb = f(a), f(b)
        if fa * fb > 0:
            raise ValueError(
                f"the model's c/a over E_s = {low:g}-{high:g} kPa spans {ratio(high):.3f}-"
                f"{ratio(low):.3f} and does not reach {target:.3f}: change the range of E_s"
            )
        return math.exp(brentq(f, a, b, xtol=tolerance_kPa / max(low, 1.0)))

    if observation.thickness_nm is None:
        best = root(observation.aspect_ratio)
        sd = observation.aspect_ratio_sd
        if sd > 0:
            ends = []
            for target in (observation.aspect_ratio + sd, observation.aspect_ratio - sd):
                try:
                    ends.append(root(target))
                except ValueError:
                    ends.append(low if target > ratio(low) else high)
            interval = (min(ends), max(ends))
        else:
            interval = (best, best)
        return best, interval, "root of c/a(E_s) = observed; interval from observed +- sd" + suffix

    def chi2(E):
        q = model(E)
        return ((q["aspect_ratio"] - observation.aspect_ratio) / observation.aspect_ratio_sd) ** 2 + (
            (q["actin_thickness_at_contact_nm"] - observation.thickness_nm) / observation.thickness_sd_nm
        ) ** 2

    grid = np.geomspace(low, high, 7)
    values = [chi2(E) for E in grid]
    k = int(np.argmin(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    found = minimize_scalar(
        lambda logE: chi2(math.exp(logE)),
        bounds=(math.log(lo), math.log(hi)),
        method="bounded",
        options={"xatol": tolerance_kPa / max(lo, 1.0)},
    )
    best, minimum = math.exp(found.x), float(found.fun)
    ends = []
    for edge in (low, high):
        g = lambda logE: chi2(math.exp(logE)) - minimum - 1.0
        if g(math.log(edge)) <= 0:
            ends.append(edge)
        else:
            ends.append(math.exp(brentq(g, math.log(edge), math.log(best), xtol=tolerance_kPa / max(low, 1.0))))
    return (
        best,
        (min(ends), max(ends)),
        (f"minimum of chi2 = {minimum:.3f} (c/a and thickness); interval chi2 <= min + 1" + suffix),
    )


def chi2(observation: Observation, quantities: dict) -> float:
    """The misfit of one model state: c/a (and the thickness, if observed) in standard deviations."""
    value = 0.0
    if observation.aspect_ratio_sd > 0:
        value += ((quantities["aspect_ratio"] - observation.aspect_ratio) / observation.aspect_ratio_sd) ** 2
    if observation.thickness_nm is not None:
        value += (
            (quantities["actin_thickness_at_contact_nm"] - observation.thickness_nm) / observation.thickness_sd_nm
        ) ** 2
    return float(value)


def fit_over_poisson_ratios(
    observation: Observation,
    models: dict[float, Callable[[float], dict]],
    bounds_kPa: tuple[float, float],
    moduli_kPa: np.ndarray,
) -> dict:
    """E_s at each nu_s, the chi2 surface over (E_s, nu_s) on ``moduli_kPa``, and whether
    the data identify nu_s (a profile minimum inside the range, rising by more than 1
    at both ends)."""
    rows = []
    surface = np.zeros((len(models), len(moduli_kPa)))
    for i, (nu, model) in enumerate(sorted(models.items())):
        best, interval, message = fit_modulus(observation, model, bounds_kPa)
        rows.append(
            {
                "poisson_ratio": nu,
                "youngs_modulus_kPa": best,
                "interval_kPa": list(interval),
                "chi2_min": chi2(observation, model(best)),
                "message": message,
            }
        )
        surface[i] = [chi2(observation, model(E)) for E in moduli_kPa]
    profile = np.array([r["chi2_min"] for r in rows])
    k = int(np.argmin(profile))
    identified = 0 < k < len(rows) - 1 and profile[0] > profile[k] + 1 and profile[-1] > profile[k] + 1
    return {
        "rows": rows,
        "best": rows[k],
        "poisson_ratio_identified": bool(identified),
        "surface": {
            "poisson_ratios": [r["poisson_ratio"] for r in rows],
            "youngs_moduli_kPa": list(map(float, moduli_kPa)),
            "chi2": surface.tolist(),
        },
    }


# --------------------------------------------------------------------------- the result
@dataclass
class FitResult:
    """The fitted shell modulus: ``youngs_modulus_kPa`` with its ``interval_kPa`` (where
    chi2 rises by 1; None where the observation has no standard deviation), at
    ``poisson_ratio``, by ``method``, from ``source`` (direct solves or a sweep's table);
    ``model_points``: E_s (kPa) -> the quantities solved on the way.

    Examples
    --------
    >>> f = fit_observation(Observation(2.0, 0.2), Parameters().with_values({"mesh.size_um": 0.6}))  # doctest: +SKIP
    >>> f"{f.youngs_modulus_kPa:.0f} kPa ({f.interval_kPa[0]:.0f}-{f.interval_kPa[1]:.0f})"  # doctest: +SKIP
    '56 kPa (43-77)'
    """

    youngs_modulus_kPa: float
    interval_kPa: tuple[float, float] | None
    poisson_ratio: float
    method: str
    message: str
    model_points: dict[float, dict] = field(default_factory=dict)
    source: str = ""
    observation: Observation | None = None
    parameters: Parameters | None = None
    # the folder it was read from (:meth:`load`): saved again, it is copied unchanged
    directory: Path | None = field(default=None, repr=False, compare=False)

    @property
    def converged(self) -> bool:
        return True  # a fit that cannot be made raises; one that is made is a result

    @property
    def events(self) -> tuple:
        return ()  # a fit follows no load path

    @property
    def quantities(self) -> Quantities:
        return Quantities({"youngs_modulus_kPa": self.youngs_modulus_kPa})

    def plot(self, ax=None):
        """The model's c/a against E_s on the way, the observation (its band) and the fit."""
        fig = curve_figure(self.to_dict()["model_points"], "youngs_modulus_kPa", ("aspect_ratio",), ax=ax,
                           title=f"{self.message[:70]}")  # fmt: skip
        axes = fig.axes[0] if ax is None else ax
        if self.observation is not None:
            mean, sd = self.observation.aspect_ratio, self.observation.aspect_ratio_sd
            axes.axhspan(mean - sd, mean + sd, color="0.85", zorder=0, label="observed c/a +- sd")
        axes.axvline(self.youngs_modulus_kPa, color="r", lw=0.8, label="fitted E_s")
        axes.legend(fontsize=7)
        return fig

    @classmethod
    def load(cls, directory: str | Path) -> "FitResult":
        """A fit's folder (fit.json) read back as a FitResult."""
        directory = Path(directory)
        data = read_json(directory / "fit.json", "fit record")
        with record_fields(directory / "fit.json"):
            observation = None if data.get("observation") is None else Observation(**data["observation"])
            interval = data["interval_kPa"]
            points = {p["youngs_modulus_kPa"]: dict(p) for p in data.get("model_points", [])}
            return cls(float(data["youngs_modulus_kPa"]), None if interval is None else tuple(interval),
                       float(data["poisson_ratio"]), data["method"], data["message"], points, data.get("source", ""),
                       observation, Parameters.from_dict(data["parameters"]), directory)  # fmt: skip

    def to_dict(self) -> dict:
        data = {
            "youngs_modulus_kPa": self.youngs_modulus_kPa,
            "interval_kPa": None if self.interval_kPa is None else list(self.interval_kPa),
            "poisson_ratio": self.poisson_ratio,
            "source": self.source,
            "message": self.message,
            "observation": None if self.observation is None else dataclasses.asdict(self.observation),
            "method": self.method,
            "model_points": [
                {
                    "youngs_modulus_kPa": E,
                    "aspect_ratio": q["aspect_ratio"],
                    "actin_thickness_at_contact_nm": q["actin_thickness_at_contact_nm"],
                }
                for E, q in sorted(self.model_points.items())
            ],  # fmt: skip
        }
        if self.interval_kPa is None:
            data["interval_note"] = "no standard deviation of the observation was given"
        return data

    def save(self, directory: str | Path) -> Path:
        """fit.json (with the parameters, versions and the command), written atomically;
        a fit read back is copied unchanged."""
        if self.directory is not None:
            return copy_folder(self.directory, directory)
        with staged_folder(directory) as staging:
            write_record(staging / "fit.json", self.parameters or Parameters(), self.to_dict())
        return Path(directory)

    def to_dataframe(self):
        """The model's points on the way (E_s, c/a, the wall at contact) as a pandas table."""
        return data_frame(self.to_dict()["model_points"], index="youngs_modulus_kPa")


def fit_observation(
    observation: Observation,
    parameters: Parameters,
    from_sweep: str | Path | None = None,
    bounds_kPa: tuple[float, float] = (10.0, 200.0),
) -> FitResult:
    """E_s for ``observation``: by direct solves of ``parameters``' cell over ``bounds_kPa``,
    or interpolated in the sweep in ``from_sweep`` (which must hold that cell and nu_s:
    :class:`SweepTable`). Raises where the observation is out of the model's reach."""
    nu = parameters.nucleus.poisson_ratio
    if from_sweep is not None:
        model = SweepTable(from_sweep, nu, parameters)
        bounds_kPa, source = model.bounds, f"sweep table {from_sweep}"
    else:
        low, high = bounds_kPa
        if not 0 < low < high:
            raise ParameterError(f"--min-kPa {low!r} and --max-kPa {high!r}: need 0 < min < max")
        model, source = direct_model(parameters), f"direct solves ({parameters.method})"
    best, interval, message = fit_modulus(observation, model, bounds_kPa)
    has_sd = observation.aspect_ratio_sd > 0 or observation.thickness_nm is not None
    return FitResult(best, tuple(interval) if has_sd else None, nu, parameters.method, message,
                     dict(getattr(model, "solved", {})), source, observation, parameters)  # fmt: skip


@dataclass
class PoissonRangeFit:
    """E_s fitted at each nu_s of a range (``rows``), the best of them, whether the data
    identify nu_s (a profile minimum inside the range, chi2 rising by more than 1 at both
    ends) and the chi2 surface over (E_s, nu_s) (:func:`fit_over_poisson_ratios`)."""

    observation: Observation
    rows: list[dict]
    best: dict
    poisson_ratio_identified: bool
    surface: dict
    parameters: Parameters
    directory: Path | None = field(default=None, repr=False, compare=False)

    @property
    def converged(self) -> bool:
        return True  # a range that cannot be fitted raises

    @property
    def message(self) -> str:
        if self.poisson_ratio_identified:
            return "the data identify nu_s"
        return "the data do not identify nu_s in this range (the misfit's profile is flat to within 1)"

    @property
    def events(self) -> tuple:
        return ()

    @property
    def quantities(self) -> Quantities:
        return Quantities({"youngs_modulus_kPa": self.best["youngs_modulus_kPa"]})

    def to_dict(self) -> dict:
        return {"rows": self.rows, "best": self.best, "poisson_ratio_identified": self.poisson_ratio_identified,
                "surface": self.surface, "observation": dataclasses.asdict(self.observation)}  # fmt: skip

    def to_dataframe(self):
        """One row per nu_s: the E_s fitted there, its interval and the misfit."""
        return data_frame(self.rows, index="poisson_ratio")

    def plot(self, ax=None):
        """The chi2 surface over (E_s, nu_s) with the best point (:func:`~nucdeform.io.figures.likelihood_figure`)."""
        obs = self.observation
        return likelihood_figure(self.surface, ax=ax, best=self.best,
                                 title=f"c/a = {obs.aspect_ratio:g} +- {obs.aspect_ratio_sd:g}")  # fmt: skip

    def save(self, directory: str | Path) -> Path:
        """fit.json and likelihood.png, atomically; one read back is copied unchanged."""
        if self.directory is not None:
            return copy_folder(self.directory, directory)
        with staged_folder(directory) as staging:
            write_record(staging / "fit.json", self.parameters, self.to_dict())
            save_figure(self.plot(), staging / "likelihood.png")
        return Path(directory)

    @classmethod
    def load(cls, directory: str | Path) -> "PoissonRangeFit":
        directory = Path(directory)
        data = read_json(directory / "fit.json", "fit record")
        with record_fields(directory / "fit.json"):
            return cls(Observation(**data["observation"]), data["rows"], data["best"],
                       bool(data["poisson_ratio_identified"]), data["surface"],
                       Parameters.from_dict(data["parameters"]), directory)  # fmt: skip


def fit_poisson_range(
    observation: Observation,
    parameters: Parameters,
    poisson_ratios: Sequence[float],
    from_sweep: str | Path | None = None,
    bounds_kPa: tuple[float, float] = (10.0, 200.0),
) -> PoissonRangeFit:
    """E_s at each of ``poisson_ratios`` (by direct solves of ``parameters``' cell, or in the
    sweep ``from_sweep``, then at the sweep's own nu_s within their range) and whether the
    data identify nu_s (:func:`fit_over_poisson_ratios`)."""
    ratios = [float(nu) for nu in poisson_ratios]
    if len(ratios) < 2:
        raise ParameterError(f"a fit over nu_s needs at least two values of nu_s, got {ratios}")
    low, high = min(ratios), max(ratios)
    if from_sweep is not None:  # the sweep's own nu_s inside the range
        ratios = [nu for nu in SweepTable.poisson_ratios(from_sweep) if low - 1e-12 <= nu <= high + 1e-12]
        if len(ratios) < 2:
            raise ParameterError(f"{from_sweep}: fewer than two nu_s of the sweep lie in {low:g}-{high:g}")
    models = {}
    for nu in ratios:
        params = parameters.with_values({"nucleus.poisson_ratio": nu})  # validates each nu_s
        models[nu] = SweepTable(from_sweep, nu, params) if from_sweep is not None else direct_model(params)
    bounds = next(iter(models.values())).bounds if from_sweep is not None else bounds_kPa
    out = fit_over_poisson_ratios(observation, models, bounds, np.geomspace(bounds[0], bounds[1], 9))
    return PoissonRangeFit(observation, out["rows"], out["best"], out["poisson_ratio_identified"], out["surface"],
                           parameters)  # fmt: skip
