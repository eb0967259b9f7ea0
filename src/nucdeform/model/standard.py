"""The standard small-strain analyses of the assays, which the field applies to measured
curves: what they would conclude from nucdeform's curves is a result (their bias for a
shell), and their limits verify nucdeform's curves (MODEL.md, "Other assays").

Hertz (indentation)
-------------------
A homogeneous elastic sphere of radius R (plane-strain modulus E* = E / (1 - nu^2)) in
frictionless contact with a rigid body of curvature radius R_t carries, at the approach
d_i of that contact,

    F = (4/3) E* sqrt(R_i*) d_i^(3/2),     R_i* = R R_t / (R + R_t)   (R_i* = R for a plane).

A nucleus on a substrate pressed by an indenter has two contacts carrying the same F, and
the indenter's travel is the sum of both approaches, d = d_top + d_bottom. Solving each
for F and adding,

    F = (4/3) E* d^(3/2) / (R_top*^(-1/3) + R_bottom*^(-1/3))^(3/2),

which for a flat plate (R_top* = R_bottom* = R) is each contact taking half the depth.
It is a small-strain limit: the half-space solution each contact is made of holds as the
contact radius a / R -> 0; a finite sphere departs by O(a / R) (the far field of each
contact, F / (E R), compresses the sphere between them: the force at a given depth is
larger than Hertz's).

Theret (aspiration)
-------------------
An incompressible elastic half-space sucked into a rigid pipette of inner radius R_p by
a pressure difference dP draws in a tongue of length (Theret et al. 1988)

    L / R_p = 3 Phi dP / (2 pi E),

Phi the wall function (2.0-2.1 by the pipette's wall). A limit, as the body's radius
over R_p grows and L / R_p -> 0: a finite sphere is more compliant.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["hertz_force_nN", "hertz_modulus_kPa", "hertz_effective_radii_um", "theret_modulus_kPa"]


def hertz_effective_radii_um(radius_um: float, indenter_radius_um: float | None) -> tuple[float, float]:
    """(R_top*, R_bottom*): the indenter's contact (a sphere of ``indenter_radius_um``, or a
    plate for None) and the flat substrate's, on a sphere of ``radius_um``."""
    top = radius_um if indenter_radius_um is None else radius_um * indenter_radius_um / (radius_um + indenter_radius_um)
    return top, radius_um


def _hertz_shape(depth_um, radius_um: float, indenter_radius_um: float | None) -> np.ndarray:
    """F / E* at each depth (um^2): (4/3) d^(3/2) / (R_top*^(-1/3) + R_bottom*^(-1/3))^(3/2)."""
    top, bottom = hertz_effective_radii_um(radius_um, indenter_radius_um)
    compliance = top ** (-1.0 / 3.0) + bottom ** (-1.0 / 3.0)
    depth = np.clip(np.asarray(depth_um, dtype=float), 0.0, None)
    return (4.0 / 3.0) * depth**1.5 / compliance**1.5


def hertz_force_nN(depth_um, youngs_modulus_kPa: float, poisson_ratio: float, radius_um: float,
                   indenter_radius_um: float | None) -> np.ndarray:  # fmt: skip
    """Hertz's force (nN) at the indenter's travel ``depth_um`` (um) on a homogeneous sphere
    on a flat substrate (see the module docstring); ``indenter_radius_um`` None: a plate."""
    plane_strain = youngs_modulus_kPa / (1.0 - poisson_ratio**2)
    return plane_strain * _hertz_shape(depth_um, radius_um, indenter_radius_um)


def hertz_modulus_kPa(depth_um, force_nN, poisson_ratio: float, radius_um: float,
                      indenter_radius_um: float | None) -> float:  # fmt: skip
    """The E (kPa) of the least-squares Hertz fit of a curve (its force is linear in E*:
    E* = sum F g / sum g^2 with g = F_Hertz / E*), at the assumed ``poisson_ratio``."""
    shape = _hertz_shape(depth_um, radius_um, indenter_radius_um)
    force = np.asarray(force_nN, dtype=float)
    denominator = float(shape @ shape)
    if denominator <= 0.0:
        return math.nan
    return float(shape @ force / denominator) * (1.0 - poisson_ratio**2)


def theret_modulus_kPa(pressure_kPa: float, length_um: float, inner_radius_um: float, wall_function: float) -> float:
    """The E (kPa) that Theret's law reads from a suction ``pressure_kPa`` and the tongue's
    growth ``length_um`` it drew: E = 3 Phi dP R_p / (2 pi L)."""
    if not length_um > 0:
        return math.nan
    return 3.0 * wall_function * pressure_kPa * inner_radius_um / (2.0 * math.pi * length_um)
