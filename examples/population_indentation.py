"""A population pressed by a colloidal probe: the indentation surrogate, a synthetic
population of 50 cells with 5 % force noise, and the hierarchical fit on it (the docs'
"A population of cells" page, "Cells measured by an assay").

    python examples/population_indentation.py [surrogate_folder] [output_folder]

The surrogate (12 indentation curves at the default mesh and probe) takes about 3 minutes
on 1 core; an existing folder is reused (the sweep resumes).
"""

import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from nucdeform import fit_cells, surrogate
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.indentation import run_indentation
from nucdeform.orchestration.population import MODULUS, draw_population
from nucdeform.orchestration.population_quadrature import quadrature_posterior

out = Path(sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp(prefix="nucdeform-population-indentation-"))
out.mkdir(parents=True, exist_ok=True)
where = Path(sys.argv[1]) if len(sys.argv) > 1 else out / "surrogate"
built = surrogate({MODULUS: (10.0, 300.0, 8)}, where, validation_points=4, assay="indentation", workers=2)
fit = built.fits["max_force_nN"]
print(f"surrogate: {built.message}")

# the surrogate against a curve it never saw
direct = run_indentation(Parameters().with_values({MODULUS: 45.0}))
predicted = float(built.predict("max_force_nN", {MODULUS: 45.0}))
print(f"E_s = 45 kPa: max force {direct.summary['max_force_nN']:.5f} nN solved, {predicted:.5f} nN predicted "
      f"(held-out rms {fit.model_error:.2g} nN)")  # fmt: skip

# 50 cells, E_pop = 40 kPa, sigma_pop = 0.3, each force measured to 5 % of the median cell's
noise = 0.05 * float(built.predict("max_force_nN", {MODULUS: 40.0}))
data, truth = draw_population(built, 50, math.log(40.0), 0.3, noise, np.random.default_rng(7), output="max_force_nN")
cells = out / "forces.csv"
values, sds = data.extra["max_force_nN"]
cells.write_text("label,max_force_nN,max_force_sd_nN\n" + "".join(
    f"cell{i + 1},{v:.6f},{s:.6f}\n" for i, (v, s) in enumerate(zip(values, sds))))  # fmt: skip
population = fit_cells(cells, built)
population.save(out / "fit")
exact = quadrature_posterior(population.data, built)
e, s = population.population_modulus(), population.population_log_sd()
print(f"fit ({population.wall_time_s:.1f} s of sampling): {population.message}")
print(f"truth: E_pop 40 kPa, sigma_pop 0.3; the 50 cells' own: median {math.exp(np.median(truth)):.1f} kPa, "
      f"sd of ln E {np.std(truth):.3f}")  # fmt: skip
name = "log_population_modulus"
print(
    f"E_pop {e['median']:.1f} kPa ({e['lo90']:.1f}-{e['hi90']:.1f}); mean of ln E_pop: quadrature "
    f"{exact.mean(name):.4f}, NUTS {float(np.mean(population.samples[name])):.4f} (sd {exact.sd(name):.4f})"
)
print(f"sigma_pop {s['median']:.3f} ({s['lo90']:.3f}-{s['hi90']:.3f})")
print(f"written: {cells}, {out / 'fit'}")
