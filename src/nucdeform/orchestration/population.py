"""A population of cells: the moduli's hierarchical Bayesian fit on a surrogate (issue 31).

The model
---------
Cell i has its observed c/a y_i with sd s_i (and optionally the actin layer's width
w_i with sd t_i) and its own geometry g_i (the columns named as the surrogate's
inputs; the base cell's value where absent)::

    ln E_pop    ~ Uniform(ln E_lo, ln E_hi)             (the surrogate's box)
    sigma_pop   ~ HalfNormal(sigma_scale)               (ln units; default 0.5)
    nu_s        ~ Uniform(nu_lo, nu_hi)                 (only with fit_poisson_ratio)
    ln E_i      ~ Normal(ln E_pop, sigma_pop) truncated to [ln E_lo, ln E_hi]
    y_i         ~ Normal(f(E_i, nu_s, g_i), s_i^2 + e_f^2)
    w_i         ~ Normal(h(E_i, nu_s, g_i), t_i^2 + e_h^2)

f and h are the surrogate's polynomials; e_f and e_h its errors on held-out solves.
Every observable is one such line: a column named as one of the surrogate's outputs
(an assay's surrogate has the end of its curve, e.g. ``max_force_nN``), with its sd in
the column that puts ``_sd`` before the unit (``max_force_sd_nN``). A cell is fitted on
whatever it has measured; c/a is one observable among them.
The cells' moduli are truncated to the box because the surrogate knows nothing
outside it; a cell whose posterior presses against the box's edge is named, so
that a wider box is built. The cells' moduli are sampled centred (ln E_i itself)
or non-centred (a uniform v_i mapped through the truncated normal's quantile),
the same model either way: centred mixes when each cell's data pin its modulus,
non-centred when sigma_pop is small beside the data's noise (the funnel that
sigma_pop -> 0 opens). ``auto`` tries centred, then non-centred.

Sampling is NumPyro's NUTS (the ``population`` extra). A fit whose chains have not
mixed (r_hat > 1.01, a bulk effective sample size under 100 per chain, or any
divergent transition) is refused as a result: ``converged`` is False and the
message says which and what to do.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.stats import truncnorm

from ..io.figures import population_figures
from ..io.files import read_json, staged_folder
from ..io.result_files import write_record
from ..model.parameters import ParameterError, Parameters
from ..model.quantities import Quantities
from ..validation import ResultFileError
from .protocol import data_frame, record_fields
from .surrogate import ASSAY_OUTPUTS, Surrogate, check_inputs, make_input

__all__ = ["PopulationData", "PopulationPriors", "PopulationFit", "read_population", "fit_population",
           "sample_population", "draw_population", "data_box", "data_assay", "maximum_aspect_ratio", "MODULUS",
           "POISSON"]  # fmt: skip

log = logging.getLogger(__name__)

MODULUS = "nucleus.youngs_modulus_kPa"
POISSON = "nucleus.poisson_ratio"
THICKNESS = "actin_thickness_at_contact_nm"
UNIT_SUFFIXES = ("_nN", "_nm", "_um", "_kPa", "_fJ")


def sd_column(column: str) -> str:
    """The column of ``column``'s sd: ``_sd`` before the unit (``width_sd_nm``,
    ``max_force_sd_nN``), else after the name (``aspect_ratio_sd``)."""
    for suffix in UNIT_SUFFIXES:
        if column.endswith(suffix):
            return column[: -len(suffix)] + "_sd" + suffix
    return column + "_sd"


def _observable_columns(surrogate: Surrogate) -> dict[str, str]:
    """The data's column of each output of ``surrogate`` (the width's is ``width_nm``)."""
    return {("width_nm" if output == THICKNESS else output): output for output in surrogate.fits}


# every column that is an observable of some surrogate: one the given surrogate did not learn is refused, not ignored
ASSAY_COLUMNS = tuple(o for outputs in ASSAY_OUTPUTS.values() for o in outputs)
OBSERVABLE_COLUMNS = ("aspect_ratio", "width_nm") + ASSAY_COLUMNS
R_HAT_MAX = 1.01
ESS_PER_CHAIN_MIN = 100
PARAMETRISATIONS = ("centred", "non_centred")
INSTALL = "the population fit needs NumPyro and ArviZ: pip install 'nucdeform[population]'"


@dataclass(frozen=True)
class PopulationData:
    """The cells' observations (one entry per cell, in input order): c/a and its sd,
    the width (nm, NaN where not measured) and its sd, and the geometry inputs of the
    surrogate (name -> per-cell values)."""

    aspect_ratio: np.ndarray
    aspect_ratio_sd: np.ndarray
    width_nm: np.ndarray
    width_sd_nm: np.ndarray
    geometry: dict[str, np.ndarray] = field(default_factory=dict)
    labels: tuple[str, ...] = ()
    source: str = ""
    # the other observables: the surrogate's output -> (values, sds), NaN where not measured
    extra: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    @property
    def cells(self) -> int:
        return len(self.aspect_ratio)

    @property
    def has_width(self) -> bool:
        return bool(np.any(np.isfinite(self.width_nm)))

    def observations(self) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
        """Each observable measured on any cell: the surrogate output it is, its values,
        their sds and the cells (indices) that measured it."""
        out = []
        pairs = {"aspect_ratio": (self.aspect_ratio, self.aspect_ratio_sd),
                 THICKNESS: (self.width_nm, self.width_sd_nm), **self.extra}  # fmt: skip
        for output, (values, sds) in pairs.items():
            cells = np.flatnonzero(np.isfinite(values))
            if cells.size:
                out.append((output, np.asarray(values)[cells], np.asarray(sds)[cells], cells))
        return out


@dataclass(frozen=True)
class PopulationPriors:
    """The priors (see the module docstring): sigma_pop's half-normal scale, in ln units."""

    sigma_scale: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sigma_scale) and self.sigma_scale > 0):
            raise ParameterError(f"sigma_scale = {self.sigma_scale!r} must be a positive number (ln units)")


def _number(text: str | None, what: str) -> float:
    if text is None or not text.strip():
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise ParameterError(f"{what}: {text!r} is not a number") from None


def read_population(path: str | Path, surrogate: Surrogate, aspect_ratio_sd: float | None = None) -> PopulationData:
    """The cells of a CSV, one row per cell: the observables the surrogate learnt, each in
    a column named as its output (``aspect_ratio``; ``width_nm`` for the actin layer's
    thickness; an assay's ``max_force_nN``, ...) with its sd beside it (:func:`sd_column`;
    for c/a, ``aspect_ratio_sd`` here may give one for all), and geometry columns named as
    the surrogate's inputs (e.g. ``nucleus.outer_radius_um``), each inside its box. A cell
    may leave an observable empty, not all of them. The nuclei.csv that ``nucdeform
    measure`` writes is read as it is (its other columns are ignored)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"--population {path}: no such file")
    if aspect_ratio_sd is not None and not (math.isfinite(aspect_ratio_sd) and aspect_ratio_sd > 0):
        raise ParameterError(f"--aspect-ratio-sd = {aspect_ratio_sd!r} must be a positive number")
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except (UnicodeDecodeError, csv.Error) as error:
        raise ParameterError(f"--population {path}: not a CSV table ({error})") from None
    columns = set(rows[0]) if rows else set()
    learnt = _observable_columns(surrogate)
    given = [c for c in OBSERVABLE_COLUMNS if c in columns]
    if not given:
        raise ParameterError(f"--population {path}: expected an {' or '.join(repr(c) for c in learnt)} column (one "
                             f"row per cell), found {sorted(columns) or 'no rows'}")  # fmt: skip
    for column in given:
        if sd_column(column) not in columns and not (column == "aspect_ratio" and aspect_ratio_sd is not None):
            if column == "aspect_ratio":
                raise ParameterError(f"--population {path}: no 'aspect_ratio_sd' column; give the measurement's sd of "
                                     "c/a with --aspect-ratio-sd (e.g. 0.05)")  # fmt: skip
            raise ParameterError(f"--population {path}: {column!r} and {sd_column(column)!r} come together (a "
                                 "measurement needs its sd)")  # fmt: skip
    uses = {c for c in given if any((r.get(c) or "").strip() for r in rows)}
    for column in sorted(uses - set(learnt)):
        what = "widths" if column == "width_nm" else f"{column!r}"
        lacks = "actin thickness" if column == "width_nm" else column
        assay = next((a for a, outputs in ASSAY_OUTPUTS.items() if column in outputs), None)
        build = f"; build one with nucdeform surrogate build --assay {assay}" if assay else ""
        raise ParameterError(f"--population {path}: {what} given, but the surrogate has no {lacks} (it learnt "
                             f"{', '.join(learnt)}){build}")  # fmt: skip
    parameter_columns = [c for c in columns if c in Parameters.names()]
    geometry_names = [n for n in surrogate.names if n not in (MODULUS, POISSON)]
    for name in parameter_columns:
        if name in (MODULUS, POISSON):
            raise ParameterError(f"--population {path}: column {name!r} is what the fit infers, not data")
        if name not in geometry_names:
            raise ParameterError(f"--population {path}: column {name!r} varies a parameter the surrogate does not "
                                 f"span ({', '.join(surrogate.names)}); build one with "
                                 f"--box {name}=LOW:HIGH:COUNT")  # fmt: skip
    observed: dict[str, tuple[list[float], list[float]]] = {c: ([], []) for c in learnt}
    labels: list[str] = []
    geometry: dict[str, list[float]] = {n: [] for n in geometry_names}
    for line, row in enumerate(rows, start=2):
        where = f"{path}, line {line}"
        measured = 0
        for column in learnt:
            value = _number(row.get(column), f"{where}, {column}") if column in uses else math.nan
            sd = _number(row.get(sd_column(column)), f"{where}, {sd_column(column)}") if column in uses else math.nan
            if math.isfinite(value):
                if not value > 0:
                    raise ParameterError(f"{where}: {column} = {row.get(column)!r} must be a number > 0")
                if column == "aspect_ratio" and not math.isfinite(sd):
                    if aspect_ratio_sd is None:
                        raise ParameterError(f"{where}: aspect_ratio_sd is empty (give --aspect-ratio-sd for such "
                                             "rows)")  # fmt: skip
                    sd = aspect_ratio_sd
                if not (math.isfinite(sd) and sd > 0):
                    raise ParameterError(f"{where}: {sd_column(column)} = {sd!r} must be > 0 (the sd of {column} = "
                                         f"{value!r})")  # fmt: skip
                measured += 1
            elif (row.get(column) or "").strip():
                raise ParameterError(f"{where}: {column} = {row.get(column)!r} must be a number > 0")
            observed[column][0].append(value if math.isfinite(value) else math.nan)
            observed[column][1].append(sd if math.isfinite(value) else math.nan)
        if not measured:
            raise ParameterError(f"{where}: the cell has none of {', '.join(sorted(uses))} (every cell needs one)")
        for name in geometry_names:
            g = _number(row.get(name), f"{where}, {name}") if name in columns else surrogate.base_value(name)
            box = surrogate.input_named(name)
            if not (math.isfinite(g) and box.contains(g)):
                raise ParameterError(f"{where}: {name} = {g!r} is outside the surrogate's box "
                                     f"{box.low:g}-{box.high:g}; build one that covers the data")  # fmt: skip
            geometry[name].append(g)
        # measure's nuclei.csv numbers the nuclei per image (and frame): the label alone repeats
        where_from = [str(row[k]) for k in ("image", "frame") if (row.get(k) or "").strip()]
        labels.append(":".join(where_from + [str(row.get("label") or row.get("cell") or line)]))
    if len(labels) < 2:
        raise ParameterError(f"--population {path}: {len(labels)} cell(s); a population needs at least 2")
    missing = [n for n in geometry_names if n not in columns]
    if missing:
        log.info("%s: no column %s: every cell at the base cell's value", path, ", ".join(missing))
    arrays = {c: (np.array(v), np.array(sd)) for c, (v, sd) in observed.items()}
    nan = np.full(len(labels), math.nan)
    ratio, ratio_sd = arrays.pop("aspect_ratio", (nan, nan))
    width, width_sd = arrays.pop("width_nm", (nan, nan))
    return PopulationData(ratio, ratio_sd, width, width_sd, {n: np.array(v) for n, v in geometry.items()},
                          tuple(labels), str(path), {learnt[c]: pair for c, pair in arrays.items()})  # fmt: skip


# --------------------------------------------------------------------------- the model
def _model(surrogate: Surrogate, priors: PopulationPriors, fit_poisson_ratio: bool, centred: bool,
           geometry_names: tuple[str, ...], outputs: tuple[str, ...]):  # fmt: skip
    """The NumPyro model (its sites: log_population_modulus, population_log_sd, the
    cells' unit positions when non-centred, log_modulus, poisson_ratio when fitted, and
    one observed site per output). The data are its arguments, so that one compiled
    sampler serves every population of the same shape (a calibration's hundreds)."""
    import jax.numpy as jnp
    import numpyro
    import numpyro.distributions as dist
    from jax.scipy.special import ndtr, ndtri

    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)

    def model(cells_count, geometry, observed):
        cells = cells_count.shape[0]
        mu = numpyro.sample("log_population_modulus", dist.Uniform(low, high))
        sigma = numpyro.sample("population_log_sd", dist.HalfNormal(priors.sigma_scale))
        if centred:
            with numpyro.plate("cells", cells):
                log_modulus = numpyro.sample("log_modulus", dist.TruncatedNormal(mu, sigma, low=low, high=high))
        else:
            with numpyro.plate("cells", cells):
                unit = numpyro.sample("unit", dist.Uniform(0.0, 1.0))
            lo_p, hi_p = ndtr((low - mu) / sigma), ndtr((high - mu) / sigma)
            probability = jnp.clip(lo_p + unit * (hi_p - lo_p), 1e-12, 1.0 - 1e-12)
            log_modulus = numpyro.deterministic("log_modulus", jnp.clip(mu + sigma * ndtri(probability), low, high))
        values = {MODULUS: jnp.exp(log_modulus), **dict(zip(geometry_names, geometry))}
        if fit_poisson_ratio:
            nu_box = surrogate.input_named(POISSON)
            values[POISSON] = numpyro.sample("poisson_ratio", dist.Uniform(nu_box.low, nu_box.high))
        # each observable's likelihood on the cells that measured it
        for output, (value, scale, measured) in zip(outputs, observed):
            predicted = surrogate.predict(output, values, xp=jnp)[measured]
            numpyro.sample(output, dist.Normal(predicted, scale), obs=value)

    return model


def _persistent_compilation_cache(jax) -> None:
    """JAX's compiled programs kept on disk (``$XDG_CACHE_HOME/nucdeform/jax``, or
    ``NUCDEFORM_JAX_CACHE``; ``NUCDEFORM_JAX_CACHE=off`` keeps none): a second fit of the same
    shape loads its sampler instead of compiling it again (~10 s). Left alone where the user
    set a cache of their own."""
    setting = os.environ.get("NUCDEFORM_JAX_CACHE", "")
    if setting.lower() in ("off", "0", "no") or jax.config.jax_compilation_cache_dir:
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = Path(setting) if setting else base / "nucdeform" / "jax"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # a read-only home: compile every time
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


def sample_population(data: PopulationData, surrogate: Surrogate, *, priors: PopulationPriors | None = None,
                      fit_poisson_ratio: bool = False, chains: int = 4, warmup: int = 1000, draws: int = 1000,
                      seed: int = 0, target_accept: float = 0.9, progress: bool = False,
                      parametrisation: str = "centred"):  # fmt: skip
    """NUTS on the hierarchical model, ``parametrisation`` of the cells' moduli
    ``centred`` or ``non_centred``: the samples (site -> array, chains x draws [x cells]),
    the number of divergent transitions and the wall time (s)."""
    try:
        import jax
        import numpyro
        from numpyro.infer import MCMC, NUTS
    except ImportError:
        raise ParameterError(INSTALL) from None
    numpyro.enable_x64()  # double precision, as everywhere else in nucdeform (JAX's default is single)
    _persistent_compilation_cache(jax)
    for name, value, least in (("chains", chains, 2), ("warmup", warmup, 10), ("draws", draws, 10)):
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= least):
            why = " (r_hat, the test of convergence, compares chains)" if name == "chains" else ""
            raise ParameterError(f"{name} = {value!r} must be an integer >= {least}{why}")
    priors = PopulationPriors() if priors is None else priors
    if parametrisation not in PARAMETRISATIONS:
        raise ParameterError(f"parametrisation = {parametrisation!r}; one of {', '.join(PARAMETRISATIONS)}")
    if fit_poisson_ratio and POISSON not in surrogate.names:
        raise ParameterError("fit_poisson_ratio: the surrogate does not span nucleus.poisson_ratio")
    names = tuple(data.geometry)
    observations = data.observations()
    outputs = tuple(output for output, *_ in observations)
    model = _model(surrogate, priors, fit_poisson_ratio, parametrisation == "centred", names, outputs)
    mcmc = MCMC(NUTS(model, target_accept_prob=target_accept), num_warmup=warmup, num_samples=draws,
                num_chains=chains, chain_method="vectorized", progress_bar=progress, jit_model_args=True)  # fmt: skip
    # the measurement's noise and the surrogate's own error, in quadrature
    observed = tuple((value, np.sqrt(sd**2 + surrogate.fits[output].model_error ** 2), cells)
                     for output, value, sd, cells in observations)  # fmt: skip
    start = time.perf_counter()
    try:
        mcmc.run(jax.random.PRNGKey(seed), np.zeros(data.cells), tuple(data.geometry[n] for n in names), observed,
                 extra_fields=("diverging",))  # fmt: skip
        samples = {k: np.asarray(v) for k, v in mcmc.get_samples(group_by_chain=True).items() if k != "unit"}
        divergences = int(np.sum(np.asarray(mcmc.get_extra_fields()["diverging"])))
    finally:
        # every run compiles anew (NumPyro's loop is a new function each time), and JAX keeps each
        # executable mapped: a few hundred fits in one process exhausted the kernel's memory maps
        del mcmc
        jax.clear_caches()
    return samples, divergences, time.perf_counter() - start


def _interval(values: np.ndarray) -> dict[str, float]:
    lo, median, hi = np.quantile(values, [0.05, 0.5, 0.95])
    return {"median": float(median), "lo90": float(lo), "hi90": float(hi)}


@dataclass
class PopulationFit:
    """A population's posterior: ``samples`` (site -> array, chains x draws [x cells]),
    its ``diagnostics``, the data and the surrogate's summary; ``converged`` only when
    the chains mixed (module docstring)."""

    samples: dict[str, np.ndarray]
    diagnostics: dict[str, Any]
    data: PopulationData
    surrogate_summary: dict[str, Any]
    parameters: Parameters
    settings: dict[str, Any]
    wall_time_s: float = 0.0
    directory: Path | None = None
    idata: Any = None
    # an observable (c/a where measured) of a new cell drawn from each posterior draw (chains x
    # draws), with a measuring cell's noise
    predictive: np.ndarray | None = None
    predictive_output: str = "aspect_ratio"

    @property
    def converged(self) -> bool:
        return not self.diagnostics.get("problems")

    @property
    def message(self) -> str:
        if not self.converged:
            return ("the chains have not converged: " + "; ".join(self.diagnostics["problems"]) +
                    ". No result: run longer (--draws, --warmup), more chains, or check the data "
                    "against the surrogate's box")  # fmt: skip
        e, s = self.population_modulus(), self.population_log_sd()
        return (f"{self.data.cells} cells: E_pop = {e['median']:.3g} kPa (90 %: {e['lo90']:.3g}-{e['hi90']:.3g}), "
                f"sigma_pop = {s['median']:.3g} (90 %: {s['lo90']:.3g}-{s['hi90']:.3g}) in ln E_s")  # fmt: skip

    @property
    def events(self) -> tuple:
        return ()

    @property
    def quantities(self) -> Quantities:
        values = {"population_youngs_modulus_kPa": self.population_modulus()["median"],
                  "population_log_sd": self.population_log_sd()["median"]}  # fmt: skip
        if "poisson_ratio" in self.samples:
            values["population_poisson_ratio"] = _interval(self.samples["poisson_ratio"].ravel())["median"]
        return Quantities(values)

    def population_modulus(self) -> dict[str, float]:
        return _interval(np.exp(self.samples["log_population_modulus"].ravel()))

    def population_log_sd(self) -> dict[str, float]:
        return _interval(self.samples["population_log_sd"].ravel())

    def cell_moduli(self) -> list[dict[str, float]]:
        flat = np.exp(self.samples["log_modulus"].reshape(-1, self.data.cells))
        return [_interval(flat[:, i]) for i in range(self.data.cells)]

    def _cell_rows(self) -> list[dict[str, Any]]:
        """Each cell's label and what it measured (None where it did not), in input order."""
        columns = {"aspect_ratio": self.data.aspect_ratio, "width_nm": self.data.width_nm,
                   **{output: values for output, (values, _) in self.data.extra.items()}}  # fmt: skip
        shown = {c: v for c, v in columns.items() if c == "aspect_ratio" or np.isfinite(v).any()}
        return [{"label": label, **{c: (float(v[i]) if math.isfinite(v[i]) else None) for c, v in shown.items()}}
                for i, label in enumerate(self.data.labels)]  # fmt: skip

    def record(self) -> dict[str, Any]:
        out = {"scenario": "population_fit", "converged": self.converged, "message": self.message,
               "cells_count": self.data.cells, "data": self.data.source,
               "population_youngs_modulus_kPa": self.population_modulus(),
               "population_log_sd": self.population_log_sd(),
               "cells": [{**row, "youngs_modulus_kPa": m} for row, m in zip(self._cell_rows(), self.cell_moduli())],
               "diagnostics": self.diagnostics, "surrogate": self.surrogate_summary, "settings": self.settings,
               "wall_time_s": self.wall_time_s}  # fmt: skip
        if "poisson_ratio" in self.samples:
            out["population_poisson_ratio"] = _interval(self.samples["poisson_ratio"].ravel())
        return out

    def to_dataframe(self):
        """One row per cell: its data and its modulus's posterior median and 90 % interval."""
        rows = [{**row, "youngs_modulus_kPa": m["median"], "youngs_modulus_lo90_kPa": m["lo90"],
                 "youngs_modulus_hi90_kPa": m["hi90"]}
                for row, m in zip(self._cell_rows(), self.cell_moduli())]  # fmt: skip
        return data_frame(rows)

    def plot(self, ax=None):
        return population_figures(self, ax=ax)[0]

    def save(self, directory: str | Path) -> Path:
        """population.json, posterior.nc (ArviZ InferenceData) and the figures; a fit that
        did not converge writes its record (converged false, the diagnostics) and no figures."""
        with staged_folder(directory) as staging:
            if self.idata is not None:
                _write_netcdf(self.idata, staging / "posterior.nc")
            if self.converged:
                for name, figure in zip(("posterior.png", "cells.png", "predictive.png"), population_figures(self)):
                    figure.savefig(staging / name, dpi=130)
            write_record(staging / "population.json", self.parameters, self.record())
        self.directory = Path(directory)
        return self.directory

    @classmethod
    def load(cls, directory: str | Path) -> "PopulationFit":
        """population.json and posterior.nc read back (needs ArviZ)."""
        directory = Path(directory)
        file = directory / "population.json"
        held = read_json(file, "population fit")
        try:
            import arviz as az
        except ImportError:
            raise ParameterError(INSTALL) from None
        posterior = directory / "posterior.nc"
        if not posterior.is_file():
            raise ResultFileError(f"{posterior} does not exist: the posterior was not written", posterior)
        idata = az.from_netcdf(str(posterior))
        samples = {name: np.asarray(idata.posterior[name]) for name in idata.posterior.data_vars}
        with record_fields(file):
            cells = held["cells"]
            nan = np.full(len(cells), math.nan)

            def column(name):
                return np.array([math.nan if c.get(name) is None else float(c[name]) for c in cells])

            extra = {o: (column(o), nan) for o in ASSAY_COLUMNS if any(c.get(o) is not None for c in cells)}
            data = PopulationData(column("aspect_ratio"), nan, column("width_nm"), nan, {},
                                  tuple(str(c["label"]) for c in cells), str(held.get("data", "")), extra)  # fmt: skip
            predictive, output = None, "aspect_ratio"
            if "posterior_predictive" in idata.groups():
                name = next(iter(idata.posterior_predictive.data_vars))
                predictive, output = np.asarray(idata.posterior_predictive[name]), name.removesuffix("_new_cell")
            fit = cls(samples, held["diagnostics"], data, held["surrogate"], Parameters.from_dict(held["parameters"]),
                      held["settings"], float(held["wall_time_s"]), directory, idata, predictive, output)  # fmt: skip
        return fit


def _write_netcdf(idata, path: Path) -> None:
    """The InferenceData written in this process: xarray hands the write to dask when dask is
    installed, and a dask configured for a distributed scheduler whose client has gone (a
    sweep's, earlier in the session) would refuse it."""
    try:
        import dask
    except ImportError:
        idata.to_netcdf(str(path))
        return
    with dask.config.set(scheduler="synchronous"):
        idata.to_netcdf(str(path))


def _diagnose(idata, chains: int, draws: int, divergences: int, names: Sequence[str]) -> dict[str, Any]:
    import arviz as az

    summary_vars = [n for n in names if n in idata.posterior]
    r_hat = az.rhat(idata, var_names=summary_vars)
    ess = az.ess(idata, var_names=summary_vars, method="bulk")
    r_hat_max = float(max(np.nanmax(np.asarray(r_hat[n])) for n in summary_vars))
    ess_min = float(min(np.nanmin(np.asarray(ess[n])) for n in summary_vars))
    problems = []
    if not r_hat_max <= R_HAT_MAX:
        problems.append(f"r_hat_max = {r_hat_max:.3f} > {R_HAT_MAX}")
    if not ess_min >= ESS_PER_CHAIN_MIN * chains:
        problems.append(f"ess_min = {ess_min:.0f} < {ESS_PER_CHAIN_MIN} per chain ({ESS_PER_CHAIN_MIN * chains})")
    if divergences:
        problems.append(f"{divergences} divergent transition(s) of {chains * draws}")
    return {"r_hat_max": r_hat_max, "ess_min": ess_min, "divergences": int(divergences), "chains": chains,
            "draws": draws, "problems": problems}  # fmt: skip


def fit_population(data: PopulationData, surrogate: Surrogate, *, priors: PopulationPriors | None = None,
                   fit_poisson_ratio: bool = False, chains: int = 4, warmup: int = 1000, draws: int = 1000,
                   seed: int = 0, progress: bool = False, parametrisation: str = "auto") -> PopulationFit:  # fmt: skip
    """The hierarchical fit (module docstring) of ``data`` on ``surrogate``; ``auto``: the
    centred parametrisation, and the non-centred one when its chains do not mix."""
    try:
        import arviz as az
    except ImportError:
        raise ParameterError(INSTALL) from None
    priors = PopulationPriors() if priors is None else priors
    if parametrisation not in ("auto",) + PARAMETRISATIONS:
        raise ParameterError(f"parametrisation = {parametrisation!r}; one of auto, {', '.join(PARAMETRISATIONS)}")
    # the same model either way: centred mixes when each cell's data pin its modulus, non-centred
    # when sigma_pop is small beside the data's spread (the funnel); auto tries both in turn
    attempts, wall, best = [], 0.0, None
    for name in PARAMETRISATIONS if parametrisation == "auto" else (parametrisation,):
        samples, divergences, seconds = sample_population(
            data, surrogate, priors=priors, fit_poisson_ratio=fit_poisson_ratio, chains=chains, warmup=warmup,
            draws=draws, seed=seed, progress=progress, parametrisation=name)  # fmt: skip
        wall += seconds
        idata = az.from_dict(posterior=samples, coords={"cell": list(range(data.cells))},
                             dims={"log_modulus": ["cell"]})  # fmt: skip
        names = ["log_population_modulus", "population_log_sd", "log_modulus", "poisson_ratio"]
        checked = _diagnose(idata, chains, draws, divergences, names)
        checked["parametrisation"] = name
        attempts.append({k: checked[k] for k in ("parametrisation", "r_hat_max", "ess_min", "divergences")})
        # kept: the first that mixed, else the one nearest to it
        rank = (len(checked["problems"]), checked["r_hat_max"])
        if best is None or rank < best[0]:
            best = (rank, samples, checked)
        if not checked["problems"]:
            break
        log.info("the %s parametrisation did not mix (%s)", name, "; ".join(checked["problems"]))
    _, grouped, diagnostics = best
    diagnostics["attempts"] = attempts
    output, predictive = _predictive(grouped, data, surrogate, np.random.default_rng(seed))
    # the cells by their position in the table (labels may repeat across tables); their labels in population.json
    idata = az.from_dict(posterior=grouped, posterior_predictive={f"{output}_new_cell": predictive},
                         coords={"cell": list(range(data.cells))}, dims={"log_modulus": ["cell"]})  # fmt: skip
    box = surrogate.input_named(MODULUS)
    edge = [label for label, m in zip(data.labels, np.exp(grouped["log_modulus"].reshape(-1, data.cells)).T)
            if np.quantile(m, 0.95) > 0.99 * box.high or np.quantile(m, 0.05) < 1.01 * box.low]  # fmt: skip
    if edge:
        log.warning("%d cell(s) have moduli pressed against the surrogate's box (%g-%g kPa): %s; a wider box "
                    "would let them go further", len(edge), box.low, box.high, ", ".join(edge[:10]))  # fmt: skip
    diagnostics["cells_at_box_edge"] = edge
    if surrogate.unusable:
        # the polynomial spans them, but the model has no equilibrium there: a cell placed there is no answer
        log.warning("the surrogate has %d point(s) where the model met an instability or failed (surrogate.json, "
                    "unusable_points); a cell whose modulus and geometry lie near them is not represented",
                    len(surrogate.unusable))  # fmt: skip
    diagnostics["surrogate_unusable_points"] = len(surrogate.unusable)
    summary = {"training_points": len(surrogate.training_rows),
               "validation_error": {n: f.model_error for n, f in surrogate.fits.items()},
               "inputs": {i.name: [i.low, i.high] for i in surrogate.inputs},
               "directory": None if surrogate.directory is None else str(surrogate.directory)}  # fmt: skip
    settings = {"chains": chains, "warmup": warmup, "draws": draws, "seed": seed, "sigma_scale": priors.sigma_scale,
                "fit_poisson_ratio": fit_poisson_ratio, "sampler": "numpyro NUTS, target_accept 0.9",
                "parametrisation": diagnostics["parametrisation"]}  # fmt: skip
    return PopulationFit(grouped, diagnostics, data, summary, surrogate.parameters, settings, wall, None, idata,
                         predictive, output)  # fmt: skip


def _predictive(grouped: Mapping[str, np.ndarray], data: PopulationData, surrogate: Surrogate,
                rng: np.random.Generator) -> tuple[str, np.ndarray]:  # fmt: skip
    """The first observable (c/a where measured) of a new cell per posterior draw: its
    ln E_s from the draw's truncated normal, the geometry and noise of a cell that measured
    it taken at random, the surrogate's error. Returns the output and the values."""
    output, _, sds, measured = data.observations()[0]
    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)
    mu, sigma = grouped["log_population_modulus"], grouped["population_log_sd"]
    log_modulus = truncnorm.rvs((low - mu) / sigma, (high - mu) / sigma, loc=mu, scale=sigma, random_state=rng)
    pick = rng.integers(0, len(measured), size=mu.shape)
    cell = measured[pick]
    values = {MODULUS: np.exp(log_modulus), **{n: v[cell] for n, v in data.geometry.items()}}
    if "poisson_ratio" in grouped:
        values[POISSON] = grouped["poisson_ratio"]
    predicted = np.asarray(surrogate.predict(output, values))
    scale = np.sqrt(sds[pick] ** 2 + surrogate.fits[output].model_error ** 2)
    return output, predicted + rng.normal(0.0, 1.0, mu.shape) * scale


# --------------------------------------------------------------------------- synthetic populations
def draw_population(surrogate: Surrogate, cells: int, log_population_modulus: float, population_log_sd: float,
                    aspect_ratio_sd: float, rng: np.random.Generator,
                    geometry: Mapping[str, np.ndarray] | None = None,
                    output: str = "aspect_ratio") -> tuple[PopulationData, np.ndarray]:  # fmt: skip
    """A population drawn from the model (the truncated normal of ln E_i, the observable
    ``output`` through the surrogate, the noise sd ``aspect_ratio_sd`` (in ``output``'s
    unit) and the surrogate's error added): its data and the true ln E_i."""
    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)
    a, b = (low - log_population_modulus) / population_log_sd, (high - log_population_modulus) / population_log_sd
    log_modulus = truncnorm.rvs(a, b, loc=log_population_modulus, scale=population_log_sd, size=cells,
                                random_state=rng)  # fmt: skip
    geometry = {n: np.full(cells, surrogate.base_value(n)) for n in surrogate.names
                if n not in (MODULUS, POISSON)} if geometry is None else dict(geometry)  # fmt: skip
    predicted = np.asarray(surrogate.predict(output, {MODULUS: np.exp(log_modulus), **geometry}))
    scale = math.sqrt(aspect_ratio_sd**2 + surrogate.fits[output].model_error ** 2)
    observed = (predicted + rng.normal(0.0, scale, cells), np.full(cells, aspect_ratio_sd))
    nan = (np.full(cells, math.nan), np.full(cells, math.nan))
    pairs = {"aspect_ratio": nan, THICKNESS: nan, output: observed}
    data = PopulationData(*pairs.pop("aspect_ratio"), *pairs.pop(THICKNESS), geometry,
                          tuple(str(i + 1) for i in range(cells)), "synthetic", pairs)  # fmt: skip
    return data, log_modulus


# the box a surrogate is built over when the data come without one: E_s always, nu_s when it
# is fitted, and each geometry column over the data's range (a margin of 5 % each side)
DEFAULT_MODULUS_BOX = (10.0, 300.0, 8)
DEFAULT_POISSON_BOX = (0.1, 0.45, 4)
GEOMETRY_COUNT = 4


def data_box(path: str | Path, fit_poisson_ratio: bool = False) -> list:
    """The surrogate box the data of ``path`` need (see DEFAULT_MODULUS_BOX)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"--population {path}: no such file")
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    inputs = [make_input(MODULUS, *DEFAULT_MODULUS_BOX)]
    if fit_poisson_ratio:
        inputs.append(make_input(POISSON, *DEFAULT_POISSON_BOX))
    for name in rows[0] if rows else {}:
        if name in Parameters.names() and name not in (MODULUS, POISSON):
            values = np.array([_number(r.get(name), f"{path}, {name}") for r in rows])
            values = values[np.isfinite(values)]
            if not len(values):
                continue
            low, high = float(values.min()), float(values.max())
            margin = max(0.05 * (high - low), 0.02 * abs(high), 1e-6)
            inputs.append(make_input(name, low - margin, high + margin, GEOMETRY_COUNT))
    return check_inputs(inputs)


def data_assay(path: str | Path) -> str | None:
    """The assay whose number the data of ``path`` carry (None: the engulfment's c/a or
    width); a table that mixes two is refused (one surrogate solves one scenario)."""
    with open(path, newline="", encoding="utf-8") as handle:
        columns = set(next(csv.reader(handle), []))
    found = {assay for assay, outputs in ASSAY_OUTPUTS.items() if columns & set(outputs)}
    if columns & {"aspect_ratio", "width_nm"}:
        found.add(None)
    if len(found) > 1:
        names = sorted(a or "engulfment" for a in found)
        raise ParameterError(f"--population {path}: the table holds observables of {', '.join(names)}; a surrogate "
                             "solves one of them: give --surrogate, or fit each assay's table on its own")  # fmt: skip
    return next(iter(found), None)


# --------------------------------------------------------------------------- the largest of a population
def maximum_aspect_ratio(surrogate: Surrogate, log_population_modulus: float, population_log_sd: float, cells: int,
                         aspect_ratio_sd: float, populations: int = 4000, seed: int = 0) -> np.ndarray:  # fmt: skip
    """The largest observed c/a among ``cells`` cells of the hierarchical model (ln E_s
    truncated-normal over the surrogate's box, the base cell's geometry, the noise sd
    and the surrogate's error added): one value per simulated population. The softest
    cells make it, so it speaks to E_pop and sigma_pop together."""
    if not (isinstance(cells, int) and cells >= 1):
        raise ParameterError(f"cells = {cells!r} must be an integer >= 1")
    if not (math.isfinite(population_log_sd) and population_log_sd >= 0):
        raise ParameterError(f"population_log_sd = {population_log_sd!r} must be >= 0")
    box = surrogate.input_named(MODULUS)
    low, high = math.log(box.low), math.log(box.high)
    rng = np.random.default_rng(seed)
    if population_log_sd == 0:
        log_modulus = np.full((populations, cells), float(np.clip(log_population_modulus, low, high)))
    else:
        a, b = (low - log_population_modulus) / population_log_sd, (high - log_population_modulus) / population_log_sd
        log_modulus = truncnorm.rvs(a, b, loc=log_population_modulus, scale=population_log_sd,
                                    size=(populations, cells), random_state=rng)  # fmt: skip
    ratio = np.asarray(surrogate.predict("aspect_ratio", {MODULUS: np.exp(log_modulus)}))
    scale = math.sqrt(aspect_ratio_sd**2 + surrogate.fits["aspect_ratio"].model_error ** 2)
    return np.max(ratio + rng.normal(0.0, scale, ratio.shape), axis=1)
