"""The figures of the image measurements: the nuclei over their image, c/a per group, the layer's profiles."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Ellipse
from scipy import ndimage
from skimage import segmentation

from .layer import LayerWidth
from .reading import Image

__all__ = ["nuclei_overlay", "thickness_figure", "groups_figure"]

log = logging.getLogger(__name__)


def groups_figure(rows: list[dict], ax=None):
    """The aspect ratios of each group side by side (box and points, like the paper's Fig S3)."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 4))
    fig = ax.figure
    groups = list(dict.fromkeys(r["group"] for r in rows))
    values = [[float(r["aspect_ratio"]) for r in rows if r["group"] == g] for g in groups]
    ax.boxplot(values, widths=0.5, showfliers=False)
    jitter = np.random.default_rng(0)
    for k, v in enumerate(values, start=1):
        ax.plot(k + 0.08 * jitter.standard_normal(len(v)), v, "o", ms=3, alpha=0.6)
    ax.set_xticks(range(1, len(groups) + 1), [f"{g}\n(n = {len(v)})" for g, v in zip(groups, values)])
    ax.set_ylabel("aspect ratio (c/a)")
    fig.tight_layout()
    return fig


def nuclei_overlay(image: Image, labels: np.ndarray, rows: list[dict], ax=None, split=()):
    """The image (max projection of a stack) with each nucleus's outline, moment ellipse and
    label, drawn into ``ax`` (a new figure when None); returns the figure. The labels in
    ``split`` (nuclei split from a clump of touching ones) are outlined in magenta."""
    data = image.data.max(axis=0) if image.is_3d else image.data
    mask = labels.max(axis=0) if image.is_3d else labels
    dy, dx = image.pixel_size_um
    extent = (0, data.shape[1] * dx, data.shape[0] * dy, 0)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6 * data.shape[0] / max(data.shape[1], 1) + 0.5))
    fig = ax.figure
    ax.imshow(data, cmap="gray", extent=extent)
    edges = segmentation.find_boundaries(mask, mode="outer")
    overlay = np.zeros(edges.shape + (4,))
    overlay[edges] = (1.0, 0.8, 0.0, 1.0)
    if len(split):
        # the outer boundary's pixels lie outside the labels: each takes its nearest label's
        nearest = ndimage.distance_transform_edt(mask == 0, return_distances=False, return_indices=True)
        owner = mask[tuple(nearest)]
        overlay[edges & np.isin(owner, list(split))] = (1.0, 0.2, 1.0, 1.0)
    ax.imshow(overlay, extent=extent)
    for row in rows:
        minor = row["minor_semiaxis_um"] if not image.is_3d else row["middle_semiaxis_um"]
        ax.add_patch(
            Ellipse(
                (row["centroid_x_um"], row["centroid_y_um"]),
                2 * row["major_semiaxis_um"],
                2 * minor,
                angle=-row["orientation_deg"],
                fill=False,
                color="tab:cyan",
                lw=1,
            )
        )
        ax.annotate(
            f"{row['label']}: {row['aspect_ratio']:.2f}",
            (row["centroid_x_um"], row["centroid_y_um"]),
            color="white",
            ha="center",
            va="center",
            fontsize=8,
        )
    ax.set_xlabel("x (um)")
    ax.set_ylabel("y (um)")
    split_text = f"; {len(split)} split from touching clumps (magenta)" if len(split) else ""
    ax.set_title(f"{Path(image.source).name}: {len(rows)} nuclei (label: aspect ratio){split_text}", fontsize=9)
    fig.tight_layout()
    return fig


def thickness_figure(widths: list[LayerWidth], ax=None, title: str = ""):
    """The profiles with their half level and FWHM marked (like the paper's Fig S2), drawn
    into ``ax`` (a new figure when None); returns the figure."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4))
    fig = ax.figure
    for k, w in enumerate(widths):
        r = w.result
        (line,) = ax.plot(
            w.positions_um,
            w.profile,
            "-",
            lw=1.2,
            label=f"line {k + 1}: FWHM {w.fwhm_nm:.0f} nm"
            + (f", width {w.width_nm:.0f} nm through the PSF" if w.fit is not None else "")
            + (" (unresolved)" if w.below_diffraction_limit else ""),
        )
        ax.hlines(r["half_level"], r["left"], r["right"], color=line.get_color(), ls="--", lw=1)
        ax.plot([r["left"], r["right"]], [r["half_level"]] * 2, "|", color=line.get_color(), ms=10)
    if widths and widths[0].diffraction_limit_nm is not None:
        ax.set_title(f"{title} diffraction limit {widths[0].diffraction_limit_nm:.0f} nm".strip(), fontsize=9)
    elif title:
        ax.set_title(title, fontsize=9)
    ax.set_xlabel("position along the line (um)")
    ax.set_ylabel("intensity (a.u.)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
