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

import importlib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .model.parameters import Parameters
from .orchestration.engulfment import check_mesh, run_method
from .validation import ParameterError, ParameterTypeError

if TYPE_CHECKING:
    from .orchestration.assay_curves import AssayCurve
    from .orchestration.fitting import FitResult
    from .orchestration.loading import load
    from .orchestration.measurement import NucleiMeasurement, measure_images
    from .orchestration.path import EngulfmentPath
    from .orchestration.population import PopulationFit
    from .orchestration.results import FullEngulfmentResult, SegregatedResult
    from .orchestration.surrogate import Surrogate
    from .orchestration.sweeps import SweepSummary

# each driver's module is imported where it is first called (measured: importing every
# driver here, scipy.stats and scipy.interpolate with them, took ~1 s of `nucdeform solve`)
_LAZY = {
    "load": "nucdeform.orchestration.loading",
    "measure_images": "nucdeform.orchestration.measurement",
    "NucleiMeasurement": "nucdeform.orchestration.measurement",
    "FitResult": "nucdeform.orchestration.fitting",
    "Surrogate": "nucdeform.orchestration.surrogate",
    "PopulationFit": "nucdeform.orchestration.population",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'nucdeform.api' has no attribute {name!r}")


__all__ = ["solve", "engulfment_path", "assay", "sweep", "fit", "FitResult", "measure_nuclei", "measure_images",
           "NucleiMeasurement", "parameters_with", "load", "surrogate", "Surrogate", "fit_cells",
           "PopulationFit"]  # fmt: skip


def parameters_with(parameters: Parameters | None = None, overrides: Mapping[str, Any] | None = None,
                    **keyword_overrides: Any) -> Parameters:  # fmt: skip
    """The parameters of a run: a base with overrides applied and validated.

    Parameters
    ----------
    parameters : Parameters or mapping, optional
        The base; the paper's defaults when None; a mapping of dotted names is
        applied to the defaults, as ``overrides`` is.
    overrides : mapping, optional
        Dotted names to values, e.g. ``{"nucleus.youngs_modulus_kPa": 50}``.
    **keyword_overrides
        The same with ``__`` for the dot: ``nucleus__youngs_modulus_kPa=50``.

    Returns
    -------
    Parameters
        Validated; a bad name or value raises :class:`~nucdeform.ParameterError`
        naming it, its value and the allowed range.

    Examples
    --------
    >>> parameters_with(nucleus__youngs_modulus_kPa=50).nucleus.youngs_modulus_kPa
    50.0
    """
    values: dict[str, Any] = {}
    if parameters is None or isinstance(parameters, Mapping):
        base, values = Parameters(), dict(parameters or {})
    elif isinstance(parameters, Parameters):
        base = parameters
    else:
        raise ParameterTypeError(
            f"parameters must be Parameters, a mapping of dotted names or None, got {type(parameters).__name__}"
        )
    values.update(overrides or {})
    values.update({name.replace("__", "."): value for name, value in keyword_overrides.items()})
    return base.with_values(values) if values else base


def solve(
    parameters: Parameters | None = None,
    *,
    check_mesh_error: bool = False,
    on_step: Callable[[float, Any], None] | None = None,
    on_point: Callable[[Any], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> FullEngulfmentResult | SegregatedResult:
    """The equilibrium of the fully engulfed nucleus.

    Minimises the total elastic energy E_N + E_T of the shell and the tube under
    frictionless non-penetration ("coupled", the exact two-body contact, reached
    by growing the tube's stress-free radius to its true value), or by the
    paper's segregated contact-ellipsoid method (``method="segregated"``).

    Parameters
    ----------
    parameters : Parameters, optional
        The cell and the numerics; the paper's defaults when None.
    check_mesh_error : bool
        Also solve on a mesh half the size and store each quantity's relative change
        in ``result.discretisation_error`` (coupled only).
    on_step : callable, optional
        ``on_step(t, x)`` after each converged step of the growth path (t in [0, 1]).
    on_point : callable, optional
        The segregated method's ``on_point(point)`` after each point of its energy curve.
    on_stage : callable, optional
        ``on_stage(text)`` when a stage begins (the mesh check's second solve).
    overrides, **keyword_overrides
        As for :func:`parameters_with`.

    Returns
    -------
    Result
        ``converged``; ``message`` (where and why, if not); ``instability``;
        ``quantities`` (empty unless converged: no result dressed as one);
        ``fields(body)``, ``plot()``, ``to_dataframe()``, ``save(directory)``.

    Examples
    --------
    >>> r = solve(nucleus__youngs_modulus_kPa=100, mesh__size_um=0.6)  # doctest: +SKIP
    >>> r.converged, r.quantities.aspect_ratio < 2                   # doctest: +SKIP
    (True, True)
    """
    params = parameters_with(parameters, overrides, **keyword_overrides)
    if params.method == "segregated" and check_mesh_error:
        raise ParameterError(
            "--check-mesh (check_mesh_error) estimates the coupled solve's discretisation error; it is not "
            "available with method = segregated"
        )
    result = run_method(params, on_step=on_step, on_point=on_point)
    if check_mesh_error and result.converged:
        if on_stage is not None:
            on_stage(f"checking the mesh: the same cell at mesh size {params.mesh.size_um / 2:g} um")
        check_mesh(result, on_step=on_step)
    return result


def engulfment_path(
    parameters: Parameters | None = None,
    *,
    on_point: Callable[[Any], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> EngulfmentPath:
    """The engulfment path: the nucleus moved along the tube, with the force on the bead.

    The direct force at each position is f = -(axial reaction of the bead on the
    tube's base); f_max is its largest value along the path, and the filament
    numbers follow from it (n = f_max / f_filament over the base ring's area).

    Parameters
    ----------
    parameters : Parameters, optional
        The cell, with ``path.*`` (direction, step, hold, what to do at an instability).
    on_point : callable, optional
        Called with each converged :class:`~nucdeform.model.path.PathPoint`.
    overrides, **keyword_overrides
        As for :func:`parameters_with`.

    Returns
    -------
    EngulfmentPath
        ``points`` (position, forces, quantities), ``snaps``, ``completed``,
        ``stop_reason`` and ``summary`` (``f_max_nN``, ``z_at_f_max_um``,
        ``filament_density_per_nm2``...).

    Examples
    --------
    >>> path = engulfment_path(mesh__size_um=0.6, path__step_um=0.5)  # doctest: +SKIP
    >>> round(path.summary["f_max_nN"])                             # doctest: +SKIP
    14
    """
    from .orchestration.path import run_engulfment_path

    return run_engulfment_path(parameters_with(parameters, overrides, **keyword_overrides), on_point=on_point)


def assay(
    name: str,
    parameters: Parameters | None = None,
    *,
    check_mesh_error: bool = False,
    on_point: Callable[[Any], None] | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> AssayCurve:
    """One assay's curve: ``"indentation"`` (``nucdeform indent``), ``"aspiration"``
    (``nucdeform aspirate``) or ``"transit"`` (``nucdeform transit``).

    Parameters
    ----------
    name : str
        The assay.
    parameters : Parameters, optional
        The cell, with the assay's tool (``indenter.*``, ``pipette.*`` or ``channel.*``).
    check_mesh_error : bool
        Also run the curve on a mesh half the size: ``curve.discretisation_error``.
    on_point : callable, optional
        Called with each converged :class:`~nucdeform.orchestration.assay_curves.CurvePoint`.
    overrides, **keyword_overrides
        As for :func:`parameters_with`.

    Returns
    -------
    AssayCurve
        ``points`` (each point's ``values``: the CSV's columns), ``completed``, ``snaps``,
        ``instability``, ``summary`` (``max_force_nN`` and ``hertz_modulus_kPa``;
        ``theret_modulus_kPa``; ``entry_force_nN``...), ``save``, ``plot``.

    Examples
    --------
    >>> curve = assay("indentation", mesh__size_um=0.6, indenter__points=5)  # doctest: +SKIP
    >>> round(curve.summary["hertz_modulus_kPa"], 2)                       # doctest: +SKIP
    0.17
    """
    from .orchestration.assays import assay_named, check_curve_mesh

    runner = assay_named(name, "assay").run
    curve = runner(parameters_with(parameters, overrides, **keyword_overrides), on_point=on_point)
    if check_mesh_error and curve.converged:
        check_curve_mesh(curve)
    return curve


def sweep(
    grids: Mapping[str, Sequence[Any]],
    directory: str | Path,
    parameters: Parameters | None = None,
    *,
    workers: int | None = None,
    follow_path: bool = False,
    warm_start: bool = True,
    assay: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> SweepSummary:
    """Solve every combination of the grids' values, one folder per point.

    Parameters
    ----------
    grids : mapping
        Dotted parameter name -> the values to take (the cartesian product is solved).
    directory : path
        The sweep's folder; a rerun skips the points already finished.
    parameters : Parameters, optional
        The base of every point.
    workers : int, optional
        Local worker processes (default: all cores).
    follow_path : bool
        Also follow the engulfment path at each point (f_max and the filaments).
    warm_start : bool
        Continue each point from its neighbour in E_s (coupled method).
    assay : str, optional
        Run this assay's curve at each point instead of the engulfment (see :func:`assay`);
        its tool's settings may be swept.
    overrides, **keyword_overrides
        As for :func:`parameters_with`.

    Returns
    -------
    SweepSummary
        ``rows`` (one per point: the grid values, ``status`` converged / instability /
        failed with its ``reason``, the quantities), also in ``directory/sweep.csv``.

    Examples
    --------
    >>> s = sweep({"nucleus.youngs_modulus_kPa": [30, 60]}, "out", mesh__size_um=0.6)  # doctest: +SKIP
    >>> [row["status"] for row in s.rows]                                              # doctest: +SKIP
    ['converged', 'converged']
    """
    from .orchestration.sweeps import run_sweep

    base = parameters_with(parameters, overrides, **keyword_overrides)
    grid_list = [(name, list(values)) for name, values in grids.items()]
    for name, values in grid_list:
        base.with_values({name: values[0]})  # a bad name or value fails here, before any solve
    return run_sweep(base, grid_list, directory, workers=workers, follow_path=follow_path, warm_start=warm_start,
                     assay=assay)  # fmt: skip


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
    """The shell's Young's modulus from an observed shape.

    Minimises chi2(E_s) = ((c/a(E_s) - c/a_obs) / sd)^2 (+ the same for the
    thickness when given); the interval is where chi2 rises by 1 above its
    minimum.

    Parameters
    ----------
    aspect_ratio, aspect_ratio_sd : float
        The observed c/a and its standard deviation.
    thickness_nm, thickness_sd_nm : float, optional
        The observed actin thickness at contact (nm) and its standard deviation.
    parameters : Parameters, optional
        The cell (its nu_s and method are used); with ``from_sweep``, the sweep's when None
        (a cell that differs from the sweep's outside its grids is refused).
    bounds_kPa : (float, float)
        The E_s range searched (direct solves).
    from_sweep : path, optional
        Interpolate a finished sweep's table instead of solving.
    overrides, **keyword_overrides
        As for :func:`parameters_with`.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        Where the observation lies outside what the model gives in the range.

    Examples
    --------
    >>> fit(2.0, 0.2, from_sweep="sweep").youngs_modulus_kPa  # doctest: +SKIP
    56.2...
    """
    from .orchestration.fitting import Observation, SweepTable, fit_observation

    if from_sweep is not None and parameters is None:  # the sweep's cell, the overrides on top
        parameters = SweepTable.base_parameters(from_sweep)
    base = parameters_with(parameters, overrides, **keyword_overrides)
    observation = Observation(aspect_ratio, aspect_ratio_sd, thickness_nm, thickness_sd_nm)
    return fit_observation(observation, base, from_sweep, bounds_kPa)


def surrogate(
    box: Mapping[str, tuple[float, float, int]],
    directory: str | Path,
    parameters: Parameters | None = None,
    *,
    validation_points: int = 16,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    on_point: Callable[[dict, int, int], None] | None = None,
    assay: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keyword_overrides: Any,
) -> Surrogate:
    """A surrogate of c/a and the actin thickness at contact (or of an assay's number)
    over a box of parameters.

    Parameters
    ----------
    box : mapping
        Dotted parameter name -> (low, high, count): the training grid (moduli in their
        logarithm); ``nucleus.youngs_modulus_kPa`` is required;
        ``nucleus.outer_radius_um`` moves the inner radius with it.
    directory : path
        Where the sweep (``sweep/``, resumable) and the surrogate are written.
    validation_points : int
        Solves at a Sobol sample of the box, held out: the surrogate's error.
    assay : str, optional
        ``indentation``, ``aspiration`` or ``transit``: each point runs that assay's
        curve (its settings in ``parameters`` / ``overrides``), and the surrogate learns
        the end of it (``max_force_nN``, ``max_aspirated_length_um``, ``entry_force_nN``).

    Returns
    -------
    Surrogate
        Its ``fits`` (one polynomial per observable, with ``model_error``) and ``predict``.

    Examples
    --------
    >>> s = surrogate({"nucleus.youngs_modulus_kPa": (10, 300, 8)}, "sur")  # doctest: +SKIP
    >>> float(s.predict("aspect_ratio", {"nucleus.youngs_modulus_kPa": 60.0}))  # doctest: +SKIP
    1.93...
    """
    from .orchestration.surrogate import build_surrogate, check_inputs, make_input

    base = parameters_with(parameters, overrides, **keyword_overrides)
    inputs = check_inputs([make_input(name, *spec) for name, spec in box.items()])
    return build_surrogate(inputs, directory, base, validation_points=validation_points, seed=seed, workers=workers,
                           scheduler=scheduler, on_point=on_point, assay=assay)  # fmt: skip


def fit_cells(
    cells: str | Path,
    surrogate: str | Path | Surrogate | None = None,
    *,
    aspect_ratio_sd: float | None = None,
    fit_poisson_ratio: bool = False,
    sigma_scale: float = 0.5,
    chains: int = 4,
    warmup: int = 1000,
    draws: int = 1000,
    seed: int = 0,
    surrogate_directory: str | Path | None = None,
    parameters: Parameters | None = None,
    workers: int | None = None,
) -> PopulationFit:
    """The hierarchical fit of a population's moduli (:mod:`nucdeform.orchestration.population`).

    Parameters
    ----------
    cells : path
        A CSV, one row per cell: ``aspect_ratio``, optionally ``aspect_ratio_sd``,
        ``width_nm`` / ``width_sd_nm``, an assay's number with its sd (e.g.
        ``max_force_nN`` / ``max_force_sd_nN``) and geometry columns named as parameters.
    surrogate : path or Surrogate, optional
        A surrogate's folder; without one, one is built over the data's box in
        ``surrogate_directory`` (the sweep shows no progress here: use the CLI, or
        :func:`surrogate` with ``on_point``).
    aspect_ratio_sd : float, optional
        The sd of c/a for rows without an ``aspect_ratio_sd``.

    Returns
    -------
    PopulationFit
        ``converged`` only when the chains mixed; ``population_modulus()``,
        ``population_log_sd()``, ``cell_moduli()``.
    """
    from .orchestration.population import PopulationPriors, data_assay, data_box, fit_population, read_population
    from .orchestration.surrogate import Surrogate, build_surrogate

    if surrogate is None:
        if surrogate_directory is None:
            raise ParameterError("fit_cells without a surrogate needs surrogate_directory (where to build one)")
        built = build_surrogate(data_box(cells, fit_poisson_ratio), surrogate_directory,
                                parameters_with(parameters), workers=workers, assay=data_assay(cells))  # fmt: skip
    else:
        built = surrogate if isinstance(surrogate, Surrogate) else Surrogate.load(surrogate)
    data = read_population(cells, built, aspect_ratio_sd)
    return fit_population(data, built, priors=PopulationPriors(sigma_scale), fit_poisson_ratio=fit_poisson_ratio,
                          chains=chains, warmup=warmup, draws=draws, seed=seed)  # fmt: skip


def measure_nuclei(
    path: str | Path,
    *,
    channel: int | None = None,
    pixel_size_um: float | None = None,
    z_step_um: float | None = None,
    axes: str | None = None,
    psf_sigma_um: Sequence[float] | None = None,
    **segmentation: Any,
) -> list[dict]:
    """Semiaxes, aspect ratio, size and orientation of each nucleus in an image file.

    Semiaxes from the second moments of each segmented nucleus (sqrt(4 lambda) in
    2D, sqrt(5 lambda) in 3D, lambda the moment tensor's eigenvalues, um): of its
    mask, or with ``psf_sigma_um`` of its light with the PSF's blur removed. Needs
    the ``imaging`` extra.

    Parameters
    ----------
    path : path
        A TIFF / OME-TIFF, 2D or a z-stack.
    channel : int, optional
        The channel, needed when the file has several.
    pixel_size_um, z_step_um : float, optional
        The voxel size where the file's metadata lack it.
    axes : str, optional
        The file's axes where it does not name them (``ZYX``, ``TYX``...); a 3-D
        array with ``z_step_um`` is a z-stack.
    psf_sigma_um : sequence of float, optional
        The PSF's Gaussian sigmas (um): (y, x) or (z, y, x), e.g. from
        :func:`nucdeform.imaging.psf_sigmas_um` (see
        :func:`nucdeform.imaging.measure_nuclei`).
    **segmentation
        Options of :func:`nucdeform.imaging.segment_nuclei`.

    Returns
    -------
    list of dict
        One per nucleus, units in the keys (``major_semiaxis_um``, ``aspect_ratio``...).

    Examples
    --------
    >>> rows = measure_nuclei("nuclei.tif")  # doctest: +SKIP
    >>> rows[0]["aspect_ratio"]              # doctest: +SKIP
    1.98...
    """
    from . import imaging  # the imaging extra, not needed by the mechanics

    image = imaging.read_image(path, channel=channel, pixel_size_um=pixel_size_um, z_step_um=z_step_um, axes=axes)
    labels, _ = imaging.segment_nuclei(image, **segmentation)
    return imaging.measure_nuclei(image, labels, psf_sigma_um)
