"""The measurement end of the pipeline on a synthetic confocal image: two nuclei of known
aspect ratio (2.0 and 1.5) and an actin band of known width (400 nm), blurred by a
Gaussian PSF with Poisson noise, written as TIFFs with their pixel size in the metadata;
then measured as a user's images would be, and the per-cell CSV read as `nucdeform fit` reads it.

    python examples/measure_image.py [output_folder]
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
import tifffile
from scipy import ndimage

from nucdeform import imaging
from nucdeform.io.figures import save_figure
from nucdeform.orchestration.fitting import read_observations

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="nucdeform-measure-"))
out.mkdir(parents=True, exist_ok=True)
rng = np.random.default_rng(1)
pixel_um = 0.1

# two filled ellipses (semiaxes 3.6 x 1.8 um and 2.7 x 1.8 um), oversampled 4x, blurred, Poisson noise
y, x = (np.mgrid[0 : 160 * 4, 0 : 260 * 4] + 0.5) / 4 - 0.5
inside = ((x - 70) / 36) ** 2 + ((y - 80) / 18) ** 2 <= 1
inside |= ((x - 190) / 18) ** 2 + ((y - 80) / 27) ** 2 <= 1
clean = inside.reshape(160, 4, 260, 4).mean(axis=(1, 3))
nuclei = rng.poisson(ndimage.gaussian_filter(20 + 180 * clean, 1.5)).astype(np.uint16)
tifffile.imwrite(
    out / "nuclei.tif", nuclei, imagej=True, resolution=(1 / pixel_um, 1 / pixel_um), metadata={"unit": "um"}
)

image = imaging.read_image(out / "nuclei.tif")
labels, level = imaging.segment_nuclei(image)
rows = imaging.measure_nuclei(image, labels)
imaging.write_rows(rows, imaging.NUCLEUS_COLUMNS_2D, out / "nuclei.csv")
save_figure(imaging.nuclei_overlay(image, labels, rows), out / "nuclei_overlay.png")
for row in rows:
    print(
        f"nucleus {row['label']}: semiaxes {row['major_semiaxis_um']:.3f} x {row['minor_semiaxis_um']:.3f} um, "
        f"aspect ratio {row['aspect_ratio']:.3f}"
    )

# an actin band 400 nm wide at 50 nm pixels, blurred to the optics' resolution (FWHM 188 nm)
cols = np.arange(120 * 8) / 8 + 1 / 16 - 0.5
band = (np.abs(cols - 60) <= 4).reshape(120, 8).mean(axis=1)
actin = rng.poisson(ndimage.gaussian_filter(np.tile(10 + 400 * band, (60, 1)), 1.6)).astype(np.uint16)
tifffile.imwrite(out / "actin.tif", actin, imagej=True, resolution=(20, 20), metadata={"unit": "um"})
actin_image = imaging.read_image(out / "actin.tif")
widths = imaging.measure_thickness(
    actin_image, [(40, 30, 80, 30), (40, 20, 80, 20)], width_px=3, wavelength_nm=520, numerical_aperture=1.4
)
imaging.write_rows([w.row("actin.tif") for w in widths], imaging.THICKNESS_COLUMNS, out / "thickness.csv")
save_figure(imaging.thickness_figure(widths, title="actin.tif"), out / "actin_profiles.png")
for w in widths:
    print(f"actin layer FWHM {w.thickness_nm:.0f} nm (true 400 nm; diffraction limit {w.diffraction_limit_nm:.0f} nm)")

observation = read_observations(out / "nuclei.csv", out / "thickness.csv")
print(
    f"for nucdeform fit: c/a = {observation.aspect_ratio:.3f} +- {observation.aspect_ratio_sd:.3f}, "
    f"thickness {observation.thickness_nm:.0f} +- {observation.thickness_sd_nm:.0f} nm ({out})"
)
