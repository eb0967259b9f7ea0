"""Theret's half-space law reached by the finite elements (the ``theret_limit`` case of
``nucdeform verify``).

Theret et al. (1988): a linear, nearly incompressible half-space sucked into a pipette of
bore R_p and a sharp wall takes a tongue L = 3 Phi dP R_p / (2 pi E) (Phi = 2.1; with the
compressible correction (1 - nu^2) / 0.75). It is the limit of a sphere of radius R as
R / R_p -> infinity and L / R_p -> 0.

The FE body is a homogeneous sphere (R = 2.8 um, nu = 0.49): a shell 3 R_p thick with 24
elements through it (the tongue's field reaches a few R_p deep; 6 elements left it 5-12 %
stiff), bonded to a core of the same material; pole elements R_p / 25; a pipette wall of
R_p / 2 with a lip of R_p / 50 (the default R_p / 10 rounds the wall enough to hold the
slope 11 % above Theret's however flat the body). Its slope d(L / R_p) / d(dP / E) between
dP / E = 0.04 and 0.05, over Theret's, falls as R / R_p grows. What is left at the largest
ratio is the sphere still seating on the wall (the gap r^2 / 2R across the wall against the
tongue's L) and the lip's rounding: the boundary-integral reference of
:mod:`nucdeform.verification.halfspace`, solved for the same sphere and pipette, is beside
it.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ..model.parameters import Parameters
from ..verification.halfspace import halfspace_aspiration
from ..verification.suite import Check, theret_slope
from .aspiration import run_aspiration

__all__ = ["THERET_FE_RATIOS", "homogeneous_sphere_values", "theret_fe_slopes", "theret_limit"]

THERET_FE_RATIOS = (20, 40, 80)
SPHERE_RADIUS_UM = 2.8
POISSON_RATIO = 0.49
LIP_OVER_BORE = 0.02
WALL_OVER_BORE = 0.5
PRESSURES_OVER_MODULUS = (0.01, 0.02, 0.03, 0.04, 0.05)


def homogeneous_sphere_values(ratio: float, lip_over_bore: float = LIP_OVER_BORE, wall_elements: int = 24,
                              pressures=PRESSURES_OVER_MODULUS) -> dict:  # fmt: skip
    """The settings of the homogeneous sphere (E = 1 kPa, so dP in kPa is dP / E) against a
    pipette of bore R / ``ratio``."""
    bore = SPHERE_RADIUS_UM / ratio
    return {"nucleus.outer_radius_um": SPHERE_RADIUS_UM, "nucleus.youngs_modulus_kPa": 1.0,
            "nucleus.poisson_ratio": POISSON_RATIO, "nucleus.interior": "solid",
            "nucleus.core_youngs_modulus_kPa": 1.0, "nucleus.core_poisson_ratio": POISSON_RATIO,
            "nucleus.inner_radius_um": SPHERE_RADIUS_UM - 3 * bore, "mesh.nucleus_wall_elements": wall_elements,
            "pipette.inner_radius_um": bore, "pipette.wall_um": WALL_OVER_BORE * bore,
            "pipette.lip_radius_um": lip_over_bore * bore, "mesh.pole_size_um": bore / 25,
            "pipette.max_pressure_kPa": pressures[-1], "pipette.points": len(pressures)}  # fmt: skip


def theret_fe_slopes(ratios=THERET_FE_RATIOS) -> dict[int, dict]:
    """For each R / R_p: the FE's L / R_p at each dP / E, the reference's, and the FE's
    slope over the last step over Theret's; raises where a curve does not complete."""
    out = {}
    for ratio in ratios:
        curve = run_aspiration(Parameters().with_values(homogeneous_sphere_values(ratio)))
        if not curve.completed:
            raise RuntimeError(f"the homogeneous sphere at R / R_p = {ratio}: {curve.message}")
        bore = SPHERE_RADIUS_UM / ratio
        pressures = curve.column("pressure_kPa")
        length = (curve.column("aspirated_length_um") - curve.resting_length_um) / bore
        reference = halfspace_aspiration(pressures, WALL_OVER_BORE, LIP_OVER_BORE, ratio, POISSON_RATIO)
        out[ratio] = {
            "pressure_over_modulus": pressures,
            "length_over_bore": length,
            "reference_length_over_bore": reference.length_over_bore,
            "slope_over_theret": float(
                (length[-1] - length[-2]) / (pressures[-1] - pressures[-2]) / theret_slope(POISSON_RATIO)
            ),
            "wall_time_s": curve.wall_time_s,
        }
    return out


# the FE's tongue against the reference's: 24 elements through the depth leave the FE
# 1-3.5 % stiff (the refinement 6 / 12 / 24 halves the gap each time: its Richardson
# estimate at 24 is the 12 -> 24 change, 2-3 %), so 5 % is the discretisation's allowance
REFERENCE_BOUND = 0.05


def theret_limit() -> Iterator[Check]:
    """The FE sphere's slope at R / R_p = 20, 40, 80 falls towards Theret's and is within
    5 % of it at the largest; its tongue within REFERENCE_BOUND of the reference's at each
    ratio."""
    slopes = theret_fe_slopes()
    case = "homogeneous sphere in a pipette (lip R_p / 50), finite elements"
    for ratio, curve in slopes.items():
        worst = float(np.max(np.abs(curve["length_over_bore"][1:] / curve["reference_length_over_bore"][1:] - 1)))
        yield Check(f"{case}, R / R_p = {ratio}", "L against the half-space reference, dP / E >= 0.02", worst,
                    REFERENCE_BOUND)  # fmt: skip
    values = [curve["slope_over_theret"] for curve in slopes.values()]
    yield Check(case, "the slope falls at every step of R / R_p (0: it does)", float(not np.all(np.diff(values) < 0)),
                0.5)  # fmt: skip
    largest = max(slopes)
    yield Check(case, f"the slope at R / R_p = {largest} (dP / E 0.04-0.05) against Theret's",
                abs(slopes[largest]["slope_over_theret"] - 1.0), 0.05)  # fmt: skip
