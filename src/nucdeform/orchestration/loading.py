"""Any result folder read back as its own type (``nucdeform.load``).

The folder's record says what it holds: ``result.json`` (a solve, an engulfment path, a
kinetics run, by its ``scenario``), ``sweep.json`` (a sweep), ``fit.json`` (a fit, or a
fit over nu_s), ``measurement.json`` (an image measurement of nuclei), ``layer.json`` (of the
actin layer's width) or ``verification.json`` (the verification suite). Each type's ``load``
reads it and its ``save`` writes it again unchanged (:mod:`.protocol`).
"""

from __future__ import annotations

from pathlib import Path

from ..io.files import read_json
from ..validation import ResultFileError
from .assay_fit import AssayFit, JointFit
from .fitting import FitResult, PoissonRangeFit
from .measurement import LayerMeasurement, NucleiMeasurement
from .results import SavedResult
from .sweeps import SweepSummary
from .verification import VerificationReport

__all__ = ["load"]


def load(directory: str | Path):
    """The result in ``directory``, as its own type.

    Parameters
    ----------
    directory : path
        A folder that nucdeform wrote: ``solve``, ``path``, ``kinetics``, ``sweep``,
        ``fit``, ``measure nuclei``, ``measure thickness`` or ``verify``.

    Returns
    -------
    result
        The folder's own type: SavedResult, SavedPath, SavedKinetics, SweepSummary,
        FitResult, PoissonRangeFit, NucleiMeasurement, LayerMeasurement or VerificationReport; each with
        ``converged``, ``message``, ``events``, ``parameters``, ``quantities``,
        ``save(dir)``, ``to_dataframe()`` and ``plot()``.

    Raises
    ------
    ResultFileError
        A folder that holds none of nucdeform's records, or one whose record is damaged (named).

    Examples
    --------
    >>> again = load("nucdeform-out")          # doctest: +SKIP
    >>> again.quantities.aspect_ratio          # doctest: +SKIP
    """
    directory = Path(directory)
    if not directory.is_dir():
        what = "is a file, not a result folder" if directory.exists() else "does not exist"
        raise ResultFileError(f"result folder {directory} {what}", directory)
    if (directory / "result.json").exists():
        return SavedResult.load(directory)
    if (directory / "sweep.json").exists():
        return SweepSummary.load(directory)
    if (directory / "fit.json").exists():
        record = read_json(directory / "fit.json", "fit record")
        if isinstance(record, dict) and "assay" in record:
            return AssayFit.load(directory)
        if isinstance(record, dict) and record.get("joint"):
            return JointFit.load(directory)
        over_nu = isinstance(record, dict) and "rows" in record
        return (PoissonRangeFit if over_nu else FitResult).load(directory)
    if (directory / "measurement.json").exists():
        return NucleiMeasurement.load(directory)
    if (directory / "layer.json").exists():
        return LayerMeasurement.load(directory)
    if (directory / "verification.json").exists():
        return VerificationReport.load(directory)
    raise ResultFileError(
        f"{directory} holds no result of nucdeform: no result.json (solve, path, kinetics), sweep.json, fit.json "
        "measurement.json, layer.json or verification.json",
        directory,
    )
