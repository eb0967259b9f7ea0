"""Every reported quantity: its name, unit and meaning, in one place.

A quantity's name carries its unit as a suffix (``_um``, ``_nN``, ``_fJ``,
``_kPa``, ``_nm``; none for ratios), and the same name is the key in
``result.json``, the column in the CSV files, the row of the CLI's table and
the attribute of :class:`Quantities` in Python. Nothing else in the package
spells a unit or a description of a quantity.

Example
-------
>>> QUANTITIES["aspect_ratio"].label
'c/a'
>>> q = Quantities({"equatorial_semiaxis_um": 1.5, "polar_semiaxis_um": 2.9})
>>> q.polar_semiaxis_um, q.unit("polar_semiaxis_um")
(2.9, 'um')
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

__all__ = [
    "Quantity",
    "QUANTITIES",
    "Quantities",
    "UnknownQuantityError",
    "quantity_problem",
    "tagged",
    "TAGS",
    "FULL_ENGULFMENT_TABLE",
    "SEGREGATED_TABLE",
    "SWEEP_COLUMNS",
    "PATH_SUMMARY",
    "PATH_TABLE",
    "PATH_COLUMNS",
    "KINETICS_COLUMNS",
    "INDENTATION_COLUMNS",
    "INDENTATION_TABLE",
    "ASPIRATION_COLUMNS",
    "ASPIRATION_TABLE",
    "TRANSIT_COLUMNS",
    "TRANSIT_TABLE",
]


# a quantity's tags: what it is (signed: may be negative, every other one is >= 0; ratio:
# of two positive lengths, areas or volumes, > 0; axis: a curve's independent variable)
# and the outputs that show it (each output's columns in the registry's order)
TAGS = {
    "signed": "may be negative: a position along the axis, a force along z, a pressure, an error",
    "ratio": "a ratio of two positive lengths, areas or volumes (> 0)",
    "axis": "a curve's independent variable, its first column",
    "drive": "a force or speed that drives a curve's state, in the columns after its axis",
    "solve_table": "the table of a solve (nucdeform solve, result.json's order)",
    "segregated_table": "added to the table by the segregated method",
    "sweep_column": "a column of sweep.csv",
    "path_table": "the table of an engulfment path's summary",
    "path_summary": "kept from a path's summary by a sweep that follows paths",
    "path_column": "a column of path.csv",
    "kinetics_column": "a column of kinetics.csv",
    "indentation_column": "a column of indentation.csv",
    "indentation_table": "the table of an indentation curve's summary (nucdeform indent)",
    "aspiration_column": "a column of aspiration.csv",
    "aspiration_table": "the table of an aspiration curve's summary (nucdeform aspirate)",
    "transit_column": "a column of transit.csv",
    "transit_table": "the table of a transit's summary (nucdeform transit)",
    "population_column": "a population-level posterior of nucdeform fit --population (population.json)",
}


@dataclass(frozen=True)
class Quantity:
    """A reported quantity: ``name`` (with its unit's suffix), ``unit`` ("" for a
    ratio or a count), ``label`` (a short name for tables) and ``description``.

    Examples
    --------
    >>> q = QUANTITIES["actin_thickness_at_contact_nm"]
    >>> q.unit, q.label
    ('nm', 'actin thickness at contact (min)')
    """

    name: str
    unit: str
    label: str
    description: str
    # what the quantity is and where it is shown (:data:`TAGS`)
    tags: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "tags", frozenset(self.tags))
        unknown = self.tags - set(TAGS)
        if unknown:
            raise ValueError(f"quantity {self.name!r}: unknown tags {sorted(unknown)}; the tags are {sorted(TAGS)}")


def _registry(*quantities: Quantity) -> dict[str, Quantity]:
    return {q.name: q for q in quantities}


QUANTITIES: dict[str, Quantity] = _registry(
    # --- the nucleus's shape (its outer surface, deformed)
    Quantity(
        "equatorial_semiaxis_um",
        "um",
        "a (equatorial semiaxis)",
        "half the largest radial extent, 2a, of the nucleus's outer surface",
        tags=("solve_table", "sweep_column", "path_column", "kinetics_column", "indentation_column"),
    ),
    Quantity(
        "polar_semiaxis_um",
        "um",
        "c (polar semiaxis)",
        "half the axial extent, 2c, of the nucleus's outer surface",
        tags=("solve_table", "sweep_column", "path_column", "kinetics_column", "indentation_column"),
    ),
    Quantity(
        "aspect_ratio",
        "",
        "c/a",
        "polar over equatorial semiaxis of the nucleus's outer surface",
        tags=("transit_column", "solve_table", "sweep_column", "path_column", "kinetics_column", "ratio"),
    ),
    Quantity(
        "equatorial_semiaxis_fit_um",
        "um",
        "a (ellipse fit)",
        "equatorial semiaxis of the least-squares ellipse through the outer surface",
    ),
    Quantity(
        "polar_semiaxis_fit_um",
        "um",
        "c (ellipse fit)",
        "polar semiaxis of the least-squares ellipse through the outer surface",
    ),
    Quantity(
        "aspect_ratio_fit",
        "",
        "c/a (ellipse fit)",
        "c/a of the least-squares ellipse",
        tags=("solve_table", "sweep_column", "ratio"),
    ),
    Quantity(
        "nucleus_area_ratio",
        "",
        "nucleus outer area / initial",
        "area of the deformed outer surface over that of the undeformed sphere",
        tags=("solve_table", "sweep_column", "ratio"),
    ),
    Quantity(
        "nucleus_volume_ratio",
        "",
        "nucleus cavity volume / initial",
        "volume the shell's deformed inner surface encloses over its initial value",
        tags=("solve_table", "sweep_column", "path_column", "aspiration_column", "ratio"),
    ),
    Quantity(
        "interior_pressure_kPa",
        "kPa",
        "interior pressure on the shell",
        "pressure the nucleus's interior exerts on the shell (> 0 compressed; 0 for the empty shell)",
        tags=("solve_table", "sweep_column", "path_column", "signed"),
    ),
    Quantity(
        "nucleus_centre_z_um",
        "um",
        "nucleus centre z",
        "axial position of the nucleus's centre, deformed",
        tags=("signed",),
    ),
    Quantity(
        "nucleus_cap_inversion_um",
        "um",
        "cap pushed in (0: convex caps)",
        "how far the more inverted pole lies inside the shell's convex hull along the axis",
        tags=("solve_table", "signed"),
    ),
    # --- the actin tube
    Quantity(
        "actin_thickness_at_contact_nm",
        "nm",
        "actin thickness at contact (min)",
        "smallest radial wall thickness of the tube where it touches the nucleus",
        tags=("solve_table", "sweep_column", "path_column"),
    ),
    Quantity(
        "actin_thickness_at_base_nm",
        "nm",
        "actin thickness at base",
        "wall thickness at the tube's base",
        tags=("solve_table", "sweep_column"),
    ),
    # --- energies
    Quantity(
        "energy_nucleus_fJ",
        "fJ",
        "elastic energy, nucleus",
        "strain energy stored in the nuclear shell",
        tags=("solve_table", "sweep_column", "path_column"),
    ),
    Quantity(
        "energy_actin_fJ",
        "fJ",
        "elastic energy, actin",
        "strain energy stored in the actin tube",
        tags=("solve_table", "sweep_column", "path_column"),
    ),
    Quantity(
        "energy_core_fJ",
        "fJ",
        "stored energy, interior",
        "strain energy of a solid core, or the stored energy of a fluid interior (0 for the empty shell)",
        tags=("solve_table", "sweep_column"),
    ),
    Quantity(
        "energy_total_fJ",
        "fJ",
        "elastic energy, total",
        "strain energy of every body (the nucleus; the actin in the engulfment), plus the interior's stored energy",
        tags=(
            "transit_column",
            "solve_table",
            "sweep_column",
            "path_column",
            "indentation_column",
            "aspiration_column",
        ),
    ),
    Quantity(
        "energy_contact_penalty_fJ",
        "fJ",
        "contact penalty energy",
        "energy left in the augmented-Lagrangian contact terms (a measure of the remaining overlap)",
    ),
    # --- contact and forces
    Quantity(
        "max_contact_pressure_kPa",
        "kPa",
        "max contact pressure",
        "largest normal contact pressure on the nucleus (normal force per deformed area)",
        tags=("transit_column", "solve_table", "path_column"),
    ),
    Quantity(
        "max_penetration_nm",
        "nm",
        "max penetration",
        "largest overlap of the bodies over the contact passes",
        tags=("solve_table", "sweep_column"),
    ),
    Quantity("contact_extent_z_min_um", "um", "contact from z", "lowest z of the contact zone", tags=("signed",)),
    Quantity("contact_extent_z_max_um", "um", "contact to z", "highest z of the contact zone", tags=("signed",)),
    Quantity(
        "nucleus_holding_force_nN",
        "nN",
        "axial force holding the nucleus",
        "multiplier of the constraint that holds the nucleus's axial position",
        tags=("solve_table", "sweep_column", "signed"),
    ),
    Quantity(
        "base_reaction_nN",
        "nN",
        "axial reaction at the base",
        "axial reaction of the bead on the tube's base",
        tags=("solve_table", "sweep_column", "signed"),
    ),
    Quantity(
        "indirect_force_nN",
        "nN",
        "indirect force estimate (paper's)",
        "the paper's estimate of the polymerisation force: the axial contact force on the tube from the "
        "nucleus's centre to its base end",
        tags=("solve_table", "sweep_column", "path_table", "signed"),
    ),
    # --- the segregated method
    Quantity(
        "contact_ellipsoid_equatorial_semiaxis_um",
        "um",
        "contact ellipsoid a",
        "equatorial semiaxis of the rigid contact ellipsoid at the energy minimum",
        tags=("segregated_table",),
    ),
    Quantity(
        "contact_ellipsoid_polar_semiaxis_um",
        "um",
        "contact ellipsoid c",
        "polar semiaxis of the contact ellipsoid from the coincidence condition",
        tags=("segregated_table",),
    ),
    Quantity(
        "contact_ellipsoid_aspect_ratio",
        "",
        "contact ellipsoid c/a",
        "c/a of the contact ellipsoid",
        tags=("segregated_table", "ratio"),
    ),
    Quantity(
        "area_preserving_polar_semiaxis_um",
        "um",
        "area-preserving c",
        "polar semiaxis of the ellipsoid of the same area as the undeformed shell",
    ),
    Quantity(
        "max_contact_pressure_nucleus_kPa",
        "kPa",
        "max contact pressure, nucleus side",
        "largest contact pressure of the ellipsoid on the shell",
        tags=("segregated_table",),
    ),
    Quantity(
        "max_contact_pressure_actin_kPa",
        "kPa",
        "max contact pressure, actin side",
        "largest contact pressure of the ellipsoid on the tube",
        tags=("segregated_table",),
    ),
    Quantity(
        "contact_extent_nucleus_z_min_um",
        "um",
        "shell contact from z",
        "lowest z of the shell's contact",
        tags=("signed",),
    ),
    Quantity(
        "contact_extent_nucleus_z_max_um",
        "um",
        "shell contact to z",
        "highest z of the shell's contact",
        tags=("signed",),
    ),
    Quantity(
        "contact_extent_actin_z_min_um",
        "um",
        "tube contact from z",
        "lowest z of the tube's contact",
        tags=("signed",),
    ),
    Quantity(
        "contact_extent_actin_z_max_um",
        "um",
        "tube contact to z",
        "highest z of the tube's contact",
        tags=("signed",),
    ),
    # --- the engulfment path
    Quantity(
        "z_nuc_um",
        "um",
        "nucleus position z",
        "axial position of the held nucleus along the path",
        tags=("path_column", "signed", "axis"),
    ),
    Quantity(
        "hold_z_um",
        "um",
        "held position z",
        "axial position of the part of the nucleus the hold holds (its cap, or its centre): the tube advances "
        "over the nucleus by its change",
        tags=("path_column", "signed", "axis"),
    ),
    Quantity(
        "direct_force_nN",
        "nN",
        "direct force",
        "axial reaction at the bead: the force the layer must push with",
        tags=("path_column", "signed", "drive"),
    ),
    Quantity(
        "holding_force_nN",
        "nN",
        "holding force",
        "the constraint force holding the nucleus at z_nuc",
        tags=("path_column", "signed", "drive"),
    ),
    Quantity(
        "contact_z_min_um",
        "um",
        "contact from z",
        "lowest z of the contact zone at a path position",
        tags=("path_column", "signed"),
    ),
    Quantity(
        "contact_z_max_um",
        "um",
        "contact to z",
        "highest z of the contact zone at a path position",
        tags=("path_column", "signed"),
    ),
    Quantity("newton_iterations", "", "Newton iterations", "Newton iterations of the solve", tags=("path_column",)),
    Quantity(
        "f_max_nN",
        "nN",
        "largest force on the path",
        "largest direct force along the engulfment path",
        tags=("path_table", "path_summary", "signed"),
    ),
    Quantity(
        "z_at_f_max_um",
        "um",
        "position of f_max",
        "nucleus position where the direct force is largest",
        tags=("path_table", "path_summary", "signed"),
    ),
    Quantity(
        "indirect_force_error",
        "",
        "indirect estimate error",
        "(indirect estimate - f_max) / f_max: the error of the paper's estimator",
        tags=("signed",),
    ),
    Quantity(
        "force_at_full_engulfment_nN",
        "nN",
        "force at full engulfment",
        "direct force in the engulfed state",
        tags=("signed",),
    ),
    Quantity("base_area_um2", "um2", "tube base area", "area of the ring the tube rests on, pi (R_o^2 - R_i^2)"),
    Quantity(
        "shell_2d_modulus_mN_per_m",
        "mN/m",
        "shell 2D modulus",
        "E_s h, the shell's stretching modulus",
        tags=("path_table",),
    ),
    Quantity("positions", "", "path positions", "converged positions along the path"),
    # --- a fit (nucdeform fit)
    Quantity(
        "youngs_modulus_kPa",
        "kPa",
        "E_s (fitted)",
        "the shell's Young's modulus that fits the observation best (nucdeform fit)",
    ),
    # --- a population's fit (nucdeform fit --population): each a posterior {median, lo90, hi90}
    Quantity(
        "population_youngs_modulus_kPa",
        "kPa",
        "E_pop (population median)",
        "the population's median shell modulus, exp of the mean of log E_s over the cells",
        tags=("population_column",),
    ),
    Quantity(
        "population_log_sd",
        "",
        "sigma_pop (sd of ln E_s)",
        "the cell-to-cell standard deviation of ln E_s (0.1: about 10 % from cell to cell)",
        tags=("population_column",),
    ),
    Quantity(
        "population_poisson_ratio",
        "",
        "nu_s (shared)",
        "the shell's Poisson ratio, shared by the population, when fitted",
        tags=("population_column",),
    ),
    Quantity(
        "core_youngs_modulus_kPa",
        "kPa",
        "E_core (fitted)",
        "a solid interior's Young's modulus that fits an assay's curve best (nucdeform fit --fit)",
    ),
    Quantity(
        "interior_bulk_modulus_kPa",
        "kPa",
        "K (fitted)",
        "a fluid interior's bulk modulus that fits an assay's curve best (nucdeform fit --fit)",
    ),
    Quantity(
        "poisson_ratio",
        "",
        "nu_s (fitted)",
        "the shell's Poisson ratio that fits an assay's curve best (nucdeform fit --fit)",
    ),
    Quantity("filament_count", "", "filaments", "f_max over the force of one filament", tags=("path_table",)),
    Quantity(
        "area_per_filament_nm2",
        "nm2",
        "area per filament",
        "tube base area per filament end",
        tags=("path_table", "path_summary"),
    ),
    Quantity(
        "filament_density_per_nm2",
        "1/nm2",
        "filament density",
        "filament ends per base area",
        tags=("path_table", "path_summary"),
    ),
    # --- the kinetics of engulfment
    Quantity(
        "time_s",
        "s",
        "time",
        "time since the path's first position with contact",
        tags=("kinetics_column", "axis"),
    ),
    Quantity(
        "position_um",
        "um",
        "held position z",
        "where the nucleus is held (the path's hold_z_um), from the tube's free edge: its change is the tube's advance",
        tags=("kinetics_column", "signed", "axis"),
    ),
    Quantity(
        "force_nN",
        "nN",
        "force",
        "the axial force that drives the curve: on the bead, shared by the filament ends (kinetics.csv); on "
        "the indenter, the nucleus's push back (indentation.csv); that moves the nucleus into the channel "
        "(transit.csv)",
        tags=("kinetics_column", "indentation_column", "transit_column", "signed", "drive"),
    ),
    Quantity(
        "velocity_um_per_s",
        "um/s",
        "layer velocity",
        "the layer's advance over the nucleus, v(f)",
        tags=("kinetics_column", "drive"),
    ),
    Quantity(
        "time_to_full_engulfment_s",
        "s",
        "time to full engulfment",
        "time from the path's first contact to its end, the full engulfment (none where the layer stalls)",
    ),
    Quantity(
        "stall_position_um",
        "um",
        "stall position",
        "where the linear law's load first reaches N f1",
        tags=("signed",),
    ),
    Quantity(
        "min_filament_density_per_nm2",
        "1/nm2",
        "minimal filament density",
        "smallest filament density that completes the engulfment within kinetics.observation_time_s",
    ),
    # --- transit (nucdeform transit)
    Quantity(
        "nucleus_position_um",
        "um",
        "nucleus position",
        "the nucleus's centre (its volume-weighted mean axial position) from the channel's mouth",
        tags=("transit_column", "axis", "signed"),
    ),
    Quantity(
        "entry_force_nN",
        "nN",
        "entry force",
        "the largest force that moves the nucleus into the channel: the barrier",
        tags=("transit_table",),
    ),
    Quantity(
        "entry_pressure_kPa",
        "kPa",
        "entry pressure",
        "the entry force over the channel's cross-section, pi R_c^2: the pressure that would push it in",
        tags=("transit_table",),
    ),
    # --- aspiration (nucdeform aspirate)
    Quantity(
        "pressure_kPa",
        "kPa",
        "suction",
        "the pressure difference that sucks the nucleus into the pipette",
        tags=("aspiration_column", "axis"),
    ),
    Quantity(
        "aspirated_length_um",
        "um",
        "aspirated length",
        "how far the tongue's tip lies beyond the pipette's mouth plane",
        tags=("aspiration_column", "drive"),
    ),
    Quantity(
        "theret_modulus_kPa",
        "kPa",
        "Theret modulus",
        "the E Theret's half-space law, L / R_p = 3 Phi dP / (2 pi E), reads from the curve's initial slope "
        "(its first step): the standard analysis, not the model's E_s",
        tags=("aspiration_table",),
    ),
    Quantity(
        "max_aspirated_length_um",
        "um",
        "largest aspirated length",
        "the tongue's length beyond the mouth at the largest suction reached",
        tags=("aspiration_table",),
    ),
    # --- indentation (nucdeform indent)
    Quantity(
        "depth_um",
        "um",
        "depth",
        "the indenter's travel from first touch (the approach of indenter and substrate)",
        tags=("indentation_column", "axis"),
    ),
    Quantity(
        "contact_radius_top_um",
        "um",
        "contact radius, indenter",
        "radius of the nucleus's contact with the indenter (the edge between nodes where p^2 extrapolates to 0)",
        tags=("indentation_column",),
    ),
    Quantity(
        "contact_radius_bottom_um",
        "um",
        "contact radius, substrate",
        "radius of the nucleus's contact with the substrate",
        tags=("indentation_column",),
    ),
    Quantity(
        "max_force_nN",
        "nN",
        "largest force",
        "the largest force on the indenter along the curve",
        tags=("indentation_table",),
    ),
    Quantity(
        "hertz_modulus_kPa",
        "kPa",
        "Hertz modulus",
        "the E a Hertz fit of the whole curve reports (a homogeneous sphere between the indenter and the "
        "substrate, indenter.hertz_poisson_ratio assumed): the standard analysis, not the model's E_s",
        tags=("indentation_table",),
    ),
    Quantity(
        "work_energy_error",
        "",
        "work vs energy",
        "largest relative difference along an assay's curve between the work of its load (the indenter's int F "
        "d(depth), the suction's int dP dV) and the stored energy: a check of the curve (dE = F dx)",
        tags=("indentation_table", "aspiration_table", "transit_table", "signed"),
    ),
)


def tagged(*tags: str) -> tuple[str, ...]:
    """The names of the quantities with any of ``tags``, in the registry's order, a curve's
    independent variables (tag ``axis``: its position, its time) first, then what drives
    it (tag ``drive``: the forces, the speed).

    Examples
    --------
    >>> tagged("kinetics_column")[:5]
    ('time_s', 'position_um', 'force_nN', 'velocity_um_per_s', 'equatorial_semiaxis_um')
    """
    names = [q.name for q in QUANTITIES.values() if q.tags & set(tags)]
    rank = {"axis": 0, "drive": 1}
    return tuple(sorted(names, key=lambda name: min([rank.get(t, 2) for t in QUANTITIES[name].tags])))


# which quantities each output shows, in order
FULL_ENGULFMENT_TABLE = tagged("solve_table")
SEGREGATED_TABLE = tagged("solve_table", "segregated_table")
SWEEP_COLUMNS = tagged("sweep_column")
PATH_TABLE = tagged("path_table")
PATH_SUMMARY = tagged("path_summary")
PATH_COLUMNS = tagged("path_column")
KINETICS_COLUMNS = tagged("kinetics_column")
INDENTATION_COLUMNS = tagged("indentation_column")
INDENTATION_TABLE = tagged("indentation_table")
ASPIRATION_COLUMNS = tagged("aspiration_column")
ASPIRATION_TABLE = tagged("aspiration_table")
TRANSIT_COLUMNS = tagged("transit_column")
TRANSIT_TABLE = tagged("transit_table")
SIGNED = frozenset(tagged("signed"))
RATIOS = frozenset(tagged("ratio"))


def quantity_problem(name: str, value) -> str | None:
    """What is wrong with ``value`` as the quantity ``name`` (a result file's entry), or None:
    not a quantity of nucdeform, not a number, or outside its sign.

    Examples
    --------
    >>> quantity_problem("aspect_ratio", -5)
    'aspect_ratio = -5 is not allowed: a ratio of lengths must be > 0'
    >>> quantity_problem("aspect_ratio", 1.93) is None
    True
    """
    if name not in QUANTITIES:
        return f"{name!r} is not a quantity of nucdeform"
    if value is None:  # written for a value not defined for that state (strict JSON has no NaN)
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{name} = {value!r} is not a number"
    if not math.isfinite(value):
        return f"{name} = {value!r} is not finite"
    if name in RATIOS and not value > 0:
        return f"{name} = {value!r} is not allowed: a ratio of lengths must be > 0"
    if name not in SIGNED and value < 0:
        return f"{name} = {value!r} is not allowed: it must be >= 0"
    return None


class UnknownQuantityError(KeyError):
    """A name that is not in :data:`QUANTITIES`."""


def quantity(name: str) -> Quantity:
    """The registry entry of ``name``; an error lists the near names."""
    try:
        return QUANTITIES[name]
    except KeyError:
        near = [k for k in QUANTITIES if name.split("_")[0] in k][:6]
        raise UnknownQuantityError(
            f"{name!r} is not a quantity of nucdeform" + (f" (did you mean {', '.join(near)}?)" if near else "")
        ) from None


class Quantities(Mapping[str, float]):
    """The quantities of one solution, each with its unit and meaning.

    A read-only mapping from name to value (floats; NaN where undefined), with
    the names also as attributes, e.g. ``q.aspect_ratio``. Every name must be
    in :data:`QUANTITIES`.

    Examples
    --------
    >>> q = Quantities({"equatorial_semiaxis_um": 1.87, "polar_semiaxis_um": 3.62})
    >>> round(q.polar_semiaxis_um / q.equatorial_semiaxis_um, 3), q.unit("polar_semiaxis_um")
    (1.936, 'um')
    >>> q.table(("polar_semiaxis_um",))
    [('polar_semiaxis_um', 3.62, 'um', 'c (polar semiaxis)')]
    >>> Quantities({"aspect": 2.0})
    Traceback (most recent call last):
    ...
    nucdeform.model.quantities.UnknownQuantityError: "'aspect' is not a quantity of nucdeform (did you mean ...)"
    """

    def __init__(self, values: Mapping[str, float] | None = None):
        values = dict(values or {})
        for name in values:
            quantity(name)
        object.__setattr__(self, "_values", values)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __getattr__(self, name: str) -> float:
        values = object.__getattribute__(self, "_values")
        if name in values:
            return values[name]
        if name in QUANTITIES:
            raise AttributeError(f"{name} was not computed for this solution")
        raise AttributeError(f"{name!r} is not a quantity of nucdeform")

    def __setattr__(self, name, value):
        raise AttributeError("Quantities are read-only")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self._values))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in self._values.items())
        return f"Quantities({inner})"

    @staticmethod
    def unit(name: str) -> str:
        return quantity(name).unit

    @staticmethod
    def description(name: str) -> str:
        return quantity(name).description

    def to_dict(self) -> dict[str, float]:
        return dict(self._values)

    def table(self, names: tuple[str, ...] | None = None) -> list[tuple[str, float, str, str]]:
        """(name, value, unit, label) rows for the ``names`` present (all by default)."""
        names = tuple(self._values) if names is None else names
        return [(k, self._values[k], quantity(k).unit, quantity(k).label) for k in names if k in self._values]


def finite_or_none(value):
    """NaN and infinities as None, for JSON."""
    return None if isinstance(value, float) and not math.isfinite(value) else value
