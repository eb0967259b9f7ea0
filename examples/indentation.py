"""The paper's nucleus indented by a colloidal probe, with each interior, and what a Hertz
analysis of each curve would conclude; and the Hertz limit of a homogeneous sphere (the
docs' "Indentation" page).

    python examples/indentation.py [mesh_size_um] [output_folder] [points]

The default mesh (0.3 um) and 25 points per curve take a few minutes on 2 cores; a
coarser mesh and fewer points (the tests use 0.6 um and 8) well under one.
"""

import json
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from nucdeform.model.parameters import Parameters  # noqa: E402
from nucdeform.model.standard import hertz_force_nN  # noqa: E402
from nucdeform.orchestration.indentation import run_indentation  # noqa: E402

size_um = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
out = Path(sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="nucdeform-indentation-"))
out.mkdir(parents=True, exist_ok=True)
points = int(sys.argv[3]) if len(sys.argv) > 3 else 25
mesh = {"mesh.size_um": size_um}
INTERIORS = {
    "empty (the paper's)": {"nucleus.interior": "empty"},
    "fluid, incompressible": {"nucleus.interior": "fluid"},
    "solid core, E_core = 0.5 kPa": {"nucleus.interior": "solid", "nucleus.core_youngs_modulus_kPa": 0.5},
}

record = {"mesh_size_um": size_um, "interiors": [], "hertz_limit": []}
fig, ax = plt.subplots(figsize=(5.5, 4))
for label, interior in INTERIORS.items():
    parameters = Parameters().with_values({**mesh, **interior, "indenter.points": points})
    curve = run_indentation(parameters)
    if not curve.converged:
        raise SystemExit(f"{label}: {curve.message}")
    q = curve.quantities
    E_s = parameters.nucleus.youngs_modulus_kPa
    print(f"{label:30s} max force {q.max_force_nN:8.4g} nN   Hertz modulus {q.hertz_modulus_kPa:8.4g} kPa "
          f"({q.hertz_modulus_kPa / E_s:.3g} x E_s)   work vs energy {q.work_energy_error:+.1e}   "
          f"{curve.wall_time_s:.0f} s")  # fmt: skip
    record["interiors"].append({"interior": label, "completed": curve.completed, "message": curve.message,
                                "youngs_modulus_kPa": E_s, **curve.summary, "wall_time_s": curve.wall_time_s,
                                "newton_iterations": curve.newton_iterations, "snaps": len(curve.snaps),
                                "curve": curve.rows()})  # fmt: skip
    ax.plot(curve.column("depth_um"), curve.column("force_nN"), "o-", ms=3, label=label)
ax.set_xlabel("depth (um)")
ax.set_ylabel("force on the probe (nN)")
ax.set_yscale("log")
ax.set_title(f"the paper's nucleus (E_s = 60 kPa) under a 2.5 um probe (mesh {size_um:g} um)", fontsize=8)
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "indentation_curves.png", dpi=150)

# the homogeneous sphere (shell and core of one law) against Hertz, as the contact grows
homogeneous = {**mesh, "nucleus.youngs_modulus_kPa": 1.0, "nucleus.interior": "solid",
               "nucleus.core_youngs_modulus_kPa": 1.0, "nucleus.core_poisson_ratio": 0.3,
               "indenter.max_depth_um": 0.2, "indenter.points": min(points, 10)}  # fmt: skip
parameters = Parameters().with_values(homogeneous)
curve = run_indentation(parameters)
radius = parameters.nucleus.outer_radius_um
print(f"{'depth (um)':>10s} {'a/R':>7s} {'F (nN)':>10s} {'Hertz (nN)':>10s} {'F/Hertz - 1':>12s}")
for point in curve.points:
    depth, force = point.values["depth_um"], point.values["force_nN"]
    hertz = float(hertz_force_nN(depth, 1.0, 0.3, radius, parameters.indenter.radius_um))
    ratio = point.values["contact_radius_top_um"] / radius
    print(f"{depth:10.3f} {ratio:7.4f} {force:10.4g} {hertz:10.4g} {force / hertz - 1:+12.4f}")
    record["hertz_limit"].append({"depth_um": depth, "contact_radius_over_radius": ratio, "force_nN": force,
                                  "hertz_force_nN": hertz})  # fmt: skip
(out / "indentation.json").write_text(json.dumps(record, indent=1) + "\n")
print(f"written: {out / 'indentation.json'}, {out / 'indentation_curves.png'}")
