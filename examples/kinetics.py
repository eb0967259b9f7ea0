"""How long engulfment takes, and the filament density it needs: the force-velocity laws
along computed push-in paths (the README's "The time course of engulfment").

    python examples/kinetics.py [mesh_size_um] [output_folder]

Push-in paths at seven E_s (a resumable sweep, ~15 min on 2 cores at the default
0.3 um mesh), then for the best fit (E_s = 55 kPa): the time to engulf for
v0 = 0.05, 0.1, 0.3 um/s under both laws, with the paper's rho_a = 0.0012 nm^-2 and
with the density the computed f_max requires at 1 pN per filament; and the minimal
density for engulfment within 300 s against E_s.
"""

import json
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import nucdeform
from nucdeform.io.figures import kinetics_figure, save_figure
from nucdeform.kinetics import ForceVelocity, minimal_filament_density, trajectory
from nucdeform.model.parameters import KineticsSettings
from nucdeform.orchestration.kinetics import profile_from_folder

size_um = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
out = Path(sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="nucdeform-kinetics-"))
moduli_kPa = [25, 40, 55, 60, 80, 100, 150]
best_fit_kPa = 55
velocities = [0.05, 0.1, 0.3]
paper_density = 0.0012

summary = nucdeform.sweep({"nucleus.youngs_modulus_kPa": moduli_kPa}, out / "paths", follow_path=True, workers=2,
                          path__direction="push_in", mesh__size_um=size_um)  # fmt: skip
print(summary.line(), flush=True)
profiles, partial = {}, {}
for row in summary.rows:
    E = float(row["nucleus.youngs_modulus_kPa"])
    folder = out / "paths" / "points" / row["key"] / "path"
    if row["status"] != "converged":
        print(f"E_s = {E:g} kPa: no full engulfment ({row['reason']})")
        continue
    if row.get("path_completed") in (True, "True"):
        profiles[E] = profile_from_folder(folder)[0]
    else:
        # the push-in path stopped (where the shell's rear snaps in, on stiff shells): the
        # part before holds f_max; it gives a lower bound of the time, and of the density
        partial[E] = profile_from_folder(folder)[0]
        print(f"E_s = {E:g} kPa: the push-in path stopped: {str(row.get('path_stop_reason'))[:120]}...")
# every push-in path starts at the same place and travels the same distance: its end is theirs
end_um = max(float(p.position_um[-1]) for p in profiles.values())

shape = profiles[best_fit_kPa]
base = shape.base_area_um2
f_max = float(shape.force_nN.max())
required = 1e3 * f_max / 1.0 / (base * 1e6)  # f_max / (1 pN) filaments over the base ring
times = []
for law in ("ratchet", "linear"):
    for density, which in ((paper_density, "paper's"), (required, "f_max / 1 pN")):
        for v0 in velocities:
            settings = KineticsSettings(law=law, free_velocity_um_per_s=v0, filament_density_per_nm2=density)
            course = trajectory(shape, ForceVelocity.from_settings(settings, base))
            times.append({"law": law, "density_per_nm2": density, "density": which, "free_velocity_um_per_s": v0,
                          "time_to_full_engulfment_s": course.time_to_full_engulfment_s,
                          "stall_position_um": course.stall_position_um})  # fmt: skip
            if law == "ratchet" and v0 == 0.1 and which == "paper's":
                save_figure(kinetics_figure(course), out / "kinetics_E55.png")
minimal, bounds = {}, {}
for law in ("ratchet", "linear"):
    for v0 in velocities:
        settings = KineticsSettings(law=law, free_velocity_um_per_s=v0)
        label = f"{law}, v0 = {v0:g} um/s"
        minimal[label] = {E: minimal_filament_density(p, settings, 300.0) for E, p in profiles.items()}
        # an incomplete path: the rest at v0 at best (load >= 0 there), so the density found
        # for the time left is a lower bound of the minimal one
        bounds[label] = {}
        for E, p in partial.items():
            left = 300.0 - (end_um - float(p.position_um[-1])) / v0
            bounds[label][E] = minimal_filament_density(p, settings, left) if left > 0 else None
fig, ax = plt.subplots(figsize=(8.5, 4.4))
for label, curve in minimal.items():
    E = sorted(e for e, d in curve.items() if d is not None)
    ax.plot(E, [curve[e] for e in E], "o-" if label.startswith("ratchet") else "s--", ms=3, label=label)
for index, curve in enumerate(bounds.values()):
    E = sorted(e for e, d in curve.items() if d is not None)
    ax.plot(E, [curve[e] for e in E], "^", color=f"C{index}", ms=5, mfc="none")
every = {**profiles, **partial}
ax.plot(sorted(every), [1e3 * float(every[E].force_nN.max()) / (base * 1e6) for E in sorted(every)], "k:",
        label="f_max / (1 pN) per base area")  # fmt: skip
ax.axhline(paper_density, color="0.5", lw=0.8, label="the paper's 0.0012 nm^-2")
ax.set_yscale("log")
ax.set_xlabel("E_s (kPa)")
ax.set_ylabel("minimal density, engulfed in 300 s (nm^-2)")
ax.legend(fontsize=6, title="open triangles: lower bounds\n(push-in path incomplete)", title_fontsize=6,
          loc="center left", bbox_to_anchor=(1.01, 0.5))  # fmt: skip
fig.tight_layout()
save_figure(fig, out / "minimal_density_vs_E.png")
record = {
    "mesh_size_um": size_um,
    "best_fit_kPa": best_fit_kPa,
    "f_max_nN": {E: float(p.force_nN.max()) for E, p in profiles.items()},
    "required_density_per_nm2": required,
    "times": times,
    "minimal_density_per_nm2": minimal,
    "minimal_density_lower_bound_per_nm2": bounds,
    "incomplete_paths_stop_um": {E: float(p.position_um[-1]) for E, p in partial.items()},
    "path_end_um": end_um,
}
(out / "kinetics.json").write_text(json.dumps(record, indent=2) + "\n")
print(json.dumps(record, indent=1))
print(f"written: {out / 'kinetics.json'}, {out / 'minimal_density_vs_E.png'}, {out / 'kinetics_E55.png'}")
