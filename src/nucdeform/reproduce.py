"""Regenerating the paper's figures from the model (``nucdeform reproduce``).

Made here: Fig 4 (the fully engulfed shapes for E_s = 25, 60, 100, 150 kPa
at nu_s = 0.3, coloured by the strain-energy density, semiaxes below each),
Fig 5 (a, c and c/a against E_s for several nu_s, with the observed 2:1
line; from a sweep), Fig S6 (the segregated method's energy curves at
nu_s = 0.1), and ``report.md`` with the headline numbers of both methods next
to the paper's. Not made yet: Fig S7 and S8 and the revolved 3D view; the
force along the engulfment path stops at a limit point (see
:mod:`nucdeform.path`), so f_max is reported as not computed and the paper's
indirect estimate is given instead.

``quick`` uses a coarse mesh (0.6 um) and fewer points, for a check in a few
minutes; the full run uses the default mesh.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from .parameters import Parameters

__all__ = ["reproduce"]

log = logging.getLogger(__name__)

PAPER = {
    "best-fit E_s (c/a = 2, nu_s = 0.3)": "~60 kPa",
    "c/a at E_s = 60 kPa, nu_s = 0.3": "~2",
    "actin thickness at contact, E_s = 50 kPa": "~500 nm",
    "actin thickness at contact, E_s = 150 kPa": "~400 nm",
    "indirect force estimate, E_s = 60 kPa": "~7.6 nN (their f_max estimate)",
    "filament density from that force": "~0.0012 nm^-2",
    "2D modulus of the shell, E_s h": "~6 mN/m",
    "a at E_s = 50 kPa, nu_s = 0.1 (segregated)": "1.72 um",
}


def reproduce(directory: str | Path, quick: bool = False, workers: int | None = None, log_line=print) -> Path:
    from .figures import energy_curves_figure, fig4_figure, fig5_figure
    from .fitting import Observation, SweepTable, fit_modulus
    from .path import filaments
    from .results import run_full_engulfment, run_segregated
    from .segregated import SegregatedModel
    from .sweeps import run_sweep

    start = time.perf_counter()
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    base = Parameters().with_values({"mesh.size_um": 0.6} if quick else {})
    # Fig 4
    shapes = {}
    for E in (25.0, 60.0, 100.0, 150.0):
        result = run_full_engulfment(base.with_values({"nucleus.youngs_modulus_kPa": E}))
        if result.converged:
            shapes[E] = result
        log_line(f"Fig 4: E_s = {E:g} kPa {'converged' if result.converged else 'NOT converged'}")
    fig4_figure(shapes, out / "fig4_shapes.png")
    at50 = run_full_engulfment(base.with_values({"nucleus.youngs_modulus_kPa": 50.0}))  # the paper's 500 nm
    # Fig 5 from a sweep
    moduli = "25:150:4" if quick else "25:150:8"
    ratios = "0.1,0.3,0.45" if quick else "0.1,0.2,0.3,0.45"
    from .sweeps import parse_grid

    grids = [parse_grid(f"nucleus.youngs_modulus_kPa={moduli}"), parse_grid(f"nucleus.poisson_ratio={ratios}")]
    summary = run_sweep(base, grids, out / "fig5_sweep", workers=workers, warm_start=True)
    log_line(f"Fig 5: sweep {summary.line()}")
    fig5_figure(summary.rows, out / "fig5_semiaxes.png")
    # Fig S6 and the segregated numbers
    seg_base = base.with_values({"nucleus.poisson_ratio": 0.1})
    seg_model = SegregatedModel(seg_base.with_values({"nucleus.youngs_modulus_kPa": 50.0}))
    curves, minima = {}, {}
    for E in ((50.0, 100.0) if quick else (25.0, 50.0, 100.0, 150.0)):
        eq = seg_model.equilibrium(E)
        curves[E] = eq.curve
        if eq.converged:
            minima[E] = eq.point.equatorial_semiaxis_um
        log_line(f"Fig S6: E_s = {E:g} kPa: {eq.message}")
    energy_curves_figure(curves, out / "figS6_energy_curves.png", "segregated method, nu_s = 0.1", minima)
    # headline numbers
    table = SweepTable(out / "fig5_sweep", 0.3)
    try:
        best, interval, _ = fit_modulus(Observation(2.0, 0.2), table, table.bounds)
        best_text = f"{best:.1f} kPa ({interval[0]:.1f}-{interval[1]:.1f})"
    except ValueError as error:
        best_text = f"not found ({error})"
    coupled = {k: shapes[k].quantities for k in shapes}
    direct = {**shapes, **({50.0: at50} if at50.converged else {})}
    thick = lambda E: f"{direct[E].quantities['actin_thickness_at_contact_nm']:.0f} nm" if E in direct else "-"
    seg60 = run_segregated(base.with_values({"method": "segregated"}))
    q60 = coupled.get(60.0, {})
    indirect = q60.get("indirect_force_nN")
    computed = {
        "best-fit E_s (c/a = 2, nu_s = 0.3)": (best_text, "-"),
        "c/a at E_s = 60 kPa, nu_s = 0.3": (f"{q60.get('aspect_ratio', float('nan')):.3f}",
                                              f"{seg60.quantities.get('aspect_ratio', float('nan')):.3f}"),
        "actin thickness at contact, E_s = 50 kPa": (thick(50.0), "-"),
        "actin thickness at contact, E_s = 150 kPa": (thick(150.0), "-"),
        "indirect force estimate, E_s = 60 kPa": (f"{indirect:.2f} nN" if indirect else "-",
                                                   f"{seg60.quantities.get('indirect_force_nN', float('nan')):.2f} nN"),
        "filament density from that force": (
            f"{filaments(indirect, 1.0, base.actin.base_area_um2)['filament_density_per_nm2']:.5f} nm^-2"
            if indirect else "-", "-"),
        "2D modulus of the shell, E_s h": (f"{60.0 * base.nucleus.shell_thickness_um:.1f} mN/m", "same"),
        "a at E_s = 50 kPa, nu_s = 0.1 (segregated)": ("-", f"{minima.get(50.0, float('nan')):.3f} um"),
    }
    lines = ["# nucdeform reproduce: the paper's figures and numbers from the model", "",
             f"{'quick (mesh 0.6 um, fewer points)' if quick else 'default mesh (0.3 um)'}; "
             f"{time.perf_counter() - start:.0f} s.", "",
             "| quantity | coupled (exact) | segregated (paper's method) | paper |", "| --- | --- | --- | --- |"]
    lines += [f"| {name} | {computed[name][0]} | {computed[name][1]} | {PAPER[name]} |" for name in PAPER]
    lines += ["", "f_max along the engulfment path: not computed (the path stops at a limit point when the",
              "nucleus's leading end reaches the free edge; see the README).", "",
              "![Fig 4](fig4_shapes.png)", "", "![Fig 5](fig5_semiaxes.png)", "", "![Fig S6](figS6_energy_curves.png)", ""]
    report = out / "report.md"
    report.write_text("\n".join(lines))
    (out / "report.json").write_text(json.dumps({k: {"coupled": v[0], "segregated": v[1], "paper": PAPER[k]}
                                                 for k, v in computed.items()}, indent=2) + "\n")
    log_line(f"written: {report}")
    return report
