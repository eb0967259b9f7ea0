"""The measurements' CSV tables."""

from __future__ import annotations

import csv
import logging
from pathlib import Path
from typing import Sequence

__all__ = ["write_rows"]

log = logging.getLogger(__name__)


def write_rows(rows: list[dict], columns: Sequence[str], path: str | Path) -> Path:
    """A CSV with the given columns (floats to 6 significant digits)."""
    path = Path(path)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{row[k]:.6g}" if isinstance(row[k], float) else row[k]) for k in columns})
    return path
