"""The paper's numbers, in one place (Fabrikant et al., Biophys J 105:1316, 2013).

The observations the model is fitted to, and the values the paper reports, to
print beside what nucdeform computes. Nothing here is used to tune a solve.
"""

from __future__ import annotations

__all__ = ["OBSERVED_ASPECT_RATIO", "OBSERVED_ASPECT_RATIO_SD", "OBSERVED_THICKNESS_NM", "OBSERVED_THICKNESS_SD_NM",
           "BY_QUANTITY", "BY_QUANTITY_SEGREGATED", "BY_PATH_QUANTITY", "REPORT"]  # fmt: skip

# the observed shape of T-cell nuclei in the actin tube (the paper's Fig 2, text): c/a ~ 2
OBSERVED_ASPECT_RATIO = 2.0
OBSERVED_ASPECT_RATIO_SD = 0.2
# the actin layer's width measured on confocal images, FWHM (the paper's text)
OBSERVED_THICKNESS_NM = 410.0
OBSERVED_THICKNESS_SD_NM = 92.0

# beside the quantities of one solve (the CLI's table), keyed by quantity name
BY_QUANTITY = {
    "aspect_ratio": "~2 at E_s ~ 60 kPa, nu_s > 0.3",
    "actin_thickness_at_contact_nm": "500 at E_s = 50 kPa, 400 at 150 kPa (measured 410 +/- 92)",
    "actin_thickness_at_base_nm": "750",
    "indirect_force_nN": "~7.6 at the best fit; ~10 for E_s = 60-100 kPa",
}
# beside the engulfment path's summary (the CLI's table of nucdeform path)
BY_PATH_QUANTITY = {
    "f_max_nN": "~7.6 at the best fit; ~10 for E_s = 60-100 kPa",
    "z_at_f_max_um": "~1 (mid-penetration)",
    "indirect_force_nN": "the paper's method",
    "filament_density_per_nm2": "~0.0012",
    "shell_2d_modulus_mN_per_m": "~6",
}
BY_QUANTITY_SEGREGATED = {
    **BY_QUANTITY,
    "contact_ellipsoid_equatorial_semiaxis_um": "1.72 at E_s = 50 kPa, nu_s = 0.1 (Fig S7)",
}

# beside the reproduction's report, keyed by the report's rows
REPORT = {
    "best-fit E_s (c/a = 2, nu_s = 0.3)": "~60 kPa",
    "c/a at E_s = 60 kPa, nu_s = 0.3": "~2",
    "actin thickness at contact, E_s = 50 kPa": "~500 nm",
    "actin thickness at contact, E_s = 150 kPa": "~400 nm",
    "indirect force estimate, E_s = 60 kPa": "~7.6 nN (their f_max estimate)",
    "f_max along the engulfment path, E_s = 60 kPa": "~7.6 nN (estimated, not computed)",
    "f_max for E_s = 60-100 kPa": "~10 nN",
    "filament density from f_max, E_s = 60 kPa": "~0.0012 nm^-2",
    "f_max, the paper's Fig S7 case (E_s = 50 kPa, nu_s = 0.1)": "~7.6 nN",
    "2D modulus of the shell, E_s h": "~6 mN/m",
    "a at E_s = 50 kPa, nu_s = 0.1 (segregated)": "1.72 um",
}
