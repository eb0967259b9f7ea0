"""Micropipette aspiration (``nucdeform aspirate``): the isolated nucleus against the
mouth of a rigid pipette on its axis, sucked in by a pressure difference.

Set-up
------
The pipette (:class:`~nucdeform.mechanics.tools.FilletedPipette`: inner radius R_p,
wall w, both edges of its mouth filleted with the lip radius rho) stands on the axis
with its mouth plane at z = 0, opening downwards. The nucleus (shell and interior:
:mod:`nucdeform.model.assays`) sits below it, touching the inner lip's fillet, its
meridian refined from the pole out past the outer lip (``mesh.pole_size_um``), where
the tongue forms. Nothing holds it but the pipette (frictionless; u_r = 0 on the axis):
the suction pulls it against the lip.

The load
--------
The suction dP (``pipette.max_pressure_kPa`` in ``pipette.points`` steps,
:func:`~nucdeform.orchestration.assay_curves.follow_curve`) acts on the part of the
nucleus's outer surface inside the bore's cylinder r < R_p: the tongue, from its tip down
to where it meets the lip (:class:`~nucdeform.mechanics.loads.Suction`).

- It is a follower load, normal to the deformed surface, and conservative: its potential
  is -dP V_in, V_in the nucleus's volume inside the cylinder r < R_p above a plane a
  nuclear radius below the mouth (``SUCTION_FLOOR_RADII``). The nucleus is wider than the
  bore there, so the only surface inside the cylinder above it is the tongue, and V_in's
  variation is exactly the suction on the tongue. The part that carries the suction is
  decided by the deformed positions at every Newton iteration, as the surface slides in.
- Its net axial force is exactly dP pi R_p^2 (the nucleus fills the bore where it meets
  the lip): the force Theret's analysis assumes. The surface on the lip, outside the
  bore's radius, carries none; the bore's radius is rounded (C2) over rho / 2 so that the
  load's derivatives are continuous as the surface crosses it.
- The plane is far below the mouth, not in it: a tongue pressed flat on the pipette's
  face has its rim within a lip radius of the mouth plane, and a step across that plane
  would have sucked its rim only in part (for a sphere 40 times wider than the bore, half
  the pull was lost so).
- Outside the pipette the pressure is the reference (no load).

Outputs
-------
At each suction: the aspirated length (the tongue's tip beyond the mouth plane z = 0),
the cavity's volume ratio and the stored energy. Over the curve: the largest length,
the modulus Theret's half-space law reads from the initial slope (its first step, from
the unloaded state, with ``pipette.theret_wall_function``) and the work-energy check
(the stored energy against int dP dV_in). A step that finds no equilibrium (the nucleus
drawn into the pipette past a limit pressure) ends the curve with an instability event.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.figures import curve_figure
from ..mechanics.loads import EnclosedVolume, Suction
from ..mechanics.tools import FilletedPipette
from ..model.assays import AssayModel, build_assay, centre_touching_fillet_z_um
from ..model.parameters import Parameters
from ..model.quantities import ASPIRATION_COLUMNS
from ..model.standard import theret_modulus_kPa
from ..validation import ComputationError
from .assay_curves import AssayCurve, CurvePoint, follow_curve, work_energy_errors
from .results import SavedAspiration

__all__ = ["AspirationCurve", "build_aspiration", "run_aspiration", "resting_centre_z_um"]

# the pipette's length in nuclear radii: longer than any tongue before the nucleus is drawn in
PIPETTE_LENGTH_RADII = 4.0
# the suction's edges (across the bore's radius and its plane), as a share of the lip radius
SUCTION_EDGE_SHARE = 0.5
# the suction's plane, in nuclear radii below the mouth: the nucleus is wider than the bore
# there, so the surface inside the bore's cylinder beyond it is the tongue alone, however
# close to the mouth plane the tongue's rim lies (a nucleus pressed flat on the pipette's face)
SUCTION_FLOOR_RADII = 1.0
# ... and its band's width, in nuclear radii: wide, so that coarse elements resolve it
SUCTION_FLOOR_WIDTH_RADII = 0.5
# the suction's net pull must be dP pi R_p^2 to this share (2e-4 at mesh 0.6): beyond it the
# floor has met the surface inside the bore's cylinder (a nucleus drawn far in) and the load
# is no longer the pipette's
SUCTION_PULL_TOLERANCE = 0.01
# the first suction is solved from the nucleus moved this share of a pole element into the lip
SEATING_SHARE = 0.05


def resting_centre_z_um(parameters: Parameters) -> float:
    """The centre of the undeformed nucleus (radius R) touching the inner lip's fillet (its
    circle centred at (R_p + rho, rho), radius rho, with the mouth plane at z = 0)."""
    pipette = parameters.pipette
    return centre_touching_fillet_z_um(parameters.nucleus.outer_radius_um, pipette.inner_radius_um,
                                       pipette.lip_radius_um)  # fmt: skip


class AspirationCurve(AssayCurve):
    """The aspiration curve (:class:`~nucdeform.orchestration.assay_curves.AssayCurve`):
    each point's ``values`` hold aspiration.csv's columns, ``suction_volume_um3`` (V_in) and
    the axial forces of the suction on the nucleus and of the nucleus on the pipette, nN
    (nothing else holds the nucleus: they balance)."""

    SCENARIO = "aspiration"
    TABLE = "aspiration.csv"
    COLUMNS = ASPIRATION_COLUMNS
    FIGURE = "aspiration.png"
    # the unloaded nucleus's cap beyond the mouth plane (um), and its volume within the bore
    # beyond the suction's plane (um^3): where the curve starts
    resting_length_um = math.nan
    resting_volume_um3 = math.nan

    @property
    def summary(self) -> dict[str, float]:
        """The curve's numbers: the largest length, Theret's modulus, the work-energy check."""
        if not self.points:
            return {}
        pressure, length = self.column("pressure_kPa"), self.column("aspirated_length_um")
        volume = self.column("suction_volume_um3") - self.resting_volume_um3
        errors = work_energy_errors(pressure, volume, self.column("energy_total_fJ"))
        pipette = self.parameters.pipette
        return {
            "theret_modulus_kPa": theret_modulus_kPa(
                pressure[0], length[0] - self.resting_length_um, pipette.inner_radius_um, pipette.theret_wall_function
            ),  # fmt: skip
            "max_aspirated_length_um": float(length.max()),
            "work_energy_error": float(errors[np.argmax(np.abs(errors))]) if len(errors) else math.nan,
        }

    def plot(self, ax=None):
        """The aspirated length against the suction."""
        return curve_figure(self.rows(), "pressure_kPa", ("aspirated_length_um",), ax=ax, title=self.message[:70])

    @staticmethod
    def load(directory: str | Path) -> SavedAspiration:
        """An aspiration folder read back (:class:`~nucdeform.orchestration.results.SavedAspiration`)."""
        return SavedAspiration.load(directory)

    def to_dict(self) -> dict:
        return {**super().to_dict(), "resting_length_um": self.resting_length_um}


def build_aspiration(parameters: Parameters) -> tuple[AssayModel, Suction]:
    """The nucleus resting against the pipette's mouth, and the suction on it (its pressure
    set by ``suction.scale``, per kPa)."""
    R, pipette = parameters.nucleus.outer_radius_um, parameters.pipette
    rho = pipette.lip_radius_um
    tool = FilletedPipette(pipette.inner_radius_um, pipette.wall_um, rho, 0.0, PIPETTE_LENGTH_RADII * R)
    # fine from the pole out past the outer lip, where the tongue forms and slides in (at both
    # poles: a solid core's blocks are laid out symmetric about the equator)
    rim = min(1.0, (pipette.inner_radius_um + pipette.wall_um) / R)
    fine_arcs = (R * math.asin(rim),) * 2
    suction = []

    def suction_on(shell):
        bore = pipette.inner_radius_um
        term = Suction(shell, "outer", 1.0, -SUCTION_FLOOR_RADII * R, bore, None, SUCTION_EDGE_SHARE * rho,
                       mouth_width_um=SUCTION_FLOOR_WIDTH_RADII * R)  # fmt: skip
        term.scale = 0.0
        suction.append(term)
        return term

    model = build_assay(parameters, {"pipette": tool}, {"pipette": "top"}, resting_centre_z_um(parameters), fine_arcs,
                        terms=(suction_on,))  # fmt: skip
    return model, suction[0]


def run_aspiration(parameters: Parameters, on_point: Callable[[CurvePoint], None] | None = None) -> AspirationCurve:
    """Suck the nucleus in up to ``pipette.max_pressure_kPa`` (see the module docstring)."""
    parameters.check_assay("pipette")
    model, suction = build_aspiration(parameters)
    cavity = EnclosedVolume(model.nucleus, "inner")
    settings = parameters.pipette
    pressures = np.linspace(0.0, settings.max_pressure_kPa, settings.points + 1)[1:]
    curve = AspirationCurve(parameters, model)
    rest = np.zeros(model.nucleus.ndof)
    curve.resting_length_um = float(model.nucleus.mesh.points_rz[:, 1].max())
    curve.resting_volume_um3 = suction.volume(rest)

    def apply(pressure: float) -> None:
        suction.scale = pressure

    def point_at(pressure: float, state) -> CurvePoint:
        x = state.x
        u = model.nucleus_state(x)
        values = {
            "pressure_kPa": pressure,
            "aspirated_length_um": float(model.nucleus.deformed_points_rz(u)[:, 1].max()),
            "nucleus_volume_ratio": cavity.value(u) / cavity.reference_um3,
            "energy_total_fJ": model.stored_energy(x),
            "suction_volume_um3": suction.volume(u),
            "pipette_force_nN": model.tool_force_nN("pipette", x),
            "suction_force_nN": -float(suction.gradient(u)[0][0::2].sum()),
        }
        intended = pressure * math.pi * settings.inner_radius_um**2
        if pressure > 0 and abs(values["suction_force_nN"] / intended - 1.0) > SUCTION_PULL_TOLERANCE:
            raise ComputationError(
                f"at suction {pressure:.4g} kPa the suction pulls {values['suction_force_nN']:.4g} nN, not "
                f"dP pi R_p^2 = {intended:.4g} nN: the surface inside the bore's cylinder reaches the suction's "
                f"plane {SUCTION_FLOOR_RADII:g} nuclear radii below the mouth, and the load is no longer the "
                "pipette's (the tongue is not alone inside the bore)"
            )
        return CurvePoint(pressure, values, state.total_newton_iterations, x)

    def work(before: CurvePoint | None, after: CurvePoint) -> float:
        p0, v0 = (
            (0.0, curve.resting_volume_um3) if before is None else (before.load, before.values["suction_volume_um3"])
        )
        return 0.5 * (p0 + after.load) * (after.values["suction_volume_um3"] - v0)

    # the first suction solved from the nucleus moved into the lip by a twentieth of a pole
    # element: in contact, so that the lip holds it against the pull from the first iteration
    seated = np.zeros(model.assembly.ndof)
    seated[0 : model.assembly.ndof : 2] = SEATING_SHARE * parameters.mesh.pole_size_um
    follow_curve(curve, pressures, apply, point_at, work, lambda p: f"suction {p:.4g} kPa", on_point, seated)
    if curve.instability is not None and curve.points:
        # under a controlled suction, no equilibrium beyond a limit pressure: the nucleus is drawn in
        last = curve.points[-1]
        message = (f"drawn in: beyond a suction of {last.load:.4g} kPa (the tongue "
                   f"{last.values['aspirated_length_um']:.3g} um long) the pipette holds the nucleus in no "
                   f"equilibrium; {curve.instability.message}")  # fmt: skip
        curve.instability = dataclasses.replace(curve.instability, message=message, cause="drawn_in")
        curve.stop_reason = message
    return curve
