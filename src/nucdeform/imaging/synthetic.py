"""Synthetic confocal stacks of a known nucleus: the ground truth the measurements are
tested against (and that a user can image through their own PSF)."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .reading import Image

__all__ = ["ellipsoid_stack"]


def ellipsoid_stack(
    aspect_ratio: float,
    tilt_deg: float = 0.0,
    lateral_sigma_um: float = 0.2,
    axial_ratio: float = 3.0,
    z_step_um: float = 0.3,
    photons: float = 200.0,
    seed: int = 0,
    minor_semiaxis_um: float = 1.8,
    pixel_um: float = 0.1,
    oversample: int = 3,
) -> tuple[Image, tuple[float, float, float]]:
    """A uniform prolate ellipsoid (c/a = ``aspect_ratio``, its major axis in the x-z plane
    tilted ``tilt_deg`` from x) in a z-stack: drawn on a grid ``oversample`` (odd) times
    finer than the z step (so that an axial blur under a z step is resolved), blurred by
    a Gaussian PSF (lateral sigma, axial sigma ``axial_ratio`` times it), sampled at the
    voxels' centres as a point-scanning confocal samples it, ``photons`` at the plateau
    on a background of a tenth of it, Poisson noise. Returns the image and the true
    semiaxes (um), largest first."""
    if oversample < 1 or oversample % 2 == 0:
        raise ValueError(f"oversample = {oversample!r} must be odd, so that a voxel's centre is on the fine grid")
    major = aspect_ratio * minor_semiaxis_um
    half = major * 1.1 + 8 * axial_ratio * lateral_sigma_um
    shape = (int(math.ceil(2 * half / z_step_um)), int(math.ceil(2 * (major + 3.0) / pixel_um)),
             int(math.ceil(2 * (major + 3.0) / pixel_um)))  # fmt: skip
    fine_z_um = z_step_um / oversample
    z = (np.arange(shape[0] * oversample) + 0.5) * fine_z_um
    y, x = ((np.arange(n) + 0.5) * pixel_um for n in shape[1:])
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij", sparse=True)
    cz, cy, cx = (0.5 * n * step + 0.013 for n, step in zip(shape, (z_step_um, pixel_um, pixel_um)))
    t = math.radians(tilt_deg)
    u = (X - cx) * math.cos(t) + (Z - cz) * math.sin(t)
    w = -(X - cx) * math.sin(t) + (Z - cz) * math.cos(t)
    inside = ((u / major) ** 2 + ((Y - cy) / minor_semiaxis_um) ** 2 + (w / minor_semiaxis_um) ** 2 <= 1).astype(float)
    sigma_fine = (axial_ratio * lateral_sigma_um / fine_z_um, lateral_sigma_um / pixel_um, lateral_sigma_um / pixel_um)
    voxels = ndimage.gaussian_filter(inside, sigma_fine)[oversample // 2 :: oversample]
    counts = np.random.default_rng(seed).poisson(0.1 * photons + photons * voxels).astype(float)
    return Image(counts, (pixel_um, pixel_um), z_step_um, "synthetic"), (major, minor_semiaxis_um, minor_semiaxis_um)
