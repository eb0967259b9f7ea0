"""Measurements from fluorescence microscopy: nuclear shapes and actin-layer thickness.

The measurement end of the pipeline (the paper's Fig S2-S4), feeding
``nucdeform fit --data``.

Reading (:func:`read_image`)
----------------------------
TIFF and OME-TIFF through ``tifffile``. The image's axes come from the
file's first series (``YX``, ``CYX``, ``ZYX``, ``ZCYX``...; a time axis must
be of length one for :func:`read_image`). The voxel size comes, in this order, from the command
line (``pixel_size_um``, ``z_step_um``), the OME-XML (``PhysicalSizeX/Y/Z``),
the ImageJ description (``spacing``, with ``unit`` micron/um/nm) with the
TIFF resolution tags; without any of them the read fails and says which
option to give. A file with several channels needs ``channel`` (0-based).
A time-lapse (a T axis) is read frame by frame by :func:`read_frames`, with its
frame interval (OME ``TimeIncrement``, ImageJ ``finterval``, or given); its
nuclei are linked across frames by :mod:`nucdeform.imaging.tracking`.

Nuclei (:func:`segment_nuclei`, :func:`measure_nuclei`)
-------------------------------------------------------
1. Gaussian smoothing with ``smoothing_um`` (in physical units, per axis);
2. a global threshold: Otsu's (default; it maximises the between-class
   variance of the smoothed intensities, so a blurred edge is cut half-way
   between background and nucleus), ``li`` or ``triangle`` from
   scikit-image, or a number (intensity units of the image);
3. holes filled, connected components labelled; components touching the
   image's border (in x, y) and those below ``min_size_um`` equivalent
   diameter dropped;
4. each nucleus's edge placed at its half maximum (``edges="half_maximum"``,
   the default): re-thresholded, within 3 voxels of its first mask, at
   (background + plateau) / 2, the background the median of the smoothed
   image outside every object and the plateau the median inside this one.
   A blurred edge passes through the half level where the true edge is, so
   the global threshold's bias (Otsu's level sits nearer the background when
   the background dominates the histogram, dilating every nucleus; measured
   -2 % on the aspect ratio of a 2.5:1 ellipsoid blurred by 0.2 um) goes.
   ``edges="threshold"`` keeps the global threshold's masks.

Each nucleus is measured by the second moments of its mask in physical
coordinates (voxels scaled by their size): the covariance's eigenvalues
lambda_i give the semiaxes of the ellipse (ellipsoid) with the same
moments, s_i = sqrt(4 lambda_i) in 2D and sqrt(5 lambda_i) in 3D (a uniform
ellipse has variance s^2/4 along an axis, a uniform ellipsoid s^2/5). The
aspect ratio is the major semiaxis over the minor one in 2D, and over the
mean of the two smaller ones in 3D (a prolate nucleus's c/a). Orientation:
the major axis's angle from the image's x axis (deg, counter-clockwise as
displayed, -90..90) and in 3D its angle from the z axis.

Thickness (:func:`line_profile`, :func:`fwhm`, :func:`measure_thickness`)
------------------------------------------------------------------------
The intensity along a line (x0, y0) -> (x1, y1) in pixels (x: column, y:
row, as ImageJ), sampled every pixel with linear interpolation and averaged
over ``width_px`` parallel lines (``skimage.measure.profile_line``). The
background is the median of the profile's outer ``background_fraction`` at
both ends (or a given value); the half level is background + (peak -
background) / 2, and each side's crossing is interpolated linearly between
the samples on either side of it (sub-pixel). The diffraction limit of the
optics is the FWHM of the Airy disk, 0.51 lambda / NA; a layer whose FWHM is
below it is not resolved and is flagged. The FWHM overestimates a layer near
the resolution (a 150 nm layer under a 250 nm PSF reads 283 nm): with the PSF
given, the layer's width is fitted through it (:mod:`nucdeform.imaging.psf`).
"""

from __future__ import annotations

import csv
import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
import tifffile
from matplotlib.patches import Ellipse
from scipy import ndimage
from skimage import filters, measure, segmentation
from skimage.measure import profile_line

from ..validation import InputFileError, ParameterError
from .psf import LayerFit, fit_layer_width

__all__ = [
    "Image",
    "ImageError",
    "read_image",
    "read_frames",
    "read_labels",
    "segment_nuclei",
    "measure_nuclei",
    "line_profile",
    "fwhm",
    "LayerWidth",
    "measure_thickness",
    "diffraction_limit_nm",
    "read_lines",
    "write_rows",
    "nuclei_overlay",
    "thickness_figure",
    "GROUP_COLUMNS",
    "summarise_groups",
    "groups_figure",
    "NUCLEUS_COLUMNS_2D",
    "NUCLEUS_COLUMNS_3D",
    "THICKNESS_COLUMNS",
    "THRESHOLDS",
    "EDGES",
]

log = logging.getLogger(__name__)

THRESHOLDS = ("otsu", "li", "triangle")
_UNITS_UM = {
    "micron": 1.0,
    "microns": 1.0,
    "um": 1.0,
    "µm": 1.0,
    "\\u00b5m": 1.0,
    "nm": 1e-3,
    "nanometer": 1e-3,
    "mm": 1e3,
    "millimeter": 1e3,
}


class ImageError(InputFileError, ParameterError):
    """An image that cannot be read or measured as asked (the message says why)."""


@dataclass
class Image:
    """One channel: ``data`` (Y, X) or (Z, Y, X) as float; voxel size in um."""

    data: np.ndarray
    pixel_size_um: tuple[float, float]  # (y, x)
    z_step_um: float | None = None
    source: str = ""
    metadata: dict = field(default_factory=dict)

    @property
    def is_3d(self) -> bool:
        return self.data.ndim == 3

    @property
    def spacing_um(self) -> tuple[float, ...]:
        """Voxel size along the data's axes, um."""
        return ((self.z_step_um,) if self.is_3d else ()) + tuple(self.pixel_size_um)


# --------------------------------------------------------------------------- reading
def _ome_sizes(ome_xml: str) -> dict[str, float]:
    sizes = {}
    pixels = re.search(r"<(?:\w+:)?Pixels\b[^>]*>", ome_xml)
    if pixels is None:
        return sizes
    tag = pixels.group(0)
    for axis in "XYZ":
        value = re.search(rf'PhysicalSize{axis}="([^"]+)"', tag)
        if value is None:
            continue
        unit = re.search(rf'PhysicalSize{axis}Unit="([^"]+)"', tag)
        scale = _UNITS_UM.get(unit.group(1), None) if unit else 1.0
        if scale is None:
            raise ImageError(f"OME-XML PhysicalSize{axis}Unit {unit.group(1)!r} is not a length unit nucdeform knows")
        sizes[axis] = float(value.group(1)) * scale
    return sizes


def _tiff_resolution_um(page, unit_um: float | None) -> tuple[float, float] | None:
    """Pixel size (y, x) from the X/YResolution tags (pixels per unit)."""
    tags = page.tags
    if "XResolution" not in tags or "YResolution" not in tags:
        return None
    values = []
    for name in ("YResolution", "XResolution"):
        numerator, denominator = tags[name].value
        if numerator == 0:
            return None
        values.append(denominator / numerator)  # units per pixel
    resolution_unit = int(tags["ResolutionUnit"].value) if "ResolutionUnit" in tags else 1
    # ImageJ writes its unit in the description (ResolutionUnit NONE); otherwise only a
    # centimetre unit is a microscope's (inches are a scanner's dpi, NONE is no unit)
    scale = unit_um if unit_um is not None else (1e4 if resolution_unit == 3 else None)
    if scale is None or values == [1.0, 1.0]:
        return None
    return values[0] * scale, values[1] * scale


@dataclass
class _TiffContents:
    data: np.ndarray
    axes: str
    ome: str | None
    imagej: dict
    unit_um: float | None
    resolution_um: tuple[float, float] | None


def _read_tiff(path: Path) -> _TiffContents:
    """The first series of a TIFF with its axes and the metadata that can give its voxel size."""
    try:
        with tifffile.TiffFile(path) as tif:
            series = tif.series[0]
            imagej = tif.imagej_metadata or {}
            unit = imagej.get("unit")
            unit_um = None
            if unit is not None:
                unit_um = _UNITS_UM.get(str(unit).strip().lower())
                if unit_um is None:
                    log.warning("%s: ImageJ unit %r is not a length; the pixel size must be given", path, unit)
            return _TiffContents(series.asarray(), series.axes.upper(), tif.ome_metadata if tif.is_ome else None,
                                 imagej, unit_um, _tiff_resolution_um(tif.pages[0], unit_um))  # fmt: skip
    except ImageError:
        raise
    except Exception as error:  # tifffile raises several types on a file it cannot parse
        raise ImageError(f"cannot read {path} as a TIFF image: {error}") from None


def _one_plane_or_stack(
    path: Path, data: np.ndarray, axes: str, channel: int | None, frame: int | None = None
) -> tuple[np.ndarray, str]:
    """The data reduced to YX or ZYX: other axes of length 1 dropped, one channel chosen,
    and of a time-lapse (a T axis) the ``frame`` given (none given: an error)."""
    if "C" not in axes:  # samples of a pixel (RGB) are channels
        axes = axes.replace("S", "C")
    if "T" in axes and frame is not None:
        index = axes.index("T")
        if not 0 <= frame < data.shape[index]:
            raise ImageError(f"{path} has {data.shape[index]} frames: there is no frame {frame}")
        data = np.take(data, frame, axis=index)
        axes = axes.replace("T", "")
    for axis in list(axes):
        if axis in "YXZC":
            continue
        index = axes.index(axis)
        if data.shape[index] != 1:
            raise ImageError(
                f"{path}: axis {axis!r} has length {data.shape[index]}; nucdeform measures one "
                f"time point here (axes {axes}, shape {data.shape}; a time-lapse is read by read_frames)"
            )
        data = np.take(data, 0, axis=index)
        axes = axes.replace(axis, "")
    if "C" in axes:
        index = axes.index("C")
        count = data.shape[index]
        if channel is None:
            if count > 1:
                raise ImageError(f"{path} has {count} channels (axes {axes}): choose one with --channel 0..{count - 1}")
            channel = 0
        if not 0 <= channel < count:
            raise ImageError(f"{path} has {count} channel(s): there is no channel {channel} (0-based)")
        data = np.take(data, channel, axis=index)
        axes = axes.replace("C", "")
    elif channel not in (None, 0):
        raise ImageError(f"{path} has a single channel: there is no channel {channel} (0-based)")
    if axes not in ("YX", "ZYX"):
        raise ImageError(f"{path}: cannot interpret the axes {axes!r} (shape {data.shape}) as a 2D image or z-stack")
    return data, axes


def _voxel_size(path: Path, tiff: _TiffContents, stack: bool, pixel_size_um, z_step_um, need_z_step: bool):
    """(pixel (y, x) um, its source, z step um or None, its source): the command line
    first, then OME-XML, then ImageJ's metadata and the resolution tags."""
    sizes = _ome_sizes(tiff.ome) if tiff.ome else {}
    if pixel_size_um is not None:
        pixel, source_xy = (float(pixel_size_um), float(pixel_size_um)), "command line"
    elif "X" in sizes and "Y" in sizes:
        pixel, source_xy = (sizes["Y"], sizes["X"]), "OME-XML"
    elif tiff.resolution_um is not None:
        pixel, source_xy = tiff.resolution_um, "TIFF resolution tags"
    else:
        raise ImageError(
            f"{path}: no pixel size in the file's metadata (OME-XML, ImageJ or resolution tags); "
            "give it with --pixel-size-um"
        )
    z_step, source_z = None, None
    if stack:
        if z_step_um is not None:
            z_step, source_z = float(z_step_um), "command line"
        elif "Z" in sizes:
            z_step, source_z = sizes["Z"], "OME-XML"
        elif "spacing" in tiff.imagej:
            z_step, source_z = float(tiff.imagej["spacing"]) * (tiff.unit_um or 1.0), "ImageJ spacing"
        elif need_z_step:
            raise ImageError(f"{path}: a z-stack without a z step in its metadata; give it with --z-step-um")
    for name, value, source in (("pixel size", min(pixel), source_xy), ("z step", z_step, source_z)):
        if value is not None and not (math.isfinite(value) and value > 0):
            option = "--pixel-size-um" if name == "pixel size" else "--z-step-um"
            raise ImageError(
                f"{path}: the {name} from the {source} is {value!r} um: it must be a positive, finite length "
                f"(give it with {option})"
            )
    return pixel, source_xy, z_step, source_z


def _checked_pixels(path: Path, data: np.ndarray, frame: int | None = None) -> np.ndarray:
    """The pixels as floats, refused where they cannot be measured: NaN or infinite
    values, fewer than 3 pixels along an axis, or no signal (one value everywhere)."""
    where = f"{path}" + (f", frame {frame}" if frame is not None else "")
    values = np.asarray(data, dtype=float)
    if min(values.shape[-2:]) < 3:
        raise ImageError(
            f"{where}: an image of shape {values.shape} is too small to hold a nucleus (>= 3 pixels a side)"
        )
    bad = int(np.count_nonzero(~np.isfinite(values)))
    if bad:
        raise ImageError(
            f"{where}: {bad} of {values.size} pixels are NaN or infinite: replace them (e.g. by the background) "
            "before measuring"
        )
    if values.max() == values.min():
        raise ImageError(f"{where}: no signal, every pixel is {values.flat[0]:g}: no nucleus can be found in it")
    return values


def _check_voxel_options(pixel_size_um, z_step_um) -> None:
    for name, value in (("pixel_size_um", pixel_size_um), ("z_step_um", z_step_um)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ImageError(f"{name} = {value!r} is not allowed: it must be a positive, finite number of micrometres")


def read_image(
    path: str | Path,
    channel: int | None = None,
    pixel_size_um: float | None = None,
    z_step_um: float | None = None,
    need_z_step: bool = True,
) -> Image:
    """One channel of a TIFF / OME-TIFF with its voxel size (see the module docstring).

    ``need_z_step``: a z-stack without a z step is an error (not for
    measurements within one plane)."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"image {path} does not exist")
    _check_voxel_options(pixel_size_um, z_step_um)
    tiff = _read_tiff(path)
    data, axes = _one_plane_or_stack(path, tiff.data, tiff.axes, channel)
    pixel, source_xy, z_step, source_z = _voxel_size(path, tiff, axes == "ZYX", pixel_size_um, z_step_um, need_z_step)
    metadata = {"axes": axes, "pixel_size_source": source_xy, "z_step_source": source_z}
    image = Image(_checked_pixels(path, data), pixel, z_step, str(path), metadata)
    z_text = f", z step {z_step:.4g} um ({source_z})" if z_step else ""
    log.info("%s: %s %s, pixel %.4g x %.4g um (%s)%s", path, axes, data.shape, pixel[0], pixel[1], source_xy, z_text)
    return image


_TIME_UNITS_S = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0}


def _frame_interval_s(path: Path, tiff: _TiffContents) -> tuple[float | None, str | None]:
    """The time between frames from the OME-XML (``TimeIncrement``) or ImageJ (``finterval``)."""
    if tiff.ome:
        pixels = re.search(r"<(?:\w+:)?Pixels\b[^>]*>", tiff.ome)
        if pixels is not None:
            value = re.search(r'TimeIncrement="([^"]+)"', pixels.group(0))
            if value is not None:
                unit = re.search(r'TimeIncrementUnit="([^"]+)"', pixels.group(0))
                scale = _TIME_UNITS_S.get(unit.group(1).strip().lower(), None) if unit else 1.0
                if scale is None:
                    raise ImageError(
                        f"{path}: OME TimeIncrementUnit {unit.group(1)!r} is not a time unit nucdeform knows"
                    )
                return float(value.group(1)) * scale, "OME-XML"
    if "finterval" in tiff.imagej:
        return float(tiff.imagej["finterval"]), "ImageJ finterval"
    return None, None


def read_frames(
    path: str | Path,
    channel: int | None = None,
    pixel_size_um: float | None = None,
    z_step_um: float | None = None,
    frame_interval_s: float | None = None,
) -> tuple[list[Image], float | None]:
    """Every frame of a time-lapse (OME-TIFF or ImageJ hyperstack with a T axis; a file
    without one is a single frame), each an :class:`Image`, and the time between frames (s):
    ``frame_interval_s``, else the file's (OME ``TimeIncrement``, ImageJ ``finterval``),
    else None."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"image {path} does not exist")
    if frame_interval_s is not None and not (math.isfinite(frame_interval_s) and frame_interval_s > 0):
        raise ImageError(f"frame_interval_s = {frame_interval_s!r} must be a positive number of seconds")
    _check_voxel_options(pixel_size_um, z_step_um)
    tiff = _read_tiff(path)
    count = tiff.data.shape[tiff.axes.index("T")] if "T" in tiff.axes else 1
    interval, source = (
        (frame_interval_s, "command line") if frame_interval_s is not None else _frame_interval_s(path, tiff)
    )
    frames, voxel = [], None
    for frame in range(count):
        data, axes = _one_plane_or_stack(path, tiff.data, tiff.axes, channel, frame if "T" in tiff.axes else None)
        if voxel is None:  # every frame has the file's voxel size
            voxel = _voxel_size(path, tiff, axes == "ZYX", pixel_size_um, z_step_um, True)
        pixel, source_xy, z_step, source_z = voxel
        metadata = {"axes": axes, "pixel_size_source": source_xy, "z_step_source": source_z, "frame": frame,
                    "frame_interval_s": interval, "frame_interval_source": source}  # fmt: skip
        frames.append(Image(_checked_pixels(path, data, frame if count > 1 else None), pixel, z_step, str(path),
                            metadata))  # fmt: skip
    return frames, interval


def read_labels(path: str | Path, frames: list[Image]) -> list[np.ndarray]:
    """A label image (0: background; each nucleus its own integer, as Cellpose, StarDist
    or any segmenter writes it) for each of ``frames``: a 2D image, a z-stack, or a
    time-lapse of either (a T axis, one label image per frame), of the frames' shape."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"label image {path} does not exist")
    tiff = _read_tiff(path)
    if not np.issubdtype(tiff.data.dtype, np.integer):
        raise ImageError(f"{path}: a label image holds integers (one per nucleus), not {tiff.data.dtype}")
    out = []
    for k, frame in enumerate(frames):
        index = k if "T" in tiff.axes else None
        if "T" in tiff.axes and tiff.data.shape[tiff.axes.index("T")] != len(frames):
            raise ImageError(f"{path} has {tiff.data.shape[tiff.axes.index('T')]} frames, the image {len(frames)}")
        labels, _ = _one_plane_or_stack(path, tiff.data, tiff.axes, None, index)
        if labels.shape != frame.data.shape:
            raise ImageError(f"{path}: labels of shape {labels.shape} for an image of shape {frame.data.shape}")
        relabelled, _, _ = segmentation.relabel_sequential(labels.astype(np.int64))
        out.append(relabelled)
    return out


# --------------------------------------------------------------------------- nuclei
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


NUCLEUS_COLUMNS_2D = (
    "image",
    "label",
    "centroid_x_um",
    "centroid_y_um",
    "major_semiaxis_um",
    "minor_semiaxis_um",
    "aspect_ratio",
    "area_um2",
    "orientation_deg",
    "semiaxes_from",
)
NUCLEUS_COLUMNS_3D = (
    "image",
    "label",
    "centroid_x_um",
    "centroid_y_um",
    "centroid_z_um",
    "major_semiaxis_um",
    "middle_semiaxis_um",
    "minor_semiaxis_um",
    "aspect_ratio",
    "volume_um3",
    "orientation_deg",
    "tilt_from_z_deg",
    "semiaxes_from",
)


# the window of a nucleus's intensity moments: its mask dilated by this many PSF sigmas per
# axis (the blurred profile beyond holds < 0.3 % of its light)
MOMENT_WINDOW_SIGMAS = 3.0
# without a PSF, a z step above this fraction of a nucleus's smallest semiaxis is warned about
Z_STEP_WARNING_FRACTION = 0.25


def _moment_covariance(
    points: np.ndarray, weights: np.ndarray, spacing: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Centre and covariance of weighted points; with ``spacing``, each point is a filled
    voxel (a mask's), whose own extent adds spacing^2 / 12 per axis."""
    total = weights.sum()
    centre = (points * weights[:, None]).sum(axis=0) / total
    d = points - centre
    covariance = np.einsum("ni,nj,n->ij", d, d, weights) / total
    if spacing is not None:
        covariance = covariance + np.diag(spacing**2 / 12.0)
    return centre, covariance


def _psf_removed_covariances(image: Image, labels: np.ndarray, psf_sigma_um: Sequence[float]) -> dict[int, tuple]:
    """Each nucleus's centre and covariance from its background-subtracted intensity, with
    the PSF's covariance subtracted: a uniform body blurred by a Gaussian PSF has the
    intensity covariance of the body plus that of the PSF, exactly (convolution adds
    covariances). The window is the nucleus's mask dilated by ``MOMENT_WINDOW_SIGMAS``
    sigmas; the background is the mean (not the median, which is biased for Poisson
    counts) outside every window, and the weights are not clipped at zero (clipping the
    noise would bias the tails up). The light is taken as sampled at the voxels' centres,
    as a point-scanning confocal samples it: the sum over the samples is the continuous
    moment, with no voxel extent added (a detector that integrates over its pixel adds
    the pixel's box, p^2 / 12, to the PSF's variance: include it in the sigma given)."""
    spacing = np.array(image.spacing_um)
    sigma = np.asarray(psf_sigma_um, dtype=float)
    reach = np.maximum(1, np.round(MOMENT_WINDOW_SIGMAS * sigma / spacing)).astype(int)
    size = tuple(2 * reach + 1)
    # a box's dilation is a maximum filter, separable by axis: linear in the box's side
    windows = ndimage.maximum_filter(labels > 0, size=size)
    if windows.all():
        raise ImageError(
            "no background left outside the nuclei's windows: the image is too crowded for the PSF correction"
        )
    background = float(np.mean(image.data[~windows]))
    out = {}
    for value, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is None:
            continue
        # the nucleus's bounding box grown by the window's reach, clipped to the image
        box = tuple(slice(max(0, b.start - r), min(n, b.stop + r)) for b, r, n in zip(box, reach, labels.shape))
        near = labels[box]
        own = near == value
        window = ndimage.maximum_filter(own, size=size) & ((near == 0) | own)
        weights = image.data[box][window] - background
        if weights.sum() <= 0:
            continue
        offset = np.array([b.start for b in box])
        centre, covariance = _moment_covariance((np.argwhere(window) + offset) * spacing, weights, None)
        out[value] = (centre, covariance - np.diag(sigma**2))
    return out


def measure_nuclei(image: Image, labels: np.ndarray, psf_sigma_um: Sequence[float] | None = None) -> list[dict]:
    """One row per labelled nucleus: semiaxes and aspect ratio by moments (um), size, orientation.

    Without a PSF the moments are those of each mask. With ``psf_sigma_um`` (the PSF's
    Gaussian sigmas along the image's axes: (y, x) in 2D, (z, y, x) in 3D, of which a 2D
    image uses (y, x); or one value for all) they are those of the nucleus's light with the PSF's covariance removed
    (:func:`_psf_removed_covariances`): the axial blur of a confocal no longer stretches
    the nucleus along z. ``semiaxes_from`` says which."""
    spacing = np.array(image.spacing_um)
    ndim = labels.ndim
    if psf_sigma_um is not None:
        sigma = np.atleast_1d(np.asarray(psf_sigma_um, dtype=float))
        if sigma.size == 1:
            sigma = np.full(ndim, sigma[0])
        if sigma.size == 3 and ndim == 2:
            sigma = sigma[1:]
        if sigma.size == 2 and ndim == 3:
            raise ImageError("a z-stack's PSF needs its axial sigma too: --psf-sigma-um XY,Z")
        if sigma.size != ndim or not np.all(sigma > 0):
            raise ImageError(f"psf_sigma_um = {psf_sigma_um!r}: one sigma (um, > 0) per image axis")
        corrected = _psf_removed_covariances(image, labels, sigma)
    rows = []
    factor = 4.0 if ndim == 2 else 5.0
    for value in range(1, int(labels.max()) + 1):
        index = np.argwhere(labels == value)
        if len(index) == 0:
            continue
        if psf_sigma_um is not None:
            if value not in corrected:
                continue
            centre, covariance = corrected[value]
        else:
            centre, covariance = _moment_covariance(index * spacing, np.ones(len(index)), spacing)
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        order = np.argsort(eigenvalues)[::-1]
        eigenvalues, eigenvectors = eigenvalues[order], eigenvectors[:, order]
        semiaxes = np.sqrt(factor * np.clip(eigenvalues, 0.0, None))
        major = eigenvectors[:, 0]
        # angle of the major axis from +x, counter-clockwise on screen (y points down)
        dy, dx = major[-2], major[-1]
        angle = math.degrees(math.atan2(-dy, dx))
        angle = (angle + 90.0) % 180.0 - 90.0
        row = {"image": image.source, "label": value, "centroid_x_um": centre[-1], "centroid_y_um": centre[-2]}
        if ndim == 2:
            row.update(
                major_semiaxis_um=semiaxes[0],
                minor_semiaxis_um=semiaxes[1],
                aspect_ratio=semiaxes[0] / semiaxes[1],
                area_um2=len(index) * float(np.prod(spacing)),
                orientation_deg=angle,
            )
        else:
            row.update(
                centroid_z_um=centre[0],
                major_semiaxis_um=semiaxes[0],
                middle_semiaxis_um=semiaxes[1],
                minor_semiaxis_um=semiaxes[2],
                aspect_ratio=semiaxes[0] / (0.5 * (semiaxes[1] + semiaxes[2])),
                volume_um3=len(index) * float(np.prod(spacing)),
                orientation_deg=angle,
                tilt_from_z_deg=math.degrees(math.acos(min(1.0, abs(major[0])))),
            )
        row["semiaxes_from"] = "mask" if psf_sigma_um is None else "light, PSF removed"
        rows.append(row)
    if psf_sigma_um is None and ndim == 3 and rows:
        smallest = min(r["minor_semiaxis_um"] for r in rows)
        if image.z_step_um > Z_STEP_WARNING_FRACTION * smallest:
            log.warning(
                "%s: the z step %.3g um is %.0f %% of the smallest semiaxis (%.3g um): the axial blur and sampling "
                "stretch the nuclei along z; give the PSF (--psf-sigma-um XY,Z) to correct for it",
                image.source, image.z_step_um, 100 * image.z_step_um / smallest, smallest,
            )  # fmt: skip
    return rows


GROUP_COLUMNS = ("group", "n", "mean_aspect_ratio", "sd_aspect_ratio", "q25_aspect_ratio", "median_aspect_ratio",
                 "q75_aspect_ratio")  # fmt: skip


def summarise_groups(rows: list[dict]) -> list[dict]:
    """Per group (the rows' ``group``): n, mean, sample sd and quartiles of the aspect ratio."""
    out = []
    for group in dict.fromkeys(r["group"] for r in rows):
        values = np.array([float(r["aspect_ratio"]) for r in rows if r["group"] == group])
        q25, median, q75 = np.percentile(values, [25, 50, 75])
        out.append({"group": group, "n": len(values), "mean_aspect_ratio": float(values.mean()),
                    "sd_aspect_ratio": float(values.std(ddof=1)) if len(values) > 1 else math.nan,
                    "q25_aspect_ratio": float(q25), "median_aspect_ratio": float(median),
                    "q75_aspect_ratio": float(q75)})  # fmt: skip
    return out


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


def nuclei_overlay(image: Image, labels: np.ndarray, rows: list[dict], ax=None):
    """The image (max projection of a stack) with each nucleus's outline, moment ellipse and
    label, drawn into ``ax`` (a new figure when None); returns the figure."""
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
    ax.set_title(f"{Path(image.source).name}: {len(rows)} nuclei (label: aspect ratio)", fontsize=9)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- thickness
def diffraction_limit_nm(wavelength_nm: float, numerical_aperture: float) -> float:
    """The FWHM of the Airy disk, 0.51 lambda / NA (nm): the narrowest width the optics resolve."""
    if not (math.isfinite(wavelength_nm) and wavelength_nm > 0):
        raise ImageError(f"wavelength_nm = {wavelength_nm!r} must be positive")
    if not (math.isfinite(numerical_aperture) and 0 < numerical_aperture < 1.7):
        raise ImageError(f"numerical aperture {numerical_aperture!r} must be in (0, 1.7)")
    return 0.51 * wavelength_nm / numerical_aperture


def _plane(image: Image, z_index: int | None) -> np.ndarray:
    if not image.is_3d:
        if z_index not in (None, 0):
            raise ImageError(f"{image.source} is a 2D image: there is no z index {z_index}")
        return image.data
    if z_index is None:
        raise ImageError(f"{image.source} is a z-stack of {image.data.shape[0]} planes: choose one with --z-index")
    if not 0 <= z_index < image.data.shape[0]:
        raise ImageError(f"{image.source}: z index {z_index} outside 0..{image.data.shape[0] - 1}")
    return image.data[z_index]


def line_profile(
    image: Image, line: Sequence[float], width_px: float = 1.0, z_index: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Positions along the line (um) and the intensity there, averaged over ``width_px``."""

    plane = _plane(image, z_index)
    if len(line) != 4:
        raise ImageError(f"a line is x0,y0,x1,y1 in pixels, got {line!r}")
    x0, y0, x1, y1 = (float(v) for v in line)
    if not (math.isfinite(width_px) and width_px >= 1):
        raise ImageError(f"width_px = {width_px!r} must be >= 1")
    rows, cols = plane.shape
    half = 0.5 * (width_px - 1)
    for x, y in ((x0, y0), (x1, y1)):
        if not (0 <= x <= cols - 1 and 0 <= y <= rows - 1):
            raise ImageError(
                f"line {line!r}: the point (x={x:g}, y={y:g}) px lies outside the image "
                f"(x 0..{cols - 1}, y 0..{rows - 1})"
            )
    length_px = math.hypot(x1 - x0, y1 - y0)
    if length_px < 3:
        raise ImageError(f"line {line!r} is {length_px:.2g} px long: too short for a profile")
    # the band of parallel lines must stay inside too
    nx, ny = -(y1 - y0) / length_px, (x1 - x0) / length_px
    for x, y in ((x0, y0), (x1, y1)):
        for sign in (-1, 1):
            xs, ys = x + sign * half * nx, y + sign * half * ny
            if not (-0.5 <= xs <= cols - 0.5 and -0.5 <= ys <= rows - 0.5):
                raise ImageError(f"line {line!r} with width {width_px:g} px leaves the image")
    values = profile_line(
        plane, (y0, x0), (y1, x1), linewidth=int(round(width_px)), order=1, mode="nearest", reduce_func=np.mean
    )
    dy, dx = image.pixel_size_um
    step_um = math.hypot((x1 - x0) * dx, (y1 - y0) * dy) / max(len(values) - 1, 1)
    return np.arange(len(values)) * step_um, np.asarray(values, dtype=float)


def fwhm(
    positions: np.ndarray, values: np.ndarray, background: float | None = None, background_fraction: float = 0.15
) -> dict[str, float]:
    """The full width at half maximum of the profile's highest peak, interpolated linearly.

    Returns the width, the two crossings, the peak, its position, the
    background and the half level (all in the positions' and values' units).
    Raises :class:`ImageError` when the profile does not fall to half on both
    sides of its peak."""
    positions, values = np.asarray(positions, float), np.asarray(values, float)
    n = len(values)
    if background is None:
        if not 0 < background_fraction < 0.5:
            raise ImageError(f"background_fraction = {background_fraction!r} must be in (0, 0.5)")
        k = max(1, int(round(background_fraction * n)))
        background = float(min(np.median(values[:k]), np.median(values[-k:])))
    peak_index = int(np.argmax(values))
    peak = float(values[peak_index])
    if peak <= background:
        raise ImageError("the profile has no peak above its background")
    half = background + 0.5 * (peak - background)

    def crossing(indices) -> float:
        previous = peak_index
        for i in indices:
            if values[i] < half:
                # between previous (>= half) and i (< half)
                fraction = (values[previous] - half) / (values[previous] - values[i])
                return float(positions[previous] + fraction * (positions[i] - positions[previous]))
            previous = i
        raise ImageError(
            "the profile does not fall to half its peak on both sides: lengthen the line "
            "so that it crosses the whole layer"
        )

    left = crossing(range(peak_index - 1, -1, -1))
    right = crossing(range(peak_index + 1, n))
    return {
        "width": right - left,
        "left": left,
        "right": right,
        "peak": peak,
        "peak_position": float(positions[peak_index]),
        "background": background,
        "half_level": half,
    }


@dataclass
class LayerWidth:
    """The layer along one line: its FWHM and, with a PSF, its width fitted through it
    (:func:`nucdeform.imaging.psf.fit_layer_width`)."""

    line: tuple[float, float, float, float]
    positions_um: np.ndarray
    profile: np.ndarray
    result: dict[str, float]
    diffraction_limit_nm: float | None
    fit: LayerFit | None = None

    @property
    def fwhm_nm(self) -> float:
        return 1e3 * self.result["width"]

    @property
    def thickness_nm(self) -> float:
        """The FWHM (nm): the old name of :attr:`fwhm_nm`, kept for one release."""
        return self.fwhm_nm

    @property
    def width_nm(self) -> float | None:
        """The layer's width through the PSF (nm), None without a PSF."""
        return None if self.fit is None else 1e3 * self.fit.width_um

    @property
    def below_diffraction_limit(self) -> bool:
        return self.diffraction_limit_nm is not None and self.thickness_nm < self.diffraction_limit_nm

    def row(self, image: str) -> dict:
        x0, y0, x1, y1 = self.line
        return {
            "image": image,
            "x0_px": x0,
            "y0_px": y0,
            "x1_px": x1,
            "y1_px": y1,
            "width_nm": "" if self.fit is None else 1e3 * self.fit.width_um,
            "width_sd_nm": "" if self.fit is None else 1e3 * self.fit.width_sd_um,
            "fwhm_nm": self.fwhm_nm,
            "thickness_nm": self.fwhm_nm,
            "psf_sigma_nm": "" if self.fit is None else 1e3 * self.fit.blur_sigma_um,
            "peak_intensity": self.result["peak"],
            "background_intensity": self.result["background"],
            "diffraction_limit_nm": "" if self.diffraction_limit_nm is None else self.diffraction_limit_nm,
            "below_diffraction_limit": str(self.below_diffraction_limit).lower(),
        }


THICKNESS_COLUMNS = (
    "image",
    "x0_px",
    "y0_px",
    "x1_px",
    "y1_px",
    "width_nm",
    "width_sd_nm",
    "fwhm_nm",
    "thickness_nm",
    "psf_sigma_nm",
    "peak_intensity",
    "background_intensity",
    "diffraction_limit_nm",
    "below_diffraction_limit",
)


def measure_thickness(
    image: Image,
    lines: Sequence[Sequence[float]],
    width_px: float = 1.0,
    background: float | None = None,
    wavelength_nm: float | None = None,
    numerical_aperture: float | None = None,
    z_index: int | None = None,
    psf_sigma_um: float | None = None,
) -> list[LayerWidth]:
    """The layer's FWHM along each line (nm), with the optics' diffraction limit beside it;
    with ``psf_sigma_um`` (the lateral PSF's Gaussian sigma) also its width fitted through
    the PSF (``width_nm``, with ``width_sd_nm``)."""
    if (wavelength_nm is None) != (numerical_aperture is None):
        raise ImageError("give both the wavelength (--wavelength-nm) and the numerical aperture (--na), or neither")
    limit = diffraction_limit_nm(wavelength_nm, numerical_aperture) if wavelength_nm is not None else None
    if not lines:
        raise ImageError("no line given: use --line x0,y0,x1,y1 (pixels) or --lines FILE.csv")
    out = []
    for line in lines:
        positions, profile = line_profile(image, line, width_px, z_index)
        try:
            result = fwhm(positions, profile, background)
        except ImageError as error:
            raise ImageError(f"line {tuple(line)}: {error}") from None
        fit = None
        if psf_sigma_um is not None:
            step = float(positions[1] - positions[0])
            fit = fit_layer_width(positions, profile, psf_sigma_um, pixel_size_um=step)
        width = LayerWidth(tuple(float(v) for v in line), positions, profile, result, limit, fit)
        if width.below_diffraction_limit:
            log.warning(
                "line %s: FWHM %.0f nm is below the diffraction limit %.0f nm: not resolved",
                tuple(line),
                width.thickness_nm,
                limit,
            )
        out.append(width)
    return out


def read_lines(path: str | Path) -> list[tuple[float, float, float, float]]:
    """Lines from a CSV with columns x0, y0, x1, y1 (pixels; ``_px`` suffixes accepted)."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"lines file {path} does not exist")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    lines = []
    for number, row in enumerate(rows, start=2):
        try:
            lines.append(tuple(float(row.get(k) or row[f"{k}_px"]) for k in ("x0", "y0", "x1", "y1")))
        except (KeyError, TypeError, ValueError):
            raise ImageError(f"{path}, line {number}: expected numeric columns x0, y0, x1, y1 (pixels)") from None
    return lines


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


def write_rows(rows: list[dict], columns: Sequence[str], path: str | Path) -> Path:
    """A CSV with the given columns (floats to 6 significant digits)."""
    path = Path(path)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{row[k]:.6g}" if isinstance(row[k], float) else row[k]) for k in columns})
    return path
