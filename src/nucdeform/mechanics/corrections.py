"""What one corrector (a Newton solve at fixed load factor) returns or raises: shared by
the energy Newton of :mod:`.solver` and the active-set Newton of :mod:`.active_set`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StepFailure", "NewtonStep"]


class StepFailure(Exception):
    """A load step that did not converge (the step is cut and retried).

    ``x`` is Newton's last iterate, ``indefinite_iterations`` how many of its
    iterations met a tangent that is not positive definite along the Newton
    direction (the state was losing stability)."""

    def __init__(self, message: str, x: np.ndarray | None = None, indefinite_iterations: int = 0, iterations: int = 0):
        super().__init__(message)
        self.x = x
        self.indefinite_iterations = indefinite_iterations
        self.iterations = iterations


@dataclass
class NewtonStep:
    """A converged corrector: the state (um), its iterations and residuals (nN), and the
    linear constraints' multipliers (nN)."""

    x: np.ndarray
    iterations: int
    residuals: list[float]
    multipliers: np.ndarray
    indefinite_iterations: int = 0
