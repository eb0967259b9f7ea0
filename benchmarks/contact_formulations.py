"""Benchmark: the contact's formulations side by side in one process, node-to-segment
(the tube's nodes against the nucleus's spline, two passes) and segment-to-segment
(mortar: each tube node's weighted gap, integrated over the tube's edges, one pass), the
latter with its multipliers by Uzawa updates or exact (a primal-dual active set).
Prints JSON lines: for the paper's case, the solve's wall time (median), Newton
iterations and augmentations, the quantities, and each quantity's mesh error (the
relative change when the mesh is halved); with ``--path``, the default engulfment
path's f_max and the ripple of its force (the step-to-step second difference
|f_i - (f_(i-1) + f_(i+1)) / 2| away from the snaps).

    python benchmarks/contact_formulations.py [--repeat 3] [--path] [--set name=value ...]
"""

import argparse
import json
import statistics
import time

import numpy as np

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import discretisation_error, refined_parameters, run_full_engulfment
from nucdeform.orchestration.path import run_engulfment_path

FORMULATIONS = {
    "node_to_segment": {"contact.formulation": "node_to_segment"},
    "segment_to_segment": {"contact.formulation": "segment_to_segment"},
    # the same contact with exact multipliers, found inside Newton (mechanics.active_set)
    "segment_to_segment_active_set": {"contact.formulation": "segment_to_segment", "contact.multipliers": "active_set"},
    # and against the nucleus's surface as a C2 B-spline (contact.master_spline)
    "segment_to_segment_active_set_b_spline": {
        "contact.formulation": "segment_to_segment",
        "contact.multipliers": "active_set",
        "contact.master_spline": "b_spline",
    },
}
SHOWN = ("aspect_ratio", "actin_thickness_at_contact_nm", "energy_total_fJ", "indirect_force_nN",
         "max_contact_pressure_kPa", "max_penetration_nm")  # fmt: skip


def ripple(path) -> dict:
    """The force's step-to-step second difference away from the snaps (0.6 um either side)."""
    z = np.array([p.z_nuc_um for p in path.points])
    f = np.array([p.direct_force_nN for p in path.points])
    second = np.abs(f[1:-1] - 0.5 * (f[:-2] + f[2:]))
    spans = [(min(s["z_before_um"], s["z_after_um"]), max(s["z_before_um"], s["z_after_um"])) for s in path.snaps]
    near = np.array([any(a - 0.6 <= v <= b + 0.6 for a, b in spans) for v in z[1:-1]], dtype=bool)
    away = second[~near]
    return {"ripple_max_nN": float(away.max()), "ripple_median_nN": float(np.median(away))}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--path", action="store_true", help="also the default engulfment path (minutes)")
    args = parser.parse_args()
    base = Parameters().with_values(dict(item.split("=", 1) for item in args.set))
    run_full_engulfment(base.with_values({"mesh.size_um": 0.6}))  # imports and caches warm
    for name, setting in FORMULATIONS.items():
        params = base.with_values(setting)
        walls = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            result = run_full_engulfment(params)
            walls.append(time.perf_counter() - start)
        fine = run_full_engulfment(refined_parameters(params))
        q = result.quantities
        error = discretisation_error(dict(q), dict(fine.quantities)) if fine.converged else {}
        print(json.dumps({"benchmark": "contact_formulations", "formulation": name, "converged": result.converged,
                          "solve_s": round(statistics.median(walls), 3), "repeat": args.repeat,
                          "newton_iterations": result.solve.total_newton_iterations,
                          "augmentations": result.solve.augmentations, "dofs": result.solve.dofs,
                          **{k: q.get(k) for k in SHOWN},
                          **{f"mesh_error_{k}": error.get(k) for k in SHOWN if k != "max_penetration_nm"}}),
              flush=True)  # fmt: skip
        if args.path:
            start = time.perf_counter()
            path = run_engulfment_path(params)
            print(json.dumps({"benchmark": "contact_formulations_path", "formulation": name,
                              "completed": path.completed, "wall_s": round(time.perf_counter() - start, 1),
                              "positions": len(path.points), "newton_iterations": path.newton_iterations,
                              "f_max_nN": path.summary.get("f_max_nN"),
                              "z_at_f_max_um": path.summary.get("z_at_f_max_um"),
                              "snaps_z_um": [[s["z_before_um"], s["z_after_um"]] for s in path.snaps],
                              **ripple(path)}), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
