"""Figures (matplotlib, Agg backend).

``cross_section_figure``: the deformed r-z cross-section of both bodies,
mirrored about the axis, coloured by the strain-energy density in kPa (like
the paper's Fig 4).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["cross_section_figure", "quad9_triangles"]

# each 9-node quad (VTK order) as 8 triangles around its centre node 8
_SPLIT = np.array([[0, 4, 8], [4, 1, 8], [1, 5, 8], [5, 2, 8], [2, 6, 8], [6, 3, 8], [3, 7, 8], [7, 0, 8]])


def quad9_triangles(cells: np.ndarray) -> np.ndarray:
    return cells[:, _SPLIT].reshape(-1, 3)


def cross_section_figure(model, x, path: str | Path, title: str = "") -> Path:
    fig, ax = plt.subplots(figsize=(4.5, 8))
    values, triangulations = [], []
    for body, u in zip(model.assembly.bodies, model.assembly.split(x)):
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
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
