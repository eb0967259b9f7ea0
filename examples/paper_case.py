"""The paper's best-fit case (E_s = 60 kPa, nu_s = 0.3): the coupled full engulfment,
its quantities with units, and the paper's segregated method next to it.

    python examples/paper_case.py [mesh_size_um]
"""
import sys

from nucdeform import Parameters
from nucdeform.results import run_full_engulfment

size = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
params = Parameters().with_values({"mesh.size_um": size})
result = run_full_engulfment(params)
if not result.converged:
    sys.exit(f"not converged: {result.solve.message}")
q = result.quantities
print(f"a = {q['equatorial_semiaxis_um']:.3f} um, c = {q['polar_semiaxis_um']:.3f} um, c/a = {q['aspect_ratio']:.3f}")
print(f"actin thickness at contact {q['actin_thickness_at_contact_nm']:.1f} nm (paper: ~500 nm at 50 kPa)")
print(f"elastic energy {q['energy_total_fJ']:.2f} fJ; indirect force estimate {q['indirect_force_nN']:.2f} nN")
