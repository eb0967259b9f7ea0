"""Exact contact multipliers found inside Newton's method: a primal-dual active set.

Formulation
-----------
The segment-to-segment contact (:class:`~nucdeform.mechanics.contact.SegmentContact`)
constrains each slave node j by its weighted gap g~_j(x) = sum_q W_jq g(x_q) (um^3).
With multipliers lambda_j (kPa, the node's contact pressure) the conditions of
frictionless contact are those of Karush, Kuhn and Tucker,

    grad E(x) - sum_j lambda_j grad g~_j(x) = 0,
    lambda_j >= 0,   g~_j >= 0,   lambda_j g~_j = 0,

E the bodies' energy (fJ). The inequalities are one equation per node by the
complementarity function

    C_j(x, lambda) = lambda_j - max(0, lambda_j - c gbar_j) = 0,   gbar_j = g~_j / A_j,

for any c > 0 (kPa/um; it sets which nodes are tried, not the answer). Its generalised
(semi-smooth) Newton step is the primal-dual active set method (Hintermueller, Ito and
Kunisch 2002; for mortar contact Hueber and Wohlmuth 2005, Popp, Gee and Wall 2009):
with the active set A = {j : lambda_j - c gbar_j > 0} of the current iterate, the step
(dx, lambda+) solves

    [K - sum_j lambda_j d2g~_j    B_A^T] [ dx       ]   [ -grad E ]
    [ B_A                          0   ] [ -lambda+_A ] = [ -g~_A   ],   lambda+_j = 0 off A,

B_A the rows dg~_j/dx of the active nodes: the active weighted gaps are closed to first
order and their pressures come out of the same saddle system as the displacements (the
solver's linear constraints join it as further rows). Off A the multipliers vanish.
Once the active set stops changing, this is Newton's method on a smooth system:
quadratic convergence, and the multipliers are exact (no penalty, no augmentation loop).

The contact term in the assembly is the Lagrangian's contact part at the current
multipliers, -sum_j lambda_j g~_j (its gradient and Hessian are the terms above), so the
assembly's gradient is the residual of the first condition.

Globalisation: the energy is no merit function for a saddle point, so the step is
damped by a backtracking line search on

    phi(x, lambda) = |R_free|^2 + sum_j (c A_j C_j)^2     (nN^2),

R_free the free residual with the linear constraints' multipliers taken out, and a trial
point with det F <= 0 anywhere is rejected. Both parts are forces (nN).

Where this iteration fails (a snap to relax past, a line search that stalls), the
solver's corrector (:func:`nucdeform.mechanics.solver.exact_newton`) descends on the
augmented Lagrangian at the multipliers reached, an energy, and then runs this iteration
again from there. For the state of a relaxation past a limit point, whose alternative is the end of the
path, a stalled line search is followed by whole steps from the start (the plain
semi-smooth Newton, which lets the active set follow); an equilibrium they reach is
checked like any, and one farther than UNDAMPED_MOVE_UM from the start is refused as
another branch's. A converged state is checked for stability on the active constraints
by the inertia of its saddle matrix (:meth:`~.linear.SaddleSolver.negative_pivots`): the
merit function finds saddle points as readily as minima.

Why (measured on the paper's case, segment-to-segment, benchmarks/contact_formulations.py):
51 Newton iterations against 78 for the penalty with its Uzawa updates (35 with
``solver.initial_steps = 4`` and ``solver.max_step_fraction = 0.5``), the same c/a to
1e-5 and the same energy to 5e-6. The choice c = 10 kPa/um was measured in a prototype
of this module (4 load steps): 1, 100 and 1000 kPa/um took 92, 59 and 102 iterations
against 55. A line search on the merit with Armijo's condition took fewer iterations
than a non-monotone one (51 against 63) or none (56, and 91 more in failed steps).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp

from ..validation import ParameterError
from .corrections import NewtonStep, StepFailure
from .linear import SaddleSolver
from .problem import Problem
from .settings import SolverSettings

__all__ = ["exact_contacts", "active_set_newton", "ACTIVE_SET_PARAMETER_KPA_PER_UM"]

log = logging.getLogger(__name__)

# c of the complementarity function (kPa/um): which nodes a step tries in contact;
# the answer does not depend on it (measured: 10 takes the fewest iterations, above)
ACTIVE_SET_PARAMETER_KPA_PER_UM = 10.0
# the complementarity residual (um) at which the contact conditions hold: far below
# any mesh's discretisation; the iteration reaches it quadratically
COMPLEMENTARITY_TOLERANCE_UM = 1e-9
ARMIJO = 1e-4
MIN_LINE_STEP = 1e-4
# where the line search stalls the iteration goes on with whole steps; an equilibrium they
# reach farther than this from where they began (um, any dof) is another branch's, which
# the load controller's cuts and relaxation are for (its own threshold for a jump)
UNDAMPED_MOVE_UM = 0.05


def exact_contacts(problem: Problem) -> list:
    """The problem's contact terms whose multipliers are unknowns of Newton's method."""
    return [t for t in problem.assembly.terms if getattr(t, "multiplier_method", None) == "active_set"]


class _Contacts:
    """The exact-multiplier contacts of a problem: their weighted gaps, complementarity
    and constraint rows in the free dofs."""

    def __init__(self, problem: Problem):
        self.problem = problem
        self.asm = problem.assembly
        self.items = exact_contacts(problem)
        self.position = np.full(self.asm.ndof, -1)
        self.position[problem.free_dofs] = np.arange(len(problem.free_dofs))
        self.to_global = [
            np.concatenate([np.arange(self.asm.slice(b).start, self.asm.slice(b).stop) for b in c.bodies])
            for c in self.items
        ]

    def states(self, c, x):
        us, *um = self.asm.term_states(c, x)
        return us, tuple(um)

    def complementarity(self, x):
        """Per contact: (its active set, its complementarity residual C_j (um))."""
        out = []
        cN = ACTIVE_SET_PARAMETER_KPA_PER_UM
        for c in self.items:
            us, um = self.states(c, x)
            gbar = c.mean_gap(us, *um)
            lam = c.multipliers_kPa
            out.append((lam - cN * gbar > 0, lam / cN - np.maximum(0.0, lam / cN - gbar)))
        return out

    def contact_gradient(self, x) -> np.ndarray:
        """The contact terms' part of dE/dx (-sum lambda_j dg~_j/dx)."""
        g = np.zeros(self.asm.ndof)
        for c, to_global in zip(self.items, self.to_global):
            g[to_global] += np.concatenate(c.gradient(*self.asm.term_states(c, x)))
        return g

    def rows(self, x, actives):
        """The active nodes' constraint rows in the free dofs and their weighted gaps."""
        blocks, gaps = [], []
        n_free = len(self.problem.free_dofs)
        for c, to_global, active in zip(self.items, self.to_global, actives):
            us, um = self.states(c, x)
            nodes = np.flatnonzero(active)
            B = c.constraint_rows(us, um, nodes).tocoo()
            columns = self.position[to_global[B.col]]
            kept = columns >= 0
            blocks.append(sp.csr_matrix((B.data[kept], (B.row[kept], columns[kept])), shape=(len(nodes), n_free)))
            gaps.append(c.weighted_gap(us, *um)[nodes])
        return blocks, gaps


def augmented_view(problem: Problem) -> list:
    """Turn the problem's exact-multiplier contacts into augmented-Lagrangian penalties at
    their current multipliers (clipped at zero), for an energy descent; returns them, for
    :func:`exact_view`. At an exact solution (gbar = 0 where lambda > 0) the penalty's
    pressure -e'(gbar - lambda/eps) is lambda again: both have the same equilibria there."""
    contacts = exact_contacts(problem)
    for c in contacts:
        c.multipliers_kPa = np.maximum(c.multipliers_kPa, 0.0)
        c.multiplier_method = "augmented"
    return contacts


def exact_view(problem: Problem, contacts: list, x: np.ndarray) -> None:
    """Back to exact multipliers, starting from the penalty's pressures at ``x``."""
    for c in contacts:
        c.multipliers_kPa = c.pressure_kPa(*problem.assembly.term_states(c, x))
        c.multiplier_method = "active_set"


def active_set_newton(
    problem: Problem,
    x: np.ndarray,
    settings: SolverSettings,
    t: float,
    max_iterations: int | None = None,
    linear=None,
    whole_steps_on_stall: bool = False,
):
    """The primal-dual active set iteration at fixed load factor t (the module's
    derivation): the interface of :func:`nucdeform.mechanics.solver.newton`, whose
    corrector it replaces where a contact's multipliers are exact. Converged where the
    free residual meets the solver's tolerance and every complementarity residual is
    below COMPLEMENTARITY_TOLERANCE_UM; raises StepFailure (with the last iterate, the
    contacts' multipliers restored to their values at the call) otherwise.
    ``whole_steps_on_stall``: where the line search stalls, whole steps from the start
    (with a budget of their own) before giving up; for the state of a relaxation past a
    limit point, whose alternative is the end of the path (measured on the default path:
    in its ordinary steps they converged in none of 5 stalls and cost 190 iterations)."""
    linear = SaddleSolver(settings.linear_solver) if linear is None else linear
    asm, free = problem.assembly, problem.free_dofs
    contacts = _Contacts(problem)
    start_multipliers = [c.multipliers_kPa.copy() for c in contacts.items]
    C0 = _linear_constraints(problem)
    projector = linear.constraint_projector(C0) if problem.constraints else None
    cN = ACTIVE_SET_PARAMETER_KPA_PER_UM
    max_iterations = settings.max_newton_iterations if max_iterations is None else max_iterations

    def measure(state):
        """(free residual norm, its multipliers, internal force norm, complementarity, its
        largest, merit, and the gradient without the contacts' part: the Newton step's)."""
        # dE/dx by its parts, so that the contacts' part is assembled once: the Newton step
        # takes the rest, the residual both
        internal = asm.internal_force(state)
        without_contacts = internal.copy()
        for term in asm.terms:
            if term not in contacts.items:
                for body, part in zip(term.bodies, term.gradient(*asm.term_states(term, state))):
                    without_contacts[asm.slice(body)] += part
        g = without_contacts + contacts.contact_gradient(state)
        g_free, multipliers = g[free], np.zeros(len(problem.constraints))
        if projector is not None:
            g_free, multipliers = projector.project(g_free)
        comp = contacts.complementarity(state)
        worst = max((float(np.abs(r).max(initial=0.0)) for _, r in comp), default=0.0)
        merit = float(g_free @ g_free) + sum(
            float(np.sum((cN * c.areas_um2 * r) ** 2)) for c, (_, r) in zip(contacts.items, comp)
        )
        return (
            float(np.linalg.norm(g_free)),
            multipliers,
            float(np.linalg.norm(internal)),
            comp,
            worst,
            merit,
            without_contacts,
        )

    def fail(message, iteration, unstable=0):
        for c, lam in zip(contacts.items, start_multipliers):
            c.multipliers_kPa = lam.copy()
        # ``indefinite_iterations``: the unstable directions of an equilibrium that was reached
        text = f"t = {t:.6g}, iteration {iteration}: {message} (active-set contact)"
        return StepFailure(text, x, unstable, iteration)

    if not asm.admissible(x):
        raise fail("the start inverts an element (det F <= 0)", 0)
    residuals: list[float] = []
    norm, multipliers, scale, comp, worst, merit, g = measure(x)
    start = x.copy()
    # whole steps: the problem's choice, or from the start once the line search stalled
    undamped, stalled = problem.contact_steps == "whole", None
    iteration, limit = 0, max_iterations
    while True:
        residuals.append(norm)
        if norm <= settings.residual_tolerance * scale + settings.absolute_tolerance_nN and (
            worst <= COMPLEMENTARITY_TOLERANCE_UM
        ):
            unstable = _unstable_directions(problem, contacts, x, C0, linear)
            if unstable:
                # the merit function finds saddle points as readily as minima: an
                # equilibrium that the contact's constraints do not make stable is no answer
                raise fail(
                    f"converged to an unstable equilibrium (the tangent has {unstable} direction(s) of negative "
                    "curvature along the active contact constraints)",
                    iteration,
                    unstable,
                )
            if undamped:
                moved = float(np.abs(x - start).max())
                if moved > UNDAMPED_MOVE_UM:
                    raise fail(
                        _stalled(stalled, "and ")
                        + f"whole steps from the start reached an equilibrium {moved:.3f} um away (another branch's)",
                        iteration,
                    )
            return NewtonStep(x, iteration, residuals, multipliers, 0)
        if iteration == limit:
            break
        actives = [active for active, _ in comp]
        K = asm.hessian(x, free)
        blocks, gaps = contacts.rows(x, actives)
        C = sp.vstack([C0] + blocks).tocsr()
        c_rhs = np.concatenate([np.zeros(C0.shape[0])] + [-gap for gap in gaps])
        try:
            dx_free, solved = linear.solve(K, -g[free], C, c_rhs)
        except RuntimeError as error:
            raise fail(f"singular Newton system ({error})", iteration) from None
        new = []
        offset = C0.shape[0]
        for c, active in zip(contacts.items, actives):
            lam = np.zeros_like(c.multipliers_kPa)
            lam[active] = -solved[offset : offset + active.sum()]
            offset += active.sum()
            new.append(lam)
        dx = np.zeros_like(x)
        dx[free] = dx_free
        old = [c.multipliers_kPa.copy() for c in contacts.items]
        alpha = 1.0
        while True:
            trial = x + alpha * dx
            if asm.admissible(trial):
                for c, lam0, lam1 in zip(contacts.items, old, new):
                    c.multipliers_kPa = lam0 + alpha * (lam1 - lam0)
                measured = measure(trial)
                if undamped or measured[5] <= (1.0 - ARMIJO * alpha) * merit:
                    break
            alpha *= 0.5
            if alpha < MIN_LINE_STEP:
                if not undamped and whole_steps_on_stall:
                    # the merit falls only along tiny steps (measured on the robustness box's
                    # cell 58: a soft tangent on the contact, whose whole steps push the
                    # neighbours of the active set into the master): whole steps from the
                    # start, which let the active set follow, as the plain semi-smooth
                    # Newton does (measured there: from the stalled iterate they do not
                    # converge in 40 iterations, from the start in 20)
                    undamped, stalled = True, (norm, worst)
                    for c, lam0 in zip(contacts.items, start_multipliers):
                        c.multipliers_kPa = lam0.copy()
                    limit = iteration + max_iterations  # a budget of their own
                    trial = start.copy()
                    measured = measure(trial)
                    break
                for c, lam0 in zip(contacts.items, old):
                    c.multipliers_kPa = lam0
                raise fail(f"line search failed (residual {norm:.3e} nN, complementarity {worst:.3e} um)", iteration)
        log.debug(
            "t = %.6g, iteration %d: residual %.3e nN, complementarity %.3e um, %s active, alpha %.3g",
            t, iteration, norm, worst, "+".join(str(int(a.sum())) for a in actives), alpha,
        )  # fmt: skip
        x = trial
        norm, multipliers, scale, comp, worst, merit, g = measured
        iteration += 1
    stall = "" if stalled is None else (
        f"; its line search stalled at residual {stalled[0]:.3e} nN, complementarity {stalled[1]:.3e} um, "
        "and whole steps from the start did not converge either"
    )  # fmt: skip
    raise fail(
        f"no convergence in {limit} iterations (residual {residuals[-1]:.3e} nN, "
        f"complementarity {worst:.3e} um){stall}",
        limit,
    )


def _stalled(stalled, joint: str) -> str:
    """The words for a stalled line search (residual, complementarity), if there was one."""
    if stalled is None:
        return ""
    return f"line search failed (residual {stalled[0]:.3e} nN, complementarity {stalled[1]:.3e} um), {joint}"


def _touching(contact, problem, x) -> np.ndarray:
    """The nodes that hold the state: loaded (lambda > 0), or closed without load (gbar at
    zero within COMPLEMENTARITY_TOLERANCE_UM, a weakly active constraint)."""
    u_slave, *u_master = problem.assembly.term_states(contact, x)
    closed = contact.mean_gap(u_slave, *u_master) <= COMPLEMENTARITY_TOLERANCE_UM
    return (contact.multipliers_kPa > 0) | closed


def _linear_constraints(problem: Problem) -> sp.csr_matrix:
    """The problem's linear constraints in its free dofs (no rows where it has none)."""
    return problem.constraint_matrix() if problem.constraints else sp.csr_matrix((0, len(problem.free_dofs)))


def unstable_directions(problem: Problem, x: np.ndarray, linear: SaddleSolver) -> int:
    """:func:`_unstable_directions` at ``x`` with the contacts' current multipliers."""
    return _unstable_directions(problem, _Contacts(problem), x, _linear_constraints(problem), linear)


def _unstable_directions(problem, contacts, x, C0, linear) -> int:
    """How many directions of negative curvature the tangent has on the null space of the
    linear constraints and the touching nodes' gaps at the converged x (0: a stable
    equilibrium; 0 too where LDL^T cannot tell, a zero pivot, which a converged Newton step
    has not met). A weakly active node counts as holding: the test is on the subspace
    that keeps every touching node closed (measured: with the loaded nodes alone, a cell
    of the robustness box whose augmented-Lagrangian minimum is stable was called unstable)."""
    K = problem.assembly.hessian(x, problem.free_dofs)
    blocks, _ = contacts.rows(x, [_touching(c, problem, x) for c in contacts.items])
    C = sp.vstack([C0] + blocks).tocsr()
    negative = linear.negative_pivots(K, C)
    return 0 if negative is None else max(0, negative - C.shape[0])


def refuse_energy_newton(problem: Problem) -> None:
    """Raise where an energy-based Newton solve meets an exact-multiplier contact."""
    if exact_contacts(problem):
        raise ParameterError(
            "contact.multipliers = 'active_set' is solved by nucdeform.mechanics.solver.solve (its corrector "
            "exact_newton); this energy-based Newton solve needs contact.multipliers = 'augmented'"
        )
