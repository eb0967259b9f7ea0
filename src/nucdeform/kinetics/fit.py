"""The free velocity v0 and the filament density rho_a from a measured c/a(t).

The model of a movie: c/a(t) = c/a(z(t - t0)), z(t) the trajectory of
:func:`~nucdeform.kinetics.trajectory.trajectory` for (v0, rho_a), t0 the
contact time (free). Before the path's start the nucleus has its starting
shape, after its end (full engulfment) its final one. v0 and rho_a are fitted
in logarithms (both positive, spanning decades) by least squares
(``scipy.optimize.least_squares``, from a few starts); either may be fixed.
Intervals: the estimate +- 1.96 standard errors from the Jacobian's covariance
s^2 (J^T J)^-1, s^2 the residuals' variance, in log space (so the interval is
asymmetric in the value).

Identifiability: the data identify both parameters when their estimated
correlation is below ``IDENTIFIED_CORRELATION`` and each interval spans less
than ``IDENTIFIED_SPAN`` (a factor) of its value. Where the load stays far
below the law's force scale (N k_B T / delta, or N f1) the speed is v0
throughout and rho_a has no effect on c/a(t): only v0 is identified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .laws import ForceVelocity
from .trajectory import ForceProfile, trajectory

__all__ = ["KineticsFit", "aspect_ratio_course", "fit_movie", "IDENTIFIED_CORRELATION", "IDENTIFIED_SPAN"]

IDENTIFIED_CORRELATION = 0.95
IDENTIFIED_SPAN = 10.0


def aspect_ratio_course(profile: ForceProfile, law: ForceVelocity, times_s: np.ndarray, contact_time_s: float):
    """c/a at ``times_s`` for the layer ``law`` starting the path at ``contact_time_s``."""
    course = trajectory(profile, law)
    t, ratio = course.time_s, course.aspect_ratio
    finite = np.isfinite(t)
    t, ratio = t[finite], ratio[finite]
    # a jump shows as two samples at one time: keep the later (the new branch)
    t_unique, last = np.unique(t[::-1], return_index=True)
    ratio_unique = ratio[::-1][last]
    return np.interp(np.asarray(times_s, dtype=float) - contact_time_s, t_unique, ratio_unique)


@dataclass
class KineticsFit:
    """Fitted v0 (um/s), rho_a (nm^-2) and the contact time t0 (s), each with its 95 %
    interval (None for a fixed parameter), the residuals' rms, whether both are
    identified, and a message saying what the data determine."""

    free_velocity_um_per_s: float
    filament_density_per_nm2: float
    contact_time_s: float
    intervals: dict[str, tuple[float, float] | None]
    rms_residual: float
    identified: bool
    correlation: float | None
    message: str
    fixed: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "free_velocity_um_per_s": self.free_velocity_um_per_s,
            "filament_density_per_nm2": self.filament_density_per_nm2,
            "contact_time_s": self.contact_time_s,
            "intervals_95": {k: list(v) if v else None for k, v in self.intervals.items()},
            "rms_residual": self.rms_residual,
            "both_identified": self.identified,
            "log_correlation": self.correlation,
            "fixed": self.fixed,
            "message": self.message,
        }


def fit_movie(
    profile: ForceProfile,
    settings,
    times_s: np.ndarray,
    aspect_ratios: np.ndarray,
    fix_free_velocity: bool = False,
    fix_filament_density: bool = False,
) -> KineticsFit:
    """Least squares of c/a(t) over log v0, log rho_a (unless fixed at ``settings``') and t0."""
    times_s, aspect_ratios = np.asarray(times_s, dtype=float), np.asarray(aspect_ratios, dtype=float)
    if len(times_s) < 4:
        raise ValueError(f"a kinetics fit needs at least 4 time points, got {len(times_s)}")
    if fix_free_velocity and fix_filament_density:
        raise ValueError("fixing both v0 and rho_a leaves only the contact time to fit")
    names = [n for n, fixed in (("free_velocity_um_per_s", fix_free_velocity),
                                 ("filament_density_per_nm2", fix_filament_density)) if not fixed]  # fmt: skip
    fixed = {n: getattr(settings, n) for n in ("free_velocity_um_per_s", "filament_density_per_nm2") if n not in names}

    def unpack(p):
        values = {**fixed, **{n: math.exp(v) for n, v in zip(names, p[:-1])}}
        return values, p[-1]

    def residuals(p):
        values, t0 = unpack(p)
        law = ForceVelocity.from_settings(settings, profile.base_area_um2, **values)
        return aspect_ratio_course(profile, law, times_s, t0) - aspect_ratios

    span = float(times_s.max() - times_s.min())
    # a search box far wider than the biology (v0 1e-4-10 um/s, rho_a 1e-7-10 nm^-2, the
    # contact within a span of the data either side), so that the model stays evaluable
    boxes = {"free_velocity_um_per_s": (1e-4, 10.0), "filament_density_per_nm2": (1e-7, 10.0)}
    lower = [math.log(boxes[n][0]) for n in names] + [float(times_s.min()) - span]
    upper = [math.log(boxes[n][1]) for n in names] + [float(times_s.max()) + span]
    length = float(profile.position_um[-1] - profile.position_um[0])
    v_starts = [length / span * k for k in (0.5, 1.0, 2.0)] if "free_velocity_um_per_s" in names else [None]
    rho_starts = (
        [settings.filament_density_per_nm2 * k for k in (0.3, 1.0, 3.0)]
        if "filament_density_per_nm2" in names
        else [None]
    )
    starts = [[math.log(x) for x, n in ((v, "free_velocity_um_per_s"), (rho, "filament_density_per_nm2"))
               if n in names] + [float(times_s.min())] for v in v_starts for rho in rho_starts]  # fmt: skip
    best = _best_of_starts(residuals, starts, (lower, upper))
    values, t0 = unpack(best.x)
    covariance, computed, spans = _intervals(best, names, len(times_s))
    intervals = {**{n: None for n in fixed}, **computed}
    identified, correlation, message = _identification(covariance, names, spans)
    return KineticsFit(
        values["free_velocity_um_per_s"],
        values["filament_density_per_nm2"],
        float(t0),
        intervals,
        float(math.sqrt(2 * best.cost / len(times_s))),
        identified,
        correlation,
        message,
        fixed,
    )


def _best_of_starts(residuals, starts: list[list[float]], bounds) -> Any:
    """The least-squares solution of lowest cost over ``starts`` (a start where the model
    cannot be evaluated is skipped); ValueError where none can."""
    best = None
    for start in starts:
        try:
            solution = least_squares(residuals, start, bounds=bounds, x_scale="jac", diff_step=1e-4)
        except ValueError:
            continue
        if best is None or solution.cost < best.cost:
            best = solution
    if best is None:
        raise ValueError("the kinetics fit found no start from which the model could be evaluated")
    return best


def _intervals(best, names: list[str], points: int) -> tuple[np.ndarray, dict, list[float]]:
    """The covariance of the fitted (log) parameters and t0 from the Jacobian, their 95 %
    intervals (the moduli's back on the linear scale) and how many times its value each
    log interval spans."""
    dof = max(1, points - len(best.x))
    variance = 2 * best.cost / dof
    J = best.jac
    try:
        covariance = variance * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        covariance = np.full((len(best.x), len(best.x)), np.inf)
    intervals: dict[str, tuple[float, float] | None] = {}
    spans = []
    for i, n in enumerate(names):
        sd = math.sqrt(max(covariance[i, i], 0.0)) if np.isfinite(covariance[i, i]) else math.inf
        low, high = math.exp(best.x[i] - 1.96 * sd), math.exp(min(best.x[i] + 1.96 * sd, 700.0))
        intervals[n] = (low, high)
        spans.append(high / low if low > 0 else math.inf)
    t0 = best.x[-1]
    sd_t0 = math.sqrt(max(covariance[-1, -1], 0.0)) if np.isfinite(covariance[-1, -1]) else math.inf
    intervals["contact_time_s"] = (float(t0 - 1.96 * sd_t0), float(t0 + 1.96 * sd_t0))
    return covariance, intervals, spans


def _identification(covariance: np.ndarray, names: list[str], spans: list[float]) -> tuple[bool, float | None, str]:
    """Whether the data identify the fitted parameters (each interval narrower than
    IDENTIFIED_SPAN times its value, and two not correlated beyond IDENTIFIED_CORRELATION
    in log), their log correlation, and what to say."""
    correlation = None
    if len(names) == 2 and np.all(np.isfinite(covariance[:2, :2])):
        correlation = float(covariance[0, 1] / math.sqrt(covariance[0, 0] * covariance[1, 1]))
    identified = all(s < IDENTIFIED_SPAN for s in spans) and (
        correlation is None or abs(correlation) < IDENTIFIED_CORRELATION
    )
    if len(names) == 2 and not identified:
        message = (
            "the data do not identify v0 and rho_a separately (log correlation "
            f"{correlation if correlation is not None else float('nan'):.3f}, interval spans "
            + ", ".join(f"{s:.3g}x" for s in spans)
            + "): fix one (--set kinetics.filament_density_per_nm2=... and --fix density) and fit the other"
        )
    elif not identified:
        message = f"the fitted parameter is poorly determined (its interval spans {spans[0]:.3g}x its value)"
    else:
        message = "the data identify " + " and ".join(names)
    return identified, correlation, message
