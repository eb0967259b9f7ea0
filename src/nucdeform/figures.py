"""Figures (matplotlib). The backend is the caller's: a notebook keeps its own;
the command line picks Agg (``MPLBACKEND``, set by :func:`nucdeform.cli.main`).

``cross_section_figure``: the deformed r-z cross-section of both bodies,
mirrored about the axis, coloured by the strain-energy density in kPa (like
the paper's Fig 4).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import matplotlib.tri as mtri
import numpy as np

__all__ = ["cross_section_figure", "energy_curves_figure", "path_figures", "likelihood_figure", "fig4_figure", "fig5_figure", "quad9_triangles"]

# each 9-node quad (VTK order) as 8 triangles around its centre node 8
_SPLIT = np.array([[0, 4, 8], [4, 1, 8], [1, 5, 8], [5, 2, 8], [2, 6, 8], [6, 3, 8], [3, 7, 8], [7, 0, 8]])


def _save(fig, ax, path: str | Path, title: str = "") -> Path:
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def quad9_triangles(cells: np.ndarray) -> np.ndarray:
    return cells[:, _SPLIT].reshape(-1, 3)


def cross_section_figure(body_states, path: str | Path, title: str = "") -> Path:
    """``body_states``: (body, displacement) pairs, drawn deformed and mirrored about the axis."""
    fig, ax = plt.subplots(figsize=(4.5, 8))
    values, triangulations = [], []
    for body, u in body_states:
        xy = body.deformed_points_rz(u)
        psi = body.project_to_nodes(body.energy_density(u)).ravel()
        tri = quad9_triangles(body.mesh.cells)
        for sign in (1.0, -1.0):
            triangulations.append(mtri.Triangulation(sign * xy[:, 0], xy[:, 1], tri))
            values.append(np.maximum(psi, 0.0))
    vmax = max(float(np.percentile(v, 99.5)) for v in values)
    for triang, v in zip(triangulations, values):
        image = ax.tripcolor(triang, v, shading="gouraud", cmap="viridis", vmin=0.0, vmax=vmax)
    fig.colorbar(image, ax=ax, label="strain energy density (kPa)", shrink=0.7)
    ax.set_aspect("equal")
    ax.set_xlabel("r (um)")
    ax.set_ylabel("z (um)   (free edge at 0, base on the bead at the top)")
    return _save(fig, ax, path, title)


def energy_curves_figure(curves: dict[float, list], path: str | Path, title: str = "",
                         minima: dict[float, float] | None = None) -> Path:
    """E_tot against a (the paper's Fig S6): ``curves`` maps E_s (kPa) to curve points
    (objects with ``equatorial_semiaxis_um`` and ``energy_total_fJ``); ``minima``
    maps E_s to the equilibrium a (um), marked on its curve."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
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
    return _save(fig, ax, path, title)


def path_figures(path, directory) -> list[Path]:
    """Force against the nucleus's position (like the paper's Fig S7B, the indirect
    estimate marked) and contact-pressure profiles at several positions (Fig S7A)."""
    directory = Path(directory)
    z = np.array([p.z_nuc_um for p in path.points])
    force = np.array([p.direct_force_nN for p in path.points])
    holding = np.array([p.holding_force_nN for p in path.points])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    # a snap-through is a jump between two equilibria, not a curve: break the line there
    breaks = [k for k in range(1, len(z)) for snap in path.snaps
              if abs(snap["z_after_um"] - z[k]) < 1e-9]
    pieces = np.split(np.arange(len(z)), breaks)
    for n, piece in enumerate(pieces):
        ax.plot(z[piece], force[piece], "o-", ms=3, color="tab:blue",
                label="direct: -(axial reaction of the bead on the base)" if n == 0 else None)
    for n, snap in enumerate(path.snaps):
        ax.axvspan(min(snap["z_before_um"], snap["z_after_um"]), max(snap["z_before_um"], snap["z_after_um"]),
                   color="0.85", zorder=0, label=f"snap-through ({snap['energy_released_fJ']:.2f} fJ released)"
                   if n == 0 else None)
    ax.plot(z, holding, "x", ms=4, color="tab:orange", label="holding force on the nucleus")
    indirect = path.summary.get("indirect_force_nN", np.nan)
    if np.isfinite(indirect):
        full = path.points[0] if path.direction == "pull_out" else path.points[-1]
        ax.plot([full.z_nuc_um], [indirect], "r*", ms=12, label="indirect (paper's), full engulfment")
    ax.set_xlabel("z_nuc, nucleus centre from the free edge (um)")
    ax.set_ylabel("axial force (nN)")
    ax.legend(fontsize=7)
    first = _save(fig, ax, directory / "force_vs_position.png", f"{path.direction}: {path.stop_reason[:70]}")
    fig, ax = plt.subplots(figsize=(5.5, 4))
    chosen = np.unique(np.linspace(0, len(path.points) - 1, min(6, len(path.points))).round().astype(int))
    for k in chosen:
        p = path.points[k]
        order = np.argsort(p.profile["z_um"])
        ax.plot(p.profile["z_um"][order], p.profile["pressure_kPa"][order], label=f"z_nuc = {p.z_nuc_um:.2f} um")
    ax.set_xlabel("z along the tube (um)")
    ax.set_ylabel("contact pressure (kPa)")
    ax.legend(fontsize=7)
    second = _save(fig, ax, directory / "pressure_profiles.png")
    return [first, second]


def likelihood_figure(surface: dict, path: str | Path, best: dict | None = None, title: str = "") -> Path:
    """chi2 over (E_s, nu_s) (the likelihood is exp(-chi2 / 2)), the best fit marked."""
    E = np.array(surface["youngs_moduli_kPa"])
    nu = np.array(surface["poisson_ratios"])
    chi2 = np.array(surface["chi2"])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    if len(nu) > 1:
        image = ax.contourf(E, nu, chi2, levels=20, cmap="viridis_r")
        fig.colorbar(image, ax=ax, label="chi2 (misfit in standard deviations squared)")
        ax.set_ylabel("nu_s")
    else:
        ax.plot(E, chi2[0], "o-")
        ax.set_ylabel("chi2")
    if best is not None:
        ax.plot([best["youngs_modulus_kPa"]], [best["poisson_ratio"]] if len(nu) > 1 else [best["chi2_min"]], "r*", ms=14)
    ax.set_xscale("log")
    ax.set_xlabel("E_s (kPa)")
    return _save(fig, ax, path, title)


def fig4_figure(results: dict, path: str | Path) -> Path:
    """The paper's Fig 4: fully engulfed cross-sections side by side, energy density (kPa)."""
    fig, axes = plt.subplots(1, max(1, len(results)), figsize=(3.0 * max(1, len(results)), 5.5), squeeze=False)
    vmax = 0.0
    panels = []
    for modulus, result in sorted(results.items()):
        for body, u in result.body_states():
            psi = np.maximum(body.project_to_nodes(body.energy_density(u)).ravel(), 0.0)
            vmax = max(vmax, float(np.percentile(psi, 99.5)))
            panels.append((modulus, body, u, psi))
    image = None
    for ax, (modulus, result) in zip(axes[0], sorted(results.items())):
        for m, body, u, psi in panels:
            if m != modulus:
                continue
            xy = body.deformed_points_rz(u)
            tri = quad9_triangles(body.mesh.cells)
            for sign in (1.0, -1.0):
                image = ax.tripcolor(mtri.Triangulation(sign * xy[:, 0], xy[:, 1], tri), psi, shading="gouraud",
                                     cmap="viridis", vmin=0.0, vmax=vmax)
        q = result.quantities
        ax.set_aspect("equal")
        ax.set_title(f"E_s = {modulus:g} kPa", fontsize=9)
        ax.set_xlabel(f"a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um", fontsize=8)
    if image is not None:
        fig.colorbar(image, ax=list(axes[0]), label="strain energy density (kPa)", shrink=0.7)
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def fig5_figure(rows: list[dict], path: str | Path) -> Path:
    """The paper's Fig 5: semiaxes (A) and c/a (B) against E_s for each nu_s, the 2:1 line."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    ratios = sorted({float(r["nucleus.poisson_ratio"]) for r in rows if r["status"] == "converged"})
    for nu in ratios:
        sel = sorted((float(r["nucleus.youngs_modulus_kPa"]), r) for r in rows
                     if r["status"] == "converged" and abs(float(r["nucleus.poisson_ratio"]) - nu) < 1e-12)
        E = np.array([e for e, _ in sel])
        a = np.array([float(r["equatorial_semiaxis_um"]) for _, r in sel])
        c = np.array([float(r["polar_semiaxis_um"]) for _, r in sel])
        (line,) = left.plot(E, a, "o-", ms=3, label=f"a, nu_s = {nu:g}")
        left.plot(E, c, "s--", ms=3, color=line.get_color(), label=f"c, nu_s = {nu:g}")
        right.plot(E, c / a, "o-", ms=3, label=f"nu_s = {nu:g}")
    right.axhline(2.0, color="k", lw=0.8, ls=":", label="observed 2:1")
    left.set_xlabel("E_s (kPa)")
    left.set_ylabel("semiaxis (um)")
    left.legend(fontsize=6)
    right.set_xlabel("E_s (kPa)")
    right.set_ylabel("c/a")
    right.legend(fontsize=7)
    return _save(fig, right, path)


def figS8_figure(rows: list[dict], path: str | Path, best_fit_kPa: float | None = None) -> Path:
    """The paper's Fig S8: f_max (and the indirect estimate) and the area per filament end
    against E_s, from a sweep that followed the engulfment path; the best fit marked."""
    done = sorted((float(r["nucleus.youngs_modulus_kPa"]), r) for r in rows
                  if r["status"] == "converged" and r.get("f_max_nN") not in (None, "")
                  and r.get("path_completed") in (True, "True"))
    fig, ax = plt.subplots(figsize=(5.5, 4))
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
    return _save(fig, ax, path, title)


def revolved_figure(body_states, path: str | Path, title: str = "") -> Path:
    """A 3D view of the axisymmetric state revolved about the axis (like the paper's Fig 6A):
    the nucleus's outer surface whole, the tube's outer surface cut open by a quarter."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the projection)

    fig = plt.figure(figsize=(7, 4.5))
    ax = fig.add_subplot(projection="3d")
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
        ax.plot_surface(Z, R * np.cos(T), R * np.sin(T), color=colours.get(name, "0.5"),
                        alpha=0.9 if name == "nucleus" else 0.35, linewidth=0, antialiased=True, shade=True)
    ax.set_xlabel("z (um)")
    ax.set_ylabel("x (um)")
    ax.set_zlabel("y (um)")
    ax.set_box_aspect((4, 1.2, 1.2))
    ax.view_init(elev=20, azim=-60)
    if title:
        ax.set_title(title, fontsize=9)
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
