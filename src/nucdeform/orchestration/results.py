"""Result objects of the engulfed state: what a solve gives, in memory, and its folder on
disk, read back (with a path's and a kinetics run's folders).

Every result of the fully engulfed state has the result protocol (:mod:`.protocol`):
``converged``, ``message``, ``events``, ``quantities`` (empty unless converged),
``parameters``, ``save(dir)``, ``to_dataframe()``, ``plot()`` and ``load(dir)``, with
``method`` and ``fields()``; :func:`nucdeform.load` reads any folder back. Fields go to
one VTU file per body (reference coordinates (r, z, 0) with the displacement as a
3-component vector, so ParaView's "Warp By Vector" shows the deformed state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..io.fields import BodyFields, body_fields, read_fields, write_body_fields
from ..io.figures import cross_section_figure, curve_figure, energy_curves_figure, save_figure
from ..io.files import staged_folder
from ..io.result_files import read_result_folder, write_result_files
from ..mechanics.events import Event
from ..mechanics.solver import SolveResult
from ..model.engulfment import EngulfmentModel
from ..model.parameters import Parameters
from ..model.quantities import QUANTITIES, Quantities
from ..validation import ComputationError, ResultFileError
from .protocol import copy_folder, data_frame, read_table

__all__ = [
    "Result",
    "SavedResult",
    "SavedPath",
    "SavedKinetics",
    "SavedIndentation",
    "SavedAspiration",
    "SavedTransit",
    "FullEngulfmentResult",
    "SegregatedResult",
]


BODIES = ("nucleus", "actin", "core")


class Result:
    """What every solve of the fully engulfed state gives, whichever the method.

    ``converged``; ``message`` (the solver's, saying where and why when it did
    not converge); ``quantities`` (:class:`~nucdeform.model.quantities.Quantities`,
    empty unless converged); ``parameters``; ``method``; and, where a state
    exists, its fields. Subclasses provide ``_body_states()`` or ``_fields``.

    Example
    -------
    >>> result = nucdeform.solve(nucleus__youngs_modulus_kPa=60)  # doctest: +SKIP
    >>> result.quantities.aspect_ratio                            # doctest: +SKIP
    1.93...
    """

    parameters: Parameters
    quantities: Quantities

    @property
    def method(self) -> str:
        return self.parameters.method

    @property
    def has_state(self) -> bool:
        """A converged state, or the last converged state before an instability."""
        return self.converged

    @property
    def instability(self) -> Event | None:
        """Where the growth path met an instability (the model's answer: where, how), or None."""
        return None

    @property
    def events(self) -> tuple[Event, ...]:
        """What happened on the way, in order: snaps and hard steps passed, and the event that
        stopped the path, if one did (:class:`~nucdeform.mechanics.events.Event`)."""
        return ()

    def solver_summary(self) -> dict[str, Any]:
        """The solver's work: steps, Newton iterations, wall time (s), dofs."""
        return {}

    def fields(self, body: str | None = None) -> BodyFields | list[BodyFields]:
        """The nodal fields of a body in (r, z).

        Parameters
        ----------
        body : {"nucleus", "actin", "core"}, optional
            The body; every body's fields, in that order, when None.

        Returns
        -------
        BodyFields or list of BodyFields
            Reference points (um), 9-node cells, and the named nodal fields
            (displacement, energy density, Cauchy stresses in kPa).

        Raises
        ------
        ComputationError
            Where the solve left no state (it did not converge); the message says why.

        Examples
        --------
        >>> r, z = result.fields("nucleus").deformed_um.T   # doctest: +SKIP
        >>> r.max()                                          # the equatorial semiaxis a  # doctest: +SKIP
        """
        if not self.has_state:
            raise ComputationError(f"no state to give fields of: {self.message}")
        every = self._all_fields()
        if body is None:
            return every
        named = {f.body: f for f in every}
        if body not in named:
            raise KeyError(f"no body {body!r}; the bodies are {', '.join(named)}")
        return named[body]

    def _all_fields(self) -> list[BodyFields]:
        return [body_fields(b, u) for b, u in self.body_states()]

    def plot(self, ax=None, title: str | None = None):
        """The deformed r-z cross-section of both bodies, mirrored about the axis and
        coloured by the strain-energy density (kPa).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw; a new figure when None.
        title : str, optional
            The default names the method, the moduli, a, c and c/a.

        Returns
        -------
        matplotlib Figure

        Examples
        --------
        >>> fig, (left, right) = plt.subplots(1, 2)     # doctest: +SKIP
        >>> result.plot(ax=left); other.plot(ax=right)   # doctest: +SKIP
        """
        return cross_section_figure(self.fields(), ax=ax, title=_title(self) if title is None else title)

    def to_dataframe(self):
        """The quantities as a table.

        Returns
        -------
        pandas.DataFrame
            Indexed by the quantities' names, with the columns value, unit and description.

        Raises
        ------
        ImportError
            Without pandas (an optional dependency), saying how to install it.

        Examples
        --------
        >>> result.to_dataframe().loc["aspect_ratio", "value"]   # doctest: +SKIP
        """
        rows = [
            {"name": k, "value": v, "unit": Quantities.unit(k), "description": Quantities.description(k)}
            for k, v in self.quantities.items()
        ]
        return data_frame(rows, ("name", "value", "unit", "description"), index="name")

    @classmethod
    def load(cls, directory: str | Path) -> "SavedResult":
        """A result folder of a solve read back.

        Parameters
        ----------
        directory : path
            A folder written by ``save`` or by ``nucdeform solve``: result.json,
            and the VTU files where a state was written.

        Returns
        -------
        SavedResult
            ``converged``, ``message``, ``parameters``, ``quantities`` and, where the
            VTU files exist, ``fields()`` and ``plot()``.

        Examples
        --------
        >>> again = Result.load("nucdeform-out")   # doctest: +SKIP
        >>> again.quantities.aspect_ratio           # doctest: +SKIP
        """
        return SavedResult.load(directory)


@dataclass
class SavedResult(Result):
    """A result folder read back (``nucdeform.load``): a solve of the engulfed state, or,
    as its subclasses :class:`SavedPath` and :class:`SavedKinetics`, an engulfment path or
    a kinetics run, by the ``scenario`` its result.json names; its ``quantities`` (a
    solve's, a path's summary, a kinetics run's), its ``events``, and ``save(dir)``,
    which writes the folder again unchanged."""

    directory: Path
    data: dict[str, Any]
    parameters: Parameters
    quantities: Quantities

    SCENARIO: ClassVar[str] = "full_engulfment"

    @classmethod
    def load(cls, directory: str | Path) -> "SavedResult":
        directory = Path(directory)
        data = read_result_folder(directory, None, "result folder", "nucdeform.load reads the folders of "
                                  "nucdeform solve, path and kinetics")  # fmt: skip
        kind = {
            c.SCENARIO: c
            for c in (SavedResult, SavedPath, SavedKinetics, SavedIndentation, SavedAspiration, SavedTransit)
        }[data["scenario"]]
        if cls is not SavedResult and kind is not cls:
            raise ResultFileError(
                f"{directory} holds a {data['scenario']} result, not a {cls.SCENARIO} one "
                "(nucdeform.load reads any folder as its own type)",
                directory / "result.json",
            )
        parameters = Parameters.from_dict(data["parameters"])
        if data["scenario"] == "full_engulfment":
            found = data["quantities"]
        else:  # a path's summary and a kinetics run's numbers stand at the top of the record
            found = {k: v for k, v in data.items() if k in QUANTITIES and not isinstance(v, (list, dict, bool))}
        values = {k: math.nan if v is None else v for k, v in found.items()}
        return kind(directory, data, parameters, Quantities(values))

    @property
    def scenario(self) -> str:
        return self.data["scenario"]

    @property
    def converged(self) -> bool:
        return bool(self.data.get("converged", True))  # a kinetics run is a computed time course

    @property
    def message(self) -> str:
        return self.data.get("message") or self.data.get("stop_reason", "")

    @property
    def instability(self) -> Event | None:
        record = self.data.get("instability")
        return None if not record else Event.from_dict(record)

    @property
    def events(self) -> tuple[Event, ...]:
        records = self.data.get("snaps") or (self.data.get("solver") or {}).get("snaps") or []
        stop = () if self.instability is None else (self.instability,)
        return tuple(Event.from_dict(record) for record in records) + stop

    def save(self, directory: str | Path) -> Path:
        """The folder's files written again, unchanged, atomically (:func:`~nucdeform.io.files.staged_folder`)."""
        return copy_folder(self.directory, directory)

    @property
    def has_state(self) -> bool:
        return any((self.directory / f"{b}.vtu").exists() for b in BODIES)

    def _all_fields(self) -> list[BodyFields]:
        files = [self.directory / f"{b}.vtu" for b in BODIES if (self.directory / f"{b}.vtu").exists()]
        if not files:
            raise ResultFileError(
                f"{self.directory} holds no field files (nucleus.vtu, actin.vtu): written without fields, "
                "or removed since",
                self.directory,
            )
        return [read_fields(file) for file in files]

    def fields(self, body: str | None = None) -> BodyFields | list[BodyFields]:
        if body is not None and body in BODIES and not (self.directory / f"{body}.vtu").exists():
            raise ResultFileError(
                f"{self.directory / (body + '.vtu')} does not exist: the {body}'s fields were not written "
                "(or were removed)",
                self.directory / f"{body}.vtu",
            )
        return super().fields(body)


@dataclass
class FullEngulfmentResult(Result):
    """A full-engulfment solve (coupled): converged or not, and, only if converged, its
    quantities; ``solve`` is the solver's record, ``model`` the bodies and contact."""

    parameters: Parameters
    solve: SolveResult
    model: EngulfmentModel
    quantities: Quantities = field(default_factory=Quantities)
    profile: dict[str, np.ndarray] = field(default_factory=dict)
    discretisation_error: dict[str, Any] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.solve.converged

    @property
    def message(self) -> str:
        return self.solve.message

    @property
    def has_state(self) -> bool:
        return self.converged or self.solve.instability is not None

    @property
    def instability(self) -> Event | None:
        return self.solve.instability

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self.solve.snaps) + (() if self.solve.instability is None else (self.solve.instability,))

    def solver_summary(self) -> dict[str, Any]:
        return self.solve.summary()

    def to_dict(self) -> dict[str, Any]:
        return {
            "converged": self.converged,
            "message": self.solve.message,
            "scenario": "full_engulfment",
            "solver": self.solve.summary(),
            "instability": None if self.solve.instability is None else self.solve.instability.to_dict(),
            "state_written": (
                "converged full engulfment"
                if self.converged
                else f"last converged state ({_stop_label(self.solve.instability)}), growth factor "
                f"{self.solve.load_factor:.6g}"
                if self.solve.instability
                else None
            ),
            "quantities": self.quantities.to_dict() if self.converged else {},
            **({"discretisation_error": self.discretisation_error} if self.discretisation_error else {}),
            "contact_profile": {
                k: v.tolist() if v.dtype == bool else np.round(v, 9).tolist() for k, v in self.profile.items()
            }
            if self.converged
            else {},
        }

    # ------------------------------------------------------------------ files
    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        """Write the folder atomically (:func:`nucdeform.io.files.staged_folder`): result.json,
        parameters.toml and, where a state exists, the VTU fields and cross_section.png."""
        with staged_folder(directory) as staging:
            self._write(staging, fields, figure)
        return Path(directory)

    def _write(self, directory: Path, fields: bool, figure: bool) -> None:
        write_result_files(directory, self.parameters, self.to_dict())
        # an instability keeps the last converged state before it: written, and labelled so
        state_written = self.converged or self.solve.instability is not None
        if state_written and fields:
            self.write_fields(directory)
        if state_written and figure:
            title = (
                _title(self)
                if self.converged
                else (
                    f"{_stop_label(self.solve.instability)}: last converged state, growth factor "
                    f"{self.solve.load_factor:.4g} (not engulfed)"
                )
            )
            save_figure(self.plot(title=title), directory / "cross_section.png")

    def body_states(self) -> list[tuple]:
        return list(zip(self.model.assembly.bodies, self.model.assembly.split(self.solve.x)))

    def write_fields(self, directory: Path) -> list[Path]:
        return write_body_fields(directory, self.body_states())


def _stop_label(instability: dict) -> str:
    """How a growth path that is the model's answer, not a failure, ended."""
    return "does not fit the tube" if instability.kind == "does_not_fit" else "instability"


def _title(result) -> str:
    n = result.parameters.nucleus
    head = f"{result.parameters.method}, E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}"
    if not result.converged:
        return head + ": not converged (last converged state)"
    q = result.quantities
    return (
        f"{head}: a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um, "
        f"c/a = {q['aspect_ratio']:.2f}"
    )


@dataclass
class SegregatedResult(Result):
    """The paper's segregated method for one E_s: the energy curve, its minimum and the
    two subproblems' states there. Quantities use the full-engulfment names: the shape
    is the shell's in its scaffold, the wall the tube's on the ellipsoid."""

    parameters: Parameters
    equilibrium: Any
    model: Any
    quantities: Quantities = field(default_factory=Quantities)

    @property
    def converged(self) -> bool:
        return self.equilibrium.converged

    @property
    def message(self) -> str:
        return self.equilibrium.message

    def body_states(self) -> list[tuple]:
        eq = self.equilibrium
        return [(self.model.nucleus.body, eq.nucleus.x), (self.model.actin.body, eq.actin.x)]

    def solver_summary(self) -> dict[str, Any]:
        eq, model = self.equilibrium, self.model
        results = list(model.nucleus.cache.values()) + list(model.actin.cache.values())
        return {
            "converged": eq.converged,
            "message": eq.message,
            "steps": len(eq.curve),
            "subproblem_solves": eq.subproblem_solves,
            "newton_iterations": int(sum(r.newton_iterations for r in results)),
            "wall_time_s": round(eq.wall_time_s, 3),
            "dofs": model.nucleus.body.ndof + model.actin.body.ndof,
        }

    def to_dict(self) -> dict[str, Any]:
        eq = self.equilibrium
        return {
            "converged": self.converged,
            "message": eq.message,
            "scenario": "full_engulfment",
            "method": "segregated",
            "solver": self.solver_summary(),
            "quantities": self.quantities.to_dict() if self.converged else {},
            "segregated": {
                "coincidence": self.parameters.segregated.coincidence,
                "curve": [p.to_dict() for p in eq.curve],
                "nucleus_subproblem": eq.nucleus.summary() if eq.nucleus else None,
                "actin_subproblem": eq.actin.summary() if eq.actin else None,
            },
        }

    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        """Write the folder atomically: result.json, parameters.toml, energy_curve.png and,
        where converged, the VTU fields and cross_section.png."""
        with staged_folder(directory) as staging:
            self._write(staging, fields, figure)
        return Path(directory)

    def _write(self, directory: Path, fields: bool, figure: bool) -> None:
        write_result_files(directory, self.parameters, self.to_dict())
        if figure:
            E = self.parameters.nucleus.youngs_modulus_kPa
            minima = {E: self.quantities["contact_ellipsoid_equatorial_semiaxis_um"]} if self.converged else None
            curve = energy_curves_figure(
                {E: self.equilibrium.curve},
                title=f"segregated method, nu_s = {self.parameters.nucleus.poisson_ratio:g}",
                minima=minima,
            )
            save_figure(curve, directory / "energy_curve.png")
        if self.converged and fields:
            write_body_fields(directory, self.body_states())
        if self.converged and figure:
            save_figure(self.plot(), directory / "cross_section.png")


class _SavedCurve(SavedResult):
    """A saved result whose table is a curve (its CSV): to_dataframe and plot read it."""

    TABLE: ClassVar[str] = ""
    X: ClassVar[str] = ""
    YS: ClassVar[tuple[str, ...]] = ()

    @property
    def has_state(self) -> bool:
        return False  # a curve's folder holds no single state's fields

    def to_dataframe(self):
        """The curve's table (its CSV), one row per point."""
        return data_frame(read_table(self.directory / self.TABLE, f"{self.scenario} table"))

    def plot(self, ax=None, title: str | None = None):
        """The curve from its table (:func:`~nucdeform.io.figures.curve_figure`)."""
        rows = read_table(self.directory / self.TABLE, f"{self.scenario} table")
        return curve_figure(rows, self.X, self.YS, ax=ax, title=self.message[:70] if title is None else title)


@dataclass
class SavedPath(_SavedCurve):
    """An engulfment path's folder read back: path.csv, its summary and snaps."""

    SCENARIO = "engulfment_path"
    TABLE = "path.csv"
    X = "z_nuc_um"
    YS = ("direct_force_nN",)


@dataclass
class SavedKinetics(_SavedCurve):
    """A kinetics run's folder read back: kinetics.csv and its numbers."""

    SCENARIO = "kinetics"
    TABLE = "kinetics.csv"
    X = "time_s"
    YS = ("position_um", "aspect_ratio")


@dataclass
class SavedIndentation(_SavedCurve):
    """An indentation curve's folder read back: indentation.csv, its summary and events."""

    SCENARIO = "indentation"
    TABLE = "indentation.csv"
    X = "depth_um"
    YS = ("force_nN",)


@dataclass
class SavedAspiration(_SavedCurve):
    """An aspiration curve's folder read back: aspiration.csv, its summary and events."""

    SCENARIO = "aspiration"
    TABLE = "aspiration.csv"
    X = "pressure_kPa"
    YS = ("aspirated_length_um",)


@dataclass
class SavedTransit(_SavedCurve):
    """A transit's folder read back: transit.csv, its summary and events."""

    SCENARIO = "transit"
    TABLE = "transit.csv"
    X = "nucleus_position_um"
    YS = ("force_nN",)
