"""The three assays by name: the parameter section each reads, how it is run, its curve's
columns (the drive, the response and the response's sd in measured data) and the summary
number a sweep plots; and the mesh check of a curve. One table for the fits, the sweeps,
the mesh check and the commands (one way to name each assay)."""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import numpy as np

from ..model.parameters import ASSAY_SECTION, Parameters
from ..validation import ParameterError
from .aspiration import run_aspiration
from .assay_curves import AssayCurve
from .engulfment import discretisation_error, refined_parameters
from .indentation import run_indentation
from .transit import run_transit

__all__ = ["Assay", "ASSAYS_BY_NAME", "assay_named", "check_curve_mesh", "refined_assay_parameters"]


class Assay(NamedTuple):
    section: str
    run: Callable[..., AssayCurve]
    x: str
    y: str
    sd: str
    headline: str


ASSAYS_BY_NAME = {
    "indentation": Assay(
        ASSAY_SECTION["indentation"], run_indentation, "depth_um", "force_nN", "force_sd_nN", "max_force_nN"
    ),
    "aspiration": Assay(
        ASSAY_SECTION["aspiration"],
        run_aspiration,
        "pressure_kPa",
        "aspirated_length_um",
        "aspirated_length_sd_um",
        "theret_modulus_kPa",
    ),  # fmt: skip
    "transit": Assay(
        ASSAY_SECTION["transit"], run_transit, "nucleus_position_um", "force_nN", "force_sd_nN", "entry_force_nN"
    ),
}


def assay_named(name: str, what: str = "--assay") -> Assay:
    """The assay ``name``, or an error naming the three."""
    if name not in ASSAYS_BY_NAME:
        raise ParameterError(f"{what} {name!r}: one of {tuple(ASSAYS_BY_NAME)}")
    return ASSAYS_BY_NAME[name]


def refined_assay_parameters(parameters: Parameters) -> Parameters:
    """The engulfment's refined mesh (:func:`~.engulfment.refined_parameters`) with the
    assays' pole elements halved too."""
    return refined_parameters(parameters).with_values({"mesh.pole_size_um": 0.5 * parameters.mesh.pole_size_um})


def check_curve_mesh(curve: AssayCurve, on_point=None) -> AssayCurve:
    """Run ``curve``'s assay again on a mesh half the size and store, in
    ``curve.discretisation_error``, each summary number's relative change and the largest
    change of the response along the curve (over the largest response, at the same drive
    values); where the two curves do not cover the same points, why they cannot be
    compared. Returns the refined curve."""
    assay = ASSAYS_BY_NAME[curve.SCENARIO]
    refined = assay.run(refined_assay_parameters(curve.parameters), on_point=on_point)
    info: dict[str, Any] = {
        "refined_mesh_size_um": refined.parameters.mesh.size_um,
        "refined_pole_size_um": refined.parameters.mesh.pole_size_um,
        "refined_dofs": refined.model.assembly.ndof,
        "refined_completed": refined.completed,
    }
    loads, fine_loads = [p.load for p in curve.points], [p.load for p in refined.points]
    if curve.completed and refined.completed and np.allclose(loads, fine_loads, rtol=0, atol=1e-12):
        info["relative_change"] = discretisation_error(curve.summary, refined.summary)
        response, fine = curve.column(assay.y), refined.column(assay.y)
        info["curve_relative_change"] = float(np.max(np.abs(response - fine)) / np.max(np.abs(fine)))
    else:
        info["message"] = (f"the curves cannot be compared point by point: {len(loads)} points ({curve.message}) "
                           f"against {len(fine_loads)} on the refined mesh ({refined.message})")  # fmt: skip
    curve.discretisation_error = info
    return refined
