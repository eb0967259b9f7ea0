"""Indentation (``nucdeform indent``): the isolated nucleus on a rigid flat substrate,
pressed from the top along the axis by a rigid indenter moved by displacement.

Set-up
------
The nucleus (shell and interior, its poles refined: :mod:`nucdeform.model.assays`) rests
with its lower pole on the substrate, the plane z = 0, its centre at z = R_o. The
indenter, ``indenter.shape`` = ``sphere`` (a colloidal probe of radius R_t centred on the
axis) or ``flat`` (a plate), touches its upper pole at depth 0 and moves down by
``indenter.max_depth_um`` in ``indenter.points`` equal steps; each step is one
continuation (adaptive sub-steps, Newton, both contacts augmented together at its end).
Both contacts are frictionless and nothing else holds the nucleus (u_r = 0 on the
axis): it is free to move between the two tools, and the indenter's travel (the
depth) is shared by both contacts as their equilibrium decides.

Outputs
-------
At each depth: the force on the indenter (the nucleus's push back, nN; the substrate's
reaction is equal and opposite: action = reaction, checked), both contact radii, the
nucleus's semiaxes and its stored energy. Over the curve: the largest force, the modulus
a Hertz fit reports (:func:`nucdeform.model.standard.hertz_modulus_kPa`, at
``indenter.hertz_poisson_ratio``) and the work-energy check: the stored energy against
the indenter's work, int F d(depth), integrated along the curve (a cubic spline through
the points and the origin). A state that stores more or less than the work done
between two points left its branch (a snap: recorded as an event).

A step that finds no equilibrium even with sub-steps of ``solver.min_step_fraction``
of it ends the curve there with an instability event: the points before it stand.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.interpolate import CubicSpline

from ..io.figures import indentation_figure, save_figure
from ..io.files import staged_folder
from ..io.result_files import write_result_files
from ..mechanics.events import Event, EventKind
from ..mechanics.solver import solve
from ..mechanics.tools import RigidPlane, RigidSphere
from ..model.assays import AssayModel, build_assay
from ..model.parameters import Parameters
from ..model.quantities import INDENTATION_COLUMNS, Quantities
from ..model.standard import hertz_force_nN, hertz_modulus_kPa
from .protocol import data_frame
from .results import SavedIndentation

__all__ = ["IndentationPoint", "IndentationCurve", "build_indentation", "run_indentation", "work_energy_errors"]

# the substrate and a flat indenter reach this many nuclear radii from the axis: wider than
# any nucleus pressed flat to the depths allowed (indenter.max_depth_um <= R_o)
TOOL_REACH_RADII = 4.0
# between two points the stored energy may differ from the work done by this share of the
# work before the change says the state left its branch (a snap); the trapezoid's own
# error on a smooth curve is O(step^2), a few % at the first steps of a d^(3/2) curve
SNAP_ENERGY_SHARE = 0.25


@dataclass
class IndentationPoint:
    """One converged depth of the curve."""

    depth_um: float
    force_nN: float
    substrate_force_nN: float
    quantities: dict[str, float]
    newton_iterations: int
    x: np.ndarray = field(repr=False)

    def row(self) -> dict[str, float]:
        """indentation.csv's row (:data:`~nucdeform.model.quantities.INDENTATION_COLUMNS`)."""
        own = {"depth_um": self.depth_um, "force_nN": self.force_nN}
        return {k: own[k] if k in own else self.quantities[k] for k in INDENTATION_COLUMNS}


@dataclass
class IndentationCurve:
    """The indentation curve: its points, why it ended, its summary and its events."""

    parameters: Parameters
    model: AssayModel
    points: list[IndentationPoint] = field(default_factory=list)
    completed: bool = False
    stop_reason: str = ""
    snaps: list[Event] = field(default_factory=list)
    instability: Event | None = None
    wall_time_s: float = 0.0
    newton_iterations: int = 0

    @property
    def converged(self) -> bool:
        """At least one depth converged (a curve that ended early says so in ``message``)."""
        return bool(self.points)

    @property
    def message(self) -> str:
        return self.stop_reason

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self.snaps) + (() if self.instability is None else (self.instability,))

    @property
    def summary(self) -> dict[str, float]:
        """The curve's numbers: the largest force, the Hertz fit's modulus, the work-energy check."""
        if not self.points:
            return {}
        depth = np.array([p.depth_um for p in self.points])
        force = np.array([p.force_nN for p in self.points])
        energy = np.array([p.quantities["energy_total_fJ"] for p in self.points])
        indenter = self.parameters.indenter
        radius = None if indenter.shape == "flat" else indenter.radius_um
        errors = work_energy_errors(depth, force, energy)
        return {
            "max_force_nN": float(force.max()),
            "hertz_modulus_kPa": hertz_modulus_kPa(
                depth, force, indenter.hertz_poisson_ratio, self.parameters.nucleus.outer_radius_um, radius
            ),
            "work_energy_error": float(errors[np.argmax(np.abs(errors))]) if len(errors) else math.nan,
        }

    @property
    def quantities(self) -> Quantities:
        return Quantities(self.summary)

    def rows(self) -> list[dict[str, float]]:
        return [p.row() for p in self.points]

    def to_dataframe(self):
        """indentation.csv's table: one row per depth."""
        return data_frame(self.rows(), INDENTATION_COLUMNS)

    def plot(self, ax=None):
        """The force against the depth, with Hertz's curve at the fitted modulus."""
        return indentation_figure(self.rows(), self.hertz_curve(), ax=ax)

    def hertz_curve(self) -> dict[str, np.ndarray]:
        """Hertz's force at the fitted modulus, at each depth (for the figure)."""
        depth = np.array([p.depth_um for p in self.points])
        indenter = self.parameters.indenter
        radius = None if indenter.shape == "flat" else indenter.radius_um
        modulus = self.summary.get("hertz_modulus_kPa", math.nan)
        force = hertz_force_nN(depth, modulus, indenter.hertz_poisson_ratio, self.parameters.nucleus.outer_radius_um,
                               radius)  # fmt: skip
        return {"depth_um": depth, "force_nN": force, "modulus_kPa": modulus}

    @staticmethod
    def load(directory: str | Path) -> SavedIndentation:
        """An indentation folder read back (:class:`~nucdeform.orchestration.results.SavedIndentation`)."""
        return SavedIndentation.load(directory)

    def to_dict(self) -> dict:
        return {
            "scenario": "indentation",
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
            "indentation": self.rows(),
        }

    def save(self, directory: str | Path, figure: bool = True) -> Path:
        """indentation.csv, result.json, parameters.toml and indentation.png, written atomically."""
        with staged_folder(directory) as staging:
            with open(staging / "indentation.csv", "w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=INDENTATION_COLUMNS)
                writer.writeheader()
                for row in self.rows():
                    writer.writerow({k: f"{row[k]:.10g}" for k in INDENTATION_COLUMNS})
            write_result_files(staging, self.parameters, self.to_dict())
            if figure and self.points:
                save_figure(self.plot(), staging / "indentation.png")
        return Path(directory)


def work_energy_errors(depth_um, force_nN, energy_fJ) -> np.ndarray:
    """(W - E) / E at each point but the first, W = int_0^d F the indenter's work along a
    cubic spline through the origin and the points (the first point's energy is the
    spline's extrapolation from zero, least accurate: it is not checked)."""
    depth = np.concatenate([[0.0], np.asarray(depth_um, float)])
    force = np.concatenate([[0.0], np.asarray(force_nN, float)])
    energy = np.asarray(energy_fJ, float)
    if len(depth) < 4:
        return np.array([])
    work = CubicSpline(depth, force).antiderivative()(depth[1:])
    return (work[1:] - energy[1:]) / energy[1:]


def build_indentation(parameters: Parameters) -> tuple[AssayModel, Callable[[float], None]]:
    """The nucleus between the substrate and the indenter, and ``place(depth)``, which moves
    the indenter to that depth (um) from first touch."""
    radius = parameters.nucleus.outer_radius_um
    indenter = parameters.indenter
    reach = TOOL_REACH_RADII * radius
    substrate = RigidPlane(0.0, reach, "above")
    top = 2.0 * radius
    if indenter.shape == "sphere":
        tool = RigidSphere(indenter.radius_um, top + indenter.radius_um, "outside")

        def place(depth: float) -> None:
            tool.move_to(top + indenter.radius_um - depth)
    else:
        tool = RigidPlane(top, reach, "below")

        def place(depth: float) -> None:
            tool.move_to(top - depth)

    tools = {"indenter": tool, "substrate": substrate}
    model = build_assay(parameters, tools, {"indenter": "top", "substrate": "bottom"}, radius)
    return model, place


def _point(model: AssayModel, depth: float, x: np.ndarray, iterations: int) -> IndentationPoint:
    shape = model.shape(x)
    quantities = {
        "equatorial_semiaxis_um": shape["equatorial_semiaxis_um"],
        "polar_semiaxis_um": shape["polar_semiaxis_um"],
        "energy_total_fJ": model.stored_energy(x),
        "contact_radius_top_um": model.contact_radius_um("indenter", x),
        "contact_radius_bottom_um": model.contact_radius_um("substrate", x),
    }
    force = model.tool_force_nN("indenter", x)
    substrate = model.tool_force_nN("substrate", x)
    return IndentationPoint(depth, force, substrate, quantities, iterations, x)


def run_indentation(
    parameters: Parameters, on_point: Callable[[IndentationPoint], None] | None = None
) -> IndentationCurve:
    """Press the nucleus to ``indenter.max_depth_um`` (see the module docstring)."""
    start = time.perf_counter()
    model, place = build_indentation(parameters)
    curve = IndentationCurve(parameters, model)
    settings = parameters.indenter
    depths = np.linspace(0.0, settings.max_depth_um, settings.points + 1)[1:]
    x, reached, energy, force = None, 0.0, 0.0, 0.0
    for depth in depths:
        d0 = reached
        problem = model.problem(lambda t, d0=d0, d1=depth: place(d0 + t * (d1 - d0)))
        state = solve(problem, parameters.solver, x0=x, linear=model.linear)
        curve.newton_iterations += state.total_newton_iterations
        if not state.converged:
            place(d0)
            message = (f"no equilibrium beyond depth {d0:.4g} um (towards {depth:.4g} um): a limit point or a "
                       f"bifurcation of the pressed nucleus; the solver: {state.message}")  # fmt: skip
            curve.instability = Event(EventKind.INSTABILITY, message, body="nucleus", cause="no_equilibrium",
                                      details={"depth_um": d0})  # fmt: skip
            curve.stop_reason = message
            break
        point = _point(model, float(depth), state.x, state.total_newton_iterations)
        work = 0.5 * (force + point.force_nN) * (depth - d0)
        change = point.quantities["energy_total_fJ"] - energy
        if d0 > 0 and abs(change - work) > SNAP_ENERGY_SHARE * abs(work):
            curve.snaps.append(Event(
                EventKind.SNAP,
                f"snap between depth {d0:.4g} and {depth:.4g} um: the stored energy changed by {change:.4g} fJ "
                f"where the indenter did {work:.4g} fJ of work",
                body="nucleus", energy_change_fJ=change - work, cause="energy_imbalance",
                details={"depth_before_um": d0, "depth_after_um": float(depth)},
            ))  # fmt: skip
        x, reached, energy, force = state.x, float(depth), point.quantities["energy_total_fJ"], point.force_nN
        curve.points.append(point)
        if on_point is not None:
            on_point(point)
    else:
        curve.completed = True
        curve.stop_reason = f"reached the depth {settings.max_depth_um:g} um in {settings.points} steps"
    curve.wall_time_s = time.perf_counter() - start
    return curve
