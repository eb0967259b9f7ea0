"""The Python API: the same operations as the command line, returning objects.

>>> import nucdeform
>>> result = nucdeform.solve(nucleus__youngs_modulus_kPa=60)     # doctest: +SKIP
>>> result.converged, round(result.quantities.aspect_ratio, 2)   # doctest: +SKIP
(True, 1.94)
>>> nucleus = result.fields("nucleus")                           # doctest: +SKIP
>>> fig = result.plot()                                          # doctest: +SKIP

Parameters are given as a :class:`~nucdeform.model.parameters.Parameters`,
and/or as keyword overrides whose names are the dotted parameter names with
``__`` for the dot (``nucleus__youngs_modulus_kPa=50`` sets
``nucleus.youngs_modulus_kPa``), or a mapping of dotted names. Every value is
validated before anything is meshed, with the same errors as the CLI.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import imaging
from .io.results import (
    FullEngulfmentResult,
    Result,
    SegregatedResult,
    check_mesh,
    run_full_engulfment,
    run_segregated,
)
from .model.parameters import Parameters
from .model.path import EngulfmentPath, run_engulfment_path
from .studies.fitting import DirectModel, Observation, SegregatedDirectModel, SweepTable, fit_modulus
from .studies.sweeps import SweepSummary, run_sweep

__all__ = ["solve", "engulfment_path", "sweep", "fit", "FitResult", "measure_nuclei", "parameters_with"]


def parameters_with(parameters: Parameters | None = None, overrides: Mapping[str, Any] | None = None,
                    **keyword_overrides: Any) -> Parameters:  # fmt: skip
    """``parameters`` (the paper's defaults when None) with ``overrides`` (dotted names)
    and keyword overrides (``section__name``) applied and validated."""
    base = Parameters() if parameters is None else parameters
    values = dict(overrides or {})
    values.update({name.replace("__", "."): value for name, value in keyword_overrides.items()})
    return base.with_values(values) if values else base


def solve(
    parameters: Parameters | None = None,
    *,
    check_mesh_error: bool = False,
    on_step: Callable[[float, Any], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> FullEngulfmentResult | SegregatedResult:
    """Solve the fully engulfed state by the parameters' method (``method``: "coupled",
    the exact two-body contact, or "segregated", the paper's approximation).

    Returns a :class:`~nucdeform.io.results.Result`: ``converged``, ``message``,
    ``quantities`` (empty unless converged), ``fields(body)``, ``plot()``,
    ``to_dataframe()``, ``save(directory)``. ``check_mesh_error`` solves the cell
    again on a mesh half the size and stores each quantity's relative change in
    ``result.discretisation_error`` (coupled only).

    Example
    -------
    >>> r = solve(nucleus__youngs_modulus_kPa=100, mesh__size_um=0.6)  # doctest: +SKIP
    >>> r.quantities.aspect_ratio < 2                                # doctest: +SKIP
    True
    """
    params = parameters_with(parameters, overrides, **keyword_overrides)
    if params.method == "segregated":
        if check_mesh_error:
            raise ValueError("check_mesh_error is available for the coupled method only")
        params.check_method("segregated")
        return run_segregated(params)
    result = run_full_engulfment(params, on_step=on_step)
    if check_mesh_error and result.converged:
        check_mesh(result, on_step=on_step)
    return result


def engulfment_path(
    parameters: Parameters | None = None,
    *,
    on_point: Callable[[Any], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> EngulfmentPath:
    """The nucleus moved along the tube (``path.*`` settings) with the force on the bead
    at each position; ``path.summary`` holds f_max and the filament numbers."""
    return run_engulfment_path(parameters_with(parameters, overrides, **keyword_overrides), on_point=on_point)


def sweep(
    grids: Mapping[str, Sequence[Any]],
    directory: str | Path,
    parameters: Parameters | None = None,
    *,
    workers: int | None = None,
    follow_path: bool = False,
    warm_start: bool = True,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> SweepSummary:
    """Solve every combination of ``grids`` (dotted name -> values) into ``directory``
    (resumable: finished points are kept), in parallel on ``workers`` processes. A
    failed point is recorded with its reason; ``summary.rows`` holds one row per
    point (also written to ``directory/sweep.csv``)."""
    base = parameters_with(parameters, overrides, **keyword_overrides)
    grid_list = [(name, list(values)) for name, values in grids.items()]
    for name, values in grid_list:
        base.with_values({name: values[0]})  # a bad name or value fails here, before any solve
    return run_sweep(base, grid_list, directory, workers=workers, follow_path=follow_path, warm_start=warm_start)


@dataclass(frozen=True)
class FitResult:
    """The fitted shell modulus: ``youngs_modulus_kPa`` with its ``interval_kPa``
    (where chi2 rises by 1), at ``poisson_ratio``, by ``method``; ``model_points``:
    E_s (kPa) -> the quantities solved on the way."""

    youngs_modulus_kPa: float
    interval_kPa: tuple[float, float]
    poisson_ratio: float
    method: str
    message: str
    model_points: dict[float, dict] = field(default_factory=dict)


def fit(
    aspect_ratio: float,
    aspect_ratio_sd: float,
    *,
    thickness_nm: float | None = None,
    thickness_sd_nm: float | None = None,
    parameters: Parameters | None = None,
    bounds_kPa: tuple[float, float] = (10.0, 200.0),
    from_sweep: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> FitResult:
    """Fit E_s to an observed c/a (and optionally the actin layer's thickness) by
    direct solves at the parameters' nu_s and method, or by interpolating a sweep's
    table (``from_sweep``, a sweep folder). Raises ValueError where the observation
    lies outside what the model gives in the range."""
    base = parameters_with(parameters, overrides, **keyword_overrides)
    observation = Observation(aspect_ratio, aspect_ratio_sd, thickness_nm, thickness_sd_nm)
    nu = base.nucleus.poisson_ratio
    if from_sweep is not None:
        model = SweepTable(from_sweep, nu)
        bounds_kPa = model.bounds
    else:
        model = SegregatedDirectModel(base) if base.method == "segregated" else DirectModel(base)
    best, interval, message = fit_modulus(observation, model, bounds_kPa)
    return FitResult(best, tuple(interval), nu, base.method, message, dict(getattr(model, "solved", {})))


def measure_nuclei(
    path: str | Path,
    *,
    channel: int | None = None,
    pixel_size_um: float | None = None,
    z_step_um: float | None = None,
    **segmentation: Any,
) -> list[dict]:
    """Semiaxes, aspect ratio, size and orientation of each nucleus in an image file
    (TIFF/OME-TIFF, 2D or a z-stack), one dict per nucleus with units in the keys;
    ``segmentation``: options of :func:`nucdeform.imaging.segment_nuclei`."""
    image = imaging.read_image(path, channel=channel, pixel_size_um=pixel_size_um, z_step_um=z_step_um)
    return imaging.measure_nuclei(image, imaging.segment_nuclei(image, **segmentation))


load = Result.load
