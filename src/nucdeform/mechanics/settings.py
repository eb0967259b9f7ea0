"""The solver's settings: validated, with the reasons for their defaults.

Apart from :mod:`.solver` so that reading parameters needs no FElupe.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..validation import ParameterError, boolean, choice, count, in_range, positive, set_field

__all__ = ["SolverSettings", "LINEAR_SOLVERS", "ASSEMBLIES", "MULTIPLIER_METHODS"]

# the factorisations of the Newton systems (:class:`nucdeform.mechanics.linear.SaddleSolver`)
LINEAR_SOLVERS = ("ldl", "superlu")
# the bodies' assemblies (:class:`nucdeform.mechanics.bodies.ElasticBody`; listed here so
# that reading parameters needs no FElupe)
ASSEMBLIES = ("vectorised", "felupe")
# how a segment-to-segment contact's multipliers are found: by Uzawa updates of the penalty
# after the path, or as unknowns of Newton's method (:mod:`nucdeform.mechanics.active_set`)
MULTIPLIER_METHODS = ("augmented", "active_set")


@dataclass(frozen=True)
class SolverSettings:
    """Newton-Raphson with a line search on the energy, and load stepping.

    Convergence: the norm of the free residual (nN) below
    ``residual_tolerance`` times the norm of the bodies' internal forces, plus
    ``absolute_tolerance_nN``.

    Where the steps are cut below ``min_step_fraction`` (no nearby
    equilibrium: a limit point), the load moves on by ``relaxation_step`` and
    Newton's method relaxes the state for up to ``relaxation_iterations``
    iterations (0: stop there): a state that settles is a snap, recorded and
    passed; one that loses stability and does not settle is reported as an
    instability, with where it happened (:func:`nucdeform.mechanics.solver.relax_past_limit`).
    A state that settles on the same branch is a hard step; three in a row, with no
    ordinary step between, stop the path: there it is the Newton budget
    (``max_newton_iterations``) that fails, not the path.

    ``linear_solver``: the factorisation of the Newton systems, ``"ldl"`` (QDLDL's LDL^T,
    its analysis reused; SuperLU where it cannot pivot) or ``"superlu"`` (SuperLU's LU
    alone): the same solutions to round-off (:mod:`nucdeform.mechanics.linear`).
    ``assembly``: the bodies' residuals and tangents, ``"vectorised"`` (over the elements
    at once) or ``"felupe"`` (FElupe's SolidBody, the reference; the same integrals).
    ``state_cache``: each state's deformation gradient and contact projections kept for
    its energy, residual and tangent (true), or recomputed for each (false, the
    reference). Neither changes a result beyond round-off; both are there to check that.

    Examples
    --------
    >>> SolverSettings(min_step_fraction=0.5, max_step_fraction=0.25)
    Traceback (most recent call last):
    ...
    nucdeform.validation.ParameterError: solver.min_step_fraction = 0.5 must not exceed solver.max_step_fraction = 0.25
    """

    residual_tolerance: float = 1e-8
    absolute_tolerance_nN: float = 1e-9
    max_newton_iterations: int = 40
    initial_steps: int = 8
    min_step_fraction: float = 5e-3
    max_step_fraction: float = 0.25
    relaxation_iterations: int = 300
    relaxation_step: float = 1e-3
    linear_solver: str = "ldl"
    assembly: str = "vectorised"
    state_cache: bool = True

    def __post_init__(self) -> None:
        p = "solver."
        set_field(self, "linear_solver", choice(p + "linear_solver", self.linear_solver, LINEAR_SOLVERS))
        set_field(self, "assembly", choice(p + "assembly", self.assembly, ASSEMBLIES))
        set_field(self, "state_cache", boolean(p + "state_cache", self.state_cache))
        for name in ("residual_tolerance", "absolute_tolerance_nN"):
            set_field(self, name, positive(p + name, getattr(self, name)))
        for name in ("max_newton_iterations", "initial_steps"):
            set_field(self, name, count(p + name, getattr(self, name), 1))
        set_field(self, "relaxation_iterations", count(p + "relaxation_iterations", self.relaxation_iterations, 0))
        step = positive(p + "relaxation_step", self.relaxation_step)
        set_field(self, "relaxation_step", in_range(p + "relaxation_step", step, 0.0, 0.1))
        for name in ("min_step_fraction", "max_step_fraction"):
            value = positive(p + name, getattr(self, name))
            set_field(self, name, in_range(p + name, value, 0.0, 1.0))
        if self.min_step_fraction > self.max_step_fraction:
            raise ParameterError(
                f"solver.min_step_fraction = {self.min_step_fraction!r} must not exceed "
                f"solver.max_step_fraction = {self.max_step_fraction!r}"
            )
