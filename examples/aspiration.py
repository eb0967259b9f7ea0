"""Micropipette aspiration: the paper's nucleus with each interior, what Theret's law
concludes from each curve, and the homogeneous sphere's approach to Theret's half-space
law as the sphere grows against the pipette (the docs' "Other assays" page).

    python examples/aspiration.py [mesh_size_um] [output_folder] [R/R_p list, default 5,10,20]

The default mesh (0.3 um) takes some minutes on 2 cores.
"""

import json
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from nucdeform.model.parameters import Parameters  # noqa: E402
from nucdeform.orchestration.aspiration import run_aspiration  # noqa: E402
from nucdeform.orchestration.theret_limit import POISSON_RATIO, homogeneous_sphere_values  # noqa: E402
from nucdeform.verification.halfspace import halfspace_aspiration, theret_wall_function  # noqa: E402
from nucdeform.verification.suite import theret_slope  # noqa: E402

size_um = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
out = Path(sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="nucdeform-aspiration-"))
out.mkdir(parents=True, exist_ok=True)
# the pole elements 40 nm: a fluid interior couples every node of the cavity densely, so its
# tangent grows as the square of the refined meridian
mesh = {"mesh.size_um": size_um, "mesh.pole_size_um": 0.04}
INTERIORS = {
    "empty (the paper's)": {"nucleus.interior": "empty"},
    "fluid, incompressible": {"nucleus.interior": "fluid"},
    "solid core, E_core = 0.5 kPa": {"nucleus.interior": "solid", "nucleus.core_youngs_modulus_kPa": 0.5},
}
record = {"mesh_size_um": size_um, "interiors": [], "theret_limit": []}
fig, ax = plt.subplots(figsize=(5.5, 4))
for label, interior in INTERIORS.items():
    parameters = Parameters().with_values({**mesh, **interior, "pipette.max_pressure_kPa": 5.0, "pipette.points": 20})
    curve = run_aspiration(parameters)
    if not curve.converged:
        raise SystemExit(f"{label}: {curve.message}")
    q = curve.quantities
    E_s = parameters.nucleus.youngs_modulus_kPa
    print(f"{label:30s} Theret modulus {q.theret_modulus_kPa:7.4g} kPa ({q.theret_modulus_kPa / E_s:.3g} x E_s)  "
          f"largest length {q.max_aspirated_length_um:.3g} um  work vs energy {q.work_energy_error:+.1e}  "
          f"{curve.wall_time_s:.0f} s  {curve.message[:60]}")  # fmt: skip
    record["interiors"].append({"interior": label, "completed": curve.completed, "message": curve.message,
                                "youngs_modulus_kPa": E_s, **curve.summary, "wall_time_s": curve.wall_time_s,
                                "newton_iterations": curve.newton_iterations,
                                "resting_length_um": curve.resting_length_um, "curve": curve.rows()})  # fmt: skip
    ax.plot(curve.column("pressure_kPa"), curve.column("aspirated_length_um"), "o-", ms=3, label=label)
ax.set_xlabel("suction (kPa)")
ax.set_ylabel("aspirated length (um)")
ax.set_title(f"the paper's nucleus (E_s = 60 kPa), R_p = 1 um (mesh {size_um:g} um)", fontsize=8)
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "aspiration_curves.png", dpi=150)

# a homogeneous, nearly incompressible sphere (R = 2.8 um) against ever narrower pipettes (wall
# R_p / 2, lip R_p / 10), against the linear half-space sucked into the same pipette with the
# sphere's gap r^2 / 2R (a boundary integral, no finite elements: nucdeform.verification.halfspace)
# and against Theret's law, whose Phi that reference also gives for a sharp wall. The shell is
# 3 R_p thick with 24 elements through it (R_p / 8 each: with R_p / 2 the FE sat 5-12 % stiff,
# the tongue's field reaching a few R_p deep), over a tied core; pole elements R_p / 25.
# R / R_p = 40 and 80 take 1-2 minutes each here: give them as a third argument ("5,10,20,40,80");
# `nucdeform verify --case theret_limit` runs them with the sharp lip R_p / 50
nu = POISSON_RATIO
sharp_phi = theret_wall_function(0.5)
theret = theret_slope(nu)
record["sharp_wall_function"] = sharp_phi
print(f"Phi of a sharp wall R_p / 2 on the half-space: {sharp_phi:.4f} (Theret et al.: 2.0-2.1)")
print(f"{'R/R_p':>6s} {'dP/E':>6s} {'L/R_p FE':>9s} {'half-space':>10s} {'FE / ref':>8s} {'slope/Theret':>12s}")
pressures = [0.01, 0.02, 0.03, 0.04, 0.05]
ratios = [int(r) for r in sys.argv[3].split(",")] if len(sys.argv) > 3 else [5, 10, 20]
for ratio in ratios:
    bore = 2.8 / ratio
    values = {**mesh, **homogeneous_sphere_values(ratio, lip_over_bore=0.1, pressures=pressures)}
    curve = run_aspiration(Parameters().with_values(values))
    if not curve.completed:
        raise SystemExit(f"R/R_p = {ratio}: {curve.message}")
    length = (curve.column("aspirated_length_um") - curve.resting_length_um) / bore
    reference = halfspace_aspiration(curve.column("pressure_kPa"), 0.5, 0.1, ratio, nu).length_over_bore
    slope = np.diff(np.concatenate([[0.0], length])) / np.diff(np.concatenate([[0.0], curve.column("pressure_kPa")]))
    for p, fe, ref, s in zip(curve.column("pressure_kPa"), length, reference, slope):
        print(f"{ratio:6d} {p:6.3f} {fe:9.5f} {ref:10.5f} {fe / ref:8.4f} {s / theret:12.3f}")
    record["theret_limit"].append({"radius_over_bore": ratio,
                                   "pressure_over_modulus": list(curve.column("pressure_kPa")),
                                   "length_over_bore": list(length), "halfspace_length_over_bore": list(reference),
                                   "step_slope_over_theret": list(slope / theret), "theret_slope": theret,
                                   "dofs": curve.model.assembly.ndof, "wall_time_s": curve.wall_time_s})  # fmt: skip
(out / "aspiration.json").write_text(json.dumps(record, indent=1) + "\n")
print(f"written: {out / 'aspiration.json'}, {out / 'aspiration_curves.png'}")
