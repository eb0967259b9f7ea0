"""Model parameters: frozen, validated dataclasses with units in every name.

Units follow MODEL.md: lengths in micrometres (um), moduli in kPa, so forces
come out in nN and energies in fJ.

Every parameter has a dotted name used by the CLI (``--set``) and by TOML
configuration files, e.g. ``nucleus.youngs_modulus_kPa`` or ``mesh.size_um``.
Validation happens at construction: a value that makes no sense raises
:class:`ParameterError` (a ``ValueError``) or :class:`ParameterTypeError`
(a ``TypeError``) naming the parameter, its value and the allowed range,
before anything is meshed or solved.

Example
-------
>>> p = Parameters().with_values({"nucleus.youngs_modulus_kPa": "50"})
>>> p.nucleus.youngs_modulus_kPa
50.0
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Mapping

from ..mechanics.geometry import core_nodes, fine_zone_half_length_um, graded_coordinates
from ..mechanics.settings import MULTIPLIER_METHODS, SolverSettings
from ..validation import (
    InputFileError,
    ParameterError,
    ParameterTypeError,
    choice,
    count,
    in_range,
    number,
    poisson_ratio,
    positive,
    positive_or_infinite,
    set_field,
)

__all__ = [
    "ParameterError",
    "ParameterTypeError",
    "Nucleus",
    "Actin",
    "MeshSettings",
    "ContactSettings",
    "SolverSettings",
    "SegregatedSettings",
    "PathSettings",
    "KineticsSettings",
    "IndenterSettings",
    "PipetteSettings",
    "ChannelSettings",
    "Parameters",
    "load_parameters",
]

METHODS = ("coupled", "segregated")
INTERIORS = ("empty", "fluid", "solid")


# --------------------------------------------------------------------------- bodies
@dataclass(frozen=True)
class Nucleus:
    """The nuclear shell: a hollow sphere of compressible neo-Hookean material.

    Defaults are the paper's geometry and its best-fit moduli (E_s ~ 60 kPa,
    nu_s ~ 0.3). The shell's thickness is h = R_o - R_i.

    ``interior``: what fills the shell (MODEL.md, "The nucleus's interior").
    ``"empty"`` (the paper's hollow shell, the default); ``"fluid"``: nucleoplasm
    of bulk modulus ``interior_bulk_modulus_kPa`` filling the cavity (``inf``:
    incompressible, its volume held exactly); ``"solid"``: a compressible
    neo-Hookean chromatin core (``core_youngs_modulus_kPa``,
    ``core_poisson_ratio``) bonded to the shell's inner surface. The settings of
    an interior not chosen are not used.

    Examples
    --------
    >>> round(Nucleus(inner_radius_um=2.5).shell_thickness_um, 6)
    0.3
    >>> Nucleus(poisson_ratio=0.5)
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: nucleus.poisson_ratio = 0.5 is not allowed: it must lie in (-1, 0.5) ...
    """

    inner_radius_um: float = 2.7
    outer_radius_um: float = 2.8
    youngs_modulus_kPa: float = 60.0
    poisson_ratio: float = 0.3
    interior: str = "empty"
    interior_bulk_modulus_kPa: float = math.inf
    core_youngs_modulus_kPa: float = 0.5
    core_poisson_ratio: float = 0.3

    def __post_init__(self) -> None:
        p = "nucleus."
        set_field(self, "interior", choice(p + "interior", self.interior, INTERIORS))
        set_field(
            self,
            "interior_bulk_modulus_kPa",
            positive_or_infinite(p + "interior_bulk_modulus_kPa", self.interior_bulk_modulus_kPa),
        )
        set_field(
            self, "core_youngs_modulus_kPa", positive(p + "core_youngs_modulus_kPa", self.core_youngs_modulus_kPa)
        )
        set_field(self, "core_poisson_ratio", poisson_ratio(p + "core_poisson_ratio", self.core_poisson_ratio))
        set_field(self, "inner_radius_um", positive(p + "inner_radius_um", self.inner_radius_um))
        set_field(self, "outer_radius_um", positive(p + "outer_radius_um", self.outer_radius_um))
        if not self.inner_radius_um < self.outer_radius_um:
            raise ParameterError(
                f"nucleus.inner_radius_um = {self.inner_radius_um!r} must be smaller than "
                f"nucleus.outer_radius_um = {self.outer_radius_um!r}"
            )
        set_field(self, "youngs_modulus_kPa", positive(p + "youngs_modulus_kPa", self.youngs_modulus_kPa))
        set_field(self, "poisson_ratio", poisson_ratio(p + "poisson_ratio", self.poisson_ratio))

    @property
    def shell_thickness_um(self) -> float:
        return self.outer_radius_um - self.inner_radius_um


@dataclass(frozen=True)
class Actin:
    """The polymerised actin layer: a hollow cylinder (tube).

    The tube runs along z from its free edge (z = 0) to its base on the bead
    (z = length_um), as in the paper's supplement (base at z = 12 um).
    ``free_edge_radius_um`` rounds both corners of the free edge with arcs of
    that radius (0: a square edge; thickness / 2: a semicircular edge).

    Examples
    --------
    >>> Actin().outer_radius_um, round(Actin().base_area_um2, 3)
    (1.75, 6.48)
    """

    inner_radius_um: float = 1.0
    thickness_um: float = 0.75
    length_um: float = 12.0
    youngs_modulus_kPa: float = 10.0
    poisson_ratio: float = 0.4
    free_edge_radius_um: float = 0.0

    def __post_init__(self) -> None:
        p = "actin."
        set_field(self, "inner_radius_um", positive(p + "inner_radius_um", self.inner_radius_um))
        set_field(self, "thickness_um", positive(p + "thickness_um", self.thickness_um))
        set_field(self, "length_um", positive(p + "length_um", self.length_um))
        set_field(self, "youngs_modulus_kPa", positive(p + "youngs_modulus_kPa", self.youngs_modulus_kPa))
        set_field(self, "poisson_ratio", poisson_ratio(p + "poisson_ratio", self.poisson_ratio))
        radius = number(p + "free_edge_radius_um", self.free_edge_radius_um)
        set_field(self, "free_edge_radius_um", in_range(p + "free_edge_radius_um", radius, 0.0, self.thickness_um / 2))

    @property
    def outer_radius_um(self) -> float:
        return self.inner_radius_um + self.thickness_um

    @property
    def base_area_um2(self) -> float:
        """Area of the ring on which the tube rests on the bead, pi (R_o^2 - R_i^2)."""
        return math.pi * (self.outer_radius_um**2 - self.inner_radius_um**2)


# --------------------------------------------------------------------------- numerics
@dataclass(frozen=True)
class MeshSettings:
    """Mesh resolution: one size plus the number of elements through each wall.

    Elements are 9-node (bi-quadratic) quadrilaterals. ``size_um`` is the target
    element length along the surfaces (the nucleus's arc and the tube's length);
    refining means lowering it. The tube is graded: ``size_um`` holds within
    the middle where the nucleus sits, elements grow by ``actin_grading`` per
    element towards the ends. ``pole_size_um``: in the assays (indentation, aspiration,
    transit), where rigid tools touch the nucleus's poles, the meridian's elements there
    (on the outer surface), growing by 1.2 per element to ``size_um`` (the engulfment's
    tube touches the nucleus's sides, meshed at ``size_um``).

    Guards (checked with the cell, before any meshing, by
    :meth:`Parameters.check_mesh`): ``size_um`` may not exceed
    ``MAX_SIZE_FRACTION`` of the smallest length of the cell (the shell's
    outer radius, the tube's inner radius, its wall), where the mesh stops
    resolving the geometry; and a mesh whose estimated size exceeds
    ``max_dofs`` degrees of freedom is refused with its estimated memory and
    time (raise ``max_dofs`` to run it anyway).

    Examples
    --------
    >>> MeshSettings(size_um=0.15).nucleus_wall_elements
    2
    """

    size_um: float = 0.3
    nucleus_wall_elements: int = 2
    actin_wall_elements: int = 4
    actin_grading: float = 1.15
    max_dofs: int = 200_000
    pole_size_um: float = 0.02

    def __post_init__(self) -> None:
        p = "mesh."
        set_field(self, "size_um", positive(p + "size_um", self.size_um))
        set_field(self, "pole_size_um", positive(p + "pole_size_um", self.pole_size_um))
        set_field(self, "max_dofs", count(p + "max_dofs", self.max_dofs, 1))
        for name in ("nucleus_wall_elements", "actin_wall_elements"):
            set_field(self, name, count(p + name, getattr(self, name), 1))
        grading = number(p + "actin_grading", self.actin_grading)
        set_field(self, "actin_grading", in_range(p + "actin_grading", grading, 1.0, 2.0))


@dataclass(frozen=True)
class ContactSettings:
    """Frictionless contact by an augmented-Lagrangian penalty (see :mod:`nucdeform.mechanics.contact`).

    ``penalty_kPa_per_um``: contact pressure per unit penetration while the
    load path is followed (a soft penalty keeps Newton's method fast; at
    100 kPa/um a pressure of 1 kPa penetrates 10 nm).
    ``penetration_tolerance_nm``: at the end of the path the multipliers are
    updated (Uzawa) until no point penetrates by more than this.
    ``max_augmentations``: the most multiplier updates before giving up.
    ``smoothing_um``: the width over which the penalty ramp is rounded (C2)
    around zero gap.
    ``growth_clearance_um``: the radial gap between the nucleus and the tube's
    inner surface in the stress-free state the tube is meshed in, before its
    growth to the true radius (the "shrink-fit" path).
    ``passes``: 2 (default) keeps the tube's inner nodes out of the nucleus
    and the nucleus's outer nodes out of the tube; 1 only the first (a fold
    of the shell can then pierce the tube between its nodes, see
    :mod:`nucdeform.mechanics.contact`). The engulfment path uses one pass.
    ``formulation``: ``"node_to_segment"`` (default: the tube's nodes against the
    nucleus's spline, :class:`~nucdeform.mechanics.contact.AugmentedLagrangianContact`)
    or ``"segment_to_segment"`` (the tube's surface, integrated at
    ``points_per_edge`` Gauss points per quadratic edge,
    :class:`~nucdeform.mechanics.contact.SegmentContact`; one pass).
    ``master_spline``: the curve through the nucleus's outer nodes that the tube
    contacts, ``"catmull_rom"`` (C1, through the nodes) or ``"b_spline"`` (C2, its
    curvature continuous, within about h^2 kappa / 6 of the nodes).
    ``multipliers``: how the segment-to-segment contact's pressures are found,
    ``"augmented"`` (default: the penalty along the path, then Uzawa updates to
    ``penetration_tolerance_nm``) or ``"active_set"`` (exact, as unknowns of Newton's
    method: :mod:`nucdeform.mechanics.active_set`; the engulfment's solves and path,
    indentation and aspiration, not yet the transit or the segregated method). With exact multipliers
    ``penetration_tolerance_nm`` is not used, and ``penalty_kPa_per_um`` only by the
    fallback's descent on the augmented Lagrangian.

    Examples
    --------
    >>> ContactSettings(passes=3)
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: contact.passes = 3 is not allowed: it must be 1 or 2
    """

    penalty_kPa_per_um: float = 100.0
    penetration_tolerance_nm: float = 0.1
    max_augmentations: int = 30
    smoothing_um: float = 1.0e-5
    growth_clearance_um: float = 0.05
    passes: int = 2
    formulation: str = "node_to_segment"
    points_per_edge: int = 4
    master_spline: str = "catmull_rom"
    multipliers: str = "augmented"

    def __post_init__(self) -> None:
        p = "contact."
        set_field(self, "formulation", choice(p + "formulation", self.formulation, FORMULATIONS))
        set_field(self, "multipliers", choice(p + "multipliers", self.multipliers, MULTIPLIER_METHODS))
        if self.multipliers == "active_set" and self.formulation != "segment_to_segment":
            raise ParameterError(
                f"contact.multipliers = 'active_set' needs contact.formulation = 'segment_to_segment', "
                f"got {self.formulation!r} (the node-to-segment contact's two passes would over-constrain "
                "exact multipliers)"
            )
        set_field(self, "master_spline", choice(p + "master_spline", self.master_spline, MASTER_SPLINES))
        points = count(p + "points_per_edge", self.points_per_edge, 2)
        if points > 10:
            raise ParameterError(f"contact.points_per_edge = {points!r} is not allowed: it must lie in 2-10")
        set_field(self, "points_per_edge", points)
        passes = count(p + "passes", self.passes, 1)
        if passes > 2:
            raise ParameterError(f"contact.passes = {passes!r} is not allowed: it must be 1 or 2")
        set_field(self, "passes", passes)
        for name in ("penalty_kPa_per_um", "penetration_tolerance_nm", "smoothing_um", "growth_clearance_um"):
            set_field(self, name, positive(p + name, getattr(self, name)))
        if self.penetration_tolerance_nm < 1e3 * self.smoothing_um:
            # the rounded ramp loads a point up to a gap of +smoothing: a tighter tolerance is
            # never met, and the augmentation stiffens the penalty without end (measured: to
            # 1.3e10 kPa/um, where the contact force it reported was twice the true one)
            raise ParameterError(
                f"contact.penetration_tolerance_nm = {self.penetration_tolerance_nm!r} is not allowed: it must not be "
                f"below contact.smoothing_um = {self.smoothing_um!r} um ({1e3 * self.smoothing_um:g} nm), the width of "
                "the penalty's rounding, within which a loaded point is held"
            )
        set_field(self, "max_augmentations", count(p + "max_augmentations", self.max_augmentations, 0))


COINCIDENCE = ("contact_extent", "contact_force")
# the contact's formulations and the nucleus's surface as its master (:class:`ContactSettings`)
FORMULATIONS = ("node_to_segment", "segment_to_segment")
MASTER_SPLINES = ("catmull_rom", "b_spline")


def refuse_exact_multipliers(parameters: "Parameters", what: str) -> None:
    """Raise where ``what`` (a driver other than the engulfment's solves) is asked
    for exact contact multipliers, which only that solve has (:mod:`nucdeform.mechanics.active_set`)."""
    if parameters.contact.multipliers == "active_set":
        raise ParameterError(
            f"contact.multipliers = 'active_set' is not available for {what}: only the fully engulfed state's "
            "solve, the engulfment path (nucdeform solve, path, kinetics, sweep, fit), indentation and aspiration "
            "find exact multipliers so far; use contact.multipliers = 'augmented'"
        )


@dataclass(frozen=True)
class SegregatedSettings:
    """The paper's segregated contact-ellipsoid method (see :mod:`nucdeform.model.segregated`).

    The total energy E_tot(a) is computed on ``grid_points`` equatorial
    semiaxes a from ``equatorial_semiaxis_min_um`` to
    ``equatorial_semiaxis_max_um``, its minimum refined by a bracketing
    minimiser to ``equatorial_semiaxis_tolerance_um``. For each a the contact
    ellipsoid's polar semiaxis c is found to ``polar_semiaxis_tolerance_um``
    by the ``coincidence`` condition: ``"contact_extent"`` (the default: the
    axial extents of contact on the shell and on the tube are equal) or
    ``"contact_force"`` (the total normal forces the two bodies exert on the
    ellipsoid are equal). ``tip_clearance_um``: the ellipsoid's tips stay
    this far inside the tube's ends (c <= L/2 - clearance).

    The range of a defaults (``None``) to one derived from the geometry,
    strictly between the tube's inner radius R_i and the nucleus's outer
    radius R_n: R_i + (R_n - R_i)/9 to R_n - (R_n - R_i)/9, the paper's
    1.2-2.6 um for its cell (:meth:`Parameters.segregated_semiaxis_range_um`).
    These settings are checked against the cell only when the segregated
    method runs (:meth:`Parameters.check_method`).

    Examples
    --------
    >>> SegregatedSettings().coincidence
    'contact_extent'
    """

    equatorial_semiaxis_min_um: float | None = None
    equatorial_semiaxis_max_um: float | None = None
    grid_points: int = 8
    equatorial_semiaxis_tolerance_um: float = 5e-3
    polar_semiaxis_tolerance_um: float = 2e-3
    coincidence: str = "contact_extent"
    tip_clearance_um: float = 0.5

    def __post_init__(self) -> None:
        p = "segregated."
        for name in ("equatorial_semiaxis_tolerance_um", "polar_semiaxis_tolerance_um", "tip_clearance_um"):
            set_field(self, name, positive(p + name, getattr(self, name)))
        for name in ("equatorial_semiaxis_min_um", "equatorial_semiaxis_max_um"):
            if getattr(self, name) is not None:
                set_field(self, name, positive(p + name, getattr(self, name)))
        if (
            None not in (self.equatorial_semiaxis_min_um, self.equatorial_semiaxis_max_um)
            and not self.equatorial_semiaxis_min_um < self.equatorial_semiaxis_max_um
        ):
            raise ParameterError(
                f"segregated.equatorial_semiaxis_min_um = {self.equatorial_semiaxis_min_um!r} must be smaller "
                f"than segregated.equatorial_semiaxis_max_um = {self.equatorial_semiaxis_max_um!r}"
            )
        set_field(self, "grid_points", count(p + "grid_points", self.grid_points, 3))
        if not isinstance(self.coincidence, str) or self.coincidence not in COINCIDENCE:
            raise ParameterError(
                f"segregated.coincidence = {self.coincidence!r} is not allowed: it must be one of {COINCIDENCE}"
            )


DIRECTIONS = ("pull_out", "push_in")
HOLDS = ("near_pole", "far_pole", "mean_position")
ON_INSTABILITY = ("jump", "stop")


@dataclass(frozen=True)
class PathSettings:
    """The engulfment path (see :mod:`nucdeform.orchestration.path`).

    ``direction``: ``"pull_out"`` (from full engulfment towards the free edge
    until the nucleus has left the tube, the direction of the paper's Fig S7)
    or ``"push_in"`` (from outside the free edge into the tube).
    ``step_um``: the move of the nucleus between recorded positions.
    ``filament_force_pN``: the force one actin filament end supplies.
    ``hold``: where the nucleus is held (the axial force that holds it is
    the same wherever it acts: global equilibrium): ``"near_pole"`` (the
    default: the cap of its outer surface within ``hold_cap_angle_deg`` of
    the pole towards the bead, whose area-weighted mean axial position is
    prescribed: the shell is held in tension), ``"far_pole"`` (the same cap
    at the pole away from the bead, where the plasma membrane touches it: the
    hollow shell's cap buckles under that compressive hold, see
    :mod:`nucdeform.orchestration.path`) or ``"mean_position"`` (its volume-weighted mean
    axial position, i.e. a uniform body force).
    ``on_instability``: ``"jump"`` (default: where the continuation finds no
    nearby equilibrium, the nucleus is moved on by ``jump_step_um`` and the
    state relaxed by up to ``jump_iterations`` Newton iterations to the
    equilibrium it snaps to; the snap is recorded with where it happened and
    the energy it released, and the path goes on from there) or ``"stop"``
    (the path ends at the instability).

    Examples
    --------
    >>> PathSettings().direction, PathSettings().hold
    ('pull_out', 'near_pole')
    """

    direction: str = "pull_out"
    step_um: float = 0.2
    filament_force_pN: float = 1.0
    hold: str = "near_pole"
    hold_cap_angle_deg: float = 30.0
    on_instability: str = "jump"
    jump_step_um: float = 0.01
    jump_iterations: int = 1500

    def __post_init__(self) -> None:
        if not isinstance(self.direction, str) or self.direction not in DIRECTIONS:
            raise ParameterError(f"path.direction = {self.direction!r} is not allowed: it must be one of {DIRECTIONS}")
        if not isinstance(self.hold, str) or self.hold not in HOLDS:
            raise ParameterError(f"path.hold = {self.hold!r} is not allowed: it must be one of {HOLDS}")
        if not isinstance(self.on_instability, str) or self.on_instability not in ON_INSTABILITY:
            raise ParameterError(
                f"path.on_instability = {self.on_instability!r} is not allowed: it must be one of {ON_INSTABILITY}"
            )
        set_field(self, "jump_step_um", positive("path.jump_step_um", self.jump_step_um))
        set_field(self, "jump_iterations", count("path.jump_iterations", self.jump_iterations, 1))
        angle = positive("path.hold_cap_angle_deg", self.hold_cap_angle_deg)
        set_field(self, "hold_cap_angle_deg", in_range("path.hold_cap_angle_deg", angle, 0.0, 90.0))
        set_field(self, "step_um", positive("path.step_um", self.step_um))
        set_field(self, "filament_force_pN", positive("path.filament_force_pN", self.filament_force_pN))


LAWS = ("ratchet", "linear")


@dataclass(frozen=True)
class KineticsSettings:
    """The polymerising layer's force-velocity law (see :mod:`nucdeform.kinetics`).

    The layer advances at v(f), f the axial load on the filaments at the bead,
    shared by N = ``filament_density_per_nm2`` x A_base filament ends (A_base the
    tube's base ring). ``law``: ``"ratchet"`` (Brownian ratchet, v = v0 exp(-f
    delta / (N k_B T)), delta = ``monomer_step_nm``, T = ``temperature_C``) or
    ``"linear"`` (v = v0 (1 - f / (N f1)), f1 = ``stall_force_per_filament_pN``).
    v0 = ``free_velocity_um_per_s``. ``observation_time_s``: the time within which
    the minimal filament density must complete the engulfment.

    Examples
    --------
    >>> KineticsSettings().law, KineticsSettings().monomer_step_nm
    ('ratchet', 2.7)
    """

    law: str = "ratchet"
    free_velocity_um_per_s: float = 0.1
    filament_density_per_nm2: float = 0.0012
    monomer_step_nm: float = 2.7
    temperature_C: float = 37.0
    stall_force_per_filament_pN: float = 1.0
    observation_time_s: float = 300.0

    def __post_init__(self) -> None:
        p = "kinetics."
        set_field(self, "law", choice(p + "law", self.law, LAWS))
        for name in (
            "free_velocity_um_per_s",
            "filament_density_per_nm2",
            "monomer_step_nm",
            "stall_force_per_filament_pN",
            "observation_time_s",
        ):
            set_field(self, name, positive(p + name, getattr(self, name)))
        temperature = number(p + "temperature_C", self.temperature_C)
        set_field(self, "temperature_C", in_range(p + "temperature_C", temperature, 0.0, 100.0))


INDENTER_SHAPES = ("sphere", "flat")


@dataclass(frozen=True)
class IndenterSettings:
    """Indentation (``nucdeform indent``, :mod:`nucdeform.orchestration.indentation`): the
    nucleus on a rigid flat substrate, pressed from the top along the axis by a rigid
    indenter moved by displacement, frictionless.

    ``shape``: ``"sphere"`` (a colloidal probe of ``radius_um``) or ``"flat"`` (a plate;
    ``radius_um`` not used). ``max_depth_um``: the indenter's travel from first touch,
    reached in ``points`` equal steps. ``hertz_poisson_ratio``: the Poisson ratio that the
    Hertz analysis of the curve assumes (``hertz_modulus_kPa``), as AFM software does
    (0.5, incompressible), not the model's own.

    Examples
    --------
    >>> IndenterSettings().shape, IndenterSettings().radius_um
    ('sphere', 2.5)
    """

    shape: str = "sphere"
    radius_um: float = 2.5
    max_depth_um: float = 1.0
    points: int = 25
    hertz_poisson_ratio: float = 0.5

    def __post_init__(self) -> None:
        p = "indenter."
        set_field(self, "shape", choice(p + "shape", self.shape, INDENTER_SHAPES))
        set_field(self, "radius_um", positive(p + "radius_um", self.radius_um))
        set_field(self, "max_depth_um", positive(p + "max_depth_um", self.max_depth_um))
        set_field(self, "points", count(p + "points", self.points, 2))
        ratio = number(p + "hertz_poisson_ratio", self.hertz_poisson_ratio)
        if not -1.0 < ratio <= 0.5:
            raise ParameterError(f"{p}hertz_poisson_ratio = {ratio!r} is not allowed: it must lie in (-1, 0.5]")
        set_field(self, "hertz_poisson_ratio", ratio)


@dataclass(frozen=True)
class PipetteSettings:
    """Micropipette aspiration (``nucdeform aspirate``,
    :mod:`nucdeform.orchestration.aspiration`): the nucleus against the mouth of a rigid
    pipette on its axis, frictionless, sucked in by a pressure difference.

    ``inner_radius_um`` R_p, ``wall_um`` and ``lip_radius_um`` (the fillet of both edges of
    the mouth, at most half the wall) shape the pipette; the suction rises to
    ``max_pressure_kPa`` in ``points`` equal steps. ``theret_wall_function``: the Phi of
    Theret's half-space law, L / R_p = 3 Phi dP / (2 pi E), with which
    ``theret_modulus_kPa`` reads the curve (Theret et al. 1988 give 2.0-2.1 by the wall's
    thickness; 2.1 is what most analyses use).

    Examples
    --------
    >>> PipetteSettings().inner_radius_um, PipetteSettings().max_pressure_kPa
    (1.0, 5.0)
    """

    inner_radius_um: float = 1.0
    wall_um: float = 0.5
    lip_radius_um: float = 0.1
    max_pressure_kPa: float = 5.0
    points: int = 25
    theret_wall_function: float = 2.1

    def __post_init__(self) -> None:
        p = "pipette."
        for name in ("inner_radius_um", "wall_um", "lip_radius_um", "max_pressure_kPa", "theret_wall_function"):
            set_field(self, name, positive(p + name, getattr(self, name)))
        set_field(self, "points", count(p + "points", self.points, 2))
        if self.lip_radius_um > 0.5 * self.wall_um:
            raise ParameterError(
                f"pipette.lip_radius_um = {self.lip_radius_um!r} is not allowed: it must be at most half the wall, "
                f"pipette.wall_um / 2 = {0.5 * self.wall_um!r} um (both edges of the mouth are filleted)"
            )


@dataclass(frozen=True)
class ChannelSettings:
    """Transit through a constriction (``nucdeform transit``,
    :mod:`nucdeform.orchestration.transit`): the nucleus pushed into a rigid circular
    channel on its axis, frictionless.

    The channel has the radius ``radius_um``, an entrance rounded with
    ``entrance_radius_um`` and the length ``length_um``; the nucleus's mean axial position
    is moved in steps of ``step_um``, the force that moves it the hold's multiplier.

    Examples
    --------
    >>> ChannelSettings().radius_um, ChannelSettings().step_um
    (1.5, 0.2)
    """

    radius_um: float = 1.5
    entrance_radius_um: float = 0.5
    length_um: float = 10.0
    step_um: float = 0.2

    def __post_init__(self) -> None:
        p = "channel."
        for name in ("radius_um", "entrance_radius_um", "length_um", "step_um"):
            set_field(self, name, positive(p + name, getattr(self, name)))


# --------------------------------------------------------------------------- physical ranges
@dataclass(frozen=True)
class Limit:
    """The physical range of one parameter, beyond its type and sign (checked by each
    section): ``low`` < (or <=) value <= ``high``, either bound a number or a function of
    the whole :class:`Parameters` (a length relative to the nucleus's), with the text
    that names it and the reason, as the error and ``show-config`` say them."""

    low: float | Callable[["Parameters"], float] | None
    high: float | Callable[["Parameters"], float] | None
    text: str
    reason: str
    low_open: bool = True

    def bounds(self, params: "Parameters") -> tuple[float, float]:
        value = lambda bound, default: default if bound is None else bound(params) if callable(bound) else bound
        return value(self.low, -math.inf), value(self.high, math.inf)

    def problem(self, name: str, value: float, params: "Parameters") -> str | None:
        low, high = self.bounds(params)
        above = value > low if self.low_open else value >= low
        if above and value <= high:
            return None
        return (
            f"{name} = {value!r} is not allowed: it must lie in {self.text} "
            f"(here {'(' if self.low_open else '['}{low:.4g}, {high:.4g}]): {self.reason}"
        )


_R = lambda p: p.nucleus.outer_radius_um  # noqa: E731
_MODULUS = Limit(
    1e-3,
    1e6,
    "(0.001, 1e6] kPa",
    "1 Pa (softer than any cytoplasm) to 1 GPa (stiffer than collagen); a value outside is most likely in "
    "another unit (Pa or MPa for kPa)",
)
_FORCE_PER_FILAMENT = Limit(
    0.0, 100.0, "(0, 100] pN", "one actin filament end stalls at ~1-9 pN; 100 pN is ten times any measured"
)
_CURVE_POINTS = Limit(1, 1000, "[2, 1000]", "a curve needs two points; a thousand resolve any")
# close packing of actin filaments (6-7 nm thick): hexagonal, 2 / (sqrt(3) d^2) = 0.024-0.032 nm^-2
MAX_FILAMENT_DENSITY_PER_NM2 = 0.03
LIMITS: dict[str, Limit] = {
    "nucleus.outer_radius_um": Limit(
        0.1,
        100.0,
        "(0.1, 100] um",
        "from the smallest nuclei (yeast, ~1 um) to the largest (oocytes' germinal vesicles, ~50 um); a value "
        "outside is most likely in another unit (nm for um)",
    ),
    "nucleus.youngs_modulus_kPa": _MODULUS,
    "actin.youngs_modulus_kPa": _MODULUS,
    # an interior may be as soft as wanted: -> 0 is the paper's empty shell (tested as that limit)
    "nucleus.core_youngs_modulus_kPa": Limit(
        0.0, 1e6, "(0, 1e6] kPa", "a core softer than anything is the empty shell; 1 GPa is stiffer than collagen"
    ),
    "nucleus.interior_bulk_modulus_kPa": Limit(
        0.0, math.inf, "(0 kPa, inf]", "-> 0 is the empty shell; inf holds the interior's volume exactly"
    ),
    "actin.thickness_um": Limit(
        0.0,
        _R,
        "(0, nucleus.outer_radius_um]",
        "the actin layer is a cortex around the nucleus (0.2-1.5 um); a wall thicker than the nucleus's radius "
        "is a block, not a layer, and its thickness measured along the inner surface's normal leaves it through "
        "its ends",
    ),
    "actin.length_um": Limit(
        lambda p: 2.0 * _R(p),
        lambda p: 25.0 * _R(p),
        "(2 x nucleus.outer_radius_um, 25 x nucleus.outer_radius_um]",
        "the tube must be longer than the nucleus to engulf it; the stresses of the squeezed nucleus decay "
        "within a few radii, so a longer tube adds elements and nothing to the answer",
    ),
    "contact.penetration_tolerance_nm": Limit(
        0.0,
        lambda p: 10.0 * p.smallest_length_um()[0],
        "(0, 1 % of the cell's smallest length]",
        "a penetration beyond 1 % of the thinnest wall changes the thickness at contact by more than 1 %",
    ),
    "contact.smoothing_um": Limit(
        0.0,
        lambda p: 0.01 * p.smallest_length_um()[0],
        "(0, 1 % of the cell's smallest length]",
        "the contact pressure is rounded over this gap: wider, the bodies push apart before they touch",
    ),
    "contact.growth_clearance_um": Limit(
        0.0,
        lambda p: p.nucleus.outer_radius_um,
        "(0, nucleus.outer_radius_um]",
        "the gap between the nucleus and the tube as meshed, closed by the tube's growth; wider than the "
        "nucleus's radius, the growth path is longer than the squeeze it leads to",
    ),
    "contact.max_augmentations": Limit(-1, 1000, "[0, 1000]", "a contact that needs more does not converge"),
    "path.step_um": Limit(
        0.0,
        lambda p: p.nucleus.outer_radius_um / 4.0,
        "(0, nucleus.outer_radius_um / 4]",
        "the force rises to f_max over about the nucleus's radius of travel: at least 4 positions sample the "
        "rise (a longer step skips it, and a jump over the whole rise reads as a snap)",
    ),
    "path.jump_step_um": Limit(
        0.0,
        lambda p: p.path.step_um,
        "(0, path.step_um]",
        "the move past an instability is a small part of one step",
    ),
    "path.filament_force_pN": _FORCE_PER_FILAMENT,
    "kinetics.stall_force_per_filament_pN": _FORCE_PER_FILAMENT,
    "kinetics.filament_density_per_nm2": Limit(
        0.0,
        MAX_FILAMENT_DENSITY_PER_NM2,
        f"(0, {MAX_FILAMENT_DENSITY_PER_NM2}] nm^-2",
        "close packing of 6-7 nm actin filaments, 2 / (sqrt(3) d^2) = 0.024-0.032 nm^-2; lamellipodia hold "
        "~0.001-0.005",
    ),
    "kinetics.free_velocity_um_per_s": Limit(
        0.0,
        10.0,
        "(0, 10] um/s",
        "actin networks grow at up to ~1 um/s (lamellipodia 0.1-1 um/s); 10 um/s is ten times the fastest",
    ),
    "kinetics.monomer_step_nm": Limit(
        0.0, 5.4, "(0, 5.4] nm", "a filament grows by 2.7 nm per subunit, 5.4 nm along one protofilament"
    ),
    "kinetics.observation_time_s": Limit(0.0, 86400.0, "(0, 86400] s", "engulfment takes minutes; a day at most"),
    "indenter.radius_um": Limit(
        lambda p: 0.01 * _R(p),
        lambda p: 100.0 * _R(p),
        "(nucleus.outer_radius_um / 100, 100 x nucleus.outer_radius_um]",
        "from a sharp tip (tens of nm) to a probe that is a plate to the nucleus",
    ),
    "indenter.max_depth_um": Limit(
        0.0,
        _R,
        "(0, nucleus.outer_radius_um]",
        "pressed deeper than its radius the nucleus is crushed flat, past any measured indentation",
    ),
    "indenter.points": _CURVE_POINTS,
    "pipette.inner_radius_um": Limit(
        lambda p: 2.5 * p.mesh.pole_size_um,
        lambda p: 0.9 * _R(p),
        "(2.5 x mesh.pole_size_um, 0.9 x nucleus.outer_radius_um]",
        "a bore as wide as the nucleus lets it through; the tongue, 2 R_p across, needs at least five of the "
        "meridian's pole elements across it (a narrower bore needs a smaller mesh.pole_size_um)",
    ),
    "pipette.wall_um": Limit(
        0.0,
        lambda p: 10.0 * p.pipette.inner_radius_um,
        "(0, 10 x pipette.inner_radius_um]",
        "pulled glass pipettes' walls are 0.1-2 times their bore",
    ),
    "pipette.max_pressure_kPa": Limit(
        0.0, 100.0, "(0, 100] kPa", "aspiration pressures are 0.01-10 kPa; 100 kPa is an atmosphere"
    ),
    "pipette.points": _CURVE_POINTS,
    "pipette.theret_wall_function": Limit(1.0, 3.0, "(1, 3]", "Theret et al. give 2.0-2.1 for real pipettes"),
    "channel.radius_um": Limit(
        lambda p: 0.1 * _R(p),
        lambda p: 0.95 * _R(p),
        "(nucleus.outer_radius_um / 10, 0.95 x nucleus.outer_radius_um]",
        "a channel within 5 % of the nucleus's radius barely squeezes it; a tenth of its radius is narrower than "
        "any pore a nucleus passes",
    ),
    "channel.entrance_radius_um": Limit(
        0.0, _R, "(0, nucleus.outer_radius_um]", "a rounding wider than the nucleus is a funnel, not an entrance"
    ),
    "channel.length_um": Limit(
        lambda p: 2.0 * _R(p) + p.channel.entrance_radius_um,
        lambda p: 50.0 * _R(p),
        "(2 x nucleus.outer_radius_um + channel.entrance_radius_um, 50 x nucleus.outer_radius_um]",
        "the channel holds the whole nucleus once it has entered",
    ),
    "channel.step_um": Limit(
        0.0,
        lambda p: _R(p) / 4.0,
        "(0, nucleus.outer_radius_um / 4]",
        "at least four positions sample the force's rise over the nucleus's radius",
    ),
}


# the ranges the sections check themselves at construction (types, signs, orderings,
# choices), stated for show-config and the docs: with LIMITS, every parameter has one
SECTION_RANGES: dict[str, str] = {
    "method": f"one of {METHODS}",
    "nucleus.inner_radius_um": "(0, nucleus.outer_radius_um): the shell has a thickness",
    "nucleus.poisson_ratio": "(-1, 0.5): 0.5 is incompressible and not supported by the compressible law",
    "nucleus.interior": f"one of {INTERIORS}",
    "nucleus.core_poisson_ratio": "(-1, 0.5)",
    "actin.inner_radius_um": "(0, nucleus.outer_radius_um): a wider tube does not touch the nucleus",
    "actin.poisson_ratio": "(-1, 0.5)",
    "actin.free_edge_radius_um": "[0, actin.thickness_um / 2]: at most a semicircular edge",
    "mesh.size_um": "(0, the cell's smallest length]: coarser, the mesh no longer resolves the walls",
    "mesh.nucleus_wall_elements": "an integer >= 1",
    "mesh.actin_wall_elements": "an integer >= 1",
    "mesh.actin_grading": "[1, 2]: the growth of the tube's elements towards its ends",
    "mesh.max_dofs": "an integer >= 1: larger meshes are refused with their estimated time and memory",
    "contact.penalty_kPa_per_um": "> 0",
    "contact.passes": "1 or 2",
    "solver.residual_tolerance": "> 0",
    "solver.absolute_tolerance_nN": "> 0",
    "solver.max_newton_iterations": "an integer >= 1",
    "solver.initial_steps": "an integer >= 1",
    "solver.min_step_fraction": "(0, 1], at most solver.max_step_fraction",
    "solver.max_step_fraction": "(0, 1]",
    "solver.relaxation_iterations": "an integer >= 0 (0: stop at a limit point)",
    "solver.relaxation_step": "(0, 0.1]",
    "solver.linear_solver": "one of ('ldl', 'superlu'): the same solutions to round-off, LDL^T the faster",
    "contact.formulation": "one of ('node_to_segment', 'segment_to_segment'): the tube's nodes, or its surface",
    "contact.points_per_edge": "an integer 2-10: Gauss points per quadratic edge (segment_to_segment)",
    "contact.master_spline": "one of ('catmull_rom', 'b_spline'): the nucleus's surface C1 through its nodes, or C2",
    "contact.multipliers": "one of ('augmented', 'active_set'): Uzawa updates of the penalty, or exact (Newton); "
    "active_set needs contact.formulation = 'segment_to_segment'",
    "solver.assembly": "one of ('vectorised', 'felupe'): the same integrals, FElupe's the reference",
    "solver.state_cache": "true or false: the same results, false recomputes each state's F and projections",
    "segregated.equatorial_semiaxis_min_um": "absent (derived from the cell) or in (actin.inner_radius_um, "
    "nucleus.outer_radius_um), below the maximum",
    "segregated.equatorial_semiaxis_max_um": "absent (derived from the cell) or in (actin.inner_radius_um, "
    "nucleus.outer_radius_um), above the minimum",
    "segregated.grid_points": "an integer >= 3: the energy curve's minimum needs a bracket",
    "segregated.equatorial_semiaxis_tolerance_um": "> 0",
    "segregated.polar_semiaxis_tolerance_um": "> 0",
    "segregated.coincidence": f"one of {COINCIDENCE}",
    "segregated.tip_clearance_um": "> 0, below actin.length_um / 2 - the largest semiaxis",
    "path.direction": f"one of {DIRECTIONS}",
    "path.hold": f"one of {HOLDS}",
    "path.hold_cap_angle_deg": "(0, 90] degrees",
    "path.on_instability": f"one of {ON_INSTABILITY}",
    "path.jump_iterations": "an integer >= 1",
    "kinetics.law": f"one of {LAWS}",
    "kinetics.temperature_C": "[0, 100] degrees Celsius",
    "indenter.shape": f"one of {INDENTER_SHAPES}",
    "mesh.pole_size_um": "> 0: at or above mesh.size_um the assays' meridian is uniform",
    "pipette.lip_radius_um": "(0, pipette.wall_um / 2]: both edges of the mouth are filleted",
    "indenter.hertz_poisson_ratio": "(-1, 0.5]: 0.5 (incompressible) is what AFM analyses assume",
}


def allowed(name: str) -> str:
    """What ``show-config`` says of ``name``'s range: its limit's text and reason, or the
    range its section checks.

    Examples
    --------
    >>> allowed("kinetics.filament_density_per_nm2").split(":")[0]
    'allowed (0, 0.03] nm^-2'
    """
    limit = LIMITS.get(name)
    if limit is not None:
        return f"allowed {limit.text}: {limit.reason}"
    return f"allowed {SECTION_RANGES[name]}" if name in SECTION_RANGES else ""


# --------------------------------------------------------------------------- mesh guards
# The largest element size, as a fraction of the cell's smallest length
# min(R_n, R_i, wall): where benchmarks/mesh_limit.py, on three cells spanning the
# box of plausible cells against a mesh four times finer, finds c/a and the wall at
# contact within about 1 % (its table, with the commit that measured it, is in
# docs/robustness.md, "Mesh guards"). ``nucdeform solve --check-mesh`` measures the
# error of a given mesh.
MAX_SIZE_FRACTION = 1.0
# The cost of a full-engulfment solve per degree of freedom (time, peak memory above
# the imports'), for the estimate a too-large mesh is refused with: the upper end of
# what the same benchmark measures on the paper's cell (docs/robustness.md)
SECONDS_PER_DOF = 4e-3
BASE_MEBIBYTES = 150.0
MEBIBYTES_PER_DOF = 4e-3


def estimated_dofs(nucleus: Nucleus, actin: Actin, mesh: MeshSettings) -> int:
    """Degrees of freedom of the full-engulfment meshes (nucleus, its core if solid, and
    tube), from the same element counts as :mod:`nucdeform.mechanics.geometry`, without
    meshing."""
    n_arc = max(8, math.ceil(math.pi * nucleus.outer_radius_um / mesh.size_um))
    shell_nodes = (2 * mesh.nucleus_wall_elements + 1) * (2 * n_arc + 1)
    if nucleus.interior == "solid":
        shell_nodes += core_nodes(nucleus, mesh)
    middle, half = 0.5 * actin.length_um, fine_zone_half_length_um(nucleus)
    zone = min(actin.length_um, 2 * half)
    n_fine = max(1, math.ceil(zone / mesh.size_um - 1e-9))
    wall_nodes = 2 * mesh.actin_wall_elements + 1
    if 2 * wall_nodes * (2 * n_fine + 1) > 10**9:
        # absurdly fine: the fine zone alone says enough (its coordinates are not built)
        return 2 * (shell_nodes + wall_nodes * (2 * n_fine + 1))
    edges = graded_coordinates(0.0, actin.length_um, middle - half, middle + half, mesh.size_um, mesh.actin_grading)
    return 2 * (shell_nodes + wall_nodes * (2 * (len(edges) - 1) + 1))


# --------------------------------------------------------------------------- all
_SECTIONS = (
    "nucleus",
    "actin",
    "mesh",
    "contact",
    "solver",
    "segregated",
    "path",
    "kinetics",
    "indenter",
    "pipette",
    "channel",
)
_TOP_LEVEL = ("method",)
# the assays by name and the section of the tool each reads: their ranges relative to the
# cell are checked when the assay runs
ASSAY_SECTION = {"indentation": "indenter", "aspiration": "pipette", "transit": "channel"}
ASSAY_SECTIONS = tuple(ASSAY_SECTION.values())


@dataclass(frozen=True)
class Parameters:
    """Everything a run needs: bodies, mesh, solver, and the method.

    ``method`` is ``"coupled"`` (the exact two-body contact solve) or
    ``"segregated"`` (the paper's contact-ellipsoid approximation). Every value
    has a dotted name (``section.name``, units in the name) for the CLI's
    ``--set``, TOML files and :meth:`with_values`.

    Examples
    --------
    >>> p = Parameters().with_values({"nucleus.youngs_modulus_kPa": 100, "mesh.size_um": "0.6"})
    >>> p.nucleus.youngs_modulus_kPa, p.mesh.size_um, p.actin.base_area_um2 > 0
    (100.0, 0.6, True)
    >>> Parameters().with_values({"actin.inner_radius_um": 3.0})
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: actin.inner_radius_um = 3.0 must be smaller than nucleus.outer_radius_um ...
    """

    nucleus: Nucleus = field(default_factory=Nucleus)
    actin: Actin = field(default_factory=Actin)
    mesh: MeshSettings = field(default_factory=MeshSettings)
    contact: ContactSettings = field(default_factory=ContactSettings)
    solver: SolverSettings = field(default_factory=SolverSettings)
    segregated: SegregatedSettings = field(default_factory=SegregatedSettings)
    path: PathSettings = field(default_factory=PathSettings)
    kinetics: KineticsSettings = field(default_factory=KineticsSettings)
    indenter: IndenterSettings = field(default_factory=IndenterSettings)
    pipette: PipetteSettings = field(default_factory=PipetteSettings)
    channel: ChannelSettings = field(default_factory=ChannelSettings)
    method: str = "coupled"

    def __post_init__(self) -> None:
        if not isinstance(self.method, str):
            raise ParameterTypeError(f"method must be a string, got {self.method!r}")
        if self.method not in METHODS:
            raise ParameterError(f"method = {self.method!r} is not allowed: it must be one of {METHODS}")
        if self.actin.length_um <= 2.0 * self.nucleus.outer_radius_um:
            raise ParameterError(
                f"actin.length_um = {self.actin.length_um!r} is too short: the tube must be longer "
                f"than the nucleus's diameter 2 x nucleus.outer_radius_um = "
                f"{2.0 * self.nucleus.outer_radius_um!r} um to engulf it"
            )
        if self.actin.inner_radius_um >= self.nucleus.outer_radius_um:
            raise ParameterError(
                f"actin.inner_radius_um = {self.actin.inner_radius_um!r} must be smaller than "
                f"nucleus.outer_radius_um = {self.nucleus.outer_radius_um!r}: otherwise the tube "
                "does not touch the nucleus and there is nothing to compute"
            )
        for name, limit in LIMITS.items():  # the physical ranges, some relative to the cell
            if name.split(".")[0] in ASSAY_SECTIONS:
                continue  # an assay's tool is checked against the cell when that assay runs
            problem = limit.problem(name, self.get(name), self)
            if problem is not None:
                raise ParameterError(problem)
        self.check_mesh()

    def check_assay(self, section: str) -> None:
        """Check an assay's settings (``indenter``, ``pipette`` or ``channel``) against the
        cell, before anything is meshed: its ranges relative to the nucleus (a probe's
        depth, a pipette's or channel's bore) are not checked at construction, so that a
        cell outside them can still be engulfed or pressed by another tool."""
        if section not in ASSAY_SECTIONS:
            raise ValueError(f"{section!r} is not an assay's section: one of {ASSAY_SECTIONS}")
        if self.method != "coupled":
            raise ParameterError(
                f"method = {self.method!r} is the engulfment's contact-ellipsoid approximation: the assays press "
                "the nucleus with rigid tools in one coupled solve (method = 'coupled')"
            )
        if section == "channel":
            # measured with exact multipliers (the mortar contact, the default channel): the
            # curve ends at 0.475 um on an equilibrium unstable on its contact constraints,
            # where the penalty contact records snaps and goes on to 2.475 um; not yet understood
            refuse_exact_multipliers(self, "the transit assay")
        for name, limit in LIMITS.items():
            if name.split(".")[0] == section:
                problem = limit.problem(name, self.get(name), self)
                if problem is not None:
                    raise ParameterError(problem)

    # ------------------------------------------------------------ mesh guards
    def smallest_length_um(self) -> tuple[float, str]:
        """The cell's smallest length that the mesh must resolve, and its name."""
        lengths = {
            "nucleus.outer_radius_um": self.nucleus.outer_radius_um,
            "actin.inner_radius_um": self.actin.inner_radius_um,
            "actin.thickness_um": self.actin.thickness_um,
        }
        name = min(lengths, key=lengths.get)
        return lengths[name], name

    def check_mesh(self) -> None:
        """Refuse a mesh too coarse to resolve the cell, or too large for the machine."""
        length, name = self.smallest_length_um()
        largest = MAX_SIZE_FRACTION * length
        if self.mesh.size_um > largest:
            raise ParameterError(
                f"mesh.size_um = {self.mesh.size_um!r} is too coarse for this cell: it must be <= {largest:.3g} um "
                f"({MAX_SIZE_FRACTION:g} x its smallest length, {name} = {length!r} um), where the mesh "
                "still resolves the geometry"
            )
        dofs = estimated_dofs(self.nucleus, self.actin, self.mesh)
        if dofs > self.mesh.max_dofs:
            raise ParameterError(
                f"mesh.size_um = {self.mesh.size_um!r} gives an estimated {dofs:,} degrees of freedom, more than "
                f"mesh.max_dofs = {self.mesh.max_dofs:,}: about "
                f"{(BASE_MEBIBYTES + MEBIBYTES_PER_DOF * dofs) / 1024:.1f} GiB of memory "
                f"and {SECONDS_PER_DOF * dofs / 60:.0f} min for one solve on this machine. Check the value "
                "(0.1-0.3 um resolves the paper's cell), or raise mesh.max_dofs to run it anyway"
            )

    # ------------------------------------------------------------ per method
    def segregated_semiaxis_range_um(self) -> tuple[float, float]:
        """The segregated method's range of a (um): the settings, or where they are
        ``None`` R_i + (R_n - R_i)/9 and R_n - (R_n - R_i)/9."""
        inner, outer = self.actin.inner_radius_um, self.nucleus.outer_radius_um
        margin = (outer - inner) / 9.0
        seg = self.segregated
        low = inner + margin if seg.equatorial_semiaxis_min_um is None else seg.equatorial_semiaxis_min_um
        high = outer - margin if seg.equatorial_semiaxis_max_um is None else seg.equatorial_semiaxis_max_um
        return low, high

    def settings_used(self, method: str | None = None, path: bool = False, kinetics: bool = False) -> tuple[str, ...]:
        """The sections a run of ``method`` (default: this one's) reads; ``path``: an engulfment
        path too; ``kinetics``: the time course along it."""
        method = self.method if method is None else method
        used = ("nucleus", "actin", "mesh", "contact", "solver")
        used += ("segregated",) if method == "segregated" else ()
        return used + (("path",) if path or kinetics else ()) + (("kinetics",) if kinetics else ())

    def check_method(self, method: str | None = None) -> None:
        """Check the settings only ``method`` (default: this one's) uses against the cell:
        raises :class:`ParameterError` naming the setting. The coupled method has none
        beyond those checked at construction."""
        method = self.method if method is None else method
        if method != "segregated":
            return
        if self.nucleus.interior != "empty":
            raise ParameterError(
                f"nucleus.interior = {self.nucleus.interior!r} is not modelled by the segregated method, which "
                "presses the paper's empty shell into a rigid scaffold: use method = 'coupled' (the default)"
            )
        seg = self.segregated
        low, high = self.segregated_semiaxis_range_um()
        if not low < high:
            raise ParameterError(
                f"segregated.equatorial_semiaxis_min_um = {low!r} must be smaller than "
                f"segregated.equatorial_semiaxis_max_um = {high!r}"
            )
        if 0.5 * self.actin.length_um - seg.tip_clearance_um <= high:
            raise ParameterError(
                f"segregated.tip_clearance_um = {seg.tip_clearance_um!r} leaves no room for a prolate contact "
                f"ellipsoid: L/2 - clearance must exceed segregated.equatorial_semiaxis_max_um = {high!r} um"
            )
        if not (self.actin.inner_radius_um < low and high < self.nucleus.outer_radius_um):
            raise ParameterError(
                f"the segregated method's range of a, [{low!r}, {high!r}] um (segregated.equatorial_semiaxis_min_um, "
                f"segregated.equatorial_semiaxis_max_um), must lie strictly between actin.inner_radius_um = "
                f"{self.actin.inner_radius_um!r} and nucleus.outer_radius_um = {self.nucleus.outer_radius_um!r}"
            )

    # ------------------------------------------------------------ dict / dotted names
    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (sections -> name -> value), JSON/TOML ready."""
        out: dict[str, Any] = {name: getattr(self, name) for name in _TOP_LEVEL}
        for section in _SECTIONS:
            out[section] = dataclasses.asdict(getattr(self, section))
        return out

    def to_json_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` with infinite values (an incompressible interior's bulk modulus)
        as the strings "inf" / "-inf": JSON has no infinity, and :meth:`from_dict` reads
        the strings back.

        Examples
        --------
        >>> fluid = Parameters().with_values({"nucleus.interior": "fluid"})
        >>> fluid.to_json_dict()["nucleus"]["interior_bulk_modulus_kPa"]
        'inf'
        """
        data = self.to_dict()
        for section in _SECTIONS:
            data[section] = {
                k: ("inf" if v > 0 else "-inf") if isinstance(v, float) and math.isinf(v) else v
                for k, v in data[section].items()
            }
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Parameters":
        """Build from a nested dict; unknown names are errors."""
        return cls().with_values(_flatten(data))

    @staticmethod
    def names() -> list[str]:
        """All dotted parameter names."""
        out = list(_TOP_LEVEL)
        for section in _SECTIONS:
            out += [f"{section}.{f.name}" for f in fields(_SECTION_TYPES[section])]
        return out

    def get(self, name: str) -> Any:
        """Value of a dotted parameter name."""
        section, _, key = name.rpartition(".")
        _check_name(name)
        return getattr(getattr(self, section), key) if section else getattr(self, key)

    def with_values(self, values: Mapping[str, Any]) -> "Parameters":
        """A copy with some dotted parameters replaced.

        String values (from the command line) are parsed to the field's type;
        everything is validated as at construction.
        """
        sections = {s: dataclasses.asdict(getattr(self, s)) for s in _SECTIONS}
        top = {name: getattr(self, name) for name in _TOP_LEVEL}
        for name, value in values.items():
            _check_name(name)
            section, _, key = name.rpartition(".")
            if section:
                current = sections[section][key]
                sections[section][key] = _parse_like(name, value, current)
            else:
                top[key] = value
        built = {s: _SECTION_TYPES[s](**sections[s]) for s in _SECTIONS}
        return Parameters(**built, **top)

    # ------------------------------------------------------------ TOML
    def to_toml(self, ranges: bool = False) -> str:
        """TOML text that :func:`load_parameters` reads back to an equal object; with
        ``ranges``, each value with a physical range has it above, as a comment (what
        ``nucdeform show-config`` prints)."""
        data = self.to_dict()
        lines = [f"{name} = {_toml_value(data[name])}" for name in _TOP_LEVEL]
        if ranges:
            lines.insert(0, f"# method: {allowed('method')}")
        for section in _SECTIONS:
            lines.append("")
            lines.append(f"[{section}]")
            for k, v in data[section].items():
                note = allowed(f"{section}.{k}") if ranges else ""
                if note:
                    lines.append(f"# {k}: {note}")
                # a None setting is derived from the cell: absent in TOML, said in a comment
                lines.append(f"{k} = {_toml_value(v)}" if v is not None else f"# {k}: absent, derived from the cell")
        return "\n".join(lines) + "\n"

    def save_toml(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path


_SECTION_TYPES = {
    "nucleus": Nucleus,
    "actin": Actin,
    "mesh": MeshSettings,
    "contact": ContactSettings,
    "solver": SolverSettings,
    "segregated": SegregatedSettings,
    "path": PathSettings,
    "kinetics": KineticsSettings,
    "indenter": IndenterSettings,
    "pipette": PipetteSettings,
    "channel": ChannelSettings,
}


def _check_name(name: str) -> None:
    if name not in Parameters.names():
        raise ParameterError(f"unknown parameter {name!r}; known parameters: {', '.join(Parameters.names())}")


def _flatten(data: Mapping[str, Any]) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, Mapping):
            if key not in _SECTIONS:
                raise ParameterError(f"unknown section [{key}]; known sections: {', '.join(_SECTIONS)}")
            for sub, subvalue in value.items():
                flat[f"{key}.{sub}"] = subvalue
        else:
            flat[key] = value
    return flat


def _parse_like(name: str, value: Any, current: Any) -> Any:
    """Parse a command-line string to the type of the current value."""
    if not isinstance(value, str):
        return value
    text = value.strip()
    if isinstance(current, bool):
        words = {"true": True, "false": False}
        if text.lower() not in words:
            raise ParameterTypeError(f"{name} must be true or false, got {value!r}")
        return words[text.lower()]
    if current is None or isinstance(current, (int, float)) and not isinstance(current, bool):
        if current is None and text.lower() in ("none", "auto", ""):
            return None
        try:
            parsed = float(text)
        except ValueError:
            raise ParameterTypeError(f"{name} must be a number, got {value!r}") from None
        return int(parsed) if isinstance(current, int) and parsed.is_integer() else parsed
    return text


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"cannot write {value!r} to TOML")


def load_parameters(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Parameters:
    """Parameters from a TOML file (any subset, by section), then ``overrides``.

    Parameters
    ----------
    path : path
        A TOML file as ``nucdeform show-config`` writes it.
    overrides : mapping, optional
        Dotted names to values, applied after the file.

    Raises
    ------
    InputFileError
        A missing file, a folder, a binary or non-UTF-8 file, or invalid TOML (duplicate keys too).
    ParameterError
        A bad name or value (named, with the file and the allowed range).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> file = pathlib.Path(tempfile.mkdtemp()) / "cell.toml"
    >>> _ = file.write_text("[nucleus]\\nyoungs_modulus_kPa = 45.0\\n")
    >>> load_parameters(file, {"mesh.size_um": 0.6}).nucleus.youngs_modulus_kPa
    45.0
    """
    path = Path(path)
    what = f"configuration file {str(path)!r}"
    if path.is_dir():
        raise InputFileError(f"{what} is a folder: give a TOML file (nucdeform show-config writes one)", path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputFileError(f"{what} does not exist", path) from None
    except OSError as error:
        raise InputFileError(f"{what} cannot be read: {error.strerror}", path) from None
    if b"\x00" in raw:
        raise InputFileError(f"{what} is a binary file, not TOML text", path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputFileError(
            f"{what} is not UTF-8 text (byte {error.start}): TOML files are UTF-8; save it as UTF-8", path
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        # duplicate keys are among these: TOML forbids defining a value twice
        raise InputFileError(f"{what} is not valid TOML: {error}", path) from None
    try:
        params = Parameters.from_dict(data)
    except ParameterTypeError as error:
        raise ParameterTypeError(f"{what}: {error}") from None
    except ParameterError as error:
        raise ParameterError(f"{what}: {error}") from None
    return params.with_values(overrides) if overrides else params
