"""The paper's best-fit case (E_s = 60 kPa, nu_s = 0.3): the coupled full engulfment,
its quantities with their units, its fields and a figure, written to a folder.

    python examples/paper_case.py [mesh_size_um] [output_folder]
"""

import sys

import matplotlib

matplotlib.use("Agg")  # a script draws to files

import nucdeform  # noqa: E402

size_um = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
out = sys.argv[2] if len(sys.argv) > 2 else "paper-case"
result = nucdeform.solve(mesh__size_um=size_um)
if not result.converged:
    sys.exit(f"not converged: {result.message}")
q = result.quantities
for name in ("equatorial_semiaxis_um", "polar_semiaxis_um", "aspect_ratio", "actin_thickness_at_contact_nm",
             "energy_total_fJ", "indirect_force_nN"):  # fmt: skip
    print(f"{nucdeform.QUANTITIES[name].label:38s} {q[name]:10.4g} {q.unit(name)}")
nucleus = result.fields("nucleus")
print(f"largest hoop stress in the shell {nucleus['stress_tt_kPa'].max():.1f} kPa")
result.save(out)
print(f"written: {out}/result.json, nucleus.vtu, actin.vtu, cross_section.png")
