"""Result objects of a run, and writing them: JSON, VTU fields, a PNG figure.

``result.json`` holds ``converged``, ``parameters`` (enough to rerun:
``nucdeform solve --config`` accepts the same values), ``versions``,
``solver`` and ``quantities`` (units in the names). Fields go to one VTU file
per body (reference coordinates (r, z, 0) with the displacement as a
3-component vector, so ParaView's "Warp By Vector" shows the deformed state).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..mechanics.solver import SolveResult
from ..model.analysis import analyse
from ..model.engulfment import EngulfmentModel, solve_full_engulfment
from ..model.parameters import Parameters
from ..model.path import EngulfmentPath
from ..model.quantities import PATH_COLUMNS, Quantities, quantity_problem
from ..model.segregated import SegregatedModel, segregated_quantities
from ..validation import ComputationError, ParameterError, ResultFileError
from .fields import BodyFields, body_fields, read_fields, versions, write_body_fields
from .figures import cross_section_figure, energy_curves_figure, path_figures, save_figure
from .files import read_json, staged_folder, write_json

__all__ = [
    "Result",
    "SavedResult",
    "FullEngulfmentResult",
    "SegregatedResult",
    "run_full_engulfment",
    "engulfment_result",
    "run_segregated",
    "check_mesh",
    "refined_parameters",
    "discretisation_error",
    "save_path",
    "read_result_folder",
    "validated_result",
]


def write_result_files(directory: str | Path, parameters: Parameters, data: dict[str, Any]) -> Path:
    """The one writer of ``result.json``: ``data`` with the parameters (enough to rerun)
    and the versions, and ``parameters.toml`` beside it. Returns the JSON file."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "parameters.toml").write_text(parameters.to_toml())
    payload = {**data, "parameters": parameters.to_json_dict(), "versions": versions()}
    return write_json(directory / "result.json", payload)


BODIES = ("nucleus", "actin", "core")


class Result:
    """What every solve of the fully engulfed state gives, whichever the method.

    ``converged``; ``message`` (the solver's, saying where and why when it did
    not converge); ``quantities`` (:class:`~nucdeform.model.quantities.Quantities`,
    empty unless converged); ``parameters``; ``method``; and, where a state
    exists, its fields. Subclasses provide ``_body_states()`` or ``_fields``.

    Example
    -------
    >>> result = nucdeform.solve(nucleus__youngs_modulus_kPa=60)  # doctest: +SKIP
    >>> result.quantities.aspect_ratio                            # doctest: +SKIP
    1.93...
    """

    parameters: Parameters
    quantities: Quantities

    @property
    def method(self) -> str:
        return self.parameters.method

    @property
    def has_state(self) -> bool:
        """A converged state, or the last converged state before an instability."""
        return self.converged

    def fields(self, body: str | None = None) -> BodyFields | list[BodyFields]:
        """The nodal fields of a body in (r, z).

        Parameters
        ----------
        body : {"nucleus", "actin", "core"}, optional
            The body; every body's fields, in that order, when None.

        Returns
        -------
        BodyFields or list of BodyFields
            Reference points (um), 9-node cells, and the named nodal fields
            (displacement, energy density, Cauchy stresses in kPa).

        Raises
        ------
        ComputationError
            Where the solve left no state (it did not converge); the message says why.

        Examples
        --------
        >>> r, z = result.fields("nucleus").deformed_um.T   # doctest: +SKIP
        >>> r.max()                                          # the equatorial semiaxis a  # doctest: +SKIP
        """
        if not self.has_state:
            raise ComputationError(f"no state to give fields of: {self.message}")
        every = self._all_fields()
        if body is None:
            return every
        named = {f.body: f for f in every}
        if body not in named:
            raise KeyError(f"no body {body!r}; the bodies are {', '.join(named)}")
        return named[body]

    def _all_fields(self) -> list[BodyFields]:
        return [body_fields(b, u) for b, u in self.body_states()]

    def plot(self, ax=None, title: str | None = None):
        """The deformed r-z cross-section of both bodies, mirrored about the axis and
        coloured by the strain-energy density (kPa).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw; a new figure when None.
        title : str, optional
            The default names the method, the moduli, a, c and c/a.

        Returns
        -------
        matplotlib Figure

        Examples
        --------
        >>> fig, (left, right) = plt.subplots(1, 2)     # doctest: +SKIP
        >>> result.plot(ax=left); other.plot(ax=right)   # doctest: +SKIP
        """
        return cross_section_figure(self.fields(), ax=ax, title=_title(self) if title is None else title)

    def to_dataframe(self):
        """The quantities as a table.

        Returns
        -------
        pandas.DataFrame
            Indexed by the quantities' names, with the columns value, unit and description.

        Raises
        ------
        ImportError
            Without pandas (an optional dependency), saying how to install it.

        Examples
        --------
        >>> result.to_dataframe().loc["aspect_ratio", "value"]   # doctest: +SKIP
        """
        try:
            import pandas as pd
        except ImportError as error:  # pandas is optional
            raise ImportError("to_dataframe needs pandas: pip install pandas") from error
        rows = [(k, v, Quantities.unit(k), Quantities.description(k)) for k, v in self.quantities.items()]
        return pd.DataFrame(rows, columns=["name", "value", "unit", "description"]).set_index("name")

    @staticmethod
    def load(directory: str | Path) -> "SavedResult":
        """A result folder read back.

        Parameters
        ----------
        directory : path
            A folder written by ``save`` or by ``nucdeform solve``: result.json,
            and the VTU files where a state was written.

        Returns
        -------
        SavedResult
            ``converged``, ``message``, ``parameters``, ``quantities`` and, where the
            VTU files exist, ``fields()`` and ``plot()``.

        Examples
        --------
        >>> again = Result.load("nucdeform-out")   # doctest: +SKIP
        >>> again.quantities.aspect_ratio           # doctest: +SKIP
        """
        return SavedResult.load(directory)


SCENARIOS = ("full_engulfment", "engulfment_path", "kinetics")


def validated_result(data: Any, file: Path) -> dict[str, Any]:
    """``data`` (a result.json read back) checked against what nucdeform writes: a JSON
    object with a known ``scenario``, ``parameters`` that validate, a boolean ``converged``,
    a string ``message`` and, for a solve, ``quantities`` of known names, numbers in their
    ranges. Raises :class:`~nucdeform.validation.ResultFileError` naming the file and
    the field at fault."""

    def fault(field_name: str, problem: str) -> ResultFileError:
        return ResultFileError(f"{file}: field {field_name!r} {problem} (edited by hand, or not nucdeform's?)", file)

    if not isinstance(data, dict):
        raise ResultFileError(f"{file} holds a JSON {type(data).__name__}, not a nucdeform result object", file)
    scenario = data.get("scenario")
    if scenario not in SCENARIOS:
        raise fault("scenario", f"is {scenario!r}: it must be one of {SCENARIOS}")
    if not isinstance(data.get("parameters"), dict):
        raise fault("parameters", "is missing or not an object")
    try:
        Parameters.from_dict(data["parameters"])
    except ParameterError as error:
        raise fault("parameters", f"does not validate: {error}") from None
    if scenario == "kinetics":
        return data
    if not isinstance(data.get("converged"), bool):
        raise fault("converged", f"is {data.get('converged')!r}: it must be true or false")
    if "message" in data and not isinstance(data["message"], str):
        raise fault("message", f"is {data['message']!r}: it must be a string")
    if scenario == "full_engulfment":
        quantities = data.get("quantities")
        if not isinstance(quantities, dict):
            raise fault("quantities", "is missing or not an object")
        if data["converged"] and not quantities:
            raise fault("quantities", "is empty although the solve converged")
        for name, value in quantities.items():
            problem = quantity_problem(name, value)
            if problem is not None:
                raise fault(f"quantities.{name}", f"is wrong: {problem}")
    if scenario == "engulfment_path" and not isinstance(data.get("path"), list):
        raise fault("path", "is missing or not a list of positions")
    return data


def read_result_folder(directory: str | Path, scenario: str, what: str, hint: str) -> dict[str, Any]:
    """The validated result.json (:func:`validated_result`) of a folder that must hold a
    ``scenario`` result; ``what`` names the folder in the errors (e.g. "--path-from") and
    ``hint`` says what it takes."""
    directory = Path(directory)
    if not directory.is_dir():
        state = "does not exist" if not directory.exists() else "is a file, not a folder"
        raise ResultFileError(f"{what} {directory} {state}: {hint}", directory)
    file = directory / "result.json"
    if not file.exists():
        raise ResultFileError(f"{what} {directory} holds no result.json: {hint}", file)
    data = validated_result(read_json(file), file)
    if data["scenario"] != scenario:
        raise ResultFileError(
            f"{what} {directory} holds a {data['scenario']} result, not a {scenario} one: {hint}", file
        )
    return data


@dataclass
class SavedResult(Result):
    """A result read back from its folder: result.json and the VTU files beside it."""

    directory: Path
    data: dict[str, Any]
    parameters: Parameters
    quantities: Quantities

    @classmethod
    def load(cls, directory: str | Path) -> "SavedResult":
        directory = Path(directory)
        data = read_result_folder(directory, "full_engulfment", "result folder", "nucdeform.load reads the folders "
                                  "of nucdeform solve")  # fmt: skip
        parameters = Parameters.from_dict(data["parameters"])
        values = {k: math.nan if v is None else v for k, v in data["quantities"].items()}
        return cls(directory, data, parameters, Quantities(values))

    @property
    def converged(self) -> bool:
        return bool(self.data["converged"])

    @property
    def message(self) -> str:
        return self.data.get("message", "")

    @property
    def has_state(self) -> bool:
        return any((self.directory / f"{b}.vtu").exists() for b in BODIES)

    def _all_fields(self) -> list[BodyFields]:
        files = [self.directory / f"{b}.vtu" for b in BODIES if (self.directory / f"{b}.vtu").exists()]
        if not files:
            raise ResultFileError(
                f"{self.directory} holds no field files (nucleus.vtu, actin.vtu): written without fields, "
                "or removed since",
                self.directory,
            )
        return [read_fields(file) for file in files]

    def fields(self, body: str | None = None) -> BodyFields | list[BodyFields]:
        if body is not None and body in BODIES and not (self.directory / f"{body}.vtu").exists():
            raise ResultFileError(
                f"{self.directory / (body + '.vtu')} does not exist: the {body}'s fields were not written "
                "(or were removed)",
                self.directory / f"{body}.vtu",
            )
        return super().fields(body)


@dataclass
class FullEngulfmentResult(Result):
    """A full-engulfment solve (coupled): converged or not, and, only if converged, its
    quantities; ``solve`` is the solver's record, ``model`` the bodies and contact."""

    parameters: Parameters
    solve: SolveResult
    model: EngulfmentModel
    quantities: Quantities = field(default_factory=Quantities)
    profile: dict[str, np.ndarray] = field(default_factory=dict)
    discretisation_error: dict[str, Any] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.solve.converged

    @property
    def message(self) -> str:
        return self.solve.message

    @property
    def has_state(self) -> bool:
        return self.converged or self.solve.instability is not None

    def to_dict(self) -> dict[str, Any]:
        return {
            "converged": self.converged,
            "message": self.solve.message,
            "scenario": "full_engulfment",
            "solver": self.solve.summary(),
            "instability": self.solve.instability,
            "state_written": (
                "converged full engulfment"
                if self.converged
                else f"last converged state ({_stop_label(self.solve.instability)}), growth factor "
                f"{self.solve.load_factor:.6g}"
                if self.solve.instability
                else None
            ),
            "quantities": self.quantities.to_dict() if self.converged else {},
            **({"discretisation_error": self.discretisation_error} if self.discretisation_error else {}),
            "contact_profile": {
                k: v.tolist() if v.dtype == bool else np.round(v, 9).tolist() for k, v in self.profile.items()
            }
            if self.converged
            else {},
        }

    # ------------------------------------------------------------------ files
    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        """Write the folder atomically (:func:`nucdeform.io.files.staged_folder`): result.json,
        parameters.toml and, where a state exists, the VTU fields and cross_section.png."""
        with staged_folder(directory) as staging:
            self._write(staging, fields, figure)
        return Path(directory)

    def _write(self, directory: Path, fields: bool, figure: bool) -> None:
        write_result_files(directory, self.parameters, self.to_dict())
        # an instability keeps the last converged state before it: written, and labelled so
        state_written = self.converged or self.solve.instability is not None
        if state_written and fields:
            self.write_fields(directory)
        if state_written and figure:
            title = (
                _title(self)
                if self.converged
                else (
                    f"{_stop_label(self.solve.instability)}: last converged state, growth factor "
                    f"{self.solve.load_factor:.4g} (not engulfed)"
                )
            )
            save_figure(self.plot(title=title), directory / "cross_section.png")

    def body_states(self) -> list[tuple]:
        return list(zip(self.model.assembly.bodies, self.model.assembly.split(self.solve.x)))

    def write_fields(self, directory: Path) -> list[Path]:
        return write_body_fields(directory, self.body_states())


def _stop_label(instability: dict) -> str:
    """How a growth path that is the model's answer, not a failure, ended."""
    return "does not fit the tube" if instability.get("kind") == "does_not_fit" else "instability"


def _title(result) -> str:
    n = result.parameters.nucleus
    head = f"{result.parameters.method}, E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}"
    if not result.converged:
        return head + ": not converged (last converged state)"
    q = result.quantities
    return (
        f"{head}: a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um, "
        f"c/a = {q['aspect_ratio']:.2f}"
    )


# quantities whose value is a force balance (~0) or a tolerance, not a discretised field:
# a relative change of them says nothing about the mesh
_NOT_DISCRETISED = ("nucleus_holding_force_nN", "base_reaction_nN", "max_penetration_nm", "energy_contact_penalty_fJ")


def refined_parameters(parameters: Parameters) -> Parameters:
    """The same cell on a mesh half the size: half the element length, twice the
    elements through each wall."""
    m = parameters.mesh
    return parameters.with_values(
        {
            "mesh.size_um": 0.5 * m.size_um,
            "mesh.nucleus_wall_elements": 2 * m.nucleus_wall_elements,
            "mesh.actin_wall_elements": 2 * m.actin_wall_elements,
        }
    )


def discretisation_error(coarse: dict[str, float], fine: dict[str, float]) -> dict[str, float]:
    """A-posteriori discretisation error of each quantity: |q_fine - q| / |q_fine|,
    the relative change when the mesh is halved (quantities that are balances or
    tolerances left out)."""
    out = {}
    for key, value in coarse.items():
        if key in _NOT_DISCRETISED or key not in fine:
            continue
        reference = fine[key]
        if np.isfinite(value) and np.isfinite(reference) and reference != 0:
            out[key] = float(abs(reference - value) / abs(reference))
    return out


def check_mesh(result: "FullEngulfmentResult", on_step=None) -> "FullEngulfmentResult":
    """Solve ``result``'s cell again on a mesh half the size and store each quantity's
    relative change in ``result.discretisation_error`` (with the refined mesh's size,
    its dofs and, where the refined solve fails, why). Returns the refined result."""
    refined = run_full_engulfment(refined_parameters(result.parameters), on_step=on_step)
    info: dict[str, Any] = {
        "refined_mesh_size_um": refined.parameters.mesh.size_um,
        "refined_dofs": refined.solve.dofs,
        "refined_converged": refined.converged,
    }
    if result.converged and refined.converged:
        info["relative_change"] = discretisation_error(result.quantities, refined.quantities)
    else:
        info["message"] = refined.solve.message
    result.discretisation_error = info
    return refined


def run_full_engulfment(parameters: Parameters, on_step=None) -> FullEngulfmentResult:
    """Solve the full-engulfment growth path and analyse the converged state.

    A path that does not converge gives a result with ``converged = False``,
    its solver message, and no quantities.
    """
    model, solved = solve_full_engulfment(parameters, on_step=on_step)
    return engulfment_result(parameters, model, solved)


def engulfment_result(parameters: Parameters, model: EngulfmentModel, solved: SolveResult) -> FullEngulfmentResult:
    """The result of a solve of ``model``: analysed where it converged."""
    result = FullEngulfmentResult(parameters, solved, model)
    if solved.converged:
        quantities, result.profile = analyse(model, solved)
        result.quantities = Quantities(quantities)
    return result


# --------------------------------------------------------------------------- segregated
@dataclass
class SegregatedResult(Result):
    """The paper's segregated method for one E_s: the energy curve, its minimum and the
    two subproblems' states there. Quantities use the full-engulfment names: the shape
    is the shell's in its scaffold, the wall the tube's on the ellipsoid."""

    parameters: Parameters
    equilibrium: Any
    model: Any
    quantities: Quantities = field(default_factory=Quantities)

    @property
    def converged(self) -> bool:
        return self.equilibrium.converged

    @property
    def message(self) -> str:
        return self.equilibrium.message

    def body_states(self) -> list[tuple]:
        eq = self.equilibrium
        return [(self.model.nucleus.body, eq.nucleus.x), (self.model.actin.body, eq.actin.x)]

    def solver_summary(self) -> dict[str, Any]:
        eq, model = self.equilibrium, self.model
        results = list(model.nucleus.cache.values()) + list(model.actin.cache.values())
        return {
            "converged": eq.converged,
            "message": eq.message,
            "steps": len(eq.curve),
            "subproblem_solves": eq.subproblem_solves,
            "newton_iterations": int(sum(r.newton_iterations for r in results)),
            "wall_time_s": round(eq.wall_time_s, 3),
            "dofs": model.nucleus.body.ndof + model.actin.body.ndof,
        }

    def to_dict(self) -> dict[str, Any]:
        eq = self.equilibrium
        return {
            "converged": self.converged,
            "message": eq.message,
            "scenario": "full_engulfment",
            "method": "segregated",
            "solver": self.solver_summary(),
            "quantities": self.quantities.to_dict() if self.converged else {},
            "segregated": {
                "coincidence": self.parameters.segregated.coincidence,
                "curve": [p.to_dict() for p in eq.curve],
                "nucleus_subproblem": eq.nucleus.summary() if eq.nucleus else None,
                "actin_subproblem": eq.actin.summary() if eq.actin else None,
            },
        }

    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        """Write the folder atomically: result.json, parameters.toml, energy_curve.png and,
        where converged, the VTU fields and cross_section.png."""
        with staged_folder(directory) as staging:
            self._write(staging, fields, figure)
        return Path(directory)

    def _write(self, directory: Path, fields: bool, figure: bool) -> None:
        write_result_files(directory, self.parameters, self.to_dict())
        if figure:
            E = self.parameters.nucleus.youngs_modulus_kPa
            minima = {E: self.quantities["contact_ellipsoid_equatorial_semiaxis_um"]} if self.converged else None
            curve = energy_curves_figure(
                {E: self.equilibrium.curve},
                title=f"segregated method, nu_s = {self.parameters.nucleus.poisson_ratio:g}",
                minima=minima,
            )
            save_figure(curve, directory / "energy_curve.png")
        if self.converged and fields:
            write_body_fields(directory, self.body_states())
        if self.converged and figure:
            save_figure(self.plot(), directory / "cross_section.png")


def run_segregated(parameters: Parameters, on_point=None, model=None) -> SegregatedResult:
    """The segregated method at the parameters' E_s (``model``: a SegregatedModel to reuse)."""
    model = SegregatedModel(parameters) if model is None else model
    equilibrium = model.equilibrium(parameters.nucleus.youngs_modulus_kPa, on_point=on_point)
    result = SegregatedResult(parameters, equilibrium, model)
    if equilibrium.converged:
        result.quantities = Quantities(segregated_quantities(model, equilibrium))
    return result


# --------------------------------------------------------------------------- engulfment path
def save_path(path: EngulfmentPath, directory, fields: bool = True) -> Path:
    """path.csv, result.json, force_vs_position.png, pressure_profiles.png and, with
    ``fields``, fields/step_NNN_{nucleus,actin}.vtu with path.pvd (ParaView); written
    atomically (:func:`nucdeform.io.files.staged_folder`)."""
    with staged_folder(directory) as staging:
        _write_path(path, staging, fields)
    return Path(directory)


def _write_path(path: EngulfmentPath, directory: Path, fields: bool) -> None:
    with open(directory / "path.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PATH_COLUMNS)
        writer.writeheader()
        for row in path.rows():
            writer.writerow({k: f"{row[k]:.10g}" for k in PATH_COLUMNS})
    data = {
        "converged": path.converged,
        "completed": path.completed,
        "stop_reason": path.stop_reason,
        "snaps": path.snaps,
        "scenario": "engulfment_path",
        "direction": path.direction,
        "solver": {
            "positions": len(path.points),
            "newton_iterations": path.newton_iterations,
            "wall_time_s": round(path.wall_time_s, 3),
            "dofs": path.model.assembly.ndof,
        },
        **path.summary,
        "path": path.rows(),
    }
    write_result_files(directory, path.parameters, data)
    if path.points:
        path_figures(path, directory)
    if fields and path.points:
        folder = directory / "fields"
        folder.mkdir(exist_ok=True)
        entries = []
        bodies = path.model.assembly.bodies
        for k, point in enumerate(path.points):
            step = folder / f"step_{k:03d}"
            step.mkdir(exist_ok=True)
            for part, pair in enumerate(zip(bodies, path.model.assembly.split(point.x))):
                (file,) = write_body_fields(step, [pair])
                entries.append((point.z_nuc_um, file.relative_to(directory), part))
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "<Collection>"]
        lines += [f'<DataSet timestep="{z:.6f}" part="{part}" file="{name.as_posix()}"/>' for z, name, part in entries]
        lines += ["</Collection>", "</VTKFile>"]
        (directory / "path.pvd").write_text("\n".join(lines) + "\n")
