"""From a measured aspect ratio to the nuclear shell's modulus: a small sweep over E_s,
then the fit interpolated from its table (the README's tutorial, on a coarse mesh).

    python examples/fit_modulus.py [output_folder]
"""
import sys
import tempfile

from nucdeform import Parameters
from nucdeform.fitting import Observation, SweepTable, fit_modulus
from nucdeform.sweeps import parse_grid, run_sweep

out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="nucdeform-fit-")
base = Parameters().with_values({"mesh.size_um": 0.6})
summary = run_sweep(base, [parse_grid("nucleus.youngs_modulus_kPa=30:120:4")], out, workers=2, warm_start=True)
print(summary.line())
table = SweepTable(out, base.nucleus.poisson_ratio)
best, interval, message = fit_modulus(Observation(aspect_ratio=2.0, aspect_ratio_sd=0.2), table, table.bounds)
print(f"observed c/a = 2.0 +- 0.2: E_s = {best:.1f} kPa ({interval[0]:.1f}-{interval[1]:.1f} kPa) at nu_s = 0.3")
