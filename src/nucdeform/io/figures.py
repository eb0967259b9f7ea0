"""Figures (matplotlib). The backend is the caller's: a notebook keeps its own;
the command line picks Agg (``MPLBACKEND``, set by :func:`nucdeform.cli.main`).

Every figure function draws into ``ax`` (a new figure when None; a sequence
of axes for the figures of several panels) and returns the figure;
:func:`save_figure` writes one to a file and closes it.

``cross_section_figure``: the deformed r-z cross-section of both bodies,
mirrored about the axis, coloured by the strain-energy density in kPa (like
the paper's Fig 4).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import matplotlib.tri as mtri
import numpy as np

from ..model.quantities import QUANTITIES

__all__ = [
    "save_figure",
    "cross_section_figure",
    "force_position_figure",
    "pressure_profiles_figure",
    "figS8_figure",
    "revolved_figure",
    "energy_curves_figure",
    "path_figures",
    "likelihood_figure",
    "fig4_figure",
    "fig5_figure",
    "interiors_figure",
    "kinetics_figure",
    "kinetics_fit_figure",
    "quad9_triangles",
]

# each 9-node quad (VTK order) as 8 triangles around its centre node 8
_SPLIT = np.array([[0, 4, 8], [4, 1, 8], [1, 5, 8], [5, 2, 8], [2, 6, 8], [6, 3, 8], [3, 7, 8], [7, 0, 8]])


def save_figure(fig, path: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (the format from its suffix) and close it."""
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _axes(ax, figsize):
    """``ax`` and its figure, or a new figure with one axes."""
    if ax is None:
        return plt.subplots(figsize=figsize)
    return ax.figure, ax


def _finish(fig, ax, title: str = ""):
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    return fig


def quad9_triangles(cells: np.ndarray) -> np.ndarray:
    return cells[:, _SPLIT].reshape(-1, 3)


def _draw_energy_density(ax, fields, vmax: float | None = None):
    """The deformed bodies, mirrored about the axis, coloured by the energy density."""
    values = [np.maximum(body["energy_density_kPa"], 0.0) for body in fields]
    if vmax is None:
        vmax = max(float(np.percentile(v, 99.5)) for v in values)
    image = None
    for body, v in zip(fields, values):
        xy = body.deformed_um
        tri = quad9_triangles(body.cells)
        for sign in (1.0, -1.0):
            triangulation = mtri.Triangulation(sign * xy[:, 0], xy[:, 1], tri)
            image = ax.tripcolor(triangulation, v, shading="gouraud", cmap="viridis", vmin=0.0, vmax=vmax)
    ax.set_aspect("equal")
    return image


def cross_section_figure(fields, ax=None, title: str = ""):
    """The deformed r-z cross-section of the bodies (``fields``: their
    :class:`~nucdeform.io.fields.BodyFields`), mirrored about the axis and coloured by
    the strain-energy density (kPa), like the paper's Fig 4."""
    fig, ax = _axes(ax, (4.5, 8))
    image = _draw_energy_density(ax, fields)
    fig.colorbar(image, ax=ax, label="strain energy density (kPa)", shrink=0.7)
    ax.set_xlabel("r (um)")
    ax.set_ylabel("z (um)   (free edge at 0, base on the bead at the top)")
    return _finish(fig, ax, title)


def energy_curves_figure(curves: dict[float, list], ax=None, title: str = "", minima: dict[float, float] | None = None):
    """E_tot against a (the paper's Fig S6): ``curves`` maps E_s (kPa) to curve points
    (objects with ``equatorial_semiaxis_um`` and ``energy_total_fJ``); ``minima``
    maps E_s to the equilibrium a (um), marked on its curve."""
    fig, ax = _axes(ax, (5.5, 4))
    for modulus, curve in sorted(curves.items()):
        points = sorted((p.equatorial_semiaxis_um, p.energy_total_fJ) for p in curve if p.converged)
        if not points:
            continue
        a, energy = np.array(points).T
        (line,) = ax.plot(a, energy, "o-", ms=3, label=f"E_s = {modulus:g} kPa")
        if minima and modulus in minima:
            best = int(np.argmin(np.abs(a - minima[modulus])))
            ax.plot(a[best], energy[best], "*", ms=12, color=line.get_color())
    ax.set_xlabel("equatorial semiaxis a of the contact ellipsoid (um)")
    ax.set_ylabel("total elastic energy E_N + E_T (fJ)")
    ax.legend(fontsize=8)
    return _finish(fig, ax, title)


def force_position_figure(path, ax=None):
    """Force against the nucleus's position along an engulfment ``path`` (like the
    paper's Fig S7B), the snaps shaded and the indirect estimate marked."""
    z = np.array([p.z_nuc_um for p in path.points])
    force = np.array([p.direct_force_nN for p in path.points])
    holding = np.array([p.holding_force_nN for p in path.points])
    fig, ax = _axes(ax, (5.5, 4))
    # a snap-through is a jump between two equilibria, not a curve: break the line there
    snaps = [snap.details for snap in path.snaps]
    breaks = [k for k in range(1, len(z)) for snap in snaps if abs(snap["z_after_um"] - z[k]) < 1e-9]
    pieces = np.split(np.arange(len(z)), breaks)
    for n, piece in enumerate(pieces):
        ax.plot(
            z[piece],
            force[piece],
            "o-",
            ms=3,
            color="tab:blue",
            label="direct: -(axial reaction of the bead on the base)" if n == 0 else None,
        )
    for n, snap in enumerate(snaps):
        ax.axvspan(
            min(snap["z_before_um"], snap["z_after_um"]),
            max(snap["z_before_um"], snap["z_after_um"]),
            color="0.85",
            zorder=0,
            label=f"snap-through ({snap['energy_released_fJ']:.2f} fJ released)" if n == 0 else None,
        )
    ax.plot(z, holding, "x", ms=4, color="tab:orange", label="holding force on the nucleus")
    indirect = path.summary.get("indirect_force_nN", np.nan)
    if np.isfinite(indirect):
        full = path.points[0] if path.direction == "pull_out" else path.points[-1]
        ax.plot([full.z_nuc_um], [indirect], "r*", ms=12, label="indirect (paper's), full engulfment")
    ax.set_xlabel("z_nuc, nucleus centre from the free edge (um)")
    ax.set_ylabel("axial force (nN)")
    ax.legend(fontsize=7)
    return _finish(fig, ax, f"{path.direction}: {path.stop_reason[:70]}")


def pressure_profiles_figure(path, ax=None):
    """Contact-pressure profiles along the tube at up to six positions of an engulfment
    ``path`` (like the paper's Fig S7A)."""
    fig, ax = _axes(ax, (5.5, 4))
    chosen = np.unique(np.linspace(0, len(path.points) - 1, min(6, len(path.points))).round().astype(int))
    for k in chosen:
        p = path.points[k]
        order = np.argsort(p.profile["z_um"])
        ax.plot(p.profile["z_um"][order], p.profile["pressure_kPa"][order], label=f"z_nuc = {p.z_nuc_um:.2f} um")
    ax.set_xlabel("z along the tube (um)")
    ax.set_ylabel("contact pressure (kPa)")
    ax.legend(fontsize=7)
    return _finish(fig, ax)


def path_figures(path, directory) -> list[Path]:
    """force_vs_position.png and pressure_profiles.png of an engulfment ``path``."""
    directory = Path(directory)
    return [
        save_figure(force_position_figure(path), directory / "force_vs_position.png"),
        save_figure(pressure_profiles_figure(path), directory / "pressure_profiles.png"),
    ]


def likelihood_figure(surface: dict, ax=None, best: dict | None = None, title: str = ""):
    """chi2 over (E_s, nu_s) (the likelihood is exp(-chi2 / 2)), the best fit marked."""
    E = np.array(surface["youngs_moduli_kPa"])
    nu = np.array(surface["poisson_ratios"])
    chi2 = np.array(surface["chi2"])
    fig, ax = _axes(ax, (5.5, 4))
    if len(nu) > 1:
        image = ax.contourf(E, nu, chi2, levels=20, cmap="viridis_r")
        fig.colorbar(image, ax=ax, label="chi2 (misfit in standard deviations squared)")
        ax.set_ylabel("nu_s")
    else:
        ax.plot(E, chi2[0], "o-")
        ax.set_ylabel("chi2")
    if best is not None:
        ax.plot(
            [best["youngs_modulus_kPa"]], [best["poisson_ratio"]] if len(nu) > 1 else [best["chi2_min"]], "r*", ms=14
        )
    ax.set_xscale("log")
    ax.set_xlabel("E_s (kPa)")
    return _finish(fig, ax, title)


def fig4_figure(results: dict, ax=None):
    """The paper's Fig 4: fully engulfed cross-sections side by side (``results`` maps
    E_s in kPa to a result with ``fields()`` and ``quantities``), one colour scale of
    the energy density (kPa). ``ax``: one axes per result."""
    count = max(1, len(results))
    if ax is None:
        fig, axes = plt.subplots(1, count, figsize=(3.0 * count, 5.5), squeeze=False)
        axes = list(axes[0])
    else:
        axes = list(ax)
        fig = axes[0].figure
    panels = {modulus: result.fields() for modulus, result in results.items()}
    vmax = max(
        (float(np.percentile(np.maximum(b["energy_density_kPa"], 0.0), 99.5)) for p in panels.values() for b in p),
        default=1.0,
    )
    image = None
    for axes_k, (modulus, result) in zip(axes, sorted(results.items())):
        image = _draw_energy_density(axes_k, panels[modulus], vmax)
        q = result.quantities
        axes_k.set_title(f"E_s = {modulus:g} kPa", fontsize=9)
        axes_k.set_xlabel(f"a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um", fontsize=8)
    if image is not None:
        fig.colorbar(image, ax=axes, label="strain energy density (kPa)", shrink=0.7)
    return fig


def fig5_figure(rows: list[dict], ax=None, observed_aspect_ratio: float = 2.0):
    """The paper's Fig 5: semiaxes (A) and c/a (B) against E_s for each nu_s, from a
    sweep's rows, the observed c/a drawn. ``ax``: two axes."""
    if ax is None:
        fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    else:
        left, right = ax
        fig = left.figure
    ratios = sorted({float(r["nucleus.poisson_ratio"]) for r in rows if r["status"] == "converged"})
    for nu in ratios:
        sel = sorted(
            [
                (float(r["nucleus.youngs_modulus_kPa"]), r)
                for r in rows
                if r["status"] == "converged" and abs(float(r["nucleus.poisson_ratio"]) - nu) < 1e-12
            ],
            key=lambda pair: pair[0],
        )
        E = np.array([e for e, _ in sel])
        a = np.array([float(r["equatorial_semiaxis_um"]) for _, r in sel])
        c = np.array([float(r["polar_semiaxis_um"]) for _, r in sel])
        (line,) = left.plot(E, a, "o-", ms=3, label=f"a, nu_s = {nu:g}")
        left.plot(E, c, "s--", ms=3, color=line.get_color(), label=f"c, nu_s = {nu:g}")
        right.plot(E, c / a, "o-", ms=3, label=f"nu_s = {nu:g}")
    right.axhline(observed_aspect_ratio, color="k", lw=0.8, ls=":", label=f"observed {observed_aspect_ratio:g}:1")
    left.set_xlabel("E_s (kPa)")
    left.set_ylabel("semiaxis (um)")
    left.legend(fontsize=6)
    right.set_xlabel("E_s (kPa)")
    right.set_ylabel("c/a")
    right.legend(fontsize=7)
    return _finish(fig, right)


def interiors_figure(curves: dict[str, list[dict]], ax=None, observed: tuple[float, float] = (2.0, 0.2)):
    """c/a against E_s for each interior of the nucleus (like the paper's Fig 5B):
    ``curves`` maps a label to sweep rows (``nucleus.youngs_modulus_kPa``, ``status``,
    ``aspect_ratio``); the observed c/a +- sd is shaded; a point where the nucleus no
    longer fits the tube is marked on the axis."""
    fig, ax = _axes(ax, (6, 4.2))
    mean, sd = observed
    ax.axhspan(mean - sd, mean + sd, color="0.9", label=f"observed c/a = {mean:g} +- {sd:g}")
    for index, (label, rows) in enumerate(curves.items()):
        done = sorted((float(r["nucleus.youngs_modulus_kPa"]), float(r["aspect_ratio"])) for r in rows
                      if r["status"] == "converged")  # fmt: skip
        (line,) = ax.plot(*zip(*done), "o-", ms=3, label=label) if done else ax.plot([], [], label=label)
        misfit = [float(r["nucleus.youngs_modulus_kPa"]) for r in rows if r["status"] == "does_not_fit"]
        if misfit:
            # one row of marks per interior, so that they do not hide one another
            ax.plot(misfit, [1.03 + 0.04 * index] * len(misfit), "x", color=line.get_color(), ms=6)
    ax.set_xlabel("E_s (kPa)")
    ax.set_ylabel("c/a")
    ax.set_ylim(bottom=1.0)
    ax.legend(fontsize=7, title="x near the axis: the nucleus grows longer than the tube", title_fontsize=6)
    return _finish(fig, ax)


def kinetics_figure(course, ax=None, title: str = ""):
    """z(t), the load f(t) and c/a(t) stacked, from a kinetics
    :class:`~nucdeform.kinetics.trajectory.Trajectory` (a stall marked). ``ax``: three
    axes sharing t."""
    if ax is None:
        fig, ax = plt.subplots(3, 1, figsize=(5.5, 7), sharex=True)
    fig = ax[0].figure
    finite = np.isfinite(course.time_s)
    t = course.time_s[finite]
    for axis, values, label in (
        (ax[0], course.position_um, "nucleus position z (um)"),
        (ax[1], course.force_nN, "load on the layer f (nN)"),
        (ax[2], course.aspect_ratio, "c/a"),
    ):
        axis.plot(t, values[finite], "-", lw=1.2)
        axis.set_ylabel(label)
    if course.stalled:
        ax[0].axhline(course.stall_position_um, color="r", lw=0.8, ls="--", label="stall")
        ax[0].legend(fontsize=7)
    for jump in course.jump_times_s:
        for axis in ax:
            axis.axvline(jump, color="0.6", lw=0.6, ls=":")
    ax[2].set_xlabel("time (s)")
    law = course.law
    head = title or f"{law.law} law, v0 = {law.free_velocity_um_per_s:g} um/s, N = {law.filaments:.0f} filaments"
    return _finish(fig, ax[0], head)


def kinetics_fit_figure(times_s, aspect_ratios, fitted_times_s, fitted_ratios, ax=None, title: str = ""):
    """Measured c/a(t) over the fitted kinetics curve."""
    fig, ax = _axes(ax, (5.5, 3.8))
    ax.plot(times_s, aspect_ratios, "o", ms=3, label="measured")
    ax.plot(fitted_times_s, fitted_ratios, "-", lw=1.2, label="fitted kinetics")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("c/a")
    ax.legend(fontsize=7)
    return _finish(fig, ax, title)


def figS8_figure(rows: list[dict], ax=None, best_fit_kPa: float | None = None):
    """The paper's Fig S8: f_max (and the indirect estimate) and the area per filament end
    against E_s, from a sweep that followed the engulfment path; the best fit marked."""
    done = sorted(
        [
            (float(r["nucleus.youngs_modulus_kPa"]), r)
            for r in rows
            if r["status"] == "converged"
            and r.get("f_max_nN") not in (None, "")
            and r.get("path_completed") in (True, "True")
        ],
        key=lambda pair: pair[0],
    )
    fig, ax = _axes(ax, (5.5, 4))
    if done:
        E = np.array([e for e, _ in done])
        f_max = np.array([float(r["f_max_nN"]) for _, r in done])
        indirect = np.array([float(r["indirect_force_nN"]) for _, r in done])
        area = np.array([float(r["area_per_filament_nm2"]) for _, r in done])
        ax.plot(E, f_max, "o-", label="f_max along the path (direct)")
        ax.plot(E, indirect, "s--", label="indirect estimate (paper's method)")
        twin = ax.twinx()
        twin.plot(E, area, "^:", color="tab:green", label="area per filament end")
        twin.set_ylabel("area per filament end (nm^2), 1 pN per filament", color="tab:green")
    if best_fit_kPa is not None:
        ax.axvline(best_fit_kPa, color="k", lw=0.8, ls=":", label=f"best fit, {best_fit_kPa:.0f} kPa")
    failed = [r for r in rows if r["status"] != "converged" or r.get("path_completed") not in (True, "True")]
    title = f"{len(failed)} point(s) whose path did not reach its end (left out)" if failed else ""
    ax.set_xlabel("E_s (kPa)")
    ax.set_ylabel("force (nN)")
    ax.legend(fontsize=7, loc="upper left")
    return _finish(fig, ax, title)


def revolved_figure(body_states, ax=None, title: str = ""):
    """A 3D view of the axisymmetric state revolved about the axis (like the paper's Fig 6A):
    the nucleus's outer surface whole, the tube's outer surface cut open by a quarter."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the projection)

    if ax is None:  # a 3D axes
        fig = plt.figure(figsize=(7, 4.5))
        ax = fig.add_subplot(projection="3d")
    fig = ax.figure
    colours = {"nucleus": "tab:blue", "actin": "tab:red"}
    for body, u in body_states:
        name = body.mesh.name
        boundary = "outer"
        nodes = body.mesh.boundary_nodes(boundary)
        rz = body.deformed_points_rz(u)[nodes]
        order = np.argsort(rz[:, 1])
        r, z = rz[order, 0], rz[order, 1]
        theta = np.linspace(0.0, 2 * np.pi if name == "nucleus" else 1.5 * np.pi, 60)
        R, T = np.meshgrid(r, theta)
        Z = np.meshgrid(z, theta)[0]
        ax.plot_surface(
            Z,
            R * np.cos(T),
            R * np.sin(T),
            color=colours.get(name, "0.5"),
            alpha=0.9 if name == "nucleus" else 0.35,
            linewidth=0,
            antialiased=True,
            shade=True,
        )
    ax.set_xlabel("z (um)")
    ax.set_ylabel("x (um)")
    ax.set_zlabel("y (um)")
    ax.set_box_aspect((4, 1.2, 1.2))
    ax.view_init(elev=20, azim=-60)
    if title:
        ax.set_title(title, fontsize=9)
    return fig


def quantity_label(name: str) -> str:
    """A quantity's axis label from the registry: its label and, where it has one, its unit
    (a name that is not a quantity, as a parameter swept, is its own label)."""
    entry = QUANTITIES.get(name)
    if entry is None:
        return name
    return f"{entry.label} ({entry.unit})" if entry.unit else entry.label


def _unit(name: str) -> str | None:
    """A quantity's unit from the registry (None for a name that is not a quantity)."""
    entry = QUANTITIES.get(name)
    return None if entry is None else entry.unit


def curve_figure(rows: list[dict], x: str, ys: tuple[str, ...], ax=None, title: str = ""):
    """Columns ``ys`` of a table's ``rows`` against its column ``x`` (a saved path's or
    kinetics run's table, a sweep's), labelled from the quantities' registry; one axes,
    a twin for a second column with another unit."""
    fig, ax = _axes(ax, (5.5, 4))
    xs = np.array([np.nan if r.get(x) is None else float(r[x]) for r in rows])
    axes = [ax]
    for n, name in enumerate(ys):
        target = ax
        if n and _unit(name) != _unit(ys[0]):
            target = ax.twinx()
            axes.append(target)
        values = np.array([np.nan if r.get(name) is None else float(r[name]) for r in rows])
        target.plot(xs, values, "o-", ms=3, color=f"C{n}", label=quantity_label(name))
        target.set_ylabel(quantity_label(name))
    ax.set_xlabel(quantity_label(x))
    if len(ys) > 1:
        handles = [h for a in axes for h in a.get_legend_handles_labels()[0]]
        ax.legend(handles=handles, fontsize=7)
    return _finish(fig, ax, title)


def indentation_figure(rows: list[dict], hertz: dict, ax=None, title: str = ""):
    """An indentation curve's force against its depth, with Hertz's curve at the modulus
    its fit reports (``hertz``: depth_um, force_nN, modulus_kPa)."""
    fig, ax = _axes(ax, (5.5, 4))
    depth = [r["depth_um"] for r in rows]
    ax.plot(depth, [r["force_nN"] for r in rows], "o-", ms=3, label="nucdeform")
    if np.isfinite(hertz["modulus_kPa"]):
        ax.plot(hertz["depth_um"], hertz["force_nN"], "k--", lw=1,
                label=f"Hertz fit, E = {hertz['modulus_kPa']:.3g} kPa")  # fmt: skip
    ax.set_xlabel(quantity_label("depth_um"))
    ax.set_ylabel(quantity_label("force_nN"))
    ax.legend(fontsize=7)
    return _finish(fig, ax, title)


def data_and_model_figure(data: dict, model: dict, x: str, y: str, label: str, ax=None, title: str = ""):
    """Measured points (``data``: x, y and optionally sd) against a model's curve (``model``:
    x, y), labelled from the quantities' registry."""
    fig, ax = _axes(ax, (5.5, 4))
    ax.errorbar(data["x"], data["y"], yerr=data.get("sd"), fmt="o", ms=3, label="data")
    ax.plot(model["x"], model["y"], "-", label=label)
    ax.set_xlabel(quantity_label(x))
    ax.set_ylabel(quantity_label(y))
    ax.legend(fontsize=7)
    return _finish(fig, ax, title)


def fits_figure(parts: list[dict], joint_kPa: float, joint_interval, ax=None, title: str = ""):
    """Each data set's own fitted E_s (with its interval) against the joint fit's."""
    fig, ax = _axes(ax, (5.5, 0.4 * len(parts) + 2))
    for k, part in enumerate(parts):
        own, interval = part["own_youngs_modulus_kPa"], part["own_interval_kPa"]
        err = None if interval is None else [[own - interval[0]], [interval[1] - own]]
        ax.errorbar([own], [k], xerr=err, fmt="o", color=f"C{k}")
    ax.axvline(joint_kPa, color="k", lw=1, label=f"joint fit, {joint_kPa:.3g} kPa")
    if joint_interval is not None:
        ax.axvspan(*joint_interval, color="0.85", zorder=0)
    ax.set_yticks(range(len(parts)), [p["data"] for p in parts])
    ax.set_xlabel(quantity_label("youngs_modulus_kPa"))
    ax.legend(fontsize=7)
    return _finish(fig, ax, title)


def verification_figure(checks, ax=None, title: str = ""):
    """Each verification check's error over its bound (below 1: within it), on a log
    scale, green within its bound and red outside."""
    fig, ax = _axes(ax, (6, 0.25 * len(checks) + 1.5))
    ratios = [c.error / c.bound if c.bound > 0 else np.inf for c in checks]
    shown = [min(r, 1e3) if np.isfinite(r) else 1e3 for r in ratios]
    colours = ["tab:green" if c.passed else "tab:red" for c in checks]
    ax.barh(range(len(shown)), [max(v, 1e-6) for v in shown], color=colours)
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yticks(range(len(shown)), [f"{c.case[:28]}: {c.what[:24]}" for c in checks], fontsize=5)
    ax.set_xlabel("error / bound")
    fig.tight_layout()
    return _finish(fig, ax, title)


def layer_widths_figure(rows: list[dict], ax=None, title: str = ""):
    """The layer's FWHM and, where fitted, its width through the PSF (nm), line by line,
    from a thickness.csv table's rows."""
    fig, ax = _axes(ax, (5, 3.5))
    lines = np.arange(1, len(rows) + 1)
    for column, marker, label in (("fwhm_nm", "o", "FWHM"), ("width_nm", "s", "width through the PSF")):
        values = np.array([np.nan if r.get(column) in (None, "") else float(r[column]) for r in rows])
        if np.isfinite(values).any():
            ax.plot(lines, values, marker, label=label)
    ax.set_xlabel("line")
    ax.set_ylabel("actin layer width (nm)")
    ax.legend(fontsize=7)
    return _finish(fig, ax, title)


def _observable_label(output: str) -> str:
    if output == "aspect_ratio":
        return "c/a"
    q = QUANTITIES[output]
    return f"{q.label} ({q.unit})" if q.unit else q.label


def population_figures(fit, ax=None) -> list:
    """A population fit's three figures: the posterior of E_pop and sigma_pop, the cells'
    moduli (a forest plot, sorted), and the posterior predictive of an observable (c/a
    where measured) against the observed histogram. ``ax`` (one axes) draws only the first, E_pop's posterior."""
    e_pop = np.exp(fit.samples["log_population_modulus"].ravel())
    sigma = fit.samples["population_log_sd"].ravel()
    if ax is not None:
        ax.hist(e_pop, bins=50, density=True, color="C0")
        ax.set_xlabel("E_pop (kPa)")
        return [ax.figure]
    first, (left, right) = plt.subplots(1, 2, figsize=(8, 3.4))
    left.hist(e_pop, bins=50, density=True, color="C0")
    left.set_xlabel("E_pop, the population's median E_s (kPa)")
    left.set_ylabel("posterior density")
    right.hist(sigma, bins=50, density=True, color="C1")
    right.set_xlabel("sigma_pop, sd of ln E_s between cells")
    first.suptitle(fit.message, fontsize=8)
    first.tight_layout()
    moduli = fit.cell_moduli()
    order = np.argsort([m["median"] for m in moduli])
    second, forest = plt.subplots(figsize=(5, max(3.0, 0.12 * len(moduli) + 1.0)))
    medians = np.array([moduli[i]["median"] for i in order])
    lows = medians - np.array([moduli[i]["lo90"] for i in order])
    highs = np.array([moduli[i]["hi90"] for i in order]) - medians
    rows = np.arange(len(order))
    forest.errorbar(medians, rows, xerr=[lows, highs], fmt="o", ms=2.5, lw=0.8, color="C0")
    population = fit.population_modulus()
    forest.axvspan(population["lo90"], population["hi90"], color="C1", alpha=0.25, label="E_pop, 90 %")
    forest.set_xscale("log")
    forest.set_yticks(rows[:: max(1, len(rows) // 25)])
    forest.set_yticklabels([fit.data.labels[i] for i in order][:: max(1, len(rows) // 25)], fontsize=6)
    forest.set_xlabel("E_s of each cell (kPa): median and 90 % interval")
    forest.legend(fontsize=7)
    second.tight_layout()
    third, predictive = plt.subplots(figsize=(5, 3.4))
    output = fit.predictive_output
    observed = next((values for name, values, *_ in fit.data.observations() if name == output), np.array([]))
    new = fit.predictive.ravel() if fit.predictive is not None else np.array([])
    bins = np.linspace(min(observed.min(), *(new.min(),) if new.size else ()),
                       max(observed.max(), *(new.max(),) if new.size else ()), 30)  # fmt: skip
    predictive.hist(observed, bins=bins, density=True, color="0.6", label=f"observed ({len(observed)} cells)")
    if new.size:
        predictive.hist(new, bins=bins, density=True, histtype="step", lw=1.5, color="C0",
                        label="posterior predictive (a new cell)")  # fmt: skip
    predictive.set_xlabel(_observable_label(output))
    predictive.set_ylabel("density")
    predictive.legend(fontsize=7)
    third.tight_layout()
    return [first, second, third]


def surrogate_figure(rows: list[dict], output: str, error: float, ax=None):
    """A surrogate's ``output`` predicted against solved at its validation points."""
    fig, ax = _axes(ax, (4.5, 4.2))
    rows = [r for r in rows if r.get(output) is not None]
    solved = np.array([r[output] for r in rows])
    predicted = np.array([r[f"{output}_predicted"] for r in rows])
    ax.plot(solved, predicted, "o", ms=4)
    if len(solved):
        limits = [float(min(solved.min(), predicted.min())), float(max(solved.max(), predicted.max()))]
        ax.plot(limits, limits, "k-", lw=0.8)
    label = _observable_label(output)
    ax.set_xlabel(f"{label} solved (validation points)")
    ax.set_ylabel(f"{label} predicted by the surrogate")
    ax.set_title(f"held-out rms error {error:.2g}", fontsize=9)
    return fig
