"""The engulfment path: the nucleus moved along the tube, and the polymerisation force.

Set-up
------
The full-engulfment model of :mod:`nucdeform.model.engulfment`, with the tube's
whole free-edge side meshed fine and the contact on the tube's ``lumen``
(its free edge as well as its inner surface: outside the tube the nucleus
bulges wider than the tube and presses on its end face).

The nucleus is held by one exact linear constraint whose multiplier is the
holding force (``path.hold``):

- ``near_pole`` (default): the area-weighted mean axial displacement of the
  cap of its outer surface within ``hold_cap_angle_deg`` (30 deg) of the
  pole towards the bead equals d. The tube pushes the nucleus out towards
  the free edge; held at that pole, the shell is held in tension.
- ``far_pole``: the same cap at the pole away from the bead, where the
  plasma membrane touches the nucleus. The hold then presses on that cap,
  and the hollow shell cannot carry it: a spherical shell buckles under
  p_cr = 2 E_s / sqrt(3 (1 - nu_s^2)) (h / R)^2 = 0.09 kPa (60 kPa, 0.3,
  h = 0.1, R = 2.8 um), while ~10 nN on a 30-deg cap (~6 um^2) is ~1.5 kPa.
  Measured: when the leading end reaches the free edge the cap inverts and
  the rest of the shell is squeezed out past it (no equilibrium near the
  path). A real nucleus is filled with chromatin, which this model (a
  hollow shell, MODEL.md) does not have; hence the default.
- ``mean_position``: the volume-weighted mean axial displacement (a uniform
  body force); the free leading cap is then loaded like a dome under
  pressure: measured at 60 kPa, the relaxation past the limit point at the
  free edge does not settle (400 iterations; the cap is pulled in).

Whichever the hold, global equilibrium makes the holding force equal the
force on the bead; the hold changes only the shape near where it acts.
z_nuc, the nucleus's centre, is its volume-weighted mean axial position,
measured from the free edge (z = 0; the base is at z = L). The tube is not
moved: relative to the tube, moving the nucleus by -dz is the tube advancing
by dz over the nucleus.

- ``pull_out`` (default): from the full-engulfment equilibrium (z_nuc =
  L/2) towards the free edge in steps of ``path.step_um``, until no point of
  the tube touches the nucleus (it has left the tube). This is the direction
  of the paper's Fig S7; a partly engulfed state is the same state whichever
  way it is reached, as long as the path stays elastic (tested: moving back
  reproduces it).
- ``push_in``: the nucleus starts outside the free edge (its centre R_o +
  0.05 um before it) and is pushed in until it reaches the mid-length. The
  hollow shell's front cap can invert on the way: that is detected and
  reported, and the path stops there.

Forces (nN, +z towards the base)
--------------------------------
- direct force f = -(axial reaction of the bead on the base) = -sum of the
  base's internal nodal forces (= -int sigma_zz dA over the base ring by
  virtual work): the force polymerisation must supply against the bead;
- holding force: the constraint's multiplier, the force of the membrane on
  the nucleus; global equilibrium makes it equal to f.
- f_max: the largest f along the path and its z_nuc;
- indirect estimate (the paper's): the axial component of the contact force
  on the tube, summed over the contact on the base-side half of the nucleus
  (points beyond its centre), in the fully engulfed state.

Filaments: n = f_max / f_filament, area per filament end A_base / n (nm^2),
density n / A_base (nm^-2), with A_base = pi (R_o^2 - R_i^2) the base ring of
the tube. The shell's 2D modulus is E_s h (kPa um = mN/m).

Instabilities
-------------
Each move is one continuation (adaptive sub-steps, predictor, Newton with
line search, contact augmentation). An instability is detected when

- a move cannot be completed even with sub-steps of 1/32 of it (a limit
  point: no nearby equilibrium), or
- a move changes the nucleus's shape by more than it does on a branch:
  some node moves by more than ``SHAPE_JUMP_UM`` beyond the hold's
  translation, and elastic energy is released that the hold did not supply
  (on a branch E_1 - E_0 = int f dd, which the trapezoid (f_0 + f_1)/2
  (d_1 - d_0) gives to O(move^3); an imbalance above ``ENERGY_IMBALANCE``
  times the work plus 0.5 fJ): a snap within the move. A move that jumps in
  shape but balances its energy is either a snap inside it, past which the
  force jumps so far that the trapezoid is no measure of the work, or a
  steep stretch of the branch. The ends cannot tell which, so the move is
  halved (bisecting from the last state towards its far end) down to
  ``path.step_um`` / ``BISECTIONS_PER_STEP`` (at least ``path.jump_step_um``):
  a move that still jumps there is a snap within a move, located to within
  that move; one that no longer jumps was on the branch, and the path goes
  on at ``path.step_um`` once past the far end. (Measured at 60 kPa, steps
  of 0.2 and 0.5 um: on the branches at most 0.38 um and 0.27 fJ, both from
  the contact's node-spacing ripple, and at 150 kPa on the coarse mesh
  0.25 um with 0.54 fJ; at the snap 0.94-1.02 um and 3.2-6.1 fJ. On the
  0.6 um mesh with the mortar contact and moves of 0.5 um: 0.55 um on a
  branch, and a snap with 0.95 um and 0.57 fJ, the force -0.11 -> 13.17 nN
  inside the move, which the energy alone let through as a branch.)

With ``path.on_instability = "jump"`` (default), past a limit point the hold
is moved on by ``path.jump_step_um`` and the state relaxed by Newton's
method (up to ``path.jump_iterations`` iterations) to the equilibrium it
snaps to; either kind is recorded in ``EngulfmentPath.snaps`` (where, the
holding force before and after, the largest node jump, the elastic energy
released) and the path goes on. With ``"stop"`` the path ends there. It
always ends, with the reason, when

- the leading pole of the shell is pushed in behind its neighbours by more
  than the shell's thickness (the cap has inverted; a squeezed cap flattens
  and dimples by a few nm without inverting): never continued,
- the relaxation past a limit point does not settle,
- the nucleus has left the tube (pull-out: the normal end) or reached the
  mid-length (push-in: the normal end).

What it finds (E_s = 60 kPa, nu_s = 0.3): while the nucleus is inside, the
force is zero to within +-0.4 nN (the tube's node spacing); when its
leading end reaches the free edge the front of the shell snaps out of the
mouth (z_nuc 3.59 -> 2.95 um within one move, 4.7 fJ released) and the force
jumps to its maximum, then falls almost linearly to zero as the nucleus
leaves.
"""

from __future__ import annotations

import csv
import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.fields import write_body_fields
from ..io.figures import force_position_figure, path_figures
from ..io.files import staged_folder
from ..io.result_files import write_result_files
from ..mechanics.contact import tributary_areas
from ..mechanics.events import Event, EventKind
from ..mechanics.geometry import fine_zone_half_length_um
from ..mechanics.problem import LinearConstraint
from ..mechanics.solver import SolveResult, solve
from ..model.analysis import analyse_state
from ..model.engulfment import HOLD, EngulfmentModel, build_full_engulfment, cap_inversion_um, grown_problem
from ..model.parameters import Parameters
from ..model.quantities import PATH_COLUMNS, QUANTITIES, Quantities
from .protocol import data_frame
from .results import SavedPath

__all__ = [
    "PathPoint",
    "EngulfmentPath",
    "run_engulfment_path",
    "filaments",
    "move_nucleus",
    "SHAPE_JUMP_UM",
    "ENERGY_IMBALANCE",
    "BISECTIONS_PER_STEP",
]

log = logging.getLogger(__name__)

# a move that moves some node by more than this beyond the hold's translation (um), and
# releases more elastic energy than this share of the hold's work plus 0.5 fJ, left its
# branch; one that only jumps is bisected, and at path.step_um / BISECTIONS_PER_STEP it
# left its branch: on the branches at most 0.55 um with moves of 0.5 um (so ~0.07 um at
# an eighth of it), at the snap about 1 um (the module docstring says where)
SHAPE_JUMP_UM = 0.5
ENERGY_IMBALANCE = 0.1
BISECTIONS_PER_STEP = 8
# Newton's budget for one move of the hold: contact sliding over the tube's edge takes
# 20-80 iterations, and a cut wastes those already made
PATH_NEWTON_ITERATIONS = 100


@dataclass
class PathPoint:
    """One converged position of the path."""

    z_nuc_um: float
    direct_force_nN: float
    holding_force_nN: float
    quantities: dict[str, float]
    profile: dict[str, np.ndarray]
    newton_iterations: int
    x: np.ndarray = field(repr=False)
    hold_z_um: float = math.nan

    def row(self) -> dict[str, float]:
        """The path's CSV row (:data:`nucdeform.model.quantities.PATH_COLUMNS`)."""
        own = {"z_nuc_um": self.z_nuc_um, "hold_z_um": self.hold_z_um, "direct_force_nN": self.direct_force_nN,
               "holding_force_nN": self.holding_force_nN, "newton_iterations": self.newton_iterations,
               "contact_z_min_um": self.quantities["contact_extent_z_min_um"],
               "contact_z_max_um": self.quantities["contact_extent_z_max_um"]}  # fmt: skip
        return {k: own[k] if k in own else self.quantities[k] for k in PATH_COLUMNS}


def filaments(f_max_nN: float, filament_force_pN: float, base_area_um2: float) -> dict[str, float]:
    """n = f_max / f_filament, the area per filament end (nm^2) and the density (nm^-2)."""
    count = 1e3 * f_max_nN / filament_force_pN
    area_nm2 = 1e6 * base_area_um2
    return {
        "filament_count": count,
        "area_per_filament_nm2": area_nm2 / count,
        "filament_density_per_nm2": count / area_nm2,
    }


@dataclass
class EngulfmentPath:
    """The path's positions, why it stopped, and its summary (f_max, filaments...)."""

    parameters: Parameters
    model: EngulfmentModel
    direction: str
    points: list[PathPoint] = field(default_factory=list)
    completed: bool = False
    stop_reason: str = ""
    summary: dict[str, float] = field(default_factory=dict)
    wall_time_s: float = 0.0
    newton_iterations: int = 0
    initial: SolveResult | None = None
    holding: LinearConstraint | None = None
    snaps: list[Event] = field(default_factory=list)

    @property
    def converged(self) -> bool:
        """The path reached its end, or stopped at a detected instability, with converged positions."""
        return bool(self.points) and bool(self.summary)

    @property
    def message(self) -> str:
        return self.stop_reason

    @property
    def events(self) -> tuple[Event, ...]:
        """The snaps passed, in order (a stop is said by ``completed`` and ``message``)."""
        return tuple(self.snaps)

    @property
    def quantities(self) -> Quantities:
        """The path's summary (f_max, where, the filaments, the indirect force), empty
        unless ``converged``."""
        return Quantities({k: v for k, v in self.summary.items() if k in QUANTITIES})

    def rows(self) -> list[dict[str, float]]:
        return [p.row() for p in self.points]

    def to_dataframe(self):
        """path.csv's table: one row per converged position."""
        return data_frame(self.rows(), PATH_COLUMNS)

    def plot(self, ax=None):
        """The force against the nucleus's position (:func:`~nucdeform.io.figures.force_position_figure`)."""
        return force_position_figure(self, ax=ax)

    @staticmethod
    def load(directory: str | Path) -> SavedPath:
        """A path's folder read back (:class:`~nucdeform.orchestration.results.SavedPath`)."""
        return SavedPath.load(directory)

    def save(self, directory: str | Path, fields: bool = True) -> Path:
        """path.csv, result.json, force_vs_position.png, pressure_profiles.png and, with
        ``fields``, fields/step_NNN/{nucleus,actin}.vtu with path.pvd (ParaView); written
        atomically (:func:`nucdeform.io.files.staged_folder`)."""
        with staged_folder(directory) as staging:
            _write_path(self, staging, fields)
        return Path(directory)


def _z_nuc(model: EngulfmentModel, x: np.ndarray) -> float:
    """The nucleus's centre: its volume-weighted mean axial position (um)."""
    holding = model.problem.constraints[0]
    return model.centre_z_um + float(holding.weights @ x[model.assembly.slice(model.nucleus)][0::2])


def _holding_constraint(model: EngulfmentModel, x: np.ndarray) -> LinearConstraint:
    """The path's hold (``path.hold``): the far-pole cap's area-weighted mean axial
    displacement, or the whole nucleus's volume-weighted one."""
    settings = model.parameters.path
    if settings.hold == "mean_position":
        return model.problem.constraints[0]
    mesh = model.nucleus.mesh
    outer = mesh.boundaries["outer"]
    nodes = outer.nodes
    rz = mesh.points_rz[nodes]
    # the far pole is the -z pole (away from the bead at z = L), the near pole the +z one
    towards = -1.0 if settings.hold == "far_pole" else 1.0
    angle = np.degrees(np.arctan2(rz[:, 0], towards * (rz[:, 1] - model.centre_z_um)))
    cap = angle <= settings.hold_cap_angle_deg + 1e-9
    areas = tributary_areas(mesh.points_rz, outer.edges)[nodes]
    weights = areas[cap] / areas[cap].sum()
    return LinearConstraint(HOLD, 2 * nodes[cap], weights)


def _hold_z(model: EngulfmentModel, hold: LinearConstraint, x: np.ndarray) -> float:
    """Where the hold holds the nucleus: its weighted mean deformed axial position (um).
    It moves with the hold's value, so the tube's advance over the nucleus is its change."""
    nodes = hold.dofs // 2  # the hold's dofs are u_z of the nucleus's nodes (the first body)
    return float(hold.weights @ (model.nucleus.mesh.points_rz[nodes, 1] + x[hold.dofs]))


def _point(
    model: EngulfmentModel, x: np.ndarray, holding: float, iterations: int, hold: LinearConstraint
) -> PathPoint | None:
    """Quantities at a converged position; None when the nucleus touches the tube nowhere."""
    q, profile = analyse_state(model, x, holding)  # with this state's contact multipliers
    if not np.any(profile["in_contact"]):
        return None
    return PathPoint(
        _z_nuc(model, x), -q["base_reaction_nN"], holding, q, profile, iterations, x.copy(), _hold_z(model, hold, x)
    )


def _shape_change_um(change: np.ndarray, translation_um: float) -> float:
    """The largest move of a node of the nucleus beyond the axial translation (um)."""
    return float(np.hypot(change[0::2] - translation_um, change[1::2]).max())  # (u_z, u_r) per node


def _snap(
    model: EngulfmentModel, before: tuple[np.ndarray, float], after: SolveResult, how: str, holding: LinearConstraint
) -> Event:
    """A snap-through of the path (``how``: a jump past a limit point, or within a move): where
    it happened (the nucleus's positions before and after), how far the shape jumped, the
    elastic energy it released and the holding force's jump."""
    x0, force0 = before
    x1 = after.x
    holding_change = float(holding.weights @ (x1 - x0)[holding.dofs])
    nucleus = model.assembly.slice(model.nucleus)
    released = float(model.stored_energy(x0) - model.stored_energy(x1))
    z0, z1 = _z_nuc(model, x0), _z_nuc(model, x1)
    jump = _shape_change_um(x1[nucleus] - x0[nucleus], holding_change)
    force1 = after.multipliers_nN[holding.name]
    message = (
        f"snap-through ({how}): z_nuc {z0:.3f} -> {z1:.3f} um, holding force {force0:.3f} -> {force1:.3f} nN, "
        f"{released:.3f} fJ released, largest node jump {jump:.3f} um"
    )
    details = {"z_before_um": z0, "z_after_um": z1, "holding_force_before_nN": force0,
               "holding_force_after_nN": force1, "energy_released_fJ": released}  # fmt: skip
    return Event(EventKind.SNAP, message, body="nucleus", largest_jump_um=jump, energy_change_fJ=-released,
                 iterations=after.total_newton_iterations, cause=how, details=details)  # fmt: skip


def _leading_pole_inverted(model: EngulfmentModel, x: np.ndarray, moving_up: bool) -> bool:
    top, bottom = cap_inversion_um(model, x)
    return (top if moving_up else bottom) > model.parameters.nucleus.shell_thickness_um


def move_nucleus(
    model: EngulfmentModel,
    holding: LinearConstraint,
    x: np.ndarray,
    d0: float,
    d1: float,
    settings,
    relaxing: bool = False,
) -> SolveResult:
    """From the equilibrium x with the hold at d0, the equilibrium with it at d1 (um):
    one continuation, the tube fully grown, the contact augmented at the end.
    ``relaxing``: a jump past a limit point (see :func:`nucdeform.mechanics.solver.solve`)."""
    constraint = LinearConstraint(holding.name, holding.dofs, holding.weights, lambda t: d0 + t * (d1 - d0))
    return solve(grown_problem(model, [constraint]), settings, x0=x, relaxing=relaxing, linear=model.linear)


def _path_settings(solver):
    """The solver's settings for one move of the hold."""
    # a move is one step; Newton gets room (contact sliding over the tube's edge takes 20-80
    # iterations, and a cut wastes those already made); an instability is left to the jump
    # (the path's own, which knows the hold's work: not the growth path's relaxation)
    step = dataclasses.replace(
        solver,
        initial_steps=1,
        max_step_fraction=1.0,
        relaxation_iterations=0,
        min_step_fraction=max(solver.min_step_fraction, 1 / 32),
        max_newton_iterations=max(solver.max_newton_iterations, PATH_NEWTON_ITERATIONS),
    )
    return step


class _Continuation:
    """The path's state machine. The state: the equilibrium ``x`` with the hold at
    ``displacement``, its holding force and elastic energy, and how far the nucleus has
    moved. Its transitions: ``advance`` (one move of the hold), ``jump_past_limit``
    (where a move finds no equilibrium: move on by ``path.jump_step_um`` and relax),
    ``left_the_branch`` (a move that landed on another branch) and ``accept``."""

    def __init__(self, path: EngulfmentPath, holding: LinearConstraint, state: SolveResult):
        parameters = path.parameters
        self.path, self.model, self.holding = path, path.model, holding
        self.settings = parameters.path
        self.step_settings = _path_settings(parameters.solver)
        # past an instability: one move of path.jump_step_um, no cuts, a long relaxation
        self.jump_settings = dataclasses.replace(
            self.step_settings, min_step_fraction=1.0, max_newton_iterations=self.settings.jump_iterations
        )
        self.push_in = self.settings.direction == "push_in"
        self.direction = 1.0 if self.push_in else -1.0
        self.x = state.x
        self.displacement = float(holding.weights @ self.x[holding.dofs])
        self.force = state.multipliers_nN[HOLD]
        self.energy = self.model.stored_energy(self.x)
        self.moved_so_far = 0.0
        self.nucleus = self.model.assembly.slice(self.model.nucleus)
        # the next move (um) and, while a move that jumped is bisected, how far it reached
        self.move_um, self.bisecting_to = self.settings.step_um, None
        self.finest_move_um = max(self.settings.step_um / BISECTIONS_PER_STEP, self.settings.jump_step_um)

    def _solve_move(self, x, d0: float, d1: float, settings, relaxing: bool = False) -> SolveResult:
        moved = move_nucleus(self.model, self.holding, x, d0, d1, settings, relaxing)
        self.path.newton_iterations += moved.total_newton_iterations
        return moved

    def advance(self, move: float) -> tuple[SolveResult, float]:
        """One move of the hold by ``move`` (um) in the path's direction."""
        d1 = self.displacement + self.direction * move
        return self._solve_move(self.x, self.displacement, d1, self.step_settings), d1

    def jump_past_limit(self, moved: SolveResult, d1: float) -> tuple[SolveResult, float, dict | None, str]:
        """Where ``moved`` found no equilibrium: move on past the limit point and relax.
        Returns the relaxed solve, the hold's new value, the snap (None for a hard step
        that stayed on the branch) and, where it did not settle, why."""
        d0 = self.displacement
        reached = d0 + moved.load_factor * (d1 - d0)
        before = (moved.x, moved.multipliers_nN.get(HOLD, math.nan))
        d1 = reached + self.direction * self.settings.jump_step_um
        relaxed = self._solve_move(moved.x, reached, d1, self.jump_settings, relaxing=True)
        if not relaxed.converged:
            return relaxed, d1, None, f"relaxing past it did not settle either: {relaxed.message}"
        snap = _snap(self.model, before, relaxed, "limit point", self.holding)
        # a relaxation that stays on the branch was a hard step, not a snap
        return relaxed, d1, snap if snap.largest_jump_um > SHAPE_JUMP_UM else None, ""

    def shape_change_um(self, moved: SolveResult, d1: float) -> float:
        """The largest move of a node of the nucleus from the state to ``moved`` beyond the
        hold's move to ``d1`` (um)."""
        return _shape_change_um(moved.x[self.nucleus] - self.x[self.nucleus], d1 - self.displacement)

    def bisect(self, move: float) -> None:
        """A move of ``move`` (um) jumped more than a branch does: halve the moves until the
        far end of the first such move is passed or a snap is found there."""
        if self.bisecting_to is None:
            self.bisecting_to = self.moved_so_far + move
        self.move_um = max(0.5 * move, self.finest_move_um)

    def end_bisection(self) -> None:
        self.move_um, self.bisecting_to = self.settings.step_um, None

    def balance(self, moved: SolveResult, d1: float) -> tuple[float, float, float, bool]:
        """The move to ``moved``: its shape change (um), elastic energy change and the hold's
        trapezoid work (fJ), and whether the energy change is more than the work accounts for."""
        jump = self.shape_change_um(moved, d1)
        change = self.model.stored_energy(moved.x) - self.energy
        work = 0.5 * (self.force + moved.multipliers_nN[HOLD]) * (d1 - self.displacement)
        return jump, change, work, abs(change - work) > ENERGY_IMBALANCE * abs(work) + 0.5

    def needs_bisection(self, balance: tuple[float, float, float, bool], move: float) -> bool:
        """A move of ``move`` (um) with ``balance`` (:meth:`balance`) jumped more than a branch
        does while its energy balances: the ends cannot tell a snap inside it from a steep
        branch (:meth:`bisect`)."""
        jump, _, _, imbalanced = balance
        return jump > SHAPE_JUMP_UM and not imbalanced and move > self.finest_move_um

    def left_the_branch(self, d1: float, balance: tuple[float, float, float, bool], move: float) -> str | None:
        """Why the move of ``move`` (um) to the hold's value ``d1``, with ``balance``
        (:meth:`balance`), is on another branch than the state (None where it is not): a node
        of the nucleus jumped by more than SHAPE_JUMP_UM, and the elastic energy changed by
        what the hold's work does not account for, or the move is the finest a bisection takes."""
        jump, change, work, imbalanced = balance
        if jump <= SHAPE_JUMP_UM or not (imbalanced or move <= self.finest_move_um):
            return None
        z_here = _z_nuc(self.model, self.x)
        return (
            f"snap-through between z_nuc = {z_here:.3f} and {z_here + self.direction * abs(d1 - self.displacement):.3f}"
            f" um: a node of the nucleus moved {jump:.3f} um beyond the hold's move of "
            f"{abs(d1 - self.displacement):.3f} um, and the elastic energy changed by {change:.3f} fJ "
            f"where the hold did {work:.3f} fJ of work"
        )

    def accept(self, moved: SolveResult, d1: float) -> None:
        self.moved_so_far += abs(d1 - self.displacement)
        if self.bisecting_to is not None and self.moved_so_far >= self.bisecting_to - 1e-9:
            self.end_bisection()
        self.x, self.displacement = moved.x, d1
        self.force = moved.multipliers_nN[HOLD]
        self.energy = self.model.stored_energy(moved.x)


def _starting_state(path: EngulfmentPath) -> tuple[SolveResult, str]:
    """The tube grown around the nucleus at its starting position, re-balanced under the
    path's hold; the solve and what it was (for a message)."""
    model, parameters = path.model, path.parameters
    initial = solve(model.problem, parameters.solver, linear=model.linear)
    path.initial = initial
    path.newton_iterations += initial.total_newton_iterations
    if not initial.converged:
        return initial, "the starting state (growth of the tube)"
    path.holding = _holding_constraint(model, initial.x)
    if parameters.path.hold == "mean_position":
        return initial, "the starting state (growth of the tube)"
    holding = path.holding
    value = float(holding.weights @ initial.x[holding.dofs])
    balanced = move_nucleus(model, holding, initial.x, value, value, parameters.solver)
    path.newton_iterations += balanced.total_newton_iterations
    return balanced, f"the starting state under the {parameters.path.hold} hold"


def _take_move(path: EngulfmentPath, walk: "_Continuation", z_here: float, move: float, push_in: bool):
    """One move of the hold by ``move`` (um): past a limit point by a jump (a snap,
    recorded); a move to another branch recorded as a snap within a move, or, where
    its energy balance cannot tell, bisected (:meth:`_Continuation.bisect`). Returns
    (the moved state, or None where the move is to be retried shorter; the hold's new
    value; the reason where the path must stop, else ""): it stops at an instability
    with ``path.on_instability = "stop"``, a state that does not settle, an inverted cap."""
    model, settings = path.model, path.parameters.path
    z_next = z_here + walk.direction * move
    moved, d1 = walk.advance(move)
    snapped = False
    if not moved.converged:
        where = (
            f"no equilibrium beyond z_nuc = {_z_nuc(model, moved.x):.3f} um (towards {z_next:.3f} um): "
            f"a limit point or a bifurcation; the solver: {moved.message}"
        )
        if settings.on_instability == "stop":
            return moved, d1, where
        moved, d1, snap, unsettled = walk.jump_past_limit(moved, d1)
        if unsettled:
            return moved, d1, f"{where}; {unsettled}"
        if snap is not None:
            snapped = True
            walk.end_bisection()
            path.snaps.append(snap)
            log.warning("snap-through at z_nuc = %.3f um -> %.3f um, %.2f fJ released",
                        snap.details["z_before_um"], snap.details["z_after_um"],
                        snap.details["energy_released_fJ"])  # fmt: skip
    balance = None if snapped else walk.balance(moved, d1)
    if balance is not None and walk.needs_bisection(balance, move):
        walk.bisect(move)
        return None, d1, ""
    branch_change = None if balance is None else walk.left_the_branch(d1, balance, move)
    if branch_change is not None:
        if settings.on_instability == "stop":
            return moved, d1, branch_change
        walk.end_bisection()
        path.snaps.append(_snap(model, (walk.x, walk.force), moved, "jump within a move", walk.holding))
        log.warning("%s", branch_change)
    if _leading_pole_inverted(model, moved.x, moving_up=push_in):
        return moved, d1, (f"the shell's leading cap inverted between z_nuc = {z_here:.3f} and "
                           f"{z_next:.3f} um (its pole pushed in behind its neighbours)")  # fmt: skip
    return moved, d1, ""


def run_engulfment_path(parameters: Parameters, on_point: Callable[[PathPoint], None] | None = None) -> EngulfmentPath:
    """Follow the engulfment path (``parameters.path``); see the module docstring."""
    start = time.perf_counter()
    settings = parameters.path
    nuc, middle = parameters.nucleus, 0.5 * parameters.actin.length_um
    push_in = settings.direction == "push_in"
    z_start = -(nuc.outer_radius_um + 0.05) if push_in else middle
    model = build_full_engulfment(
        parameters,
        contact_boundary="lumen",
        fine_zone_um=(0.0, middle + fine_zone_half_length_um(nuc)),
        nucleus_centre_z_um=z_start,
    )
    path = EngulfmentPath(parameters, model, settings.direction)

    def record(point: PathPoint | None) -> None:
        if point is not None:
            path.points.append(point)
            if on_point is not None:
                on_point(point)

    state, what = _starting_state(path)
    if not state.converged:
        path.stop_reason = f"{what} did not converge: {state.message}"
        path.wall_time_s = time.perf_counter() - start
        return path
    record(_point(model, state.x, state.multipliers_nN[HOLD], state.total_newton_iterations, path.holding))
    walk = _Continuation(path, path.holding, state)
    # the whole move: into the mid-length, or out until the nucleus is 2 um past the free edge
    travel = (middle - z_start) if push_in else (middle + nuc.outer_radius_um + 2.0)
    while True:
        z_here = _z_nuc(model, walk.x)
        if walk.moved_so_far >= travel - 1e-9:
            if push_in:
                path.completed, path.stop_reason = True, f"reached the tube's mid-length (z_nuc = {z_here:.3f} um)"
            else:
                path.stop_reason = f"moved to z_nuc = {z_here:.3f} um and the nucleus still touches the tube"
            break
        move = min(walk.move_um, travel - walk.moved_so_far)
        moved, d1, stop = _take_move(path, walk, z_here, move, push_in)
        if stop:
            path.stop_reason = stop
            break
        if moved is None:
            continue  # the move jumped more than a branch does: retried shorter
        walk.accept(moved, d1)
        point = _point(model, walk.x, walk.force, moved.total_newton_iterations, path.holding)
        if point is None and not push_in:
            path.completed = True
            path.stop_reason = f"the nucleus has left the tube (no contact at z_nuc = {_z_nuc(model, walk.x):.3f} um)"
            break
        record(point)  # none while a push-in has not yet reached the tube
    path.wall_time_s = time.perf_counter() - start
    if path.points:
        path.summary = _summary(parameters, model, path)
    return path


def _summary(parameters: Parameters, model: EngulfmentModel, path: EngulfmentPath) -> dict[str, float]:
    forces = np.array([p.direct_force_nN for p in path.points])
    k = int(np.argmax(forces))
    f_max = float(forces[k])
    # the fully engulfed state: where a pull-out starts, where a completed push-in ends
    full = path.points[0] if path.direction == "pull_out" else path.points[-1]
    fully_engulfed = path.direction == "pull_out" or path.completed
    indirect = full.quantities["indirect_force_nN"] if fully_engulfed else math.nan
    out = {
        "f_max_nN": f_max,
        "z_at_f_max_um": path.points[k].z_nuc_um,
        "indirect_force_nN": indirect,
        "indirect_force_error": (indirect - f_max) / f_max if fully_engulfed and f_max > 0 else math.nan,
        "force_at_full_engulfment_nN": full.direct_force_nN if fully_engulfed else math.nan,
        "base_area_um2": parameters.actin.base_area_um2,
        "shell_2d_modulus_mN_per_m": parameters.nucleus.youngs_modulus_kPa * parameters.nucleus.shell_thickness_um,
        "positions": len(path.points),
    }
    if f_max > 0:
        out.update(filaments(f_max, parameters.path.filament_force_pN, parameters.actin.base_area_um2))
    return out


def _write_path(path: EngulfmentPath, directory: Path, fields: bool) -> None:
    """path.csv, result.json, the figures and the fields of every position, into ``directory``."""
    with open(directory / "path.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PATH_COLUMNS)
        writer.writeheader()
        for row in path.rows():
            writer.writerow({k: f"{row[k]:.10g}" for k in PATH_COLUMNS})
    data = {
        "converged": path.converged,
        "completed": path.completed,
        "stop_reason": path.stop_reason,
        "snaps": [snap.to_dict() for snap in path.snaps],
        "scenario": "engulfment_path",
        "direction": path.direction,
        "solver": {
            "positions": len(path.points),
            "newton_iterations": path.newton_iterations,
            "wall_time_s": round(path.wall_time_s, 3),
            "dofs": path.model.assembly.ndof,
        },
        **path.summary,
        "path": path.rows(),
    }
    write_result_files(directory, path.parameters, data)
    if path.points:
        path_figures(path, directory)
    if fields and path.points:
        folder = directory / "fields"
        folder.mkdir(exist_ok=True)
        entries = []
        bodies = path.model.assembly.bodies
        for k, point in enumerate(path.points):
            step = folder / f"step_{k:03d}"
            step.mkdir(exist_ok=True)
            for part, pair in enumerate(zip(bodies, path.model.assembly.split(point.x))):
                (file,) = write_body_fields(step, [pair])
                entries.append((point.z_nuc_um, file.relative_to(directory), part))
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "<Collection>"]
        lines += [f'<DataSet timestep="{z:.6f}" part="{part}" file="{name.as_posix()}"/>' for z, name, part in entries]
        lines += ["</Collection>", "</VTKFile>"]
        (directory / "path.pvd").write_text("\n".join(lines) + "\n")
