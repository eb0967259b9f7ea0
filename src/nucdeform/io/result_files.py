"""result.json: the one writer of a result's record (with the parameters, the versions and
the command that made it) and its reader, which checks it against what nucdeform writes.

``result.json`` holds ``converged``, ``parameters`` (enough to rerun:
``nucdeform solve --config`` accepts the same values), ``versions``,
``command``, ``scenario`` and, for a solve, ``solver`` and ``quantities``
(units in the names).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..model.parameters import ASSAY_SECTION, Parameters
from ..model.quantities import quantity_problem
from ..validation import ParameterError, ResultFileError
from .fields import versions
from .files import current_command, read_json, write_json

__all__ = ["write_result_files", "write_record", "SCENARIOS", "validated_result", "read_result_folder"]


def write_record(file: str | Path, parameters: Parameters | None, data: dict[str, Any]) -> Path:
    """The one writer of a JSON record (result.json, fit.json, sweep.json,
    contact_ellipsoid.json, measurement.json): ``data`` with the parameters (enough to
    rerun; none for an image measurement, whose settings are in ``data``), the versions and
    the command, as strict JSON."""
    model = {} if parameters is None else {"parameters": parameters.to_json_dict()}
    payload = {**data, **model, "versions": versions(), "command": current_command()}
    return write_json(file, payload)


def write_result_files(directory: str | Path, parameters: Parameters, data: dict[str, Any]) -> Path:
    """The one writer of ``result.json``: ``data`` with the parameters (enough to rerun)
    and the versions, and ``parameters.toml`` beside it. Returns the JSON file."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "parameters.toml").write_text(parameters.to_toml())
    return write_record(directory / "result.json", parameters, data)


# the assays' curves, each a list of points under "curve"
ASSAY_SCENARIOS = tuple(ASSAY_SECTION)
SCENARIOS = ("full_engulfment", "engulfment_path", "kinetics") + ASSAY_SCENARIOS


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
    if scenario in ASSAY_SCENARIOS and not isinstance(data.get("curve"), list):
        raise fault("curve", "is missing or not a list of the curve's points")
    return data


def read_result_folder(directory: str | Path, scenario: str | None, what: str, hint: str) -> dict[str, Any]:
    """The validated result.json (:func:`validated_result`) of a folder that must hold a
    ``scenario`` result (None: any); ``what`` names the folder in the errors (e.g.
    "--path-from") and ``hint`` says what it takes."""
    directory = Path(directory)
    if not directory.is_dir():
        state = "does not exist" if not directory.exists() else "is a file, not a folder"
        raise ResultFileError(f"{what} {directory} {state}: {hint}", directory)
    file = directory / "result.json"
    if not file.exists():
        raise ResultFileError(f"{what} {directory} holds no result.json: {hint}", file)
    data = validated_result(read_json(file), file)
    if scenario is not None and data["scenario"] != scenario:
        raise ResultFileError(
            f"{what} {directory} holds a {data['scenario']} result, not a {scenario} one: {hint}", file
        )
    return data
