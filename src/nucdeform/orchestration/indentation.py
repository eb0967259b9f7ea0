"""Indentation (``nucdeform indent``): the isolated nucleus on a rigid flat substrate,
pressed from the top along the axis by a rigid indenter moved by displacement.

Set-up
------
The nucleus (shell and interior, its poles refined: :mod:`nucdeform.model.assays`) rests
with its lower pole on the substrate, the plane z = 0, its centre at z = R_o. The
indenter, ``indenter.shape`` = ``sphere`` (a colloidal probe of radius R_t centred on the
axis) or ``flat`` (a plate), touches its upper pole at depth 0 and moves down by
``indenter.max_depth_um`` in ``indenter.points`` equal steps
(:func:`~nucdeform.orchestration.assay_curves.follow_curve`). Both contacts are
frictionless and nothing else holds the nucleus (u_r = 0 on the axis): it is free to
move between the two tools, and the indenter's travel (the depth) is shared by both
contacts as their equilibrium decides.

Outputs
-------
At each depth: the force on the indenter (the nucleus's push back, nN; the substrate's
reaction is equal and opposite: action = reaction, checked), both contact radii, the
nucleus's semiaxes and its stored energy. Over the curve: the largest force, the modulus
a Hertz fit reports (:func:`nucdeform.model.standard.hertz_modulus_kPa`, at
``indenter.hertz_poisson_ratio``) and the work-energy check: the stored energy against
the indenter's work, int F d(depth)
(:func:`~nucdeform.orchestration.assay_curves.work_energy_errors`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.figures import indentation_figure
from ..model.assays import TOOL_REACH_RADII, AssayModel, build_indentation
from ..model.parameters import Parameters
from ..model.quantities import INDENTATION_COLUMNS
from ..model.standard import hertz_force_nN, hertz_modulus_kPa
from .assay_curves import AssayCurve, CurvePoint, follow_curve, work_energy_errors
from .results import SavedIndentation

__all__ = ["IndentationCurve", "build_indentation", "run_indentation", "TOOL_REACH_RADII"]


class IndentationCurve(AssayCurve):
    """The indentation curve (:class:`~nucdeform.orchestration.assay_curves.AssayCurve`):
    each point's ``values`` hold indentation.csv's columns and ``substrate_force_nN``."""

    SCENARIO = "indentation"
    TABLE = "indentation.csv"
    COLUMNS = INDENTATION_COLUMNS
    FIGURE = "indentation.png"

    def _indenter_radius(self) -> float | None:
        indenter = self.parameters.indenter
        return None if indenter.shape == "flat" else indenter.radius_um

    @property
    def summary(self) -> dict[str, float]:
        """The curve's numbers: the largest force, the Hertz fit's modulus, the work-energy check."""
        if not self.points:
            return {}
        depth, force = self.column("depth_um"), self.column("force_nN")
        errors = work_energy_errors(force, depth, self.column("energy_total_fJ"))
        radius = self.parameters.nucleus.outer_radius_um
        ratio = self.parameters.indenter.hertz_poisson_ratio
        return {
            "max_force_nN": float(force.max()),
            "hertz_modulus_kPa": hertz_modulus_kPa(depth, force, ratio, radius, self._indenter_radius()),
            "work_energy_error": float(errors[np.argmax(np.abs(errors))]) if len(errors) else math.nan,
        }

    def hertz_curve(self) -> dict[str, np.ndarray]:
        """Hertz's force at the fitted modulus, at each depth (for the figure)."""
        depth = self.column("depth_um")
        modulus = self.summary.get("hertz_modulus_kPa", math.nan)
        force = hertz_force_nN(depth, modulus, self.parameters.indenter.hertz_poisson_ratio,
                               self.parameters.nucleus.outer_radius_um, self._indenter_radius())  # fmt: skip
        return {"depth_um": depth, "force_nN": force, "modulus_kPa": modulus}

    def plot(self, ax=None):
        """The force against the depth, with Hertz's curve at the fitted modulus."""
        return indentation_figure(self.rows(), self.hertz_curve(), ax=ax)

    @staticmethod
    def load(directory: str | Path) -> SavedIndentation:
        """An indentation folder read back (:class:`~nucdeform.orchestration.results.SavedIndentation`)."""
        return SavedIndentation.load(directory)


def _point_at(model: AssayModel):
    def point_at(depth: float, state) -> CurvePoint:
        x = state.x
        shape = model.shape(x)
        values = {
            "depth_um": depth,
            "force_nN": model.tool_force_nN("indenter", x),
            "substrate_force_nN": model.tool_force_nN("substrate", x),
            "equatorial_semiaxis_um": shape["equatorial_semiaxis_um"],
            "polar_semiaxis_um": shape["polar_semiaxis_um"],
            "energy_total_fJ": model.stored_energy(x),
            "contact_radius_top_um": model.contact_radius_um("indenter", x),
            "contact_radius_bottom_um": model.contact_radius_um("substrate", x),
        }
        return CurvePoint(depth, values, state.total_newton_iterations, x)

    return point_at


def _indenter_work(before: CurvePoint | None, after: CurvePoint) -> float:
    force0, depth0 = (0.0, 0.0) if before is None else (before.values["force_nN"], before.load)
    return 0.5 * (force0 + after.values["force_nN"]) * (after.load - depth0)


def run_indentation(parameters: Parameters, on_point: Callable[[CurvePoint], None] | None = None) -> IndentationCurve:
    """Press the nucleus to ``indenter.max_depth_um`` (see the module docstring)."""
    parameters.check_assay("indenter")
    model, place = build_indentation(parameters)
    settings = parameters.indenter
    depths = np.linspace(0.0, settings.max_depth_um, settings.points + 1)[1:]
    curve = IndentationCurve(parameters, model)
    return follow_curve(curve, depths, place, _point_at(model), _indenter_work, lambda d: f"depth {d:.4g} um",
                        on_point)  # fmt: skip
