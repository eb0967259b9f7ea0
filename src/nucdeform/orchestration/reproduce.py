"""Regenerating the paper's figures from the model (``nucdeform reproduce``).

Made here, each from the model's own result files in the output folder:

- Fig 4: the fully engulfed shapes for E_s = 25, 60, 100, 150 kPa at
  nu_s = 0.3, coloured by the strain-energy density, semiaxes below each
  (``fig4/E*/result.json``);
- Fig 5: a, c and c/a against E_s for several nu_s, with the observed 2:1
  line (the sweep ``fig5_sweep/sweep.csv``), and the best fit to c/a = 2 +-
  0.2 (``fit.json``);
- Fig S6: the segregated method's energy curves at nu_s = 0.1
  (``figS6_minima.json``);
- Fig S7: the paper's case (E_s = 50 kPa, nu_s = 0.1) along the engulfment
  path: contact-pressure profiles (A) and the force against position (B)
  (``figS7_path/``);
- Fig S8: f_max and the area per filament end against E_s, the best fit
  marked (the sweep with paths, ``figS8_sweep/sweep.csv``);
- Fig 6A: a revolved 3D view of the fitted shape (``fig6_best_fit/``);
- ``report.md`` / ``report.json``: every headline number, read back from
  those files, beside the paper's value, for both methods.

``quick`` uses a coarse mesh (0.6 um), path steps of 0.5 um and fewer
points, for a check in a few minutes; the full run uses the defaults.
"""

from __future__ import annotations

import csv
import logging
import math
import time
from pathlib import Path

from ..io.figures import energy_curves_figure, fig4_figure, fig5_figure, figS8_figure, revolved_figure, save_figure
from ..io.files import read_json, write_json
from ..model import reference
from ..model.parameters import Parameters
from ..model.segregated import SegregatedModel
from .engulfment import run_full_engulfment, run_segregated
from .fitting import Observation, SweepTable, fit_modulus
from .path import run_engulfment_path
from .sweeps import parse_grid, run_sweep

__all__ = ["reproduce", "report_table"]

log = logging.getLogger(__name__)

FIG4_MODULI = (25.0, 60.0, 100.0, 150.0)


def _read_json(path: Path) -> dict:
    return read_json(path) if path.exists() else {}


def _read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _number(value, fmt: str, unit: str = "") -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "-"
    return "-" if not math.isfinite(v) else f"{v:{fmt}}{(' ' + unit) if unit else ''}"


def report_table(out: Path) -> dict[str, tuple[str, str]]:
    """The headline numbers (coupled, segregated), read from the result files in ``out``."""
    out = Path(out)
    q = lambda name: _read_json(out / name / "result.json").get("quantities", {})
    fit = _read_json(out / "fit.json")
    best = (
        f"{fit['youngs_modulus_kPa']:.1f} kPa ({fit['interval_kPa'][0]:.1f}-{fit['interval_kPa'][1]:.1f})"
        if "youngs_modulus_kPa" in fit
        else f"not found ({fit.get('message', 'no fit.json')})"
    )
    seg60 = q("segregated_E60")
    # f_max only from paths that reached their end (the nucleus out of the tube)
    paths = {
        float(r["nucleus.youngs_modulus_kPa"]): r
        for r in _read_csv(out / "figS8_sweep" / "sweep.csv")
        if r["status"] == "converged" and r.get("path_completed") == "True"
    }
    f_max = lambda E: _number(paths.get(E, {}).get("f_max_nN"), ".2f", "nN")
    in_range = [float(r["f_max_nN"]) for E, r in paths.items() if 60 <= E <= 100 and r.get("f_max_nN")]
    s7 = _read_json(out / "figS7_path" / "result.json")
    minima = _read_json(out / "figS6_minima.json")
    nucleus = _read_json(out / "fig4" / "E60" / "result.json").get("parameters", {}).get("nucleus", {})
    shell_um = nucleus.get("outer_radius_um", math.nan) - nucleus.get("inner_radius_um", math.nan)
    return {
        "best-fit E_s (c/a = 2, nu_s = 0.3)": (best, "-"),
        "c/a at E_s = 60 kPa, nu_s = 0.3": (
            _number(q("fig4/E60").get("aspect_ratio"), ".3f"),
            _number(seg60.get("aspect_ratio"), ".3f"),
        ),
        "actin thickness at contact, E_s = 50 kPa": (
            _number(q("thickness_E50").get("actin_thickness_at_contact_nm"), ".0f", "nm"),
            "-",
        ),
        "actin thickness at contact, E_s = 150 kPa": (
            _number(q("fig4/E150").get("actin_thickness_at_contact_nm"), ".0f", "nm"),
            "-",
        ),
        "indirect force estimate, E_s = 60 kPa": (
            _number(q("fig4/E60").get("indirect_force_nN"), ".2f", "nN"),
            _number(seg60.get("indirect_force_nN"), ".2f", "nN"),
        ),
        "f_max along the engulfment path, E_s = 60 kPa": (
            f_max(60.0)
            + (
                f" at z_nuc = {float(paths[60.0]['z_at_f_max_um']):.2f} um"
                if 60.0 in paths
                else " (the path did not reach its end)"
            ),
            "-",
        ),
        "f_max for E_s = 60-100 kPa": (f"{min(in_range):.1f}-{max(in_range):.1f} nN" if in_range else "-", "-"),
        "filament density from f_max, E_s = 60 kPa": (
            _number(paths.get(60.0, {}).get("filament_density_per_nm2"), ".5f", "nm^-2"),
            "-",
        ),
        "f_max, the paper's Fig S7 case (E_s = 50 kPa, nu_s = 0.1)": (
            (_number(s7.get("f_max_nN"), ".2f", "nN") if s7.get("completed") else "- (the path did not reach its end)")
            + (f" (indirect {s7['indirect_force_nN']:.2f} nN)" if s7.get("indirect_force_nN") else ""),
            "-",
        ),
        "2D modulus of the shell, E_s h": (
            _number(fit.get("youngs_modulus_kPa", math.nan) * shell_um, ".1f", "mN/m") + " at the best fit",
            "-",
        ),
        "a at E_s = 50 kPa, nu_s = 0.1 (segregated)": ("-", _number(minima.get("50.0"), ".3f", "um")),
    }


def reproduce(directory: str | Path, quick: bool = False, workers: int | None = None, log_line=print) -> Path:
    """Every figure and number of the paper from the model, into ``directory``, with
    report.md and report.json read back from the result files (see the module docstring)."""
    start = time.perf_counter()
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    base = Parameters().with_values({"mesh.size_um": 0.6, "path.step_um": 0.5} if quick else {})
    fig4(base, out, log_line)
    best = fig5_and_fit(base, out, quick, workers, log_line)
    if best is not None:
        fig6(base, out, best)
    figS6(base, out, quick, log_line)
    figS7(base, out, log_line)
    paths = figS8(base, out, best, workers, log_line)
    report = _report(out, paths.rows, quick, time.perf_counter() - start)
    log_line(f"written: {report}")
    return report


def fig4(base: Parameters, out: Path, log_line=print) -> None:
    """Fig 4: the engulfed shapes at E_s = 25-150 kPa, and the state at 50 kPa (the paper's 500 nm)."""
    shapes = {}
    for E in FIG4_MODULI:
        result = run_full_engulfment(base.with_values({"nucleus.youngs_modulus_kPa": E}))
        result.save(out / "fig4" / f"E{E:g}", fields=False, figure=False)
        if result.converged:
            shapes[E] = result
        log_line(f"Fig 4: E_s = {E:g} kPa {'converged' if result.converged else 'NOT converged'}")
    save_figure(fig4_figure(shapes), out / "fig4_shapes.png", dpi=130)
    run_full_engulfment(base.with_values({"nucleus.youngs_modulus_kPa": 50.0})).save(
        out / "thickness_E50", fields=False, figure=False
    )


def fig5_and_fit(base: Parameters, out: Path, quick: bool, workers: int | None, log_line=print) -> float | None:
    """Fig 5 from a sweep over (E_s, nu_s), and the fit of E_s to the observed c/a at
    nu_s = 0.3 (fit.json); returns the best-fit E_s (kPa) or None."""
    moduli = "25:150:4" if quick else "25:150:8"
    ratios = "0.1,0.3,0.45" if quick else "0.1,0.2,0.3,0.45"
    grids = [parse_grid(f"nucleus.youngs_modulus_kPa={moduli}"), parse_grid(f"nucleus.poisson_ratio={ratios}")]
    summary = run_sweep(base, grids, out / "fig5_sweep", workers=workers, warm_start=True)
    log_line(f"Fig 5: sweep {summary.line()}")
    save_figure(fig5_figure(summary.rows, observed_aspect_ratio=reference.OBSERVED_ASPECT_RATIO),
                out / "fig5_semiaxes.png")  # fmt: skip
    table = SweepTable(out / "fig5_sweep", 0.3)
    observation = Observation(reference.OBSERVED_ASPECT_RATIO, reference.OBSERVED_ASPECT_RATIO_SD)
    try:
        best, interval, message = fit_modulus(observation, table, table.bounds)
        fit = {
            "youngs_modulus_kPa": best,
            "interval_kPa": list(interval),
            "message": message,
            "observation": {"aspect_ratio": observation.aspect_ratio, "aspect_ratio_sd": observation.aspect_ratio_sd},
            "poisson_ratio": 0.3,
            "source": str(out / "fig5_sweep" / "sweep.csv"),
        }
    except ValueError as error:
        best, fit = None, {"message": str(error)}
    write_json(out / "fit.json", fit)
    log_line(f"fit: {fit.get('youngs_modulus_kPa', 'none')} kPa")
    return best


def fig6(base: Parameters, out: Path, best_kPa: float) -> None:
    """Fig 6A: the best-fit state revolved about the axis."""
    fitted = run_full_engulfment(base.with_values({"nucleus.youngs_modulus_kPa": round(best_kPa, 1)}))
    fitted.save(out / "fig6_best_fit", fields=True, figure=False)
    if fitted.converged:
        title = f"best fit E_s = {best_kPa:.1f} kPa, nu_s = 0.3: c/a = {fitted.quantities['aspect_ratio']:.2f}"
        save_figure(revolved_figure(fitted.body_states(), title=title), out / "fig6A_revolved.png", dpi=130)


def figS6(base: Parameters, out: Path, quick: bool, log_line=print) -> None:
    """Fig S6: the segregated method's energy curves E_tot(a) at nu_s = 0.1, and its
    solve at the paper's case."""
    seg_base = base.with_values({"nucleus.poisson_ratio": 0.1})
    seg_model = SegregatedModel(seg_base.with_values({"nucleus.youngs_modulus_kPa": 50.0}))
    curves, minima = {}, {}
    for E in (50.0, 100.0) if quick else (25.0, 50.0, 100.0, 150.0):
        eq = seg_model.equilibrium(E)
        curves[E] = eq.curve
        if eq.converged:
            minima[E] = eq.point.equatorial_semiaxis_um
        log_line(f"Fig S6: E_s = {E:g} kPa: {eq.message}")
    figure = energy_curves_figure(curves, title="segregated method, nu_s = 0.1", minima=minima)
    save_figure(figure, out / "figS6_energy_curves.png")
    write_json(out / "figS6_minima.json", {str(k): v for k, v in minima.items()})
    run_segregated(base.with_values({"method": "segregated"})).save(out / "segregated_E60", fields=False, figure=False)


def figS7(base: Parameters, out: Path, log_line=print) -> None:
    """Fig S7: the paper's case (E_s = 50 kPa, nu_s = 0.1) along the engulfment path."""
    s7 = run_engulfment_path(base.with_values({"nucleus.youngs_modulus_kPa": 50.0, "nucleus.poisson_ratio": 0.1}))
    s7.save(out / "figS7_path", fields=False)
    log_line(f"Fig S7: {len(s7.points)} positions; {s7.stop_reason}")
    for name, new in (
        ("pressure_profiles.png", "figS7A_pressure_profiles.png"),
        ("force_vs_position.png", "figS7B_force.png"),
    ):
        if (out / "figS7_path" / name).exists():
            (out / new).write_bytes((out / "figS7_path" / name).read_bytes())


def figS8(base: Parameters, out: Path, best_kPa: float | None, workers: int | None, log_line=print):
    """Fig S8: f_max along the path against E_s, from a sweep that follows the path."""
    paths = run_sweep(
        base,
        [parse_grid("nucleus.youngs_modulus_kPa=25,60,100,150")],
        out / "figS8_sweep",
        workers=workers,
        follow_path=True,
    )
    log_line(f"Fig S8: sweep {paths.line()}")
    save_figure(figS8_figure(paths.rows, best_fit_kPa=best_kPa), out / "figS8_force.png")
    return paths


def _report(out: Path, path_rows: list[dict], quick: bool, elapsed_s: float) -> Path:
    """report.md and report.json, every number read back from the files in ``out``."""
    computed = report_table(out)
    lines = [
        "# nucdeform reproduce: the paper's figures and numbers from the model",
        "",
        f"{'quick (mesh 0.6 um, path steps 0.5 um, fewer points)' if quick else 'default settings'}; "
        f"{elapsed_s:.0f} s. Every number below is read from a result file in this folder.",
        "",
        "| quantity | coupled (exact) | segregated (paper's method) | paper |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {name} | {computed[name][0]} | {computed[name][1]} | {reference.REPORT[name]} |"
        for name in reference.REPORT
    ]
    failed = [r for r in path_rows if r["status"] != "converged" or not r.get("path_completed")]
    if failed:
        lines += ["", "Paths that did not reach their end (no f_max is reported for them):"]
        lines += [
            f"- E_s = {r['nucleus.youngs_modulus_kPa']} kPa: {r.get('path_stop_reason') or r['reason']}" for r in failed
        ]
    lines += [
        "",
        "The direct f_max is the largest axial force on the bead along the computed path; the paper "
        "could not compute the path and estimated it from the fully engulfed shape (the indirect "
        "estimate). Along the path the front of the hollow shell snaps out of the tube's mouth when "
        "its leading end reaches the free edge; the force jumps there to its maximum (see Fig S7B).",
        "",
    ]
    for title, name in (
        ("Fig 4", "fig4_shapes.png"),
        ("Fig 5", "fig5_semiaxes.png"),
        ("Fig 6A", "fig6A_revolved.png"),
        ("Fig S6", "figS6_energy_curves.png"),
        ("Fig S7A", "figS7A_pressure_profiles.png"),
        ("Fig S7B", "figS7B_force.png"),
        ("Fig S8", "figS8_force.png"),
    ):
        lines += [f"![{title}]({name})", ""]
    report = out / "report.md"
    report.write_text("\n".join(lines))
    write_json(
        out / "report.json",
        {k: {"coupled": v[0], "segregated": v[1], "paper": reference.REPORT[k]} for k, v in computed.items()},
    )
    return report
