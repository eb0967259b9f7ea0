"""Benchmark: one point of the paper's segregated method (the nucleus squeezed inside a
rigid ellipse, the tube expanded by one, the ellipse chosen where their forces balance)
with the contact's projections kept per state and recomputed for every energy,
gradient and tangent (the setting ``solver.state_cache``, true or false: the rigid
ellipse's projections were not kept before session 7), side by side in one
process. Prints one JSON line per variant: wall time (median), the ellipse's
projections and the quantities (which must agree).

    python benchmarks/segregated_speed.py [--set name=value ...] [--repeat 3]
"""

import argparse
import json

from solver_speed import counted, median_wall  # benchmarks/ is on the path when run as a script

from nucdeform.mechanics import contact
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_segregated

# the segregated case of the tests: E_s 50 kPa, nu_s 0.1 (the paper's Fig 4), mesh 0.6 um
CASE = {"method": "segregated", "mesh.size_um": 0.6, "nucleus.youngs_modulus_kPa": 50, "nucleus.poisson_ratio": 0.1,
        "segregated.equatorial_semiaxis_min_um": 1.5, "segregated.equatorial_semiaxis_max_um": 2.1,
        "segregated.grid_points": 4, "segregated.equatorial_semiaxis_tolerance_um": 0.01}  # fmt: skip


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    params = Parameters().with_values({**CASE, **dict(item.split("=", 1) for item in args.set)})
    # the ellipse's projections, counted by solver_speed's wrapper (a method wraps the same way)
    calls, _ = counted(contact.RigidEllipse, "project")
    for label, kept in (("F and projections recomputed (before)", False), ("F and projections kept (now)", True)):
        variant = params.with_values({"solver.state_cache": kept})
        wall, result = median_wall(lambda v=variant: run_segregated(v), args.repeat, (calls,))
        q = result.quantities
        print(json.dumps({"benchmark": "segregated_speed", "variant": label, "converged": result.converged,
                          "wall_s": round(wall, 2), "repeat": args.repeat,
                          "ellipse_projections": calls[0], "aspect_ratio": q.get("aspect_ratio"),
                          "energy_total_fJ": q.get("energy_total_fJ")}))  # fmt: skip


if __name__ == "__main__":
    main()
