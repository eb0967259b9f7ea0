"""The verification suite run as a result (``nucdeform verify``): every check of the finite
elements against an independent solution (:mod:`nucdeform.verification.suite`), with the
result protocol (:mod:`.protocol`)."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from ..io.figures import verification_figure
from ..io.files import read_json, staged_folder
from ..io.result_files import write_record
from ..model.quantities import Quantities
from ..validation import ParameterError
from ..verification.suite import CASES, Check, run
from .protocol import copy_folder, data_frame, record_fields
from .theret_limit import theret_limit

__all__ = ["VerificationReport", "run_verification", "VERIFICATION_CASES"]

# the suite's cases, and those that run an assay's whole curve (the orchestration's)
VERIFICATION_CASES = {**CASES, "theret_limit": theret_limit}

CHECK_COLUMNS = ("case", "what", "error", "bound", "passed")


@dataclass
class VerificationReport:
    """The checks made: each a case, the quantity compared, its relative ``error`` and
    its ``bound``; ``converged`` when every check is within its bound."""

    checks: list[Check]
    directory: Path | None = field(default=None, repr=False, compare=False)

    parameters = None  # each case sets up its own bodies, not a cell of the parameters

    @property
    def failed(self) -> list[Check]:
        return [check for check in self.checks if not check.passed]

    @property
    def converged(self) -> bool:
        return bool(self.checks) and not self.failed

    @property
    def message(self) -> str:
        failed = f"; outside: {', '.join(f'{c.case}: {c.what}' for c in self.failed)}" if self.failed else ""
        return f"{len(self.checks) - len(self.failed)} of {len(self.checks)} checks within their bounds{failed}"

    @property
    def events(self) -> tuple:
        return ()

    @property
    def quantities(self) -> Quantities:
        return Quantities()  # its numbers are its checks

    def rows(self) -> list[dict]:
        return [{"case": c.case, "what": c.what, "error": c.error, "bound": c.bound, "passed": c.passed}
                for c in self.checks]  # fmt: skip

    def to_dataframe(self):
        return data_frame(self.rows(), CHECK_COLUMNS)

    def plot(self, ax=None):
        """Each check's error over its bound (below 1: within it), on a log scale."""
        return verification_figure(self.checks, ax=ax, title=self.message[:80])

    def save(self, directory: str | Path) -> Path:
        """verification.json (the checks, versions and command) and verification.csv, atomically."""
        if self.directory is not None:
            return copy_folder(self.directory, directory)
        with staged_folder(directory) as staging:
            record = {"scenario": "verification", "converged": self.converged, "message": self.message,
                      "checks": self.rows()}  # fmt: skip
            write_record(staging / "verification.json", None, record)
            with open(staging / "verification.csv", "w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=CHECK_COLUMNS)
                writer.writeheader()
                writer.writerows(self.rows())
        return Path(directory)

    @classmethod
    def load(cls, directory: str | Path) -> "VerificationReport":
        directory = Path(directory)
        data = read_json(directory / "verification.json", "verification record")
        with record_fields(directory / "verification.json"):
            checks = [Check(c["case"], c["what"], math.inf if c["error"] is None else float(c["error"]),
                            float(c["bound"])) for c in data["checks"]]  # fmt: skip
        return cls(checks, directory)


def run_verification(
    cases: Sequence[str] | None = None, on_check: Callable[[Check], None] | None = None
) -> VerificationReport:
    """The named cases of the suite (all by default), ``on_check`` called with each check
    as it is made; an unknown case is refused before any runs."""
    unknown = [name for name in cases or [] if name not in VERIFICATION_CASES]
    if unknown:
        raise ParameterError(f"unknown verification case(s) {unknown}; the cases: {', '.join(VERIFICATION_CASES)}")
    return VerificationReport(run(list(cases) if cases else None, on_check=on_check, registry=VERIFICATION_CASES))
