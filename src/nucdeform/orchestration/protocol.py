"""What every result of nucdeform offers, and the small helpers its implementations share.

Every result, in memory or read back by :func:`nucdeform.load`, has:

- ``converged``: whether it is a result (a converged solve, a path with converged
  positions, a fit made, a sweep whose points all ran, images of which none failed);
- ``message``: where and why when it is not, else what it is;
- ``events``: what happened on the way (:class:`~nucdeform.mechanics.events.Event`;
  empty where nothing can happen, as in a fit);
- ``parameters``: the model's parameters it ran with (None for an image measurement,
  which runs no model);
- ``quantities``: its numbers as :class:`~nucdeform.model.quantities.Quantities`
  (empty where it has none of its own, as a sweep, whose numbers are its table);
- ``save(directory)``: its folder, written atomically; a loaded result saves again unchanged;
- ``to_dataframe()``: its table (pandas);
- ``plot(ax=None)``: its figure;
- ``load(directory)`` (a class method): the folder read back as the same type.
"""

from __future__ import annotations

import csv
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Sequence

from ..io.files import staged_folder
from ..validation import ResultFileError

__all__ = ["RESULT_MEMBERS", "data_frame", "copy_folder", "read_table", "record_fields"]

RESULT_MEMBERS = ("converged", "message", "events", "parameters", "quantities", "save", "to_dataframe", "plot", "load")


def data_frame(rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None, index: str | None = None):
    """``rows`` as a pandas DataFrame (``columns`` in order, indexed by ``index``); pandas is optional."""
    try:
        import pandas as pd
    except ImportError as error:
        raise ImportError("to_dataframe needs pandas: pip install pandas") from error
    frame = pd.DataFrame(list(rows), columns=None if columns is None else list(columns))
    return frame.set_index(index) if index is not None and index in frame else frame


def copy_folder(source: Path, directory: str | Path) -> Path:
    """The files of ``source`` written again into ``directory``, unchanged, atomically
    (:func:`~nucdeform.io.files.staged_folder`); nothing to do when they are the same folder."""
    if Path(directory).resolve() == Path(source).resolve():
        return Path(source)
    with staged_folder(directory) as staging:
        for entry in Path(source).iterdir():
            if entry.name.startswith("."):
                continue
            (shutil.copytree if entry.is_dir() else shutil.copy2)(entry, staging / entry.name)
    return Path(directory)


def read_table(file: Path, what: str) -> list[dict[str, Any]]:
    """The rows of a CSV that nucdeform wrote, numbers as floats (empty cells as None,
    text as text). Raises :class:`~nucdeform.validation.ResultFileError` naming the file."""
    if not file.is_file():
        raise ResultFileError(f"{file} does not exist: the {what} was not written (or was removed)", file)
    try:
        with open(file, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except (UnicodeDecodeError, csv.Error) as error:
        raise ResultFileError(f"{file} is not the CSV table nucdeform writes ({error})", file) from None

    def value(text: str | None) -> Any:
        if text is None or text == "":
            return None
        try:
            return float(text)
        except ValueError:
            return text

    return [{key: value(text) for key, text in row.items()} for row in rows]


@contextmanager
def record_fields(file: Path) -> Iterator[None]:
    """Reading a record's fields into a result: a field missing, of the wrong type or out
    of its range is a :class:`~nucdeform.validation.ResultFileError` naming the file."""
    try:
        yield
    except (KeyError, TypeError, ValueError) as error:  # ParameterError is a ValueError
        raise ResultFileError(f"{file} is not the record nucdeform writes ({error!r})", file) from None
