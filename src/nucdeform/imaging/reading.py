"""Reading microscope images: TIFF and OME-TIFF with their voxel sizes, time-lapses frame by frame, label images.

Reading (:func:`read_image`)
----------------------------
TIFF and OME-TIFF through ``tifffile``. The image's axes come from ``axes``
(``--axes``: ZYX, TYX, TZYX, CZYX...) where given, else from the file's first
series (``YX``, ``CYX``, ``ZYX``, ``ZCYX``...; a time axis must be of length
one for :func:`read_image`). A file that does not name its axes (a numpy array
saved by tifffile, Cellpose or StarDist: tifffile reads ``QYX``) is a z-stack
when it has three axes and a z step is given, and otherwise needs ``axes``. A
label file is read with the image's axes. The voxel size comes, in this order, from the command
line (``pixel_size_um``, ``z_step_um``), the OME-XML (``PhysicalSizeX/Y/Z``),
the ImageJ description (``spacing``, with ``unit`` micron/um/nm) with the
TIFF resolution tags; without any of them the read fails and says which
option to give. A file with several channels needs ``channel`` (0-based).
A time-lapse (a T axis) is read frame by frame by :func:`read_frames`, with its
frame interval (OME ``TimeIncrement``, ImageJ ``finterval``, or given); its
nuclei are linked across frames by :mod:`nucdeform.imaging.tracking`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tifffile
from skimage import segmentation

from ..validation import InputFileError, ParameterError

__all__ = ["Image", "ImageError", "read_image", "read_frames", "read_labels", "write_labels"]

log = logging.getLogger(__name__)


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


# the axes a user may name (S: a pixel's samples, RGB), each once, ending in the plane's YX
AXIS_LETTERS = "TZCSYX"


def _resolved_axes(path: Path, tiff: _TiffContents, axes: str | None, z_step_um: float | None) -> _TiffContents:
    """The file's contents with their axes: ``axes`` where given (checked against the
    data), else the file's own; a file that does not name them (tifffile's ``Q``) is a
    z-stack with three axes and a z step given, and otherwise refused, saying what to give."""
    shape = tiff.data.shape
    if axes is not None:
        named = str(axes).strip().upper()
        if (len(named) != len(shape) or not named.endswith("YX") or len(set(named)) != len(named)
                or any(a not in AXIS_LETTERS for a in named)):  # fmt: skip
            raise ImageError(
                f"axes = {axes!r} is not allowed for {path} (shape {shape}): it must name each of its "
                f"{len(shape)} axes once, from {AXIS_LETTERS}, ending in YX (e.g. "
                f"{'ZYX or TYX' if len(shape) == 3 else 'TZYX or CZYX' if len(shape) == 4 else 'YX'})"
            )
        return dataclasses.replace(tiff, axes=named)
    if "Q" not in tiff.axes:
        return tiff
    if len(shape) == 3 and z_step_um is not None:
        log.info("%s: axes not in the file (%s): read as a z-stack (ZYX), the z step given", path, tiff.axes)
        return dataclasses.replace(tiff, axes="ZYX")
    raise ImageError(
        f"{path}: the file does not name its axes (tifffile reads {tiff.axes}, shape {shape}): give them with "
        "--axes (ZYX a z-stack, TYX a time-lapse, TZYX, CZYX...); a 3-D array with --z-step-um is read as a z-stack"
    )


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
    axes: str | None = None,
) -> Image:
    """One channel of a TIFF / OME-TIFF with its voxel size (see the module docstring).

    ``need_z_step``: a z-stack without a z step is an error (not for
    measurements within one plane). ``axes``: the file's axes, where it does not name them."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"image {path} does not exist")
    _check_voxel_options(pixel_size_um, z_step_um)
    tiff = _resolved_axes(path, _read_tiff(path), axes, z_step_um)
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
    axes: str | None = None,
) -> tuple[list[Image], float | None]:
    """Every frame of a time-lapse (OME-TIFF or ImageJ hyperstack with a T axis; a file
    without one is a single frame), each an :class:`Image`, and the time between frames (s):
    ``frame_interval_s``, else the file's (OME ``TimeIncrement``, ImageJ ``finterval``),
    else None. ``axes``: the file's axes, where it does not name them."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"image {path} does not exist")
    if frame_interval_s is not None and not (math.isfinite(frame_interval_s) and frame_interval_s > 0):
        raise ImageError(f"frame_interval_s = {frame_interval_s!r} must be a positive number of seconds")
    _check_voxel_options(pixel_size_um, z_step_um)
    tiff = _resolved_axes(path, _read_tiff(path), axes, z_step_um)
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
    if "Q" in tiff.axes:  # axes not in the file: the image's, one label image per frame
        plane = frames[0].metadata.get("axes", "ZYX" if frames[0].is_3d else "YX")
        axes = plane if len(frames) == 1 else "T" + plane
        if tiff.data.ndim != len(axes):
            raise ImageError(f"{path}: labels of shape {tiff.data.shape} (axes not in the file) for an image read "
                             f"as {len(frames)} frame(s) of {plane} {frames[0].data.shape}")  # fmt: skip
        tiff = dataclasses.replace(tiff, axes=axes)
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


def write_labels(path: str | Path, labels: list[np.ndarray], image: Image) -> None:
    """Label images, one per frame, as an ImageJ TIFF, (T)(Z)YX with ``image``'s voxel size,
    16-bit: each nucleus's number is its ``label`` in nuclei.csv, for curation in napari or
    Fiji; :func:`read_labels` reads it back (``--labels``), and the objects kept give the
    same rows."""
    stack = np.stack(labels) if len(labels) > 1 else labels[0]
    if stack.max() > np.iinfo(np.uint16).max:
        raise ImageError(f"{path}: {int(stack.max())} labels do not fit a 16-bit label image")
    axes = ("T" if len(labels) > 1 else "") + ("ZYX" if image.is_3d else "YX")
    metadata = {"axes": axes, "unit": "um", **({"spacing": image.z_step_um} if image.is_3d else {})}
    pixel_y, pixel_x = image.pixel_size_um
    tifffile.imwrite(path, stack.astype(np.uint16), imagej=True, resolution=(1 / pixel_x, 1 / pixel_y),
                     metadata=metadata)  # fmt: skip
