"""The time course of engulfment: the polymerising layer's force-velocity law
integrated along a computed push-in path (MODEL.md, "Kinetics of engulfment").

- :mod:`~nucdeform.kinetics.laws`: the Brownian ratchet and the linear law;
- :mod:`~nucdeform.kinetics.trajectory`: z(t), the time to full engulfment, stalling,
  the minimal filament density;
- :mod:`~nucdeform.kinetics.fit`: v0 and rho_a from a measured c/a(t).

A run from parameters or a path folder, and its files (``nucdeform kinetics``), is
:mod:`nucdeform.orchestration.kinetics`.
"""

from .fit import KineticsFit, aspect_ratio_course, fit_movie
from .laws import ForceVelocity, filament_count, thermal_energy_pN_nm
from .trajectory import ForceProfile, Trajectory, minimal_filament_density, time_to_engulf_s, trajectory

__all__ = [
    "ForceVelocity",
    "ForceProfile",
    "Trajectory",
    "KineticsFit",
    "trajectory",
    "time_to_engulf_s",
    "minimal_filament_density",
    "aspect_ratio_course",
    "fit_movie",
    "filament_count",
    "thermal_energy_pN_nm",
]
