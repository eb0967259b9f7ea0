"""Files and folders, written so that a fault loses nothing and leaves nothing.

Strict JSON
-----------
JSON has no NaN or infinity, and strict readers (JavaScript's, Go's, ``jq``)
refuse Python's bare ``NaN``. :func:`write_json` writes every non-finite
number as ``null`` and lists where it did, with the value it stood for, under
``"null_values"`` beside the data (``{"quantities.x_nm": "nan: not defined
for this state"}``); :func:`read_json` reads any JSON file with a strict parser
and names the file when it is unreadable, truncated or malformed.

Output folders
--------------
:func:`check_output_folder` is called by every command before it computes: a
path that is an existing file, or a folder that cannot be created or written, is
refused at once, not after the solve.

:func:`staged_folder` writes a result folder atomically. Everything is written
into a hidden temporary folder beside the target (``.NAME.partial-PID``); on
success its files are moved into the target, the *marker* files
(``result.json`` and the other files that make a folder loadable) last, after
the target's old marker was removed. At every moment the folder either has a
complete, consistent set of files with its marker, or no marker: a killed run
never leaves a half folder that loads as a result. Only the names the run
writes are replaced: nothing else in the folder is touched.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import shlex
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..validation import OutputFolderError, ResultFileError

__all__ = [
    "MARKERS",
    "invoked_as",
    "current_command",
    "strict_json_data",
    "write_json",
    "read_json",
    "check_output_folder",
    "staged_folder",
]

# the files whose presence makes a folder loadable (by nucdeform.load, kinetics --path-from,
# fit --from-sweep): moved into place last
MARKERS = ("result.json", "sweep.json", "fit.json", "contact_ellipsoid.json", "report.md", "measurement.json",
           "layer.json", "verification.json")  # fmt: skip


# the command line that is running, for the records it writes (None from Python)
_COMMAND: contextvars.ContextVar[str | None] = contextvars.ContextVar("nucdeform_command", default=None)


@contextlib.contextmanager
def invoked_as(argv: list[str]) -> Iterator[None]:
    """Within this block, every record written says it was made by ``nucdeform ARGV``."""
    token = _COMMAND.set(shlex.join(["nucdeform", *argv]))
    try:
        yield
    finally:
        _COMMAND.reset(token)


def current_command() -> str | None:
    """The command line that is writing (``nucdeform solve --set ...``), or None from Python."""
    return _COMMAND.get()


def strict_json_data(data: Any, reason: str = "not defined for this state") -> tuple[Any, dict[str, str]]:
    """``data`` with every non-finite float replaced by None, and where (dotted path ->
    "nan: reason")."""
    nulls: dict[str, str] = {}

    def clean(value: Any, where: str) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            nulls[where] = f"{value!r}: {reason}"
            return None
        if isinstance(value, dict):
            return {k: clean(v, f"{where}.{k}" if where else str(k)) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v, f"{where}[{i}]") for i, v in enumerate(value)]
        if hasattr(value, "item") and getattr(value, "ndim", None) == 0:  # a numpy scalar
            return clean(value.item(), where)
        return value

    return clean(data, ""), nulls


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as strict JSON (no NaN, no infinity: see the module docstring),
    through a temporary file renamed into place."""
    path = Path(path)
    cleaned, nulls = strict_json_data(data)
    if nulls and isinstance(cleaned, dict):
        cleaned = {**cleaned, "null_values": {**cleaned.get("null_values", {}), **nulls}}
    text = json.dumps(cleaned, indent=2, allow_nan=False) + "\n"
    temporary = path.with_name(f".{path.name}.partial-{os.getpid()}")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, path)
    return path


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not JSON (JSON has no NaN or Infinity)")


def read_json(path: str | Path, what: str = "result file") -> Any:
    """A JSON file read with a strict parser; a missing, unreadable, truncated or malformed
    file raises :class:`~nucdeform.validation.ResultFileError` naming it."""
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(f"{what} {path} is a folder, not a file", path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultFileError(f"{what} {path} does not exist", path) from None
    except UnicodeDecodeError:
        raise ResultFileError(f"{what} {path} is not text (not UTF-8): not a file nucdeform wrote", path) from None
    except OSError as error:
        raise ResultFileError(f"{what} {path} cannot be read: {error.strerror}", path) from None
    if not text.strip():
        raise ResultFileError(f"{what} {path} is empty (a run killed while writing it?)", path)
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except (json.JSONDecodeError, ValueError) as error:
        raise ResultFileError(
            f"{what} {path} is not valid JSON ({error}): truncated or edited by hand?", path
        ) from None


def check_output_folder(path: str | Path, option: str = "--out") -> Path:
    """Refuse, before anything is computed, an output folder that cannot take the results:
    an existing file, a folder that cannot be created (its parent is a file, or not
    writable), or one that is not writable. Creates nothing. Returns the path."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputFolderError(f"{option} {path} is an existing file, not a folder: choose a folder", path)
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputFolderError(f"{option} {path}: the folder is not writable", path)
        return path
    ancestor = path.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputFolderError(f"{option} {path} cannot be created: {ancestor} is a file, not a folder", path)
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputFolderError(f"{option} {path} cannot be created: {ancestor} is not writable", path)
    return path


@contextlib.contextmanager
def staged_folder(directory: str | Path, option: str = "--out") -> Iterator[Path]:
    """Write a result folder atomically (see the module docstring): yields the temporary
    folder to write into; on success its contents replace the target's, markers last; on
    an exception the temporary folder is removed and the target is left as it was."""
    final = Path(directory)
    check_output_folder(final, option)
    final.parent.mkdir(parents=True, exist_ok=True)
    for stale in final.parent.glob(f".{final.name}.partial-*"):  # left by a killed run
        shutil.rmtree(stale, ignore_errors=True)
    staging = final.parent / f".{final.name}.partial-{os.getpid()}"
    staging.mkdir()
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    final.mkdir(exist_ok=True)
    entries = sorted(staging.iterdir(), key=lambda entry: entry.name in MARKERS)
    for entry in entries:  # the old result stops loading before any of its files changes
        if entry.name in MARKERS and (final / entry.name).is_file():
            (final / entry.name).unlink()
    for entry in entries:
        target = final / entry.name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(entry, target)
    staging.rmdir()
