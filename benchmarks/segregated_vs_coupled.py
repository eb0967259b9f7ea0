"""Benchmark: the paper's segregated method against the exact coupled solve, on the
same mesh, for E_s = 25, 50, 60, 100, 150 kPa at nu_s = 0.3 and 50 kPa at nu_s = 0.1.
Prints one JSON line per (method, E_s, nu_s), the cost of each, and the movement of
the segregated answer under the alternative coincidence rule (contact_force).
Writes the paper's Fig S6 (energy curves at nu_s = 0.1) if --figure is given.

    python benchmarks/segregated_vs_coupled.py [--set name=value ...] [--figure PATH]
"""

import argparse
import json
import time

from nucdeform.model.parameters import Parameters
from nucdeform.model.segregated import SegregatedModel
from nucdeform.orchestration.engulfment import run_full_engulfment, run_segregated

CASES = {0.3: (25.0, 50.0, 60.0, 100.0, 150.0), 0.1: (50.0,)}
KEYS = (
    "equatorial_semiaxis_um",
    "polar_semiaxis_um",
    "aspect_ratio",
    "actin_thickness_at_contact_nm",
    "energy_nucleus_fJ",
    "energy_actin_fJ",
    "energy_total_fJ",
)
SEGREGATED_KEYS = (
    "contact_ellipsoid_equatorial_semiaxis_um",
    "contact_ellipsoid_polar_semiaxis_um",
    "contact_ellipsoid_aspect_ratio",
)


def emit(row):
    print(json.dumps(row), flush=True)
    return row


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--figure", help="write the energy curves at nu_s = 0.1 (Fig S6) to this PNG")
    args = parser.parse_args()
    overrides = dict(s.split("=", 1) for s in args.set)
    totals = {"coupled": 0.0, "segregated": 0.0}
    for nu, moduli in CASES.items():
        model = None
        for E in moduli:
            params = Parameters().with_values(
                {**overrides, "nucleus.youngs_modulus_kPa": E, "nucleus.poisson_ratio": nu}
            )
            start = time.perf_counter()
            coupled = run_full_engulfment(params)
            wall = time.perf_counter() - start
            totals["coupled"] += wall
            emit(
                {
                    "benchmark": "segregated_vs_coupled",
                    "method": "coupled",
                    "E_s_kPa": E,
                    "nu_s": nu,
                    "converged": coupled.converged,
                    "wall_time_s": round(wall, 2),
                    "newton_iterations": coupled.solve.total_newton_iterations,
                    **{k: coupled.quantities.get(k) for k in KEYS},
                }
            )
            if model is None:
                model = SegregatedModel(params)  # one model per nu_s: the shell's solves scale with E_s
            start = time.perf_counter()
            seg = run_segregated(params, model=model)
            wall = time.perf_counter() - start
            totals["segregated"] += wall
            emit(
                {
                    "benchmark": "segregated_vs_coupled",
                    "method": "segregated",
                    "E_s_kPa": E,
                    "nu_s": nu,
                    "converged": seg.converged,
                    "message": seg.equilibrium.message,
                    "wall_time_s": round(wall, 2),
                    "subproblem_solves": seg.equilibrium.subproblem_solves,
                    "curve_points": len(seg.equilibrium.curve),
                    **{k: seg.quantities.get(k) for k in KEYS + SEGREGATED_KEYS},
                }
            )
    emit(
        {
            "benchmark": "segregated_vs_coupled_cost",
            "coupled_wall_time_s": round(totals["coupled"], 1),
            "segregated_wall_time_s": round(totals["segregated"], 1),
            "wall_time_ratio_segregated_over_coupled": round(totals["segregated"] / totals["coupled"], 1),
        }
    )
    # the alternative definition of "coincide": equal total contact forces
    for E, nu in ((50.0, 0.1), (60.0, 0.3)):
        base = {**overrides, "nucleus.youngs_modulus_kPa": E, "nucleus.poisson_ratio": nu}
        rows = {}
        for rule in ("contact_extent", "contact_force"):
            result = run_segregated(Parameters().with_values({**base, "segregated.coincidence": rule}))
            rows[rule] = result.quantities
        emit(
            {
                "benchmark": "segregated_coincidence_rule",
                "E_s_kPa": E,
                "nu_s": nu,
                **{
                    f"{k}_{rule}": rows[rule].get(k)
                    for rule in rows
                    for k in (
                        "contact_ellipsoid_equatorial_semiaxis_um",
                        "contact_ellipsoid_polar_semiaxis_um",
                        "aspect_ratio",
                        "actin_thickness_at_contact_nm",
                        "energy_total_fJ",
                    )
                },
            }
        )
    if args.figure:
        from nucdeform.io.figures import energy_curves_figure, save_figure

        params = Parameters().with_values(
            {**overrides, "nucleus.youngs_modulus_kPa": 50.0, "nucleus.poisson_ratio": 0.1}
        )
        model = SegregatedModel(params)
        curves, minima = {}, {}
        for E in (25.0, 50.0, 100.0, 150.0):
            eq = model.equilibrium(E)
            curves[E] = eq.curve
            if eq.converged:
                minima[E] = eq.point.equatorial_semiaxis_um
            emit(
                {
                    "benchmark": "fig_s6",
                    "E_s_kPa": E,
                    "nu_s": 0.1,
                    "converged": eq.converged,
                    "equatorial_semiaxis_um": minima.get(E),
                    "message": eq.message,
                }
            )
        figure = energy_curves_figure(curves, title="segregated method, nu_s = 0.1 (the paper's Fig S6)", minima=minima)
        save_figure(figure, args.figure)


if __name__ == "__main__":
    main()
