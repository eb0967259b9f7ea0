"""Transit through a constriction (``nucdeform transit``): the isolated nucleus pushed
into a rigid circular channel on its axis.

Set-up
------
The channel (:class:`~nucdeform.mechanics.tools.FilletedChannel`: radius R_c, its
entrance rounded with ``channel.entrance_radius_um``, ``channel.length_um`` long) opens
at the plane z = 0 of a wall, the nucleus below it (shell and interior, its meridian
refined from the leading pole out to the channel's entrance: :mod:`nucdeform.model.assays`),
touching the entrance's rounding at rest. As the engulfment path drives it, the nucleus
is held by one linear constraint, its volume-weighted mean axial displacement, stepped by
``channel.step_um``: the constraint's multiplier is the force that moves it (a uniform
body force: :func:`~nucdeform.model.engulfment.volume_mean_axial_displacement`).
Frictionless; u_r = 0 on the axis.

Outputs
-------
At each position (the nucleus's centre from the channel's mouth): the force, the
nucleus's c/a, its stored energy and the largest contact pressure. Over the path: the
entry force (the largest force, the barrier), the entry pressure (the barrier over the
channel's cross-section pi R_c^2), the work-energy check (int F dz against the stored
energy) and ``passes``: the path ends when the nucleus's trailing pole has entered the
bore (beyond the rounding). Where a move finds no equilibrium (an event says why), or
the leading pole would pass the channel's far end first (the tip would then swell free of
the bore: no longer a channel of that length), it does not pass, and the curve ends at
the last position inside, its message saying why.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.figures import curve_figure
from ..mechanics.problem import LinearConstraint
from ..mechanics.tools import FilletedChannel
from ..model.assays import AssayModel, build_assay, centre_touching_fillet_z_um
from ..model.engulfment import HOLD, volume_mean_axial_displacement
from ..model.parameters import Parameters
from ..model.quantities import TRANSIT_COLUMNS
from .assay_curves import AssayCurve, CurvePoint, follow_curve, work_energy_errors
from .results import SavedTransit

__all__ = ["TransitCurve", "build_transit", "run_transit", "resting_centre_z_um"]


def resting_centre_z_um(parameters: Parameters) -> float:
    """The centre of the undeformed nucleus touching the entrance's rounding (its circle
    centred at (R_c + rho, rho), radius rho, the mouth at z = 0)."""
    channel = parameters.channel
    return centre_touching_fillet_z_um(parameters.nucleus.outer_radius_um, channel.radius_um,
                                       channel.entrance_radius_um)  # fmt: skip


class TransitCurve(AssayCurve):
    """The transit's force curve (:class:`~nucdeform.orchestration.assay_curves.AssayCurve`)."""

    SCENARIO = "transit"
    TABLE = "transit.csv"
    COLUMNS = TRANSIT_COLUMNS
    FIGURE = "transit.png"
    INCOMPLETE_STATUS = "does_not_pass"  # pushed the channel's length without entering whole

    @property
    def passes(self) -> bool:
        """The nucleus entered the channel whole (its trailing pole inside the bore)."""
        return self.completed

    @property
    def summary(self) -> dict[str, float]:
        """The entry force and pressure, and the work-energy check."""
        if not self.points:
            return {}
        position, force = self.column("nucleus_position_um"), self.column("force_nN")
        moved = position - self.points[0].values["rest_position_um"]
        errors = work_energy_errors(force, moved, self.column("energy_total_fJ"))
        entry = float(force.max())
        return {
            "entry_force_nN": entry,
            "entry_pressure_kPa": entry / (math.pi * self.parameters.channel.radius_um**2),
            "work_energy_error": float(errors[np.argmax(np.abs(errors))]) if len(errors) else math.nan,
        }

    def to_dict(self) -> dict:
        return {**super().to_dict(), "passes": self.passes}

    def plot(self, ax=None):
        """The force against the nucleus's position."""
        return curve_figure(self.rows(), "nucleus_position_um", ("force_nN",), ax=ax, title=self.message[:70])

    @staticmethod
    def load(directory: str | Path) -> SavedTransit:
        """A transit folder read back (:class:`~nucdeform.orchestration.results.SavedTransit`)."""
        return SavedTransit.load(directory)


def build_transit(parameters: Parameters) -> AssayModel:
    """The nucleus resting against the channel's entrance."""
    R, channel = parameters.nucleus.outer_radius_um, parameters.channel
    tool = FilletedChannel(channel.radius_um, channel.entrance_radius_um, channel.length_um,
                           face_radius_um=4.0 * R)  # fmt: skip
    # fine from the leading pole out past the entrance's rounding (at both poles: a solid
    # core's blocks are symmetric about the equator)
    rim = min(1.0, (channel.radius_um + channel.entrance_radius_um) / R)
    return build_assay(parameters, {"channel": tool}, {"channel": "top"}, resting_centre_z_um(parameters),
                       (R * math.asin(rim),) * 2)  # fmt: skip


def run_transit(
    parameters: Parameters, on_point: Callable[[CurvePoint], None] | None = None, max_positions: int | None = None
) -> TransitCurve:
    """Push the nucleus into the channel until it has entered whole (the module docstring);
    ``max_positions``: stop after that many (the start of the curve; it then does not pass)."""
    parameters.check_assay("channel")
    model = build_transit(parameters)
    channel = parameters.channel
    curve = TransitCurve(parameters, model)
    rest = resting_centre_z_um(parameters)
    hold = volume_mean_axial_displacement(model.nucleus)
    moves = np.arange(1, math.ceil(channel.length_um / channel.step_um) + 1) * channel.step_um
    moves = moves[:max_positions]

    def holds(d0: float, d1: float) -> list[LinearConstraint]:
        return [LinearConstraint(HOLD, hold.dofs, hold.weights, lambda t: d0 + t * (d1 - d0))]

    def point_at(moved: float, state) -> CurvePoint:
        x = state.x
        u = model.nucleus_state(x)
        contact = model.contacts["channel"]
        values = {
            "nucleus_position_um": rest + moved,
            "rest_position_um": rest,
            "force_nN": state.multipliers_nN[HOLD],
            "aspect_ratio": model.shape(x)["aspect_ratio"],
            "energy_total_fJ": model.stored_energy(x),
            "max_contact_pressure_kPa": float(max(0.0, contact.pressure_kPa(u).max())),
            "trailing_pole_z_um": float(model.nucleus.deformed_points_rz(u)[:, 1].min()),
            "leading_pole_z_um": float(model.nucleus.deformed_points_rz(u)[:, 1].max()),
            "channel_force_nN": model.tool_force_nN("channel", x),
        }
        return CurvePoint(moved, values, state.total_newton_iterations, x)

    def work(before: CurvePoint | None, after: CurvePoint) -> float:
        f0, d0 = (0.0, 0.0) if before is None else (before.values["force_nN"], before.load)
        return 0.5 * (f0 + after.values["force_nN"]) * (after.load - d0)

    def until(point: CurvePoint) -> str | None:
        if point.values["trailing_pole_z_um"] > channel.entrance_radius_um:
            return (f"passes: the nucleus entered the channel whole at position "
                    f"{point.values['nucleus_position_um']:.3f} um (its trailing pole inside the bore)")  # fmt: skip
        return None

    ran_off = []

    def outside(point: CurvePoint) -> str | None:
        # past the bore's far end the tip is free to swell: no longer a channel of this length
        if point.values["leading_pole_z_um"] > channel.length_um:
            ran_off.append(point)
            return (f"does not pass within the channel: at position {point.values['nucleus_position_um']:.3f} um "
                    f"its leading pole would reach z = {point.values['leading_pole_z_um']:.3f} um, beyond the "
                    f"channel's far end (channel.length_um = {channel.length_um:g}), before its trailing pole "
                    f"entered the bore; the curve ends at the last position inside")  # fmt: skip
        return None

    follow_curve(curve, moves, lambda d: None, point_at, work, lambda d: f"position {rest + d:.4g} um", on_point,
                 holds=holds, until=until, complete_at_end=False, outside=outside)  # fmt: skip
    if max_positions is not None and len(curve.points) == max_positions and not curve.completed:
        curve.stop_reason = f"stopped after the first {max_positions} positions (max_positions)"
    elif not curve.completed and curve.instability is None and curve.points and not ran_off:
        curve.stop_reason = (f"does not pass within the channel: the nucleus's leading pole reached "
                             f"z = {curve.points[-1].values['leading_pole_z_um']:.3f} um before its trailing pole "
                             "entered the bore")  # fmt: skip
    return curve
