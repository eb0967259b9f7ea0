"""The package's errors, and the checks of user-set values.

The bottom of the package. Every error a user can cause is a
:class:`NucdeformError`, and names what is at fault: the parameter, the file or
the folder, its value, and what is allowed. The command line prints it as one
line and exits with its ``exit_status``: 2 for bad input, 1 for a computation
that failed (:class:`ComputationError`). Library code never raises
``SystemExit``.

Every layer validates its own settings with the checks below, before anything
is meshed or solved.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "NucdeformError",
    "ParameterError",
    "ParameterTypeError",
    "InputFileError",
    "ResultFileError",
    "OutputFolderError",
    "ComputationError",
    "number",
    "integer",
    "count",
    "positive",
    "positive_or_infinite",
    "choice",
    "poisson_ratio",
    "in_range",
    "set_field",
]


class NucdeformError(Exception):
    """The base of every error a user can cause; ``exit_status`` is the CLI's (2: bad input)."""

    exit_status = 2


class ParameterError(NucdeformError, ValueError):
    """A parameter value outside its allowed range.

    Examples
    --------
    >>> positive("mesh.size_um", -0.3)
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: mesh.size_um = -0.3 is not allowed: it must be > 0
    """


class ParameterTypeError(ParameterError, TypeError):
    """A parameter value of the wrong type (e.g. a string where a number belongs).

    Examples
    --------
    >>> number("nucleus.youngs_modulus_kPa", "sixty")
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterTypeError: nucleus.youngs_modulus_kPa must be a number, got 'sixty' (str)
    """


class InputFileError(NucdeformError, ValueError):
    """A file given as input that cannot be used: missing, a folder, unreadable, not
    UTF-8, malformed, or holding values outside their ranges. ``path`` names it."""

    def __init__(self, message: str, path: Any = None):
        super().__init__(message)
        self.path = path


class ResultFileError(InputFileError):
    """A result folder (result.json, its field files, a sweep's table) that is missing,
    malformed, or does not match what reads it."""


class OutputFolderError(NucdeformError, ValueError):
    """An output folder that cannot be written: an existing file, not creatable, not
    writable, or holding files that are not nucdeform's. ``path`` names it."""

    def __init__(self, message: str, path: Any = None):
        super().__init__(message)
        self.path = path


class ComputationError(NucdeformError, RuntimeError):
    """A computation that ran on valid input and failed (not converged, no path to
    follow): the CLI exits with status 1."""

    exit_status = 1


def number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterTypeError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return value


def integer(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ParameterTypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    return int(value)


def boolean(name: str, value: Any) -> bool:
    """A true/false setting (TOML's true and false; "true"/"false" on the command line,
    parsed by the parameters)."""
    if not isinstance(value, bool):
        raise ParameterTypeError(f"{name} must be true or false, got {value!r} ({type(value).__name__})")
    return value


def count(name: str, value: Any, minimum: int) -> int:
    """An integer setting of at least ``minimum``."""
    value = integer(name, value)
    if value < minimum:
        raise ParameterError(f"{name} = {value!r} is not allowed: it must be >= {minimum}")
    return value


def positive(name: str, value: Any) -> float:
    value = number(name, value)
    if not value > 0.0:
        raise ParameterError(f"{name} = {value!r} is not allowed: it must be > 0")
    return value


def positive_or_infinite(name: str, value: Any) -> float:
    """A value > 0, where +inf is allowed (a limit: e.g. an incompressible fluid's bulk modulus)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value == math.inf:
        return math.inf
    return positive(name, value)


def choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    """One of the strings ``options``.

    Examples
    --------
    >>> choice("nucleus.interior", "gel", ("empty", "fluid"))
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: nucleus.interior = 'gel' is not allowed: it must be one of ('empty', 'fluid')
    """
    if not isinstance(value, str) or value not in options:
        raise ParameterError(f"{name} = {value!r} is not allowed: it must be one of {options}")
    return value


def poisson_ratio(name: str, value: Any) -> float:
    value = number(name, value)
    if not -1.0 < value < 0.5:
        raise ParameterError(
            f"{name} = {value!r} is not allowed: it must lie in (-1, 0.5) "
            "(open interval; 0.5 is incompressible and not supported)"
        )
    return value


def in_range(name: str, value: float, low: float, high: float) -> float:
    if not low <= value <= high:
        raise ParameterError(f"{name} = {value!r} is not allowed: it must lie in [{low}, {high}]")
    return value


def set_field(obj: Any, name: str, value: Any) -> None:
    """Set a field of a frozen dataclass while it validates itself."""
    object.__setattr__(obj, name, value)
