"""From a measured aspect ratio to the nuclear shell's modulus: a small sweep over E_s,
then the fit interpolated from its table (the tutorial's steps, on a coarse mesh).

    python examples/fit_modulus.py [output_folder]
"""

import json
import sys
import tempfile

import nucdeform

out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="nucdeform-fit-")
moduli_kPa = [30.0, 60.0, 90.0, 120.0]
summary = nucdeform.sweep({"nucleus.youngs_modulus_kPa": moduli_kPa}, out, mesh__size_um=0.6, workers=2)
print(summary.line())
fitted = nucdeform.fit(2.0, 0.2, from_sweep=out)
low, high = fitted.interval_kPa
print(f"observed c/a = 2.0 +- 0.2: E_s = {fitted.youngs_modulus_kPa:.1f} kPa ({low:.1f}-{high:.1f} kPa) at nu_s = 0.3")
with open(f"{out}/fit.json", "w") as handle:
    json.dump({"youngs_modulus_kPa": fitted.youngs_modulus_kPa, "interval_kPa": [low, high]}, handle)
