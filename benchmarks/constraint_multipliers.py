"""Benchmark: the constraints' multipliers in Newton's method, by the normal equations of
their sparse rows (:class:`nucdeform.mechanics.linear.ConstraintProjector`, the solver's
own) against a dense least squares of C^T at every iteration (the solver before it), side
by side in one process on a cored nucleus indented by a plate (its core's ties are
constraints). Prints JSON lines: wall time, Newton iterations and the curve's largest
force (which must agree).

    python benchmarks/constraint_multipliers.py [--set name=value ...]
"""

import argparse
import json
import time

import numpy as np

from nucdeform.mechanics import linear
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.indentation import run_indentation

CELL = {"mesh.size_um": 0.6, "nucleus.interior": "solid", "nucleus.core_youngs_modulus_kPa": 0.5,
        "indenter.points": 4, "indenter.max_depth_um": 0.4}  # fmt: skip


def dense_least_squares(self, g):
    """The multipliers as the solver found them before: an SVD least squares of dense C^T."""
    if self._dense is None:
        self._dense = self.CT.toarray()
    return np.linalg.lstsq(self._dense, g, rcond=None)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    settings = {**CELL, **dict(item.split("=", 1) for item in args.set)}
    normal_equations = linear.ConstraintProjector.multipliers
    for method, multipliers in (("normal_equations", normal_equations), ("dense_least_squares", dense_least_squares)):
        linear.ConstraintProjector.multipliers = multipliers
        start = time.perf_counter()
        curve = run_indentation(Parameters().with_values(settings))
        wall = time.perf_counter() - start
        record = {"benchmark": "constraint_multipliers", "method": method, "wall_time_s": round(wall, 2),
                  "newton_iterations": curve.newton_iterations, "max_force_nN": curve.summary["max_force_nN"],
                  "dofs": curve.model.assembly.ndof}  # fmt: skip
        print(json.dumps(record))
    linear.ConstraintProjector.multipliers = normal_equations


if __name__ == "__main__":
    main()
