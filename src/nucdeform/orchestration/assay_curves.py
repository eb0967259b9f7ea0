"""What the assays' curves share: the loop that drives the nucleus step by step through
one load (an indenter's depth, a pipette's suction, a channel's position), the events
it meets, and the result with the protocol's members (:mod:`.protocol`) and its files.

Each step is one continuation of :func:`~nucdeform.mechanics.solver.solve` from the last
converged state (adaptive sub-steps, Newton, the contacts augmented at its end). A step
that finds no equilibrium ends the curve with an instability event (the points before
it stand). A step across which the stored energy changes by more than
``SNAP_ENERGY_SHARE`` of the work the load did on it (the trapezoid of the drive over
the step) left its branch: a snap, recorded as an event, and the curve goes on. A
step that stored more energy than the load did work (by that share) did not follow the
loading path at all: it is solved again in ``RETRY_PIECES`` smaller steps, and where
it still does, the curve ends there with an instability event (cause ``energy_gain``).
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, ClassVar, NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline

from ..io.figures import save_figure
from ..io.files import staged_folder
from ..io.result_files import write_result_files
from ..mechanics.events import Event, EventKind
from ..mechanics.solver import solve
from ..model.assays import AssayModel
from ..model.parameters import Parameters
from ..model.quantities import QUANTITIES, Quantities
from .protocol import data_frame

__all__ = ["CurvePoint", "AssayCurve", "follow_curve", "work_energy_errors", "SNAP_ENERGY_SHARE"]

# between two points the stored energy may differ from the work done by this share of the
# work before the change says the state left its branch (a snap); the trapezoid's own
# error on a smooth curve is O(step^2), a few % at the first steps of a d^(3/2) curve
SNAP_ENERGY_SHARE = 0.25
# a step that stored more energy than the load supplied (beyond that share) is solved again
# in this many pieces before the curve is ended there
RETRY_PIECES = 4
# mismatches between the stored energy and the work below this share of the stored energy
# are round-off, not a snap or a jump (a nucleus sliding free inside a channel: both ~1e-14 fJ)
ENERGY_RESOLUTION = 1e-6


class _Balance(NamedTuple):
    """A step's stored-energy change and the load's work on it (fJ), and the difference
    between them beyond which the step left its path (:data:`SNAP_ENERGY_SHARE` of the work
    and the energy's resolution)."""

    change: float
    work: float
    allowed: float

    @property
    def gained(self) -> bool:
        """More stored than supplied: off the loading path."""
        return self.change - self.work > self.allowed

    @property
    def released(self) -> bool:
        """Less stored than supplied: a snap released energy."""
        return self.work - self.change > self.allowed


@dataclass
class CurvePoint:
    """One converged point of a curve: the drive's value, every value it reports (the
    table's columns and more), its Newton iterations and its state."""

    load: float
    values: dict[str, float]
    newton_iterations: int
    x: np.ndarray = field(repr=False)

    def row(self, columns) -> dict[str, float]:
        return {k: self.values[k] for k in columns}


@dataclass
class AssayCurve:
    """An assay's curve: its points, why it ended, its snaps and instability, and its
    summary (a subclass's ``summary``), with the protocol's members."""

    parameters: Parameters
    model: AssayModel
    points: list[CurvePoint] = field(default_factory=list)
    completed: bool = False
    stop_reason: str = ""
    snaps: list[Event] = field(default_factory=list)
    instability: Event | None = None
    wall_time_s: float = 0.0
    newton_iterations: int = 0
    # set by :func:`~nucdeform.orchestration.assays.check_curve_mesh` (--check-mesh)
    discretisation_error: dict | None = None

    SCENARIO: ClassVar[str] = ""
    TABLE: ClassVar[str] = ""
    COLUMNS: ClassVar[tuple[str, ...]] = ()
    FIGURE: ClassVar[str] = ""
    # a sweep point's status where the curve stopped short with no instability
    INCOMPLETE_STATUS: ClassVar[str] = "failed"

    @property
    def converged(self) -> bool:
        """At least one point converged (a curve that ended early says so in ``message``)."""
        return bool(self.points)

    @property
    def message(self) -> str:
        return self.stop_reason

    @property
    def status(self) -> str:
        """ "converged" where the curve reached its end, else its instability's kind, else
        ``INCOMPLETE_STATUS`` (a sweep point's status)."""
        if self.completed:
            return "converged"
        return self.instability.kind.value if self.instability is not None else self.INCOMPLETE_STATUS

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self.snaps) + (() if self.instability is None else (self.instability,))

    @property
    def summary(self) -> dict[str, float]:  # pragma: no cover - every assay has its own
        raise NotImplementedError

    @property
    def quantities(self) -> Quantities:
        return Quantities({k: v for k, v in self.summary.items() if k in QUANTITIES})

    def column(self, name: str) -> np.ndarray:
        """One value at every point."""
        return np.array([p.values[name] for p in self.points])

    def rows(self) -> list[dict[str, float]]:
        return [p.row(self.COLUMNS) for p in self.points]

    def to_dataframe(self):
        """The curve's table (its CSV), one row per point."""
        return data_frame(self.rows(), self.COLUMNS)

    def to_dict(self) -> dict:
        return {
            "scenario": self.SCENARIO,
            "converged": self.converged,
            "completed": self.completed,
            "message": self.stop_reason,
            "snaps": [snap.to_dict() for snap in self.snaps],
            "instability": None if self.instability is None else self.instability.to_dict(),
            "solver": {
                "points": len(self.points),
                "newton_iterations": self.newton_iterations,
                "wall_time_s": round(self.wall_time_s, 3),
                "dofs": self.model.assembly.ndof,
            },
            **self.summary,
            **({} if self.discretisation_error is None else {"discretisation_error": self.discretisation_error}),
            "curve": self.rows(),
        }

    def save(self, directory: str | Path, figure: bool = True) -> Path:
        """The curve's CSV, result.json, parameters.toml and its figure, written atomically."""
        with staged_folder(directory) as staging:
            with open(staging / self.TABLE, "w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=self.COLUMNS)
                writer.writeheader()
                for row in self.rows():
                    writer.writerow({k: f"{row[k]:.10g}" for k in self.COLUMNS})
            write_result_files(staging, self.parameters, self.to_dict())
            if figure and self.points:
                save_figure(self.plot(), staging / self.FIGURE)
        return Path(directory)


def follow_curve(
    curve: AssayCurve,
    values: np.ndarray,
    apply: Callable[[float], None],
    point_at: Callable[[float, object], CurvePoint],
    work: Callable[[CurvePoint | None, CurvePoint], float],
    what: Callable[[float], str],
    on_point: Callable[[CurvePoint], None] | None = None,
    seated: np.ndarray | None = None,
    holds: Callable[[float, float], list] | None = None,
    until: Callable[[CurvePoint], str | None] | None = None,
    complete_at_end: bool = True,
    outside: Callable[[CurvePoint], str | None] | None = None,
) -> AssayCurve:
    """Drive ``curve.model`` through the load's ``values`` from 0 (``apply(v)`` sets it),
    each converged solve made a point by ``point_at(v, state)``; ``work(p0, p1)``
    is the work the load did between two points (p0 None: from the unloaded state) and
    ``what(v)`` names the load's value in messages ("depth 0.4 um").

    ``seated``: a state in contact with the tools, from which the first value is solved
    whole (not continued from the unloaded state): where only a load holds the nucleus
    against a tool (the pipette's suction), the unloaded state touches it at a point and
    is not held, and a continuation from it has no stiffness against the load's pull.
    ``holds(v0, v1)``: the linear constraints of a step from v0 to v1 (a hold moved along
    it, its multiplier the force that moves the nucleus). ``until(point)``: a message where
    the curve has reached its end before the last value (the nucleus has passed);
    ``complete_at_end`` False: reaching the last value without it is not the curve's end.
    ``outside(point)``: a message where a converged state is no longer the assay's (the
    nucleus has run off the end of a tool): that point is not kept, and the curve ends
    there, not completed."""
    start = time.perf_counter()
    model, settings = curve.model, curve.parameters.solver

    def solve_step(v0: float, v1: float, x, whole: bool):
        constraints = () if holds is None else holds(v0, v1)
        if whole:
            problem = model.problem(lambda t: apply(v1), constraints)
        else:
            problem = model.problem(lambda t: apply(v0 + t * (v1 - v0)), constraints)
        state = solve(problem, settings, x0=x, linear=model.linear)
        curve.newton_iterations += state.total_newton_iterations
        return state

    def solve_in_pieces(v0: float, v1: float, x):
        ends = np.linspace(v0, v1, RETRY_PIECES + 1)
        for piece0, piece1 in zip(ends[:-1], ends[1:]):
            state = solve_step(float(piece0), float(piece1), x, whole=False)
            if not state.converged:
                return state
            x = state.x
        return state

    def balance_of(point: CurvePoint | None, previous: CurvePoint | None) -> "_Balance | None":
        if point is None or previous is None:
            return None
        before, after = previous.values["energy_total_fJ"], point.values["energy_total_fJ"]
        done = work(previous, point)
        allowed = SNAP_ENERGY_SHARE * abs(done) + ENERGY_RESOLUTION * max(abs(before), abs(after))
        return _Balance(after - before, done, allowed)

    def end(cause: str, message: str, v0: float, value: float) -> None:
        apply(v0)
        curve.instability = Event(EventKind.INSTABILITY, message, body="nucleus", cause=cause,
                                  details={"last_converged": v0, "towards": value})  # fmt: skip
        curve.stop_reason = message

    x, reached, previous = None, 0.0, None
    for value in values:
        v0, value = reached, float(value)
        first_seated = previous is None and seated is not None
        state = solve_step(v0, value, seated if first_seated else x, whole=first_seated)
        point = point_at(value, state) if state.converged else None
        balance = balance_of(point, previous)
        if balance is not None and balance.gained:
            # more energy stored than the load supplied: no quasi-static path does that;
            # Newton settled on a spurious (higher) branch. Smaller steps follow the path.
            apply(v0)
            state = solve_in_pieces(v0, value, x)
            point = point_at(value, state) if state.converged else None
            balance = balance_of(point, previous)
            if balance is not None and balance.gained:
                message = (f"between {what(v0)} and {what(value)} the stored energy rose by {balance.change:.4g} fJ "
                           f"where the load did {balance.work:.4g} fJ of work, also in {RETRY_PIECES} smaller steps: "
                           "the state left the loading path for a higher-energy equilibrium (no physical path does "
                           "that); the curve ends at the last point on the path")  # fmt: skip
                end("energy_gain", message, v0, value)
                break
        if point is None:
            message = (f"no equilibrium beyond {what(v0)} (towards {what(value)}): a limit point or a bifurcation "
                       f"of the loaded nucleus; the solver: {state.message}")  # fmt: skip
            end("no_equilibrium", message, v0, value)
            break
        left = None if outside is None else outside(point)
        if left:
            curve.stop_reason = left
            break
        curve.snaps.extend(state.snaps)  # the solver's own: a jump past a limit point within the step
        if balance is not None and balance.released:
            curve.snaps.append(Event(
                EventKind.SNAP,
                f"snap between {what(v0)} and {what(value)}: the stored energy changed by {balance.change:.4g} fJ "
                f"where the load did {balance.work:.4g} fJ of work",
                body="nucleus", energy_change_fJ=balance.change - balance.work, cause="energy_imbalance",
                details={"before": v0, "after": value},
            ))  # fmt: skip
        x, reached, previous = state.x, value, point
        curve.points.append(point)
        if on_point is not None:
            on_point(point)
        reached_end = None if until is None else until(point)
        if reached_end:
            curve.completed, curve.stop_reason = True, reached_end
            break
    else:
        curve.completed = complete_at_end
        curve.stop_reason = f"reached {what(values[-1])} in {len(values)} steps"
    curve.wall_time_s = time.perf_counter() - start
    return curve


def work_energy_errors(drive, displacement, energy_fJ) -> np.ndarray:
    """(W - E) / E at each point but the first, W = int drive d(displacement) the load's
    work along a cubic spline of the drive against the displacement through the unloaded
    state (0, 0) and the points (the first point's work is the spline's extrapolation from
    zero, least accurate: it is not checked). An indentation's drive is the force and its
    displacement the depth; an aspiration's, the suction and the volume it pulls in."""
    displacement = np.concatenate([[0.0], np.asarray(displacement, float)])
    drive = np.concatenate([[0.0], np.asarray(drive, float)])
    energy = np.asarray(energy_fJ, float)
    if len(displacement) < 4 or np.any(np.diff(displacement) <= 0):
        return np.array([])
    work = CubicSpline(displacement, drive).antiderivative()(displacement[1:])
    return (work[1:] - energy[1:]) / energy[1:]
