"""Command line: a thin layer over the package's functions.

    nucdeform solve [--config FILE] [--set name=value ...] [--out DIR]
    nucdeform contact-ellipsoid --a A --c C [--set name=value ...] [--out DIR]
    nucdeform path [--config FILE] [--set name=value ...] [--out DIR]
    nucdeform indent [--set indenter.shape=sphere|flat ...] [--out DIR]
    nucdeform aspirate [--set pipette.inner_radius_um=1 ...] [--out DIR]
    nucdeform transit [--set channel.radius_um=1.5 ...] [--out DIR]
    nucdeform sweep --grid name=start:stop:count [--grid ...] [--set ...] [--workers N | --scheduler ADDR]
    nucdeform fit --aspect-ratio 2.0 --aspect-ratio-sd 0.2 [--thickness-nm 410 --thickness-sd-nm 92]
    nucdeform reproduce [--quick] [--out DIR]
    nucdeform measure nuclei IMAGE... [--channel N] [--pixel-size-um S] [--z-step-um S] [--out DIR]
    nucdeform measure thickness IMAGE --line x0,y0,x1,y1 [--line ...] [--wavelength-nm W --na NA] [--out DIR]
    nucdeform validate-config FILE
    nucdeform show-config [--set name=value ...]

Units: lengths um, moduli kPa, forces nN, energies fJ. Parameter names are
dotted (``nucleus.youngs_modulus_kPa``); ``nucdeform show-config`` lists them
all with their defaults.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time
import traceback
from pathlib import Path

from .io.files import check_output_folder, invoked_as, staged_folder
from .model import reference
from .model.parameters import ASSAY_SECTION, ParameterError, Parameters, load_parameters
from .model.quantities import FULL_ENGULFMENT_TABLE, PATH_TABLE, SEGREGATED_TABLE, Quantities
from .validation import ComputationError, NucdeformError


def _print_table(q, names, paper: dict, error: dict | None = None) -> None:
    """The quantities ``names`` (in order) with their units (from the registry) and the
    paper's values; with ``error`` (a relative discretisation error per quantity) a
    column of it."""
    column = f" {'mesh error':>10s}" if error is not None else ""
    print(f"{'quantity':38s} {'value':>12s}  unit {column}  paper")
    for key, value, unit, label in q.table(names):
        cell = ""
        if error is not None:
            cell = f" {100 * error[key]:9.2g}%" if key in error else f" {'':10s}"
        print(f"{label:38s} {value:12.4g}  {unit:5s}{cell}  {paper.get(key, '')}")


def _overrides(pairs: list[str] | None) -> dict[str, str]:
    out = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ParameterError(f"--set expects name=value, got {pair!r}")
        name, value = pair.split("=", 1)
        out[name.strip()] = value.strip()
    return out


def _parameters(args) -> Parameters:
    overrides = _overrides(args.set)
    if getattr(args, "config", None):
        return load_parameters(args.config, overrides)
    return Parameters().with_values(overrides)


def _add_parameter_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="TOML file with any subset of the parameters")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override one parameter, e.g. --set nucleus.youngs_modulus_kPa=50 (repeatable; "
        "units are in the names: um, kPa)",
    )


def _growth_progress():
    """A progress line for the growth path (on stderr), its clock started now."""
    start = time.perf_counter()

    def progress(t, x):
        elapsed = time.perf_counter() - start
        print(f"\r  growth path {100 * t:5.1f} %  ({elapsed:6.1f} s)", end="", file=sys.stderr, flush=True)

    return progress


def cmd_solve(args) -> int:
    from .api import solve

    params = _parameters(args)
    check_output_folder(args.out)
    n = params.nucleus
    head = f"E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}, mesh size {params.mesh.size_um:g} um"
    if params.method == "segregated":
        params.check_method("segregated")
        low, high = params.segregated_semiaxis_range_um()
        print(f"segregated method: {head}; energy curve on a = {low:g}..{high:g} um "
              f"({params.segregated.grid_points} points, then refined)", file=sys.stderr)  # fmt: skip
    else:
        print(f"full engulfment: {head}", file=sys.stderr)
    result = solve(
        params,
        check_mesh_error=args.check_mesh,
        on_step=_growth_progress(),
        on_point=_segregated_progress(),
        on_stage=lambda text: print(f"\n{text}", file=sys.stderr),
    )
    print(file=sys.stderr)
    out = Path(args.out)
    result.save(out)
    for snap in getattr(result, "events", ()):
        print(f"  {snap.message}", file=sys.stderr)
    if not result.converged:
        return _report_no_solution(result, out)
    _report_solution(result, args.check_mesh)
    written = ["result.json"] + (["energy_curve.png"] if params.method == "segregated" else [])
    written += ["nucleus.vtu", "actin.vtu", "cross_section.png"]
    print("written: " + ", ".join(str(out / name) for name in written))
    return 0


def _report_no_solution(result, out: Path) -> int:
    """An instability or a solve that did not converge: what happened, what was written; exit 1."""
    if result.instability is not None:
        label = "DOES NOT FIT" if result.instability.kind == "does_not_fit" else "INSTABILITY"
        print(f"{label}: {result.message}", file=sys.stderr)
        print(
            f"(no full engulfment, so no quantities; the last converged state, growth factor "
            f"{result.solve.load_factor:.4g}, written to {out / 'nucleus.vtu'}, {out / 'actin.vtu'} and "
            f"{out / 'cross_section.png'}; where and how in {out / 'result.json'})",
            file=sys.stderr,
        )
    else:
        print(f"NOT CONVERGED: {result.message}", file=sys.stderr)
        print(f"(parameters and solver history written to {out / 'result.json'}; no quantities)", file=sys.stderr)
    return 1


def _report_solution(result, with_mesh_error: bool) -> None:
    """The quantities beside the paper's (and the mesh error), warnings, the solver's work."""
    if result.method == "segregated":
        _print_table(result.quantities, SEGREGATED_TABLE, reference.BY_QUANTITY_SEGREGATED)
        s = result.solver_summary()
        print(
            f"solver: {s['steps']} points of the energy curve, {s['subproblem_solves']} subproblem solves, "
            f"{s['newton_iterations']} Newton iterations, {s['wall_time_s']:.1f} s"
        )
        return
    check = result.discretisation_error
    error = check.get("relative_change", {}) if with_mesh_error else None
    _print_table(result.quantities, FULL_ENGULFMENT_TABLE, reference.BY_QUANTITY, error)
    if with_mesh_error:
        print(
            f"mesh error: relative change on a mesh half the size ({check['refined_mesh_size_um']:g} um, "
            f"{check['refined_dofs']} dofs)"
            + ("" if check.get("refined_converged") else f"; the refined solve failed: {check.get('message')}")
        )
    inversion = result.quantities["nucleus_cap_inversion_um"]
    if inversion > result.parameters.nucleus.shell_thickness_um:
        print(
            f"warning: a cap of the hollow shell has buckled inwards (by {inversion:.3f} um): c from the "
            "extents measures the shoulders, not the poles",
            file=sys.stderr,
        )
    s = result.solver_summary()
    print(
        f"solver: {s['steps'] - s['augmentations']} load steps ({s['step_cuts']} cut), {s['augmentations']} contact "
        f"augmentations, {s['newton_iterations']} Newton iterations, {s['dofs']} dofs, {s['wall_time_s']:.1f} s"
    )


def _segregated_progress():
    """A progress line per point of the segregated method's energy curve (on stderr)."""
    start = time.perf_counter()

    def progress(point):
        state = (
            f"c = {point.polar_semiaxis_um:.4f} um, E_tot = {point.energy_total_fJ:.3f} fJ"
            if point.converged
            else f"failed: {point.message}"
        )
        print(
            f"  a = {point.equatorial_semiaxis_um:.4f} um: {state}  ({time.perf_counter() - start:6.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    return progress


def cmd_contact_ellipsoid(args) -> int:
    import json as _json

    from .io.files import strict_json_data
    from .orchestration.engulfment import contact_ellipsoid

    params = _parameters(args)
    if args.out:
        check_output_folder(args.out)
    data = contact_ellipsoid(params, args.a, args.c)
    if args.out:
        with staged_folder(args.out) as staging:
            from .io.result_files import write_record

            file = write_record(staging / "contact_ellipsoid.json", params, data)
        print(Path(args.out) / file.name, file=sys.stderr)
    print(_json.dumps(strict_json_data(data)[0], indent=2))
    return 0 if data["converged"] else 1


def _path_progress(start: float):
    """A progress line per position of an engulfment path (on stderr)."""

    def progress(point):
        print(
            f"  z_nuc = {point.z_nuc_um:7.3f} um: force {point.direct_force_nN:8.4f} nN, "
            f"c/a {point.quantities['aspect_ratio']:.3f}  ({time.perf_counter() - start:6.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    return progress


def cmd_path(args) -> int:
    from .orchestration.path import run_engulfment_path

    params = _parameters(args)
    check_output_folder(args.out)
    start = time.perf_counter()
    n, p = params.nucleus, params.path
    print(
        f"engulfment path ({p.direction}, hold: {p.hold}): E_s = {n.youngs_modulus_kPa:g} kPa, "
        f"nu_s = {n.poisson_ratio:g}, steps of {p.step_um:g} um",
        file=sys.stderr,
    )

    path = run_engulfment_path(params, on_point=_path_progress(start))
    out = Path(args.out)
    path.save(out, fields=not args.no_fields)
    print(f"path: {path.stop_reason}", file=sys.stderr)
    for snap in path.snaps:
        print(snap.message)
    if not path.converged:
        print(f"NOT CONVERGED: no position of the path converged ({path.stop_reason})", file=sys.stderr)
        return 1
    _print_table(Quantities(path.summary), PATH_TABLE, reference.BY_PATH_QUANTITY)
    if not path.completed:
        print("note: the path stopped before its end (see above); f_max is the largest force before that")
    print(f"solver: {len(path.points)} positions, {path.newton_iterations} Newton iterations, {path.wall_time_s:.1f} s")
    print(
        f"written: {out / 'path.csv'}, {out / 'result.json'}, {out / 'force_vs_position.png'}, "
        f"{out / 'pressure_profiles.png'}" + ("" if args.no_fields else f", {out / 'path.pvd'}")
    )
    return 0


def _run_assay(args, describe, run, table, what: str, progress_text) -> int:
    """An assay's command: its parameters, a line saying what it does (``describe``), a
    progress line per point (``progress_text``), then its files, events and table."""
    params = _parameters(args)
    check_output_folder(args.out)
    start = time.perf_counter()
    n = params.nucleus
    cell = f"E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}, interior {n.interior}"
    print(f"{describe(params)}: {cell}", file=sys.stderr)

    def progress(point):
        print(f"  {progress_text(point)}  ({time.perf_counter() - start:6.1f} s)", file=sys.stderr, flush=True)

    curve = run(params, on_point=progress)
    if args.check_mesh and curve.converged:
        from .orchestration.assays import check_curve_mesh

        print("--check-mesh: the same curve on a mesh half the size", file=sys.stderr)
        check_curve_mesh(curve, on_point=progress)
    return _finish_curve(curve, Path(args.out), table, what)


def cmd_indent(args) -> int:
    from .model.quantities import INDENTATION_TABLE
    from .orchestration.indentation import run_indentation

    def describe(params):
        ind = params.indenter
        tool = f"a sphere of radius {ind.radius_um:g} um" if ind.shape == "sphere" else "a flat plate"
        return f"indentation by {tool} to {ind.max_depth_um:g} um in {ind.points} steps"

    def progress(point):
        return (f"depth {point.load:6.3f} um: force {point.values['force_nN']:9.4g} nN, contact radius "
                f"{point.values['contact_radius_top_um']:.3f} um")  # fmt: skip

    return _run_assay(args, describe, run_indentation, INDENTATION_TABLE, "depths", progress)


def cmd_aspirate(args) -> int:
    from .model.quantities import ASPIRATION_TABLE
    from .orchestration.aspiration import run_aspiration

    def describe(params):
        pip = params.pipette
        return (f"aspiration into a pipette of radius {pip.inner_radius_um:g} um up to {pip.max_pressure_kPa:g} kPa "
                f"in {pip.points} steps")  # fmt: skip

    def progress(point):
        return f"suction {point.load:7.3f} kPa: aspirated length {point.values['aspirated_length_um']:.4f} um"

    return _run_assay(args, describe, run_aspiration, ASPIRATION_TABLE, "suctions", progress)


def cmd_transit(args) -> int:
    from .model.quantities import TRANSIT_TABLE
    from .orchestration.transit import run_transit

    def describe(params):
        ch = params.channel
        return f"transit into a channel of radius {ch.radius_um:g} um in steps of {ch.step_um:g} um"

    def progress(point):
        return f"position {point.values['nucleus_position_um']:7.3f} um: force {point.values['force_nN']:9.4g} nN"

    return _run_assay(args, describe, run_transit, TRANSIT_TABLE, "positions", progress)


def _finish_curve(curve, out: Path, table, what: str) -> int:
    """Save an assay's curve, print its events and its table: exit 1 if no point converged."""
    curve.save(out)
    print(f"{curve.SCENARIO}: {curve.stop_reason}", file=sys.stderr)
    for event in curve.events:
        print(event.message)
    if not curve.converged:
        print(f"NOT CONVERGED: no point of the curve converged ({curve.stop_reason})", file=sys.stderr)
        return 1
    check = curve.discretisation_error
    _print_table(curve.quantities, table, {}, None if check is None else check.get("relative_change", {}))
    if check is not None:
        print(f"mesh error: relative change on a mesh half the size ({check['refined_mesh_size_um']:g} um, poles "
              f"{check['refined_pole_size_um']:g} um, {check['refined_dofs']} dofs)"
              + (f"; the response along the curve: {100 * check['curve_relative_change']:.2g}% of its largest"
                 if "curve_relative_change" in check else f"; {check['message']}"))  # fmt: skip
    if not curve.completed:
        print("note: the curve stopped before its last point (see above)")
    print(f"solver: {len(curve.points)} {what}, {curve.newton_iterations} Newton iterations, {curve.wall_time_s:.1f} s")
    if hasattr(curve, "passes"):
        print(f"passes: {'yes' if curve.passes else 'no'}")
    print(f"written: {out / curve.TABLE}, {out / 'result.json'}, {out / curve.FIGURE}")
    return 0


def _sweep_progress():
    """A sweep's progress on stderr: each point's grid values, status, elapsed time and ETA."""
    start = time.perf_counter()

    def progress(record, done, todo):
        elapsed = time.perf_counter() - start
        eta = elapsed / done * (todo - done)
        grid = ", ".join(f"{k} = {v}" for k, v in record["grid"].items())
        state = record["status"] + (f" ({record['reason'][:80]})" if record["reason"] else "")
        print(f"  [{done}/{todo}] {grid}: {state}; {elapsed:6.1f} s, ETA {eta:6.1f} s", file=sys.stderr, flush=True)

    return progress


def cmd_surrogate(args) -> int:
    from .orchestration.surrogate import DEFAULT_BOX, build_surrogate, parse_box
    from .orchestration.sweeps import check_workers

    base = _parameters(args)
    inputs = parse_box(args.box or DEFAULT_BOX)
    check_workers(args.workers, "--workers")
    check_output_folder(args.out)
    if args.assay is not None:
        base.check_assay(ASSAY_SECTION[args.assay])
    total = math.prod(i.count for i in inputs) + args.validation_points
    print(f"surrogate: {total} solves ({math.prod(i.count for i in inputs)} training, {args.validation_points} "
          f"validation) into {args.out}", file=sys.stderr)  # fmt: skip
    surrogate = build_surrogate(inputs, args.out, base, validation_points=args.validation_points, seed=args.seed,
                                workers=args.workers, scheduler=args.scheduler, on_point=_sweep_progress(),
                                assay=args.assay)  # fmt: skip
    print(f"surrogate: {surrogate.message}; written to {args.out}")
    return 0


def _fit_population(args, base: Parameters) -> int:
    from .orchestration.population import PopulationPriors, data_assay, data_box, fit_population, read_population
    from .orchestration.surrogate import Surrogate, build_surrogate

    if not args.out:
        raise ParameterError("fit --population needs --out DIR (population.json, posterior.nc, the figures)")
    if args.surrogate:
        surrogate = Surrogate.load(args.surrogate)
        if not args.config:  # the surrogate's cell, what --set changes on top (as fit --from-sweep)
            overrides = _overrides(args.set)
            if args.poisson_ratio is not None:
                overrides["nucleus.poisson_ratio"] = str(args.poisson_ratio)
            base = surrogate.parameters.with_values(overrides)
        surrogate.check_cell(base)
    else:
        inputs, assay = data_box(args.population, args.fit_poisson_ratio), data_assay(args.population)
        where = Path(args.out) / "surrogate"
        print(f"fit: no --surrogate: building one of the {assay or 'engulfment'} over "
              f"{', '.join(f'{i.name} {i.low:g}-{i.high:g}' for i in inputs)} in {where}", file=sys.stderr)  # fmt: skip
        surrogate = build_surrogate(inputs, where, base, workers=args.workers, on_point=_sweep_progress(), assay=assay)
    data = read_population(args.population, surrogate, args.aspect_ratio_sd)
    print(f"fit: {data.cells} cells of {args.population}; {args.chains} chains of {args.warmup} + {args.draws} draws",
          file=sys.stderr)  # fmt: skip
    fitted = fit_population(data, surrogate, priors=PopulationPriors(args.sigma_scale),
                            fit_poisson_ratio=args.fit_poisson_ratio, chains=args.chains, warmup=args.warmup,
                            draws=args.draws, seed=args.seed)  # fmt: skip
    fitted.save(args.out)
    if not fitted.converged:
        print(f"NOT FITTED: {fitted.message} (the diagnostics in {args.out}/population.json)", file=sys.stderr)
        return 1
    print(f"fit: {fitted.message}; {args.out}/population.json")
    return 0


def cmd_sweep(args) -> int:
    from .orchestration.sweeps import check_workers, parse_grid, run_sweep, sweep_points

    overrides = _overrides(args.set)
    if args.method:
        overrides["method"] = args.method
    base = load_parameters(args.config, overrides) if args.config else Parameters().with_values(overrides)
    if not args.grid:
        raise ParameterError("nucdeform sweep needs at least one --grid name=start:stop:count or name=v1,v2,...")
    grids = [parse_grid(spec) for spec in args.grid]
    total = len(sweep_points(base, grids, args.assay))  # every point validated before anything runs
    check_workers(args.workers, "--workers")
    check_output_folder(args.out)
    where = f"Dask scheduler {args.scheduler}" if args.scheduler else f"{args.workers or os.cpu_count()} worker(s)"
    print(
        f"sweep: {total} points on {where}, "
        + (f"the {args.assay} curve at each" if args.assay else f"method {base.method}")
        + (", with the engulfment path" if args.path else "")
        + f"; results in {args.out}",
        file=sys.stderr,
    )
    summary = run_sweep(
        base,
        grids,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        follow_path=args.path,
        retry_failed=args.retry_failed,
        on_point=_sweep_progress(),
        warm_start=args.warm_start,
        overwrite=args.overwrite,
        assay=args.assay,
    )
    print(f"sweep: {summary.line()}; table {summary.table}")
    return 0 if summary.failed == 0 else 1


def cmd_fit(args) -> int:

    from .orchestration.fitting import Observation, SweepTable, fit_observation, read_observations

    overrides = _overrides(args.set)
    if args.poisson_ratio is not None:
        overrides["nucleus.poisson_ratio"] = str(args.poisson_ratio)
    # a fit from a sweep starts from the sweep's cell: only what is set here differs from it
    start = SweepTable.base_parameters(args.from_sweep) if args.from_sweep else Parameters()
    base = load_parameters(args.config, overrides) if args.config else start.with_values(overrides)
    if args.out:
        check_output_folder(args.out)
    for option in ("aspect_ratio_sd", "thickness_sd_nm"):
        value = getattr(args, option)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ParameterError(
                f"--{option.replace('_', '-')} = {value!r} is not allowed: a standard deviation must be a positive, "
                "finite number (leave --aspect-ratio-sd out for the best fit without an interval)"
            )
    if args.population:
        return _fit_population(args, base)
    if args.assay:
        return _fit_assay(args, base)
    if args.fit:
        raise ParameterError(f"--fit {args.fit}: a setting other than E_s is fitted to an assay's curve (--assay NAME)")
    if args.data and any(item.split("=", 1)[0] in JOINT_NAMES for item in args.data if "=" in item):
        return _fit_joint(args, base)
    if args.data:
        observation = read_observations(*args.data)
    elif args.aspect_ratio is not None:
        observation = Observation(
            args.aspect_ratio, args.aspect_ratio_sd or 0.0, args.thickness_nm, args.thickness_sd_nm
        )
    else:
        raise ParameterError("nucdeform fit needs --aspect-ratio (with --aspect-ratio-sd) or --data FILE.csv")
    nu = base.nucleus.poisson_ratio
    if args.poisson_range:
        return _fit_poisson_range(args, base, observation)
    where = f"the sweep {args.from_sweep}" if args.from_sweep else f"{args.min_kPa:g}-{args.max_kPa:g} kPa"
    thickness = (f", thickness {observation.thickness_nm:g} +- {observation.thickness_sd_nm:g} nm"
                 if observation.thickness_nm is not None else "")  # fmt: skip
    print(f"fit: c/a = {observation.aspect_ratio:g} +- {observation.aspect_ratio_sd:g}{thickness}, nu_s = {nu:g}, "
          f"E_s over {where}", file=sys.stderr)  # fmt: skip
    try:
        fitted = fit_observation(observation, base, args.from_sweep, (args.min_kPa, args.max_kPa))
    except (ValueError, RuntimeError) as error:
        if isinstance(error, ParameterError):
            raise
        print(f"NOT FITTED: {error}", file=sys.stderr)
        return 1
    interval = fitted.interval_kPa
    span = "no interval: no --aspect-ratio-sd given" if interval is None else (
        f"interval {interval[0]:.1f}-{interval[1]:.1f} kPa")  # fmt: skip
    print(f"E_s = {fitted.youngs_modulus_kPa:.1f} kPa ({span}) at nu_s = {nu:g}, from {fitted.source}; "
          f"{fitted.message}")  # fmt: skip
    if args.out:
        fitted.save(args.out)
    return 0


def _fit_poisson_range(args, base, observation) -> int:
    import numpy as np

    from .orchestration.fitting import fit_poisson_range

    parts = args.poisson_range.split(":")
    try:
        low, high = float(parts[0]), float(parts[1])
        count = int(parts[2]) if len(parts) > 2 else 4
    except (ValueError, IndexError):
        raise ParameterError(f"--poisson-range expects low:high[:count], got {args.poisson_range!r}") from None
    if not (math.isfinite(low) and math.isfinite(high) and low < high and count >= 2):
        raise ParameterError(
            f"--poisson-range {args.poisson_range!r}: needs finite low < high and a count >= 2 (e.g. 0.1:0.45:4)"
        )
    try:
        fitted = fit_poisson_range(observation, base, np.linspace(low, high, count), args.from_sweep,
                                   (args.min_kPa, args.max_kPa))  # fmt: skip
    except (ValueError, RuntimeError) as error:
        if isinstance(error, ParameterError):
            raise
        print(f"NOT FITTED: {error}", file=sys.stderr)
        return 1
    for row in fitted.rows:
        print(
            f"nu_s = {row['poisson_ratio']:.3f}: E_s = {row['youngs_modulus_kPa']:.1f} kPa "
            f"({row['interval_kPa'][0]:.1f}-{row['interval_kPa'][1]:.1f}), chi2 = {row['chi2_min']:.3f}"
        )
    best = fitted.best
    print(f"best: E_s = {best['youngs_modulus_kPa']:.1f} kPa at nu_s = {best['poisson_ratio']:.3f}; {fitted.message}")
    if args.out:
        fitted.save(args.out)
    return 0


JOINT_NAMES = (*ASSAY_SECTION, "engulfment")


def _fit_joint(args, base: Parameters) -> int:
    """``fit --data NAME=FILE ...``: one E_s for several data sets, each one's own fit beside it."""
    from .orchestration.assay_fit import fit_joint, read_assay_data
    from .orchestration.fitting import read_observations

    datasets = []
    for item in args.data:
        name, _, file = item.partition("=")
        if name not in JOINT_NAMES or not file:
            raise ParameterError(f"--data {item!r}: a joint fit takes --data NAME=FILE, NAME one of {JOINT_NAMES}")
        datasets.append((name, read_observations(file) if name == "engulfment" else read_assay_data(file, name)))
    print(f"joint fit: E_s over {args.min_kPa:g}-{args.max_kPa:g} kPa to {len(datasets)} data sets, and each one's "
          "own fit", file=sys.stderr)  # fmt: skip
    fitted = fit_joint(base, datasets, args.min_kPa, args.max_kPa)
    interval = (
        "no interval" if fitted.interval_kPa is None else "interval {:.4g}-{:.4g} kPa".format(*fitted.interval_kPa)
    )
    print(f"E_s = {fitted.youngs_modulus_kPa:.4g} kPa ({interval}), chi2 = {fitted.chi2:.4g}")
    print(f"{'data':12s} {'points':>6s} {'chi2 at joint':>14s} {'own E_s (kPa)':>14s}")
    for part in fitted.parts:
        own = part["own_youngs_modulus_kPa"]
        print(f"{part['data']:12s} {part['points']:6d} {part['chi2_at_joint']:14.4g} {own:14.4g}")
    print(fitted.message)
    if args.out:
        fitted.save(args.out)
        print(f"written: {Path(args.out) / 'fit.json'}, {Path(args.out) / 'fit.png'}")
    return 0


def _fit_assay(args, base: Parameters) -> int:
    """``fit --assay NAME --data FILE.csv``: E_s fitted to one assay's measured curve."""
    from .model.quantities import QUANTITIES
    from .orchestration.assay_fit import DEFAULT_FIT, FITTABLE, check_fittable, fit_assay, read_assay_data

    if not args.data or len(args.data) != 1:
        raise ParameterError(f"fit --assay {args.assay} takes one --data FILE.csv: the measured curve")
    parameter = args.fit or DEFAULT_FIT
    check_fittable(base, parameter)
    data = read_assay_data(args.data[0], args.assay)
    sd = "with its sds" if data.sd is not None else "without sds (least squares, no interval)"
    logarithmic = FITTABLE[parameter][1] == "log"
    where = f"over {args.min_kPa:g}-{args.max_kPa:g} kPa" if logarithmic else "over its range"
    print(f"fit: {parameter} {where} to a {args.assay} curve of {len(data.x)} points {sd}; each trial computes "
          "the curve", file=sys.stderr)  # fmt: skip
    fitted = fit_assay(base, data, args.min_kPa, args.max_kPa, parameter)
    interval = "no interval" if fitted.interval is None else "interval {:.4g}-{:.4g}".format(*fitted.interval)
    quantity = QUANTITIES[FITTABLE[parameter][0]]
    print(f"{parameter} = {fitted.value:.4g} {quantity.unit} ({interval}), chi2 = {fitted.chi2:.4g} over "
          f"{len(data.x)} points")  # fmt: skip
    print(fitted.message)
    if args.out:
        fitted.save(args.out)
        print(f"written: {Path(args.out) / 'fit.json'}, {Path(args.out) / 'fit.png'}")
    return 0


def cmd_kinetics(args) -> int:
    from .orchestration.kinetics import fit_to_movie, read_movie_track, run_kinetics

    if args.path_from:  # the path's cell: what is set here applies on top of it, and only [kinetics] may differ
        from .orchestration.kinetics import profile_from_folder

        path_cell = profile_from_folder(args.path_from)[1]
        overrides = _overrides(args.set)
        params = load_parameters(args.config, overrides) if args.config else path_cell.with_values(overrides)
    else:
        params = _parameters(args)
    check_output_folder(args.out)
    series = read_movie_track(args.fit_to, args.track) if args.fit_to else None
    start = time.perf_counter()
    k = params.kinetics
    if args.path_from is None:
        n = params.nucleus
        print(
            f"push-in path first (E_s = {n.youngs_modulus_kPa:g} kPa, steps of {params.path.step_um:g} um)",
            file=sys.stderr,
        )
    result = run_kinetics(params, path_from=args.path_from, on_point=_path_progress(start))
    course, law = result.course, result.course.law
    print(
        f"kinetics ({k.law} law, v0 = {k.free_velocity_um_per_s:g} um/s, rho_a = {k.filament_density_per_nm2:g} nm^-2, "
        f"N = {law.filaments:.0f} filament ends; {result.source})"
    )
    if course.stalled:
        print(
            f"  the layer stalls at z_nuc = {course.stall_position_um:.3f} um: the load reaches N f1 = "
            f"{law.stall_force_nN:.3g} nN there; no full engulfment"
        )
    else:
        print(f"  time to full engulfment: {course.time_to_full_engulfment_s:.4g} s")
    minimal = result.minimal_density_per_nm2
    print(
        f"  minimal filament density for engulfment within {k.observation_time_s:g} s: "
        + (f"{minimal:.3g} nm^-2" if minimal is not None else "none (v0 alone is too slow)")
    )
    if series is not None:
        times, ratios, track = series
        movie = fit_to_movie(result, times, ratios, track, args.fit_to, args.fix)
        for name, unit in (("free_velocity_um_per_s", "um/s"), ("filament_density_per_nm2", "nm^-2"),
                           ("contact_time_s", "s")):  # fmt: skip
            interval = movie.fit.intervals.get(name)
            span = f" (95 %: {interval[0]:.3g}-{interval[1]:.3g})" if interval else " (fixed)"
            print(f"  fit, track {track}: {name} = {getattr(movie.fit, name):.4g} {unit}{span}")
        print(f"  {movie.fit.message}; rms residual of c/a {movie.fit.rms_residual:.3g}")
    out = Path(args.out)
    result.save(out)
    written = [out / "kinetics.csv", out / "result.json", out / "kinetics.png"]
    written += [out / "fit.json", out / "fit.png"] if series else []
    print("written: " + ", ".join(str(f) for f in written))
    return 0


def cmd_reproduce(args) -> int:
    from .orchestration.reproduce import reproduce
    from .orchestration.sweeps import check_workers

    check_workers(args.workers, "--workers")
    check_output_folder(args.out)
    reproduce(
        args.out, quick=args.quick, workers=args.workers, log_line=lambda text: print(text, file=sys.stderr, flush=True)
    )
    return 0


def cmd_validate(args) -> int:
    params = load_parameters(args.file)
    params.check_method()
    used = params.settings_used(path=args.path)
    print(f"{args.file}: valid for method = {params.method}{' with the engulfment path' if args.path else ''}")
    print(f"  settings used: {', '.join(f'[{s}]' for s in used)}")
    unused = [s for s in ("segregated", "path", "kinetics") if s not in used]
    if unused:
        print(f"  not used (not checked against the cell): {', '.join(f'[{s}]' for s in unused)}")
    if params.method == "segregated":
        low, high = params.segregated_semiaxis_range_um()
        print(f"  segregated range of a: {low:.4g}-{high:.4g} um")
    if args.verbose:
        print(params.to_toml())
    return 0


def _image_files(images: list[str], groups: list[str]) -> list[tuple[str, str]]:
    """(file, group) for each image: folders give their TIFFs, globs their matches;
    ``--group NAME=GLOB`` adds its matches labelled NAME (an image in no group: "")."""
    import glob

    def expand(pattern: str) -> list[str]:
        path = Path(pattern)
        if path.is_dir():
            return sorted(str(p) for p in path.iterdir() if p.suffix.lower() in (".tif", ".tiff"))
        if any(c in pattern for c in "*?["):
            matches = sorted(glob.glob(pattern))
            if not matches:
                raise ParameterError(f"no file matches {pattern!r}")
            return matches
        return [pattern]

    files = [(f, "") for pattern in images for f in expand(pattern)]
    for spec in groups:
        name, sep, pattern = spec.partition("=")
        if not sep or not name.strip() or not pattern.strip():
            raise ParameterError(f"--group {spec!r}: expected NAME=GLOB, e.g. bead=with/*.tif")
        files += [(f, name.strip()) for f in expand(pattern.strip())]
    if not files:
        raise ParameterError("no image given: name files, folders or globs, or --group NAME=GLOB")
    return files


def _psf_sigmas(text: str | None) -> tuple[float, ...] | None:
    """--psf-sigma-um XY[,Z] -> (y, x) or (z, y, x) sigmas (um)."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (1, 2) or not all(v > 0 for v in values):
        raise ParameterError(f"--psf-sigma-um {text!r}: expected XY or XY,Z (Gaussian sigmas, um, > 0)")
    return (values[0], values[0]) if len(values) == 1 else (values[1], values[0], values[0])


def _nucleus_psf(args) -> tuple[float, ...] | None:
    """The PSF's sigmas (um) from --psf-sigma-um, or from the optics (--na, --wavelength-nm,
    --refractive-index, with --pinhole-au for a confocal): (z, y, x), of which a 2D image
    uses (y, x)."""
    optics = {"--na": args.na, "--wavelength-nm": args.wavelength_nm, "--refractive-index": args.refractive_index}
    given = [name for name, value in optics.items() if value is not None]
    if args.psf_sigma_um is not None and given:
        raise ParameterError(f"--psf-sigma-um and {', '.join(given)}: give the PSF's sigmas or the optics, not both")
    if not given:
        if args.pinhole_au is not None or args.excitation_wavelength_nm is not None:
            raise ParameterError("--pinhole-au and --excitation-wavelength-nm need --na, --wavelength-nm and "
                                 "--refractive-index: the PSF is computed from the optics")  # fmt: skip
        return _psf_sigmas(args.psf_sigma_um)
    if len(given) < len(optics):
        missing = ", ".join(name for name in optics if name not in given)
        raise ParameterError(f"the PSF from the optics needs {', '.join(optics)}: {missing} missing")
    lateral, axial = _imaging().psf_sigmas_um(
        args.wavelength_nm, args.na, args.refractive_index, args.pinhole_au, args.excitation_wavelength_nm
    )
    kind = "wide-field" if args.pinhole_au is None else f"confocal, pinhole {args.pinhole_au:g} AU"
    print(f"PSF from the optics ({kind}, NA {args.na:g}, n {args.refractive_index:g}, {args.wavelength_nm:g} nm): "
          f"sigma_xy = {lateral:.4f} um, sigma_z = {axial:.4f} um")  # fmt: skip
    return (axial, lateral, lateral)


def _imaging():
    """nucdeform.imaging, or a clear error when the imaging extra is not installed."""
    try:
        from . import imaging
    except ImportError as error:
        raise ParameterError(str(error)) from None
    return imaging


def cmd_measure_nuclei(args) -> int:
    from .orchestration.measurement import measure_images

    _imaging()  # the extra installed, or a clear error
    out = check_output_folder(args.out)
    files = _image_files(args.images or [], args.group or [])
    measured = measure_images(
        files,
        labels=args.labels,
        channel=args.channel,
        pixel_size_um=args.pixel_size_um,
        z_step_um=args.z_step_um,
        axes=args.axes,
        frame_interval_s=args.frame_interval_s,
        smoothing_um=args.smoothing_um,
        threshold=args.threshold,
        min_size_um=args.min_size_um,
        keep_border=args.keep_border,
        declump_depth_um=args.declump_um,
        max_displacement_um=args.max_displacement_um,
        psf_sigma_um=_nucleus_psf(args),
    )
    written = measured.save(out)
    for image in measured.images:
        if image.error:
            print(f"error: {image.error}", file=sys.stderr)
            continue
        if image.empty:
            dropped = "" if args.keep_border else ", nuclei touching the border dropped"
            print(f"warning: {image.file}: no nucleus found ({image.how}, --min-size-um {args.min_size_um:g}{dropped})",
                  file=sys.stderr)  # fmt: skip
        print(f"{image.file}: {len(image.rows)} nuclei in {image.frames} frame(s) ({image.how}, {image.pixel_text}); "
              f"overlay {written[f'overlay:{image.file}']}", file=sys.stderr)  # fmt: skip
        if image.frames == 1:
            for row in image.rows:
                print(f"  nucleus {row['label']}: semiaxes {row['major_semiaxis_um']:.3f} / "
                      f"{row['minor_semiaxis_um']:.3f} um, aspect ratio {row['aspect_ratio']:.3f}")  # fmt: skip
    for g in measured.groups() if measured.grouped else []:
        print(f"group {g['group'] or '(none)'}: n = {g['n']}, c/a {g['mean_aspect_ratio']:.3f} "
              f"+- {g['sd_aspect_ratio']:.3f} (median {g['median_aspect_ratio']:.3f})")  # fmt: skip
    if measured.grouped:
        print(f"-> {written['groups']}, {written['groups_figure']}", file=sys.stderr)
    for movie in measured.movies:
        tracks = {r["track_id"] for r in movie.rows}
        print(f"{movie.file}: {len(tracks)} track(s) over {len({r['frame'] for r in movie.rows})} frames; "
              f"{written[f'movie:{movie.file}']}")  # fmt: skip
    table = written["table"]
    print(f"{len(measured.rows)} nuclei -> {table} (nucdeform fit --data {table})", file=sys.stderr)
    if not measured.rows:
        raise ComputationError(
            f"no nucleus found in any of the {len(files)} image(s): check the channel, --threshold and "
            "--min-size-um against the overlays written beside the table"
        )
    if measured.failed:
        print(f"NOT MEASURED ({len(measured.failed)}): {', '.join(i.file for i in measured.failed)}", file=sys.stderr)
        return 1
    return 0


def cmd_measure_thickness(args) -> int:
    from .orchestration.measurement import measure_layer

    _imaging()  # the extra installed, or a clear error
    check_output_folder(args.out)
    measured = measure_layer(args.image, [_line(text) for text in (args.line or [])], lines_file=args.lines,
                             channel=args.channel, pixel_size_um=args.pixel_size_um, axes=args.axes,
                             width_px=args.width_px,
                             background=args.background, wavelength_nm=args.wavelength_nm, numerical_aperture=args.na,
                             pinhole_au=args.pinhole_au, excitation_wavelength_nm=args.excitation_wavelength_nm,
                             z_index=args.z_index, psf_sigma_um=args.psf_sigma_um)  # fmt: skip
    if measured.psf_source.startswith("from the optics"):
        print(f"lateral PSF {measured.psf_source}: sigma = {1e3 * measured.psf_sigma_um:.0f} nm (Zhang et al. 2007)")
    widths = measured.widths
    for k, w in enumerate(widths):
        flag = " BELOW THE DIFFRACTION LIMIT (not resolved)" if w.below_diffraction_limit else ""
        through = f", width {w.width_nm:.0f} +- {1e3 * w.fit.width_sd_um:.0f} nm through the PSF" if w.fit else ""
        print(f"line {k + 1} {w.line}: FWHM {w.fwhm_nm:.0f} nm{through}{flag}")
    if widths[0].diffraction_limit_nm is not None:
        print(f"diffraction limit 0.51 lambda/NA = {widths[0].diffraction_limit_nm:.0f} nm")
    written = measured.save(args.out)
    print(f"-> {written['table']}, {written['figure']}", file=sys.stderr)
    return 0


def _line(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4:
        raise ParameterError(f"--line {text!r}: expected x0,y0,x1,y1 (pixels)")
    return values


def cmd_verify(args) -> int:
    from .orchestration.verification import run_verification

    if args.out:
        check_output_folder(args.out)

    shown = []

    def show(check) -> None:
        if not shown:  # the header once the cases are known to be valid and the first check is made
            print(f"{'case':<72} {'quantity':<38} {'error':>9} {'bound':>9}")
        shown.append(check)
        mark = "ok" if check.passed else "FAILED"
        print(f"{check.case:<72} {check.what:<38} {check.error:9.2e} {check.bound:9.0e}  {mark}", flush=True)

    report = run_verification(args.case, on_check=show)
    print(report.message.split(";")[0])
    if args.out:
        report.save(args.out)
    return 0 if report.converged else 1


def cmd_show(args) -> int:
    print(_parameters(args).to_toml(ranges=True), end="")
    return 0


def _solve_parser(sub) -> None:
    p = sub.add_parser(
        "solve",
        help="full-engulfment equilibrium (default: the paper's best fit, "
        "E_s = 60 kPa, nu_s = 0.3; --set method=segregated for the paper's "
        "contact-ellipsoid method)",
    )
    _add_parameter_options(p)
    p.add_argument("--out", default="nucdeform-out", metavar="DIR", help="output folder (default: nucdeform-out)")
    p.add_argument(
        "--check-mesh",
        action="store_true",
        help="also solve on a mesh half the size and report each quantity's relative change "
        "(the discretisation error; result.json: discretisation_error); coupled method",
    )
    p.set_defaults(func=cmd_solve)


def _contact_ellipsoid_parser(sub) -> None:
    p = sub.add_parser(
        "contact-ellipsoid",
        help="the segregated method's two subproblems at one rigid "
        "ellipsoid (a, c): energies, wall thickness, contact extents",
    )
    _add_parameter_options(p)
    p.add_argument("--a", type=float, required=True, metavar="A", help="equatorial semiaxis (um)")
    p.add_argument("--c", type=float, required=True, metavar="C", help="polar semiaxis (um)")
    p.add_argument("--out", metavar="DIR", help="also write DIR/contact_ellipsoid.json")
    p.set_defaults(func=cmd_contact_ellipsoid)


def _path_parser(sub) -> None:
    p = sub.add_parser(
        "path",
        help="the engulfment path: the nucleus moved along the tube, the force on the "
        "bead (nN) against its position (um), f_max and the filament density",
    )
    _add_parameter_options(p)
    p.add_argument("--out", default="nucdeform-path", metavar="DIR", help="output folder (default: nucdeform-path)")
    p.add_argument("--no-fields", action="store_true", help="do not write the VTU fields of every position")
    p.set_defaults(func=cmd_path)


ASSAY_COMMANDS = {
    "indent": ("indentation: the nucleus on a rigid substrate pressed by a rigid sphere or plate; force (nN) "
               "against depth (um) and the modulus a Hertz fit would report", "cmd_indent"),
    "aspirate": ("micropipette aspiration: the nucleus sucked into a rigid pipette; aspirated length (um) against "
                 "suction (kPa) and the modulus Theret's law would report", "cmd_aspirate"),
    "transit": ("transit through a constriction: the nucleus pushed into a rigid channel; force (nN) against its "
                "position (um), the entry force and pressure, and whether it passes", "cmd_transit"),
}  # fmt: skip


def _assay_parsers(sub) -> None:
    for name, (text, command) in ASSAY_COMMANDS.items():
        p = sub.add_parser(name, help=text)
        _add_parameter_options(p)
        default = f"nucdeform-{name}"
        p.add_argument("--out", default=default, metavar="DIR", help=f"output folder (default: {default})")
        p.add_argument(
            "--check-mesh",
            action="store_true",
            help="also run the curve on a mesh half the size (its poles too) and report each number's relative "
            "change and the response's along the curve (result.json: discretisation_error)",
        )
        p.set_defaults(func=globals()[command])


def _sweep_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="solve a grid of parameters (resumable; process pool or Dask cluster); one folder per point and sweep.csv",
    )
    _add_parameter_options(p)
    p.add_argument(
        "--grid",
        action="append",
        metavar="NAME=SPEC",
        help="name=start:stop:count (linear) or name=v1,v2,... (repeatable: the cartesian product)",
    )
    p.add_argument("--method", choices=["coupled", "segregated"], help="override the method")
    p.add_argument("--path", action="store_true", help="also follow the engulfment path at each point")
    p.add_argument(
        "--assay",
        choices=tuple(ASSAY_SECTION),
        help="run this assay's curve at each point instead of the engulfment (its tool's settings may be swept)",
    )
    p.add_argument("--out", default="nucdeform-sweep", metavar="DIR", help="output folder (default: nucdeform-sweep)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster, e.g. tcp://host:8786")
    p.add_argument("--retry-failed", action="store_true", help="rerun the points that failed before")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a different sweep found in --out (without it, such a folder is refused; the same sweep resumes)",
    )
    p.add_argument(
        "--warm-start",
        action="store_true",
        help="continue each point from its neighbour in E_s (coupled method; 3-4x fewer iterations)",
    )
    p.set_defaults(func=cmd_sweep)


def _fit_parser(sub) -> None:
    p = sub.add_parser(
        "fit",
        help="the shell's Young's modulus (kPa) from an observed aspect ratio "
        "(and optionally the actin thickness, nm); --set method=segregated for the "
        "paper's method",
    )
    _add_parameter_options(p)
    p.add_argument("--aspect-ratio", type=float, help="observed c/a (mean)")
    p.add_argument(
        "--aspect-ratio-sd", type=float, help="its standard deviation (> 0; without it: the best fit, no interval)"
    )
    p.add_argument("--thickness-nm", type=float, help="observed actin thickness at contact (nm)")
    p.add_argument("--thickness-sd-nm", type=float, help="its standard deviation (nm)")
    p.add_argument("--poisson-ratio", type=float, help="the shell's Poisson ratio, fixed (default: the parameters')")
    p.add_argument(
        "--poisson-range",
        metavar="LOW:HIGH[:N]",
        help="fit at N Poisson ratios (default 4; with --from-sweep: the sweep's own in the range) "
        "and say whether the data identify nu_s; writes the chi2 surface (likelihood.png) with --out",
    )
    p.add_argument(
        "--data",
        metavar="FILE.csv",
        action="append",
        help="per-cell measurements: aspect_ratio and/or thickness_nm columns, e.g. nucdeform measure's "
        "nuclei.csv and thickness.csv (repeatable); with --assay, the measured curve; as NAME=FILE (NAME "
        "indentation, aspiration, transit or engulfment), repeated, a joint fit of one E_s to all",
    )
    p.add_argument("--from-sweep", metavar="DIR", help="interpolate a finished sweep's table instead of solving")
    p.add_argument(
        "--assay",
        choices=tuple(ASSAY_SECTION),
        help="fit E_s to an assay's measured curve, --data FILE.csv with the columns the assay writes "
        "(optionally force_sd_nN / aspirated_length_sd_um); the assay's settings by --set",
    )
    p.add_argument(
        "--fit",
        metavar="NAME",
        help="with --assay: the setting fitted instead of E_s: nucleus.core_youngs_modulus_kPa (a solid interior), "
        "nucleus.interior_bulk_modulus_kPa (a compressible fluid; over --min-kPa/--max-kPa) or nucleus.poisson_ratio "
        "(over 0-0.49)",
    )
    p.add_argument(
        "--population",
        metavar="CELLS.csv",
        help="a hierarchical Bayesian fit of a population's moduli: one row per cell (aspect_ratio, optionally "
        "aspect_ratio_sd, width_nm / width_sd_nm, or an assay's max_force_nN / max_force_sd_nN, "
        "max_aspirated_length_um / max_aspirated_length_sd_um, entry_force_nN / entry_force_sd_nN; geometry columns "
        "named as parameters); measure's nuclei.csv as is",
    )
    p.add_argument("--surrogate", metavar="DIR", help="with --population: a surrogate (nucdeform surrogate build)")
    p.add_argument("--fit-poisson-ratio", action="store_true", help="with --population: nu_s shared and fitted")
    p.add_argument("--sigma-scale", type=float, default=0.5,
                   help="with --population: sigma_pop's half-normal prior scale (ln units, default 0.5)")  # fmt: skip
    p.add_argument("--chains", type=int, default=4, help="with --population: NUTS chains (default 4)")
    p.add_argument("--warmup", type=int, default=1000, help="with --population: warm-up draws per chain")
    p.add_argument("--draws", type=int, default=1000, help="with --population: kept draws per chain")
    p.add_argument("--seed", type=int, default=0, help="with --population: the sampler's seed")
    p.add_argument("--workers", type=int, metavar="N", help="with --population and no --surrogate: the sweep's workers")
    p.add_argument("--min-kPa", type=float, default=10.0, help="lowest E_s searched (default 10 kPa)")
    p.add_argument("--max-kPa", type=float, default=200.0, help="highest E_s searched (default 200 kPa)")
    p.add_argument("--out", metavar="DIR", help="write DIR/fit.json")
    p.set_defaults(func=cmd_fit)


def _surrogate_parser(sub) -> None:
    p = sub.add_parser("surrogate", help="a surrogate of the model (c/a, actin thickness, or an assay's number) over "
                       "a box of parameters")  # fmt: skip
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    q = actions.add_parser("build", help="solve the box's grid and a held-out sample, fit the polynomials, write DIR")
    _add_parameter_options(q)
    q.add_argument("--box", action="append", metavar="NAME=LOW:HIGH:COUNT",
                   help="an input and its training grid (repeatable; nucleus.youngs_modulus_kPa required, moduli "
                   "log-spaced; nucleus.outer_radius_um moves the inner radius with it; default: E_s 10-300 kPa (8), "
                   "nu_s 0.1-0.45 (4), outer radius 2.3-3.1 um (4))")  # fmt: skip
    q.add_argument("--validation-points", type=int, default=16, help="held-out solves (Sobol sample; default 16)")
    q.add_argument("--assay", choices=tuple(ASSAY_SECTION),
                   help="solve this assay's curve at each point and learn the end of it (indentation: "
                   "max_force_nN; aspiration: max_aspirated_length_um; transit: entry_force_nN), not the "
                   "engulfment's c/a")  # fmt: skip
    q.add_argument("--seed", type=int, default=0, help="the validation sample's seed")
    q.add_argument("--out", default="nucdeform-surrogate", metavar="DIR", help="output folder (resumable)")
    q.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores)")
    q.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster, e.g. tcp://host:8786")
    q.set_defaults(func=cmd_surrogate)


def _reproduce_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="the paper's Fig 4, Fig 5 and Fig S6 and report.md with the headline "
        "numbers of both methods next to the paper's",
    )
    p.add_argument("--out", default="nucdeform-reproduce", metavar="DIR", help="output folder")
    p.add_argument("--quick", action="store_true", help="coarse mesh and fewer points (a few minutes)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes for the sweep")
    p.set_defaults(func=cmd_reproduce)


def _measure_parser(sub) -> None:
    p = sub.add_parser(
        "measure",
        help="measurements from fluorescence images (TIFF / OME-TIFF): nuclear aspect "
        "ratios, actin-layer thickness (FWHM); CSVs for nucdeform fit --data",
    )
    measure = p.add_subparsers(dest="what", required=True)
    _measure_nuclei_parser(measure)
    _measure_thickness_parser(measure)


def _image_options(q) -> None:
    q.add_argument("--channel", type=int, help="channel index (0-based), needed when the file has several")
    q.add_argument("--pixel-size-um", type=float, help="pixel size (um; default: from the file's metadata)")
    q.add_argument("--axes", help="the file's axes where it does not name them: ZYX, TYX, TZYX, CZYX... "
                   "(default: the file's; a 3-D array with --z-step-um is a z-stack)")  # fmt: skip
    q.add_argument("--out", default="nucdeform-measure", metavar="DIR", help="output folder")


def _measure_nuclei_parser(measure) -> None:
    q = measure.add_parser("nuclei", help="nuclei: segment and measure every nucleus (semiaxes by moments, um)")
    q.add_argument(
        "images", nargs="*", metavar="IMAGE", help="2D images, z-stacks or time-lapses; folders and globs too"
    )
    q.add_argument(
        "--group",
        action="append",
        metavar="NAME=GLOB",
        help="label the files GLOB matches as group NAME (repeatable), e.g. bead=with/*.tif: a summary per group",
    )
    _image_options(q)
    q.add_argument("--z-step-um", type=float, help="z step of a stack (um; default: from the metadata)")
    q.add_argument("--smoothing-um", type=float, default=0.1, help="Gaussian smoothing sigma (um, default 0.1)")
    q.add_argument(
        "--threshold",
        default="otsu_two_pass",
        help="otsu_two_pass (default: Otsu, then a second Otsu "
        "level for dim nuclei where one stands clear of the noise), otsu, li, triangle, or an intensity",
    )
    q.add_argument(
        "--min-size-um",
        type=float,
        default=2.0,
        help="drop objects with an equivalent diameter below this (um, default 2)",
    )
    q.add_argument("--keep-border", action="store_true", help="keep nuclei touching the image's border")
    q.add_argument("--declump-um", type=float, default=0.3, help="split touching nuclei whose neck is this much "
                   "narrower, in radius, than both (um, default 0.3; 0: no splitting)")  # fmt: skip
    q.add_argument(
        "--frame-interval-s", type=float, help="time between the frames of a time-lapse (s; default: the metadata's)"
    )
    q.add_argument(
        "--max-displacement-um",
        type=float,
        default=5.0,
        help="how far a nucleus may move between frames to be linked (um, default 5)",
    )
    q.add_argument(
        "--psf-sigma-um",
        metavar="XY[,Z]",
        help="the PSF's Gaussian sigmas (um; XY alone for 2D images): the semiaxes from the nuclei's light with "
        "the PSF's blur removed (a confocal's axial blur no longer stretches them along z)",
    )
    _optics_options(q)
    q.add_argument(
        "--refractive-index",
        type=float,
        help="the immersion medium's refractive index (oil 1.518, water 1.333, air 1), for the axial PSF",
    )
    q.add_argument(
        "--labels",
        action="append",
        metavar="FILE",
        help="a label image (Cellpose, StarDist...) of each image, in their order, replacing the threshold",
    )
    q.set_defaults(func=cmd_measure_nuclei)


def _measure_thickness_parser(measure) -> None:
    q = measure.add_parser("thickness", help="thickness: FWHM of the layer along lines (nm)")
    q.add_argument("image", metavar="IMAGE")
    _image_options(q)
    q.add_argument("--line", action="append", metavar="x0,y0,x1,y1", help="a line in pixels (repeatable)")
    q.add_argument("--lines", metavar="FILE.csv", help="lines from a CSV with columns x0,y0,x1,y1 (pixels)")
    q.add_argument("--width-px", type=float, default=1.0, help="average over this many parallel lines")
    q.add_argument(
        "--background",
        type=float,
        help="background intensity (default: median of the profile's outer 15%% at both ends)",
    )
    _optics_options(q)
    q.add_argument("--z-index", type=int, help="the plane of a z-stack to measure (0-based)")
    q.add_argument(
        "--psf-sigma-um",
        type=float,
        help="the lateral PSF's Gaussian sigma (um): fit the layer's width through it (width_nm); default: "
        "from --na and --wavelength-nm when both are given",
    )
    q.set_defaults(func=cmd_measure_thickness)


def _optics_options(q) -> None:
    """The optics the PSF is computed from (nucdeform.imaging.psf), one wording for both measurements."""
    q.add_argument("--na", type=float, help="the objective's numerical aperture, for the PSF from the optics")
    q.add_argument("--wavelength-nm", type=float, help="the emission wavelength (nm), for the PSF from the optics")
    q.add_argument("--pinhole-au", type=float, help="a confocal's pinhole (Airy units), for the PSF from the optics")
    q.add_argument("--excitation-wavelength-nm", type=float, help="a confocal's excitation wavelength (nm)")


def _validate_config_parser(sub) -> None:
    p = sub.add_parser(
        "validate-config",
        help="check a TOML configuration file against the method it names, and say which settings that method uses",
    )
    p.add_argument("file")
    p.add_argument("--path", action="store_true", help="also the engulfment path's settings ([path])")
    p.set_defaults(func=cmd_validate)


def _kinetics_parser(sub) -> None:
    p = sub.add_parser(
        "kinetics",
        help="the time course of engulfment: the layer's force-velocity law along the push-in path "
        "(z(t), f(t), c/a(t), the time to engulf, s), the minimal filament density (nm^-2), a fit to a movie",
    )
    _add_parameter_options(p)
    p.add_argument(
        "--path-from",
        metavar="DIR",
        help="a push-in path folder (nucdeform path --out DIR --set path.direction=push_in); default: compute it",
    )
    p.add_argument(
        "--fit-to",
        metavar="CSV",
        help="fit v0 and rho_a to c/a(t) of a measure-nuclei table (columns time_s, aspect_ratio, track_id)",
    )
    p.add_argument("--track", metavar="ID", help="the track of --fit-to to fit (needed when it has several)")
    p.add_argument("--fix", choices=("velocity", "density"), help="fix v0 or rho_a at its setting, fit the other")
    p.add_argument("--out", default="nucdeform-kinetics", metavar="DIR", help="output folder")
    p.set_defaults(func=cmd_kinetics)


def _verify_parser(sub) -> None:
    p = sub.add_parser(
        "verify",
        help="the verification suite: finite elements against radial BVP solutions, Lame, finite differences "
        "and limits, each error beside its bound (exit status 1 if any exceeds it)",
    )
    p.add_argument("--case", action="append", metavar="NAME", help="run only this case (repeatable)")
    p.add_argument("--out", metavar="DIR", help="also write verification.json and verification.csv into DIR")
    p.set_defaults(func=cmd_verify)


def _show_config_parser(sub) -> None:
    p = sub.add_parser("show-config", help="print the parameters (defaults plus overrides) as TOML")
    _add_parameter_options(p)
    p.set_defaults(func=cmd_show)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="nucdeform", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="log solver steps; on an error, print its traceback"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _solve_parser(sub)
    _contact_ellipsoid_parser(sub)
    _path_parser(sub)
    _assay_parsers(sub)
    _kinetics_parser(sub)
    _sweep_parser(sub)
    _fit_parser(sub)
    _surrogate_parser(sub)
    _reproduce_parser(sub)
    _measure_parser(sub)
    _validate_config_parser(sub)
    _verify_parser(sub)
    _show_config_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    # the command line draws to files: Agg, unless the user chose a backend (the
    # library itself never switches one, so a notebook keeps its inline backend)
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    try:
        with invoked_as(sys.argv[1:] if argv is None else list(argv)):
            return args.func(args)
    except NucdeformError as error:
        # the user's input or a failed computation: one line, naming what is at fault
        if args.verbose:
            traceback.print_exc()
        print(f"error: {error}", file=sys.stderr)
        return error.exit_status
    except KeyboardInterrupt:
        print("interrupted: nothing was written for the unfinished work", file=sys.stderr)
        return 130
    except OSError as error:  # the file system refused (full, permissions changed during the run)
        if args.verbose:
            traceback.print_exc()
        where = f" {error.filename}" if error.filename else ""
        print(f"error:{where}: {error.strerror or error}", file=sys.stderr)
        return 1
    except Exception as error:
        if args.verbose:
            raise
        print(
            f"error: an unexpected failure inside nucdeform ({type(error).__name__}: {error}); rerun with "
            "--verbose for the traceback, and please report it",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
