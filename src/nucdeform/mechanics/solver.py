"""Energy minimisation by Newton's method with a line search, and load stepping.

The state x (um) stacks the displacements of all bodies. The total potential

    E(x) = sum_bodies W_b(x_b) + sum_terms Pi_t(x)      (fJ)

(terms: pressure potentials, contact) is minimised over the free degrees of
freedom with the prescribed ones held at their values, subject to optional
linear constraints ``c . x = value`` (enforced exactly with Lagrange
multipliers; their multipliers are the constraint forces, nN).

One load step (load factor t -> t + dt):

1. *Predictor.* Prescribed values and loads move to t + dt; the free dofs
   follow the tangent: K_ff dx_f = -(g_f + K_fp dx_p). Where that folds an
   element or starts higher on the energy at t + dt, the last state is used,
   with the prescribed values and the constraints met by the smallest change.
2. *Newton.* K_ff dx_f = -g_f, then a backtracking line search on E along
   dx: the first alpha in 1, 1/2, 1/4, ... with det F > 0 everywhere and
   E(x + alpha dx) <= E(x) + 1e-4 alpha g.dx (Armijo). A trial point with
   det F <= 0 anywhere has E = +inf and is rejected, so no NaN is ever
   produced.
3. *Convergence:* ||g_f|| <= rtol * ||f_int|| + atol, with f_int the
   bodies' internal forces (the force scale of the problem, nN).

The linear systems (with constraints, the saddle system [K C^T; C 0]) are
factorised by QDLDL's LDL^T, whose symbolic analysis is reused while the
matrix's pattern holds. LDL^T does not pivot, so the zero block is
regularised (-delta, a 1e-8 share of the constraint's scale) and the solve
refined against the true matrix to round-off; where it meets a zero pivot or
stays above round-off, SuperLU's LU with partial pivoting solves instead.

A step whose predictor is inadmissible, whose line search fails or whose
Newton iterations run out is cut in half and retried, down to
``min_step_fraction``; after a converged step the next step grows by 1.5
(at most ``max_step_fraction``). Where the cuts reach ``min_step_fraction``
(no nearby equilibrium: a limit point), :func:`relax_past_limit` moves the
load on by ``relaxation_step`` and lets Newton run for up to
``relaxation_iterations`` (there a shifted step taken whole is doubled while
the energy keeps falling: past a limit point the shift makes the steps short
along the direction the state snaps in): a state that settles is a snap (recorded in
``SolveResult.snaps``, the path goes on), one that lost stability (an
indefinite tangent) and jumped without settling is an instability
(``SolveResult.instability``, the message starts with "instability", the
last converged state kept). A path that cannot be completed otherwise returns a
:class:`SolveResult` with ``converged = False`` and a message saying at which
load factor, iteration and residual it stopped.

At the end of the path the problem's augmentations (:class:`Augmentation`:
the contact's augmented Lagrangian, an incompressible cavity's) update their multipliers and
re-solve at t = 1 until every constraint violation is below its tolerance; these
re-solves are recorded as further entries (t = 1) in ``load_factors`` and
``newton_iterations``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import scipy.sparse as sp

from .active_set import (
    active_set_newton,
    augmented_view,
    exact_contacts,
    exact_view,
    refuse_energy_newton,
    unstable_directions,
)
from .corrections import NewtonStep as _Newton
from .corrections import StepFailure
from .events import Event, EventKind
from .linear import SaddleSolver
from .problem import Assembly, Problem
from .settings import SolverSettings

__all__ = ["SolverSettings", "SolveResult", "StepFailure", "solve", "follow_load_path", "augment_to_tolerance",
           "newton", "relax_past_limit"]  # fmt: skip

log = logging.getLogger(__name__)

# Armijo's sufficient-decrease constant: accept a step that achieves this fraction of the
# decrease the gradient predicts; 1e-4 is the textbook value (Nocedal & Wright, 3.1), loose
# enough that Newton's full step is taken near the solution
ARMIJO = 1e-4
# the line search halves the step (bisection keeps det F > 0 reachable from an admissible x)
# and gives up below this step length
BACKTRACK = 0.5
MIN_LINE_STEP = 1e-8
# energies agree to round-off at this share of their size (double precision, after the sums
# over ~10^4 quadrature points): a trial point that rises by less is not rejected for it
ENERGY_ROUND_OFF = 1e-12
# the residual's own round-off: nodal forces summed from stresses of size ~ E (F = I + grad u
# holds the identity, however small u) over elements of ~1 um carry errors ~ eps |K| 1 um, ~ sqrt(n)
# of them; within this multiple of that floor a residual that no step lowers is converged
# (a tube of 10^4 kPa stalled at 1.1e-9 nN against the absolute tolerance, 1e-9 nN)
RESIDUAL_ROUND_OFF_MULTIPLE = 10.0
# the Levenberg-Marquardt shift scales diag(K) + this (kPa um): keeps a zero diagonal entry
# (a dof the tangent does not see) from leaving the shifted matrix singular
SHIFT_FLOOR = 1e-12
# the load factor counts as 1 within this (the steps are fractions of 1 summed in floating point)
LOAD_FACTOR_END = 1e-12
# in a relaxation, a step along a shifted tangent's direction taken whole is doubled while
# the energy falls, up to this multiple
MAX_EXTENSION = 1024.0
# after a converged load step the next grows by this factor, after a failed one it is halved:
# a cautious growth, since a step twice too long costs a failed Newton solve
STEP_GROWTH = 1.5
STEP_CUT = 0.5
# an augmentation that leaves more than this share of the previous violation contracts too
# slowly (a soft penalty against the bodies): the penalty is stiffened first
SLOW_CONTRACTION = 0.25
# a multiplier update whose re-solve fails is retried relaxed by these factors: the Uzawa
# step's jump in the contact forces shrinks with it
UPDATE_RELAXATIONS = (1.0, 0.5, 0.25, 0.125)


@dataclass
class SolveResult:
    """Outcome of a load path. ``x`` is the last converged state (um)."""

    converged: bool
    message: str
    x: np.ndarray
    load_factor: float
    load_factors: list[float] = field(default_factory=list)
    newton_iterations: list[int] = field(default_factory=list)
    residual_history: list[list[float]] = field(default_factory=list)
    step_cuts: int = 0
    wall_time_s: float = 0.0
    dofs: int = 0
    multipliers_nN: dict[str, float] = field(default_factory=dict)
    violation_history_um: list[float] = field(default_factory=list)  # the first augmentation's (the contact's)
    violation_histories_um: dict[str, list[float]] = field(default_factory=dict)  # every augmentation's, by name
    snaps: list[Event] = field(default_factory=list)
    instability: Event | None = None
    failed_newton_iterations: int = 0  # spent in steps that were cut, and in relaxations that failed
    initial_newton_iterations: int = 0  # the equilibrium at load factor 0 (none where x0 is one)

    @property
    def augmentations(self) -> int:
        return max(0, len(self.violation_history_um) - 1)

    @property
    def steps(self) -> int:
        return len(self.load_factors)

    @property
    def total_newton_iterations(self) -> int:
        """The converged Newton solves' iterations: at load factor 0, then every step's."""
        return int(self.initial_newton_iterations + sum(self.newton_iterations))

    def summary(self) -> dict:
        return {
            "converged": self.converged,
            "message": self.message,
            "steps": self.steps,
            "step_cuts": self.step_cuts,
            "newton_iterations": self.total_newton_iterations,
            "newton_iterations_per_step": list(self.newton_iterations),
            "initial_newton_iterations": self.initial_newton_iterations,
            "failed_newton_iterations": self.failed_newton_iterations,
            "augmentations": self.augmentations,
            "contact_violation_history_nm": [1e3 * p for p in self.violation_history_um],
            "violation_histories_nm": {k: [1e3 * p for p in v] for k, v in self.violation_histories_um.items()},
            "wall_time_s": round(self.wall_time_s, 3),
            "dofs": self.dofs,
            "snaps": [event.to_dict() for event in self.snaps],
            "instability": None if self.instability is None else self.instability.to_dict(),
        }


SHIFTS = [10.0**k for k in range(-6, 3)]


def _residual_round_off(K: sp.spmatrix, n: int) -> float:
    """The residual (nN) below which a stalled Newton iteration is converged to round-off
    (RESIDUAL_ROUND_OFF_MULTIPLE): ``K`` the tangent (nN/um), ``n`` its free dofs."""
    stiffness = float(abs(K).sum(axis=1).max())
    return RESIDUAL_ROUND_OFF_MULTIPLE * np.finfo(float).eps * stiffness * np.sqrt(n)  # times 1 um


def _descent_direction(K, g_free, C, t, iteration, linear: SaddleSolver, last_shift=0.0):
    """Newton direction; where the tangent is not positive definite along it
    (buckling-prone states of the thin shell), a Levenberg-Marquardt shift
    K + mu diag(K), mu = 1e-6, 1e-5, ..., until the direction goes downhill
    with positive curvature. The shifts start a decade below ``last_shift`` (the
    one that last worked in this Newton solve: the tangent changes little between
    iterations, so the smaller shifts would fail again, a factorisation each)."""
    diag = sp.diags(np.abs(K.diagonal()) + SHIFT_FLOOR)
    c_rhs = np.zeros(C.shape[0]) if C is not None else None
    for mu in [0.0] + [shift for shift in SHIFTS if shift >= 0.1 * last_shift]:
        A = K if mu == 0.0 else K + mu * diag
        try:
            dx, _ = linear.solve(A, -g_free, C, c_rhs)
        except RuntimeError as error:  # singular factorisation
            if mu == 0.0:
                continue
            raise StepFailure(f"t = {t:.6g}, iteration {iteration}: singular tangent ({error})") from None
        slope = float(g_free @ dx)
        # the unshifted Newton step must see positive curvature (else it heads
        # for a saddle); a shifted one only needs to go downhill
        if slope < 0 and (mu > 0 or float(dx @ (K @ dx)) > 0):
            if mu > 0:
                log.debug("t = %.6g, iteration %d: tangent shifted by mu = %.0e", t, iteration, mu)
            return dx, slope, mu
    raise StepFailure(f"t = {t:.6g}, iteration {iteration}: no descent direction found")


def newton(
    problem: Problem,
    x: np.ndarray,
    settings: SolverSettings,
    t: float,
    max_iterations: int | None = None,
    relaxing: bool = False,
    linear: SaddleSolver | None = None,
) -> _Newton:
    """Newton iterations with line search at fixed load factor; raises StepFailure
    (carrying the last iterate). ``max_iterations``: default solver.max_newton_iterations.
    ``relaxing`` (a relaxation past a limit point): a step along a shifted
    tangent's direction that is taken whole is doubled while the energy keeps falling.
    ``linear``: the solver of the Newton systems (a new one of ``solver.linear_solver``
    when None: pass the solve's own, so that its symbolic analysis is reused)."""
    refuse_energy_newton(problem)
    linear = SaddleSolver(settings.linear_solver) if linear is None else linear
    asm, free = problem.assembly, problem.free_dofs
    C = problem.constraint_matrix() if problem.constraints else None
    # the constraints' multipliers by least squares each iteration (ConstraintProjector)
    projector = linear.constraint_projector(C) if C is not None else None
    residuals: list[float] = []
    energy = asm.energy(x)
    multipliers = np.zeros(len(problem.constraints))
    indefinite, last_shift = 0, 0.0
    round_off = None
    max_iterations = settings.max_newton_iterations if max_iterations is None else max_iterations
    for iteration in range(max_iterations + 1):
        g, internal = asm.gradient_and_internal_force(x)
        g_free = g[free]
        if C is not None:
            # multipliers by least squares: the constrained residual is g_f - C^T lam
            g_free, multipliers = projector.project(g_free)
        norm = float(np.linalg.norm(g_free))
        residuals.append(norm)
        scale = float(np.linalg.norm(internal))
        if norm <= settings.residual_tolerance * scale + settings.absolute_tolerance_nN:
            return _Newton(x, iteration, residuals, multipliers, indefinite)
        if iteration == max_iterations:
            break
        K = asm.hessian(x, free)
        if round_off is None:  # the tangent's size, hence the floor, hardly moves within a solve
            round_off = _residual_round_off(K, len(g_free))
        if norm <= round_off:
            # a stiff body's forces cannot be summed finer than this: no step lowers the residual
            log.debug("t = %.6g, iteration %d: residual %.3e nN at its round-off: converged", t, iteration, norm)
            return _Newton(x, iteration, residuals, multipliers, indefinite)
        try:
            dx_free, slope, shift = _descent_direction(K, g_free, C, t, iteration, linear, last_shift)
        except StepFailure as failure:
            raise StepFailure(str(failure), x, indefinite, iteration) from None
        indefinite += shift > 0
        last_shift = max(last_shift, shift)
        dx = np.zeros_like(x)
        dx[free] = dx_free
        alpha, accepted = 1.0, False
        while alpha >= MIN_LINE_STEP:
            trial = x + alpha * dx
            e_trial = asm.energy(trial)
            tolerance = ENERGY_ROUND_OFF * max(abs(energy), 1e-30)
            if np.isfinite(e_trial) and e_trial <= energy + ARMIJO * alpha * slope + tolerance:
                accepted = True
                break
            alpha *= BACKTRACK
        if relaxing and accepted and alpha == 1.0 and shift > 0:
            # past a limit point the tangent is indefinite and the shift damps the step: taken
            # whole, it crawls down the direction of negative curvature (a snap; 0.3 nm per
            # iteration for 1500 iterations on the 150 kPa shell at the tube's mouth). Only
            # there: in a load step, extending could carry the state to another branch
            trial, e_trial, alpha = _extended_step(asm.energy, x, dx, energy, slope, e_trial)
        if not accepted:
            # energy differences at round-off: accept the full step if the residual drops
            trial = x + dx
            if asm.admissible(trial):
                g_trial = asm.gradient(trial)[free]
                if C is not None:
                    g_trial = projector.project(g_trial)[0]
                if np.linalg.norm(g_trial) < norm:
                    accepted, e_trial = True, asm.energy(trial)
        if not accepted:
            raise StepFailure(
                f"t = {t:.6g}, iteration {iteration}: line search failed (residual {norm:.3e} nN)",
                x,
                indefinite,
                iteration,
            )
        log.debug("t = %.6g, iteration %d: residual %.3e, alpha %.3g", t, iteration, norm, alpha)
        x, energy = trial, e_trial
    raise StepFailure(
        f"t = {t:.6g}: no convergence in {max_iterations} Newton iterations "
        f"(residual {residuals[-1]:.3e} nN; last residuals " + ", ".join(f"{r:.2e}" for r in residuals[-6:]) + ")",
        x,
        indefinite,
        max_iterations,
    )


def exact_newton(
    problem: Problem,
    x: np.ndarray,
    settings: SolverSettings,
    t: float,
    max_iterations: int | None = None,
    relaxing: bool = False,
    linear: SaddleSolver | None = None,
    whole_steps_on_stall: bool = False,
) -> _Newton:
    """The corrector where a contact's multipliers are exact: the active-set iteration
    (:func:`~.active_set.active_set_newton`); where it fails (a saddle point's merit
    function stalls, an unstable equilibrium, a snap to relax past), an energy descent on
    the augmented Lagrangian at the current multipliers (:func:`newton`, ``relaxing`` as
    given: it finds a stable minimum the way the penalty contact does), then the
    active-set iteration again from there, which makes the multipliers exact and checks
    the equilibrium's stability. The iterations of both count. A failure carries the
    unstable directions of an exact equilibrium that either attempt reached (none found
    stable: past a limit point the exact contact's equilibrium there is unstable).
    ``whole_steps_on_stall``: as for :func:`~.active_set.active_set_newton` (a relaxed
    state past a limit point, :func:`_relax`)."""
    try:
        return active_set_newton(problem, x, settings, t, max_iterations, linear, whole_steps_on_stall)
    except StepFailure as failure:
        first = failure
    log.debug("t = %.6g: %s; descending on the augmented Lagrangian", t, first)
    contacts = augmented_view(problem)
    try:
        descent = newton(problem, x, settings, t, max_iterations, relaxing, linear)
    except StepFailure as failure:
        exact_view(problem, contacts, x)
        raise StepFailure(f"{first}; the descent on the augmented Lagrangian: {failure}", failure.x,
                          first.indefinite_iterations, first.iterations + failure.iterations) from None  # fmt: skip
    exact_view(problem, contacts, descent.x)
    try:
        polished = active_set_newton(problem, descent.x, settings, t, max_iterations, linear, whole_steps_on_stall)
    except StepFailure as failure:
        raise StepFailure(f"{first}; after the descent on the augmented Lagrangian: {failure}", failure.x,
                          max(first.indefinite_iterations, failure.indefinite_iterations),
                          first.iterations + descent.iterations + failure.iterations) from None  # fmt: skip
    polished.iterations += first.iterations + descent.iterations
    polished.residuals = descent.residuals + polished.residuals
    return polished


def _extended_step(energy_of, x, dx, energy, slope, e_whole):
    """The whole step x + dx (energy ``e_whole``) doubled while the energy keeps falling
    and meets Armijo's decrease, up to MAX_EXTENSION times: (state, its energy, alpha)."""
    trial, e_trial, alpha = x + dx, e_whole, 1.0
    while alpha < MAX_EXTENSION:
        longer = x + 2 * alpha * dx
        e_longer = energy_of(longer)
        if not (np.isfinite(e_longer) and e_longer < e_trial and e_longer <= energy + ARMIJO * 2 * alpha * slope):
            break
        trial, e_trial, alpha = longer, e_longer, 2 * alpha
    return trial, e_trial, alpha


def _predict(problem: Problem, x: np.ndarray, t_new: float, linear: SaddleSolver) -> np.ndarray:
    """Tangent predictor: prescribed values and loads at t_new, free dofs follow linearly."""
    asm, free, fixed = problem.assembly, problem.free_dofs, problem.fixed_dofs
    K = asm.hessian(x)
    problem.set_load(t_new)
    g = asm.gradient(x)
    dx = np.zeros_like(x)
    dx[fixed] = problem.prescribed(t_new) - x[fixed]
    rhs = -(g[free] + K[free][:, fixed] @ dx[fixed])
    C = problem.constraint_matrix() if problem.constraints else None
    c_rhs = None
    if C is not None:
        c_rhs = np.array([c.value(t_new) - float(c.weights @ x[c.dofs]) for c in problem.constraints])
    dx[free], _ = linear.solve(K[free][:, free], rhs, C, c_rhs)
    return x + dx


def _starting_state(problem: Problem, x: np.ndarray, t_new: float, linear: SaddleSolver) -> np.ndarray:
    """Newton's start at t_new: the tangent predictor, unless it folds an element or starts
    higher on the energy at t_new than the last state moved to it by the zero-order
    predictor. The tangent is the last state's: a tool moved on by the step presses nodes
    that were free there and have no contact stiffness in it, and the extrapolation throws
    them (measured: a pressed nucleus's nodes thrown 0.5-1.3 um by a 0.01 um step of the
    probe, at 10^4 times the energy; Newton then settled in a folded, higher-energy state).
    Both starts meet the step's prescribed values and constraints; the lower one is never
    the worse start for a descent on that energy."""
    asm = problem.assembly
    tangent = _predict(problem, x, t_new, linear)
    zero_order = _zero_order_predictor(problem, x, t_new)
    if asm.admissible(tangent) and asm.energy(tangent) <= asm.energy(zero_order):
        return tangent
    if not asm.admissible(zero_order):
        raise StepFailure(f"t = {t_new:.6g}: both predictors invert an element (det F <= 0)")
    return zero_order


def _exact_starting_state(problem: Problem, x: np.ndarray, t_new: float, linear: SaddleSolver) -> np.ndarray:
    """The active-set corrector's start at t_new: the zero-order predictor (measured on the
    paper's case: fewer iterations than a tangent predictor with the active gaps held), or
    where that folds an element :func:`_starting_state` on the augmented Lagrangian."""
    problem.set_load(t_new)
    trial = _zero_order_predictor(problem, x, t_new)
    if problem.assembly.admissible(trial):
        return trial
    contacts = augmented_view(problem)
    try:
        return _starting_state(problem, x, t_new, linear)
    finally:
        for c in contacts:
            c.multiplier_method = "active_set"  # the multipliers are those of x, unchanged


def _zero_order_predictor(problem: Problem, x: np.ndarray, t_new: float) -> np.ndarray:
    """Prescribed values at t_new and the constraints met by the smallest change,
    dx = C^T (C C^T)^-1 (value - C x); the rest of the state unchanged."""
    trial = x.copy()
    trial[problem.fixed_dofs] = problem.prescribed(t_new)
    if problem.constraints:
        C = problem.constraint_matrix()
        free = problem.free_dofs
        residual = np.array([c.value(t_new) - float(c.weights @ trial[c.dofs]) for c in problem.constraints])
        CC = (C @ C.T).toarray()
        trial[free] += C.T @ np.linalg.solve(CC, residual)
    return trial


# A relaxation past a limit point moves the load factor by ~1e-3: on a stable branch
# that moves no node by more than ~1e-2 um (du/dt ~ 2 um over the growth path);
# a move beyond SNAP_JUMP_UM is a jump to another branch.
SNAP_JUMP_UM = 0.05
# hard steps in a row (each a relaxation on the same branch, with no ordinary step
# between) that say the Newton budget, not the path, is what fails: the path stops
HARD_STEPS_IN_A_ROW = 3


def _largest_move(asm: Assembly, x0: np.ndarray, x1: np.ndarray) -> tuple[float, str, np.ndarray]:
    """The largest nodal move between two states (um), the body it is in, and where that
    node was in x0 (deformed r, z)."""
    best = (0.0, "", np.zeros(2))
    for body, u0, u1 in zip(asm.bodies, asm.split(x0), asm.split(x1)):
        move = np.linalg.norm((u1 - u0).reshape(-1, 2), axis=1)
        k = int(np.argmax(move))
        if move[k] > best[0]:
            best = (float(move[k]), body.mesh.name, body.deformed_points_rz(u0)[k])
    return best


def relax_past_limit(
    problem: Problem,
    x: np.ndarray,
    t: float,
    t_past: float,
    settings: SolverSettings,
    linear: SaddleSolver | None = None,
):
    """Past a load factor where no nearby equilibrium is found (step cuts exhausted),
    move the load on to ``t_past`` and let Newton's method relax the state for up to
    ``solver.relaxation_iterations`` iterations.

    Returns (the converged step, its :class:`~nucdeform.mechanics.events.Event`: a snap or a
    hard step) when it settles, or (None, the event) when it does not: an instability
    when the state was losing stability (an indefinite tangent) and the relaxation
    released energy and changed shape, a failure otherwise. Events say where (body and
    deformed r, z of the node that moved most), the load factors, the largest move (um)
    and the elastic energy change (fJ)."""
    asm = problem.assembly
    problem.set_load(t)
    energy_before = asm.energy(x)
    problem.set_load(t_past)
    start = _zero_order_predictor(problem, x, t_past)
    try:
        step = newton(
            problem,
            start,
            settings,
            t_past,
            max_iterations=settings.relaxation_iterations,
            relaxing=True,
            linear=linear,
        )
        after, indefinite, reason, iterations = step.x, step.indefinite_iterations, "", step.iterations
    except StepFailure as failure:
        step, indefinite, reason, iterations = None, failure.indefinite_iterations, str(failure), failure.iterations
        after = failure.x if failure.x is not None else start
    energy_after = asm.energy(after)
    move, body, where = _largest_move(asm, x, after)
    change = float(energy_after - energy_before)
    place = f"{body} near (r, z) = ({where[0]:.3f}, {where[1]:.3f}) um"
    if step is not None:
        kind = EventKind.SNAP if move > SNAP_JUMP_UM else EventKind.HARD_STEP
        message = (
            f"snap at load factor {t:.6g}: past a limit point the state jumped to another equilibrium "
            f"(largest move {move:.3f} um, {place}; elastic energy change {change:+.3f} fJ)"
            if kind is EventKind.SNAP
            else f"hard step at load factor {t:.6g}: no equilibrium within the step cuts, relaxed on the same "
            f"branch (largest move {move:.3f} um, {place})"
        )
        problem.set_load(t_past)
    else:
        problem.set_load(t)
        # lost stability (an indefinite tangent on the way) and left the branch (a jump of
        # the shape): an instability; the energy change also holds the load step's work
        kind = EventKind.INSTABILITY if indefinite > 0 and move > SNAP_JUMP_UM else EventKind.FAILURE
        message = (
            f"instability at load factor {t:.6g}: the equilibrium loses stability there (the tangent is not "
            f"positive definite in {indefinite} relaxation iterations); relaxing past it moved the {place} "
            f"by {move:.3f} um (elastic energy change {change:+.3f} fJ) towards a state "
            f"this model cannot reach ({reason}). The last converged state is kept"
            if kind is EventKind.INSTABILITY
            else reason or "no equilibrium found"
        )
    event = Event(
        kind,
        message,
        load_factor_before=t,
        load_factor_after=t_past,
        body=body,
        where_r_um=float(where[0]),
        where_z_um=float(where[1]),
        largest_jump_um=move,
        energy_change_fJ=change,
        iterations=int(iterations),
        indefinite_iterations=int(indefinite),
    )
    return step, event


class _Record:
    """The :class:`SolveResult` being built: each converged step recorded as it comes, and
    the end (converged or not, and why) stated once, with the wall time."""

    def __init__(self, problem: Problem, x: np.ndarray):
        self.problem = problem
        self.start = time.perf_counter()
        self.result = SolveResult(False, "", x.copy(), 0.0, dofs=problem.assembly.ndof)

    def step(self, step: _Newton, t: float) -> None:
        result = self.result
        result.x, result.load_factor = step.x.copy(), t
        result.load_factors.append(t)
        result.newton_iterations.append(step.iterations)
        result.residual_history.append(step.residuals)
        result.multipliers_nN = {c.name: float(m) for c, m in zip(self.problem.constraints, step.multipliers)}

    def finish(self, converged: bool, message: str) -> SolveResult:
        self.result.converged, self.result.message = converged, message
        self.result.wall_time_s = time.perf_counter() - self.start
        return self.result

    def converged_message(self, detail: str = "") -> str:
        # from the same counts that summary() reports, taken when the solve ends
        result = self.result
        load_steps = result.steps - result.augmentations
        return (
            f"converged: {load_steps} load steps and {result.augmentations} contact augmentations "
            f"({result.steps} steps), {result.total_newton_iterations} Newton iterations" + detail
        )


def solve(
    problem: Problem,
    settings: SolverSettings,
    x0: np.ndarray | None = None,
    on_step: Callable[[float, np.ndarray], str | None] | None = None,
    relaxing: bool = False,
    linear: SaddleSolver | None = None,
) -> SolveResult:
    """Follow the load factor t from 0 to 1 with adaptive steps
    (:func:`follow_load_path`), then update the augmentations' multipliers until every
    constraint violation is below its tolerance (:func:`augment_to_tolerance`).

    ``on_step(t, x)`` is called after each converged step; a returned message stops the
    path there (``converged = False``, that message; ``x`` the step's state).
    ``relaxing``: the solve relaxes a state past a limit point (a caller's own
    relaxation, as the engulfment path's jump): Newton extends the shifted steps it
    takes whole (:func:`newton`'s ``relaxing``). ``linear``: the solver of the Newton
    systems, shared by every step (a new one of ``solver.linear_solver`` when None; a
    caller that solves the same problem again passes its own, to reuse its analysis).

    A problem whose contact's multipliers are exact (``multipliers = "active_set"``,
    :mod:`.active_set`) is corrected by :func:`~.active_set.active_set_newton` from the
    zero-order predictor (:func:`exact_newton`); a relaxation past a limit point is made
    on the augmented Lagrangian at the multipliers reached, then made exact."""
    linear = SaddleSolver(settings.linear_solver) if linear is None else linear
    x = np.zeros(problem.assembly.ndof) if x0 is None else np.array(x0, dtype=float)
    problem.set_load(0.0)
    x[problem.fixed_dofs] = problem.prescribed(0.0)
    record = _Record(problem, x)
    corrector = exact_newton if exact_contacts(problem) else newton
    try:
        first = corrector(problem, x, settings, 0.0, linear=linear)
    except StepFailure as failure:
        return record.finish(False, f"initial state: {failure}")
    record.result.initial_newton_iterations = first.iterations
    x = follow_load_path(problem, settings, record, first.x, on_step, relaxing, linear, corrector)
    if x is None:
        return record.result
    return augment_to_tolerance(problem, settings, record, x, linear)


def follow_load_path(
    problem: Problem,
    settings: SolverSettings,
    record: _Record,
    x: np.ndarray,
    on_step: Callable[[float, np.ndarray], str | None] | None = None,
    relaxing: bool = False,
    linear: SaddleSolver | None = None,
    corrector: Callable[..., _Newton] | None = None,
) -> np.ndarray | None:
    """The load controller: steps from t = 0 (the equilibrium ``x``) to 1, each predicted
    and corrected by :func:`newton` (or ``corrector``, from the zero-order predictor), cut
    on failure and grown on success, relaxed past a limit point where the cuts run out.
    Returns the state at t = 1, or None where the path ended before it (``record`` says why)."""
    result = record.result
    linear = SaddleSolver(settings.linear_solver) if linear is None else linear
    t, dt = 0.0, min(1.0 / settings.initial_steps, settings.max_step_fraction)
    hard_in_a_row = 0
    while t < 1.0 - LOAD_FACTOR_END:
        t_new = min(1.0, t + dt)
        try:
            if corrector is None or corrector is newton:
                trial = _starting_state(problem, x, t_new, linear)
                step = newton(problem, trial, settings, t_new, relaxing=relaxing, linear=linear)
            else:
                trial = _exact_starting_state(problem, x, t_new, linear)
                step = corrector(problem, trial, settings, t_new, relaxing=relaxing, linear=linear)
        except (StepFailure, RuntimeError) as failure:
            result.step_cuts += 1
            result.failed_newton_iterations += getattr(failure, "iterations", 0)
            log.info("step to t = %.6g failed (%s); cutting", t_new, failure)
            dt *= STEP_CUT
            problem.set_load(t)
            if dt >= settings.min_step_fraction:
                continue
            passed = _past_the_cuts(problem, settings, record, x, t, failure, hard_in_a_row, linear)
            if passed is None:
                return None
            step, t_new, hard_in_a_row = passed
            dt = settings.relaxation_step
        else:
            hard_in_a_row = 0
        x, t = step.x, t_new
        record.step(step, t)
        log.debug("t = %.6g converged in %d iterations", t, step.iterations)
        stop = on_step(t, x) if on_step is not None else None
        if stop:
            # the caller's model has left the configuration it describes: the path ends
            # here, honestly unconverged, with the caller's reason
            record.finish(False, stop)
            return None
        dt = min(STEP_GROWTH * dt, settings.max_step_fraction)
    return x


def _past_the_cuts(
    problem: Problem,
    settings: SolverSettings,
    record: _Record,
    x: np.ndarray,
    t: float,
    failure,
    hard_in_a_row: int,
    linear: SaddleSolver,
) -> tuple[_Newton, float, int] | None:
    """Where the step cuts ran out at load factor t: the relaxation past the limit point
    (:func:`relax_past_limit`). Returns (the relaxed step, its load factor, the hard steps
    in a row), or None where the path ends there (``record`` finished with why)."""
    result = record.result
    stop = (
        f"stopped at load factor {t:.6g}: {failure}; step below solver.min_step_fraction = {settings.min_step_fraction}"
    )
    if settings.relaxation_iterations == 0:
        record.finish(False, stop)
        return None
    relaxed, event = _relax(problem, x, t, min(1.0, t + settings.relaxation_step), settings, linear)
    if relaxed is None:
        result.failed_newton_iterations += event.iterations
        if event.kind is EventKind.INSTABILITY:
            result.instability = event
            record.finish(False, event.message)
        else:
            record.finish(False, stop + f"; relaxing past it did not settle either ({event.message})")
        return None
    result.snaps.append(event)
    log.info(event.message)
    hard_in_a_row = hard_in_a_row + 1 if event.kind is EventKind.HARD_STEP else 0
    if hard_in_a_row >= HARD_STEPS_IN_A_ROW:
        relaxations = ", ".join(str(e.iterations) for e in result.snaps[-hard_in_a_row:])
        record.finish(
            False,
            f"{stop}; {hard_in_a_row} hard steps in a row from load factor "
            f"{result.snaps[-hard_in_a_row].load_factor_before:.6g}: no step converges within "
            f"solver.max_newton_iterations = {settings.max_newton_iterations} Newton iterations, while the "
            f"relaxations on the same branch took {relaxations} (raise solver.max_newton_iterations)",
        )
        return None
    return relaxed, event.load_factor_after, hard_in_a_row


def _relax(problem: Problem, x: np.ndarray, t: float, t_new: float, settings: SolverSettings, linear: SaddleSolver):
    """:func:`relax_past_limit`; with exact contact multipliers, on the augmented Lagrangian
    at the multipliers reached (an energy descent), then made exact at the relaxed state."""
    if not exact_contacts(problem):
        return relax_past_limit(problem, x, t, t_new, settings, linear)
    contacts = augmented_view(problem)
    relaxed, event = relax_past_limit(problem, x, t, t_new, settings, linear)
    exact_view(problem, contacts, x if relaxed is None else relaxed.x)
    if relaxed is None:
        return relaxed, event
    relaxed_multipliers = [c.multipliers_kPa.copy() for c in contacts]
    try:
        polished = exact_newton(problem, relaxed.x, settings, t_new, linear=linear, whole_steps_on_stall=True)
    except StepFailure as failure:
        iterations = event.iterations + failure.iterations
        if failure.indefinite_iterations > 0:
            # the relaxed state, made exact, is an unstable equilibrium: past the limit point
            # the exact contact has no stable state nearby
            message = (
                f"instability at load factor {t:.6g}: past it the equilibrium with exact contact multipliers is "
                f"unstable ({failure}). The last converged state is kept"
            )
            return None, replace(event, kind=EventKind.INSTABILITY, message=message, iterations=iterations)
        for c, multipliers in zip(contacts, relaxed_multipliers):
            c.multipliers_kPa = multipliers
        unstable = unstable_directions(problem, relaxed.x, linear)
        if unstable > 0:
            # no exact equilibrium found, and the augmented Lagrangian's, held at every
            # touching node, is not stable: the branch has lost stability here (measured on
            # the robustness box's cell 12, a thin stiff shell that the penalty contact
            # also reports unstable: 1 such direction)
            message = (
                f"instability at load factor {t:.6g}: no equilibrium within the step cuts, and the state relaxed "
                f"to on the augmented Lagrangian ({event.message}) has {unstable} direction(s) of negative "
                "curvature with every touching node held closed; the multipliers made exact there did not "
                f"converge ({failure}). The last converged state is kept"
            )
            return None, replace(event, kind=EventKind.INSTABILITY, message=message, iterations=iterations)
        message = f"{event.message}; the multipliers made exact there did not converge ({failure})"
        return None, replace(event, message=message, iterations=iterations)
    polished.iterations += relaxed.iterations
    return polished, event


def augment_to_tolerance(
    problem: Problem, settings: SolverSettings, record: _Record, x: np.ndarray, linear: SaddleSolver | None = None
) -> SolveResult:
    """The augmentation loop at t = 1: the problem's augmentations (:class:`Augmentation`)
    update their multipliers and the state is re-solved until every constraint violation
    is below its tolerance; a slow contraction stiffens the penalty first, a failed
    re-solve is retried with the update relaxed (UPDATE_RELAXATIONS)."""
    result = record.result
    linear = SaddleSolver(settings.linear_solver) if linear is None else linear
    augmentations = problem.augmentations
    if not augmentations:
        return record.finish(True, record.converged_message())
    histories = result.violation_histories_um = {aug.name: [] for aug in augmentations}
    result.violation_history_um = histories[augmentations[0].name]
    max_updates = max(aug.max_updates for aug in augmentations)

    def violations_text() -> str:
        return ", ".join(f"{name} violation {1e3 * history[-1]:.3g} nm" for name, history in histories.items())

    for update in range(max_updates + 1):
        for aug in augmentations:
            histories[aug.name].append(aug.violation(x))
        pending = [aug for aug in augmentations if histories[aug.name][-1] > aug.tolerance_um]
        if not pending:
            return record.finish(True, record.converged_message(f"; {violations_text()}"))
        if update == max_updates or any(update >= aug.max_updates for aug in pending):
            break
        for aug in pending:
            if update > 0 and histories[aug.name][-1] > SLOW_CONTRACTION * histories[aug.name][-2]:
                aug.stiffen()
        reason = ""
        for relaxation in UPDATE_RELAXATIONS:
            for aug in augmentations:
                aug.update(x, relaxation)
            try:
                step = (exact_newton if exact_contacts(problem) else newton)(problem, x, settings, 1.0, linear=linear)
                break
            except StepFailure as failure:
                for aug in augmentations:
                    aug.undo()
                reason = str(failure)
                log.info("augmentation %d with relaxation %g failed (%s)", update + 1, relaxation, reason)
        else:
            return record.finish(
                False,
                f"augmentation {update + 1} at load factor 1: {reason} (also with the update relaxed down to 1/8)",
            )
        x = step.x
        record.step(step, 1.0)
    tolerances = ", ".join(f"{aug.name} {1e3 * aug.tolerance_um:.3g} nm" for aug in augmentations)
    return record.finish(
        False,
        f"the constraint violations are still {violations_text()} after {update} augmentations "
        f"(tolerances: {tolerances})",
    )
