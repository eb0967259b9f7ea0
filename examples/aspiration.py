"""Micropipette aspiration: the paper's nucleus with each interior, what Theret's law
concludes from each curve, and the homogeneous sphere's approach to Theret's half-space
law as the sphere grows against the pipette (the docs' "Other assays" page).

    python examples/aspiration.py [mesh_size_um] [output_folder]

The default mesh (0.3 um) takes some minutes on 2 cores.
"""

import json
import math
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from nucdeform.model.parameters import Parameters  # noqa: E402
from nucdeform.orchestration.aspiration import run_aspiration  # noqa: E402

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

# a homogeneous, nearly incompressible sphere (R = 2.8 um) against ever narrower pipettes:
# the initial slope d(L/R_p)/d(dP/E) against Theret's 3 Phi / (2 pi), Phi = 2.1, corrected for
# nu: the half-space's compliance is proportional to 1 - nu^2 (3 Phi / (2 pi) at nu = 1/2)
nu = 0.49
theret = 3 * 2.1 / (2 * math.pi) * (1 - nu**2) / 0.75
print(f"{'R/R_p':>6s} {'dP/E':>8s} {'L/R_p':>8s} {'slope':>8s} {'Theret':>8s} {'ratio':>7s}")
for ratio in (5, 10, 20, 40):
    bore = 2.8 / ratio
    values = {**mesh, "nucleus.youngs_modulus_kPa": 1.0, "nucleus.poisson_ratio": nu, "nucleus.interior": "solid",
              "nucleus.core_youngs_modulus_kPa": 1.0, "nucleus.core_poisson_ratio": nu,
              "pipette.inner_radius_um": bore, "pipette.wall_um": 0.5 * bore, "pipette.lip_radius_um": 0.1 * bore,
              "mesh.pole_size_um": bore / 25, "pipette.max_pressure_kPa": 0.01, "pipette.points": 2}  # fmt: skip
    curve = run_aspiration(Parameters().with_values(values))
    if not curve.completed:
        raise SystemExit(f"R/R_p = {ratio}: {curve.message}")
    first = curve.points[0]
    length = (first.values["aspirated_length_um"] - curve.resting_length_um) / bore
    slope = length / first.load
    print(f"{ratio:6d} {first.load:8.4f} {length:8.4f} {slope:8.4f} {theret:8.4f} {slope / theret:7.3f}")
    record["theret_limit"].append({"radius_over_bore": ratio, "pressure_over_modulus": first.load,
                                   "length_over_bore": length, "slope": slope, "theret_slope": theret,
                                   "dofs": curve.model.assembly.ndof, "wall_time_s": curve.wall_time_s})  # fmt: skip
(out / "aspiration.json").write_text(json.dumps(record, indent=1) + "\n")
print(f"written: {out / 'aspiration.json'}, {out / 'aspiration_curves.png'}")
