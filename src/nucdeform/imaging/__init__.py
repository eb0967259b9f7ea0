"""Measurements on microscope images: nuclear semiaxes and actin layer widths.

Independent of the mechanics; imports only :mod:`nucdeform.validation`.
"""

from .measure import (
    EDGES,
    NUCLEUS_COLUMNS_2D,
    NUCLEUS_COLUMNS_3D,
    THICKNESS_COLUMNS,
    THRESHOLDS,
    Image,
    ImageError,
    LayerWidth,
    diffraction_limit_nm,
    fwhm,
    line_profile,
    measure_nuclei,
    measure_thickness,
    nuclei_overlay,
    read_image,
    read_lines,
    segment_nuclei,
    thickness_figure,
    write_rows,
)

__all__ = [
    "Image",
    "ImageError",
    "read_image",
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
    "NUCLEUS_COLUMNS_2D",
    "NUCLEUS_COLUMNS_3D",
    "THICKNESS_COLUMNS",
    "THRESHOLDS",
    "EDGES",
]
