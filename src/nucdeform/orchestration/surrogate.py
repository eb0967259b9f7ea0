"""A surrogate of the forward model: the observables as polynomials of the parameters,
learnt from a sweep and checked on solves it did not see (issue 31).

The box
-------
Each input is a parameter with its range and its number of grid values
(``name=low:high:count``). The Young's moduli (names ending ``_kPa``) are spaced
and fitted in their logarithm, over which c/a is smooth (it follows a power law
within a few per cent); the others linearly. ``nucleus.outer_radius_um`` moves
with the inner radius, the shell's thickness held at the base cell's: a bigger
nucleus, not a thicker lamina.

The training points are the box's grid; the validation points are a scrambled
Sobol sample of its interior (their own seed), solved in the same sweep
(resumable, on a process pool or a Dask cluster) and never used in the fit.

The polynomial
--------------
Each observable is a least-squares polynomial of the inputs mapped to [-1, 1],
of total degree d, no input above its grid count less one. The degree is the one
whose leave-one-out error over the training points is smallest. Why a polynomial
(``benchmarks/surrogate_candidates.py``): in one dimension it matches the cubic
spline and a Gaussian process (0.09 % rms error in c/a from 8 solves, the forward
model's own ripple), and it is a closed form that a sampler differentiates.

Its model error, carried into the population's likelihood, is the validation
points' rms error, not the fit's residual.
"""

from __future__ import annotations

import csv
import itertools
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.stats import qmc

from ..io.figures import surrogate_figure
from ..io.files import check_output_folder, read_json, staged_folder
from ..io.result_files import write_record
from ..model.parameters import ParameterError, Parameters
from ..model.quantities import QUANTITIES, Quantities
from ..validation import ResultFileError
from .protocol import data_frame, read_table, record_fields
from .sweeps import SweepError, run_sweep

__all__ = ["DEFAULT_BOX", "SurrogateInput", "PolynomialFit", "Surrogate", "parse_box", "surrogate_design",
           "build_surrogate", "fit_polynomial", "fit_surrogate", "SURROGATE_OUTPUTS", "ASSAY_OUTPUTS"]  # fmt: skip

log = logging.getLogger(__name__)

# the observables a surrogate learns: the population fit's columns are their data. Of the
# engulfment, c/a and the actin layer's thickness; of each assay, the number of its curve that
# a measurement gives (the largest force of an indentation, at its largest depth where the curve
# rises throughout; the largest aspirated length; the barrier of a transit)
SURROGATE_OUTPUTS = ("aspect_ratio", "actin_thickness_at_contact_nm")
ASSAY_OUTPUTS = {"indentation": ("max_force_nN",), "aspiration": ("max_aspirated_length_um",),
                 "transit": ("entry_force_nN",)}  # fmt: skip
# the input whose partner moves with it
LINKED_RADIUS = ("nucleus.outer_radius_um", "nucleus.inner_radius_um")
MAX_DEGREE = 6
# the default surrogate (nucdeform surrogate build without --box): the shell's modulus and
# Poisson ratio and the nucleus's radius over the ranges of T cells' nuclei; the radius stops
# at 3.1 um because a bigger, stiff nucleus buckles in the 1 um tube (measured: at 3.5 um every
# E_s >= 114 kPa, and 3.25 um at 117 kPa, met an instability), a region no surrogate represents
DEFAULT_BOX = ("nucleus.youngs_modulus_kPa=10:300:8", "nucleus.poisson_ratio=0.1:0.45:4",
               "nucleus.outer_radius_um=2.3:3.1:4")  # fmt: skip


@dataclass(frozen=True)
class SurrogateInput:
    """One dimension of the box: the parameter, its range, its grid count, and whether it
    is spaced and fitted in its logarithm."""

    name: str
    low: float
    high: float
    count: int
    log: bool

    def scaled(self, value, xp=np):
        """``value`` mapped to [-1, 1] over the box (in its log when ``log``)."""
        if self.log:
            a, b, v = math.log(self.low), math.log(self.high), xp.log(value)
        else:
            a, b, v = self.low, self.high, value
        return (2.0 * v - (a + b)) / (b - a)

    def unscaled(self, unit):
        """The value at a point ``unit`` in [0, 1] of the box."""
        unit = np.asarray(unit, dtype=float)
        if self.log:
            return np.exp(math.log(self.low) + unit * (math.log(self.high) - math.log(self.low)))
        return self.low + unit * (self.high - self.low)

    def grid(self) -> np.ndarray:
        return self.unscaled(np.linspace(0.0, 1.0, self.count))

    def contains(self, value: float, tolerance: float = 1e-9) -> bool:
        span = self.high - self.low
        return self.low - tolerance * span <= value <= self.high + tolerance * span


def parse_box(specs: Sequence[str]) -> list[SurrogateInput]:
    """``name=low:high:count`` per input; the Young's modulus of the shell is required."""
    inputs = []
    for spec in specs:
        name, _, text = (part.strip() for part in spec.partition("="))
        parts = text.split(":")
        if not name or len(parts) != 3:
            raise SweepError(f"--box expects name=low:high:count, got {spec!r}")
        try:
            low, high, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise SweepError(f"--box {spec!r}: low and high must be numbers and count an integer") from None
        inputs.append(make_input(name, low, high, count))
    return check_inputs(inputs)


def make_input(name: str, low: float, high: float, count: int) -> SurrogateInput:
    if name not in Parameters.names():
        raise SweepError(f"--box {name}: unknown parameter; known: {', '.join(Parameters.names())}")
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise SweepError(f"--box {name}: the range needs finite low < high, got {low!r}:{high!r}")
    if count < 2:
        raise SweepError(f"--box {name}: count must be >= 2 (a polynomial needs two values), got {count}")
    log_spaced = name.endswith("_kPa")
    if log_spaced and low <= 0:
        raise SweepError(f"--box {name}: a modulus's range must be > 0 kPa, got {low!r}:{high!r}")
    return SurrogateInput(name, float(low), float(high), int(count), log_spaced)


def check_inputs(inputs: Sequence[SurrogateInput]) -> list[SurrogateInput]:
    names = [i.name for i in inputs]
    if "nucleus.youngs_modulus_kPa" not in names:
        raise SweepError("a surrogate's box needs nucleus.youngs_modulus_kPa (the modulus it is fitted for)")
    if len(set(names)) != len(names):
        raise SweepError(f"a parameter appears twice in the box: {names}")
    if set(LINKED_RADIUS) <= set(names):
        raise SweepError(f"the box moves {LINKED_RADIUS[1]} with {LINKED_RADIUS[0]} (the shell's thickness "
                         "held): give the outer radius only")  # fmt: skip
    return list(inputs)


def _point(inputs: Sequence[SurrogateInput], values: Sequence[float], base: Parameters) -> dict[str, float]:
    point = {i.name: float(f"{v:.6g}") for i, v in zip(inputs, values)}
    if LINKED_RADIUS[0] in point:
        thickness = base.nucleus.outer_radius_um - base.nucleus.inner_radius_um
        point[LINKED_RADIUS[1]] = float(f"{point[LINKED_RADIUS[0]] - thickness:.6g}")
    return point


def surrogate_design(inputs: Sequence[SurrogateInput], base: Parameters, validation_points: int,
                     seed: int = 0) -> tuple[list[dict], list[dict]]:  # fmt: skip
    """The training grid and the validation sample (Sobol, scrambled with ``seed``)."""
    grids = [i.grid() for i in inputs]
    training = [_point(inputs, combo, base) for combo in itertools.product(*grids)]
    validation = []
    if validation_points > 0:
        # a sample of 2^m points keeps Sobol's balance; the first n of it are taken
        unit = qmc.Sobol(len(inputs), scramble=True, seed=seed).random(2 ** math.ceil(math.log2(validation_points)))
        validation = [_point(inputs, [i.unscaled(u) for i, u in zip(inputs, row)], base)
                      for row in unit[:validation_points]]  # fmt: skip
    return training, validation


# --------------------------------------------------------------------------- polynomial
@dataclass(frozen=True)
class PolynomialFit:
    """One observable as sum_k coefficients[k] prod_j x_j ** exponents[k, j] over the
    scaled inputs x, with its errors: the training points' leave-one-out rms and the
    validation points' rms and largest (absolute, in the observable's unit)."""

    output: str
    exponents: np.ndarray
    coefficients: np.ndarray
    degree: int
    leave_one_out_rms: float
    validation_rms: float = math.nan
    validation_max: float = math.nan
    validation_relative_rms: float = math.nan

    def evaluate(self, scaled: Sequence, xp=np):
        """The polynomial at the scaled inputs (scalars or arrays that broadcast; ``xp``:
        numpy or an array library with its interface, e.g. jax.numpy, for a sampler's
        gradients). A few array operations whatever the number of terms: each input's
        powers gathered per term, multiplied, and summed against the coefficients."""
        product = None
        for j, x in enumerate(scaled):
            x = xp.asarray(x)
            powers = xp.stack([x**p for p in range(int(self.exponents[:, j].max()) + 1)], axis=-1)
            factor = powers[..., self.exponents[:, j]]
            product = factor if product is None else product * factor
        return product @ self.coefficients

    @property
    def model_error(self) -> float:
        """The error carried into a likelihood: the validation rms where there was a
        validation, else the leave-one-out rms."""
        return self.validation_rms if math.isfinite(self.validation_rms) else self.leave_one_out_rms

    def to_json(self) -> dict[str, Any]:
        return {"output": self.output, "degree": self.degree, "exponents": self.exponents.tolist(),
                "coefficients": self.coefficients.tolist(), "leave_one_out_rms": self.leave_one_out_rms,
                "validation_rms": self.validation_rms, "validation_max": self.validation_max,
                "validation_relative_rms": self.validation_relative_rms}  # fmt: skip

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "PolynomialFit":
        def number(key):
            value = data.get(key)
            return math.nan if value is None else float(value)

        exponents = np.asarray(data["exponents"], dtype=int)
        coefficients = np.asarray(data["coefficients"], dtype=float)
        if exponents.ndim != 2 or len(exponents) != len(coefficients) or not np.all(np.isfinite(coefficients)):
            raise ValueError(f"the polynomial of {data.get('output')!r} has inconsistent terms")
        return cls(str(data["output"]), exponents, coefficients, int(data["degree"]), number("leave_one_out_rms"),
                   number("validation_rms"), number("validation_max"), number("validation_relative_rms"))  # fmt: skip


def _exponents(caps: Sequence[int], degree: int) -> np.ndarray:
    powers = [p for p in itertools.product(*(range(c + 1) for c in caps)) if sum(p) <= degree]
    return np.array(sorted(powers, key=lambda p: (sum(p), p)), dtype=int)


def _design_matrix(scaled: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    return np.prod(scaled[:, None, :] ** exponents[None, :, :], axis=2)


def fit_polynomial(output: str, scaled: np.ndarray, values: np.ndarray, caps: Sequence[int]) -> PolynomialFit:
    """The least-squares polynomial of the total degree (<= MAX_DEGREE, input j's own
    degree <= caps[j]) with the smallest leave-one-out rms error; a degree is tried only
    when the points outnumber its terms by at least two."""
    best = None
    for degree in range(1, MAX_DEGREE + 1):
        exponents = _exponents(caps, degree)
        if len(exponents) + 2 > len(values) or (best is not None and len(exponents) == len(best[1])):
            continue
        matrix = _design_matrix(scaled, exponents)
        q, r = np.linalg.qr(matrix)
        if np.min(np.abs(np.diag(r))) < 1e-10 * np.max(np.abs(np.diag(r))):
            continue  # the points do not determine these terms
        coefficients = np.linalg.solve(r, q.T @ values)
        leverage = np.sum(q**2, axis=1)
        residual = values - matrix @ coefficients
        loo = float(np.sqrt(np.mean((residual / np.clip(1.0 - leverage, 1e-12, None)) ** 2)))
        if best is None or loo < best[0]:
            best = (loo, exponents, coefficients, degree)
    if best is None:
        raise SweepError(f"{len(values)} converged points are too few to fit {output} (a linear polynomial "
                         f"in {scaled.shape[1]} inputs needs {scaled.shape[1] + 3})")  # fmt: skip
    loo, exponents, coefficients, degree = best
    return PolynomialFit(output, exponents, coefficients, degree, loo)


# --------------------------------------------------------------------------- the surrogate
@dataclass
class Surrogate:
    """The observables as polynomials over a box of parameters (see the module
    docstring), with the base cell they were solved on and the solves they rest on."""

    inputs: tuple[SurrogateInput, ...]
    fits: dict[str, PolynomialFit]
    parameters: Parameters
    training_rows: list[dict] = field(default_factory=list)
    validation_rows: list[dict] = field(default_factory=list)
    # points that did not converge (an instability, a nucleus longer than the tube, a failure)
    unusable: list[dict] = field(default_factory=list)
    directory: Path | None = None
    # the assay whose curves were solved (None: the engulfment)
    assay: str | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inputs)

    def input_named(self, name: str) -> SurrogateInput:
        for item in self.inputs:
            if item.name == name:
                return item
        raise KeyError(name)

    def base_value(self, name: str) -> float:
        return float(self.parameters.get(name))

    def check_cell(self, parameters: Parameters) -> None:
        """Refuse a cell that differs from the one the surrogate was solved on outside its
        inputs: its answers would be the surrogate's cell's, relabelled."""
        spanned = set(self.names) | ({LINKED_RADIUS[1]} if LINKED_RADIUS[0] in self.names else set())
        differ = [n for n in Parameters.names() if n not in spanned and parameters.get(n) != self.parameters.get(n)]
        if differ:
            where = "" if self.directory is None else f" in {self.directory}"
            raise ParameterError(
                "the surrogate"
                + where
                + " was solved on another cell: "
                + ", ".join(f"{n} = {self.parameters.get(n)!r} there, {parameters.get(n)!r} here" for n in differ)
                + "; build one for this cell (nucdeform surrogate build with the same --set)"
            )

    def predict(self, output: str, values: Mapping[str, Any], xp=np):
        """``output`` at ``values`` (name -> value or array; an input not given is at the
        base cell's value)."""
        if output not in self.fits:
            raise KeyError(f"this surrogate has no {output!r}; it has {', '.join(self.fits)}")
        scaled = [i.scaled(values[i.name] if i.name in values else self.base_value(i.name), xp) for i in self.inputs]
        return self.fits[output].evaluate(scaled, xp)

    # the result protocol
    @property
    def converged(self) -> bool:
        return bool(self.fits)

    @property
    def message(self) -> str:
        errors = ", ".join(f"{name} rms {fit.model_error:.3g}{_unit(name)} (degree {fit.degree})"
                           for name, fit in self.fits.items())  # fmt: skip
        box = "; ".join(f"{i.name} {i.low:g}-{i.high:g} ({i.count})" for i in self.inputs)
        return (f"surrogate over {box}: {len(self.training_rows)} training and {len(self.validation_rows)} "
                f"validation solves; held-out error {errors}")  # fmt: skip

    @property
    def events(self) -> tuple:
        return ()

    @property
    def quantities(self) -> Quantities:
        return Quantities()  # its numbers are its tables

    def to_dataframe(self):
        """The validation points: inputs, each observable solved and predicted."""
        return data_frame(self.validation_table())

    def validation_table(self) -> list[dict]:
        rows = []
        for row in self.validation_rows:
            out = {name: row[name] for name in self.names}
            for output in self.fits:
                out[output] = row.get(output)
                out[f"{output}_predicted"] = float(self.predict(output, row))
            rows.append(out)
        return rows

    def plot(self, ax=None):
        """Predicted against solved at the validation points, of c/a (else the first output)."""
        output = "aspect_ratio" if "aspect_ratio" in self.fits else next(iter(self.fits))
        return surrogate_figure(self.validation_table(), output, self.fits[output].model_error, ax=ax)

    def record(self) -> dict[str, Any]:
        return {"scenario": "surrogate", "converged": self.converged, "message": self.message, "assay": self.assay,
                "inputs": [vars(i) for i in self.inputs], "outputs": {n: f.to_json() for n, f in self.fits.items()},
                "training_points": len(self.training_rows), "validation_points": len(self.validation_rows),
                "unusable_points": self.unusable}  # fmt: skip

    def save(self, directory: str | Path) -> Path:
        """surrogate.json (the polynomials, their errors), training.csv and validation.csv."""
        with staged_folder(directory) as staging:
            _write_rows(staging / "training.csv", self.training_rows)
            _write_rows(staging / "validation.csv", self.validation_table())
            write_record(staging / "surrogate.json", self.parameters, self.record())
        self.directory = Path(directory)
        return self.directory

    @classmethod
    def load(cls, directory: str | Path) -> "Surrogate":
        directory = Path(directory)
        file = directory / "surrogate.json"
        if not file.is_file():
            raise ResultFileError(f"{directory} holds no surrogate (no surrogate.json): build one with "
                                  "nucdeform surrogate build --out DIR", file)  # fmt: skip
        held = read_json(file, "surrogate")
        with record_fields(file):
            inputs = tuple(check_inputs([make_input(i["name"], i["low"], i["high"], i["count"])
                                         for i in held["inputs"]]))  # fmt: skip
            fits = {name: PolynomialFit.from_json(data) for name, data in held["outputs"].items()}
            for fit in fits.values():
                if fit.exponents.shape[1] != len(inputs):
                    raise ValueError(f"{fit.output}'s terms have {fit.exponents.shape[1]} inputs, the box "
                                     f"{len(inputs)}")  # fmt: skip
            parameters = Parameters.from_dict(held["parameters"])
            unusable = list(held.get("unusable_points", []))
            assay = held.get("assay")
            if assay is not None and assay not in ASSAY_OUTPUTS:
                raise ValueError(f"assay {assay!r} is not one of {tuple(ASSAY_OUTPUTS)}")
        training = read_table(directory / "training.csv", "surrogate's training table")
        if len(training) != held.get("training_points"):
            raise ResultFileError(f"{directory / 'training.csv'} has {len(training)} rows, surrogate.json records "
                                  f"{held.get('training_points')} training points: the files are not one surrogate's",
                                  directory / "training.csv")  # fmt: skip
        validation = [{k: v for k, v in row.items() if not k.endswith("_predicted")}
                      for row in read_table(directory / "validation.csv", "surrogate's validation table")]  # fmt: skip
        return cls(inputs, fits, parameters, training, validation, unusable, directory, assay)


def _unit(name: str) -> str:
    unit = QUANTITIES[name].unit if name in QUANTITIES else ""
    return f" {unit}" if unit else ""


def _write_rows(path: Path, rows: list[dict]) -> None:
    columns = list(dict.fromkeys(k for row in rows for k in row))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})


def fit_surrogate(inputs: Sequence[SurrogateInput], base: Parameters, training: list[dict], validation: list[dict],
                  outputs: Sequence[str] = SURROGATE_OUTPUTS, unusable: list[dict] | None = None,
                  assay: str | None = None) -> Surrogate:  # fmt: skip
    """The polynomials fitted to the ``training`` rows (name -> value, the outputs among
    them) and checked on the ``validation`` rows."""
    inputs = tuple(inputs)
    caps = [i.count - 1 for i in inputs]
    fits = {}
    for output in outputs:
        rows = [r for r in training if _finite(r.get(output))]
        if not rows:
            continue
        scaled = np.array([[i.scaled(float(r[i.name])) for i in inputs] for r in rows])
        fit = fit_polynomial(output, scaled, np.array([float(r[output]) for r in rows]), caps)
        held = [r for r in validation if _finite(r.get(output))]
        if held:
            solved = np.array([float(r[output]) for r in held])
            predicted = fit.evaluate([i.scaled(np.array([float(r[i.name]) for r in held])) for i in inputs])
            error = np.asarray(predicted) - solved
            fit = PolynomialFit(output, fit.exponents, fit.coefficients, fit.degree, fit.leave_one_out_rms,
                                float(np.sqrt(np.mean(error**2))), float(np.max(np.abs(error))),
                                float(np.sqrt(np.mean((error / solved) ** 2))))  # fmt: skip
        fits[output] = fit
    if not fits:
        raise SweepError(f"no training point converged: the surrogate has no {', '.join(outputs)} to learn (see the "
                         "sweep's reasons)")  # fmt: skip
    return Surrogate(inputs, fits, base, list(training), list(validation), list(unusable or []), assay=assay)


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def build_surrogate(
    inputs: Sequence[SurrogateInput],
    directory: str | Path,
    parameters: Parameters | None = None,
    *,
    validation_points: int = 16,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    on_point: Callable[[dict, int, int], None] | None = None,
    assay: str | None = None,
) -> Surrogate:
    """Solve the box's grid and validation sample (a resumable sweep in
    ``directory/sweep``), fit the polynomials and write the surrogate to ``directory``.
    ``assay``: each point runs that assay's curve and the surrogate learns
    :data:`ASSAY_OUTPUTS`; else the engulfment and :data:`SURROGATE_OUTPUTS`."""
    base = Parameters() if parameters is None else parameters
    inputs = check_inputs(inputs)
    if validation_points < 0:
        raise SweepError(f"--validation-points must be >= 0, got {validation_points}")
    directory = Path(directory)
    if assay is not None and assay not in ASSAY_OUTPUTS:
        raise SweepError(f"--assay {assay!r}: one of {tuple(ASSAY_OUTPUTS)}")
    outputs = SURROGATE_OUTPUTS if assay is None else ASSAY_OUTPUTS[assay]
    check_output_folder(directory)
    training, validation = surrogate_design(inputs, base, validation_points, seed)
    try:
        summary = run_sweep(base, (), directory / "sweep", workers=workers, scheduler=scheduler, on_point=on_point,
                            warm_start=assay is None, design=training + validation, assay=assay)  # fmt: skip
    except ParameterError as error:
        raise SweepError(f"the surrogate's box: {error}") from None
    by_point = {_key(row, inputs): row for row in summary.rows}
    unusable = [{**{i.name: row.get(i.name) for i in inputs}, "status": row["status"], "reason": row["reason"]}
                for row in summary.rows if row["status"] != "converged"]  # fmt: skip
    if unusable:
        log.warning("%d of %d surrogate points did not converge (statuses %s): the surrogate is fitted without "
                    "them and does not describe their region", len(unusable), len(summary.rows),
                    sorted({u["status"] for u in unusable}))  # fmt: skip

    def rows(points):
        out = []
        for point in points:
            row = by_point.get(_key(point, inputs))
            if row is not None and row["status"] == "converged":
                out.append({**{i.name: point[i.name] for i in inputs},
                            **{o: row.get(o) for o in outputs}})  # fmt: skip
        return out

    surrogate = fit_surrogate(inputs, base, rows(training), rows(validation), outputs, unusable, assay)
    surrogate.save(directory)
    return surrogate


def _key(row: Mapping[str, Any], inputs: Sequence[SurrogateInput]) -> tuple:
    return tuple(float(f"{float(row[i.name]):.6g}") for i in inputs)
