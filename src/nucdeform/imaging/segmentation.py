"""The segmentation of nuclei: a smoothed image thresholded, holes filled, small and border objects dropped,
edges at half maximum (see :mod:`nucdeform.imaging.nuclei`).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from scipy import ndimage
from skimage import filters, measure, segmentation

from .reading import Image, ImageError

__all__ = ["segment_nuclei", "THRESHOLDS", "EDGES"]

log = logging.getLogger(__name__)


THRESHOLDS = ("otsu", "li", "triangle")


def _threshold(values: np.ndarray, method: str | float) -> float:
    if isinstance(method, (int, float)) and not isinstance(method, bool):
        return float(method)
    text = str(method).strip().lower()
    try:
        return float(text)
    except ValueError:
        pass
    functions = {"otsu": filters.threshold_otsu, "li": filters.threshold_li, "triangle": filters.threshold_triangle}
    if text not in functions:
        raise ImageError(f"threshold {method!r}: use one of {THRESHOLDS} or a number (intensity units)")
    return float(functions[text](values))


EDGES = ("half_maximum", "threshold")


def segment_nuclei(
    image: Image,
    smoothing_um: float = 0.1,
    threshold: str | float = "otsu",
    min_size_um: float = 2.0,
    keep_border: bool = False,
    edges: str = "half_maximum",
) -> tuple[np.ndarray, float]:
    """Labels of the nuclei (0: background) and the global threshold used (see the module docstring)."""

    if not (math.isfinite(smoothing_um) and smoothing_um >= 0):
        raise ImageError(f"smoothing_um = {smoothing_um!r} must be >= 0")
    if not (math.isfinite(min_size_um) and min_size_um >= 0):
        raise ImageError(f"min_size_um = {min_size_um!r} must be >= 0")
    if edges not in EDGES:
        raise ImageError(f"edges = {edges!r}: use one of {EDGES}")
    spacing = np.array(image.spacing_um)
    smooth = ndimage.gaussian_filter(image.data, smoothing_um / spacing) if smoothing_um > 0 else image.data
    level = _threshold(smooth, threshold)
    mask = ndimage.binary_fill_holes(smooth > level)
    labels = measure.label(mask)
    if not keep_border:
        if image.is_3d:  # a nucleus cut by the top or bottom of the stack is kept only if it is inside in x, y
            border = np.zeros(labels.shape, dtype=bool)
            border[:, 0, :] = border[:, -1, :] = border[:, :, 0] = border[:, :, -1] = True
            for value in np.unique(labels[border]):
                labels[labels == value] = 0
        else:
            labels = segmentation.clear_border(labels)
    voxel = float(np.prod(spacing))
    ndim = labels.ndim
    for region in measure.regionprops(labels):
        volume = region.area * voxel
        diameter = 2 * (volume / math.pi) ** 0.5 if ndim == 2 else 2 * (3 * volume / (4 * math.pi)) ** (1 / 3)
        if diameter < min_size_um:
            labels[labels == region.label] = 0
    labels, _, _ = segmentation.relabel_sequential(labels)
    if edges == "half_maximum" and labels.max() > 0:
        labels = _half_maximum_edges(smooth, labels, mask)
    return labels, level


def _half_maximum_edges(smooth: np.ndarray, labels: np.ndarray, objects: np.ndarray) -> np.ndarray:
    """Each label re-thresholded at (background + its plateau) / 2 within 3 voxels of itself."""

    background = float(np.median(smooth[~ndimage.binary_dilation(objects, iterations=3)]))
    out = np.zeros_like(labels)
    margin = 3
    for value, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is None:
            continue
        box = tuple(slice(max(b.start - margin - 1, 0), b.stop + margin + 1) for b in box)
        own = labels[box] == value
        plateau = float(np.median(smooth[box][own]))
        if plateau <= background:
            out[box][own] = value
            continue
        region = ndimage.binary_dilation(own, iterations=margin) & ((labels[box] == 0) | own)
        refined = ndimage.binary_fill_holes(region & (smooth[box] > 0.5 * (background + plateau)))
        pieces, count = ndimage.label(refined)
        if count > 1:  # keep the piece that overlaps the first mask most
            overlap = ndimage.sum(own, pieces, index=np.arange(1, count + 1))
            refined = pieces == 1 + int(np.argmax(overlap))
        out[box][refined] = value
    return out
