"""Every example runs as a user would run it (a subprocess, coarse settings), and what it
prints is checked against something independent of the code that computed it."""

import json
import re
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(script: str, *args: str) -> str:
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def _printed(stdout: str, label: str) -> float:
    return float(re.search(re.escape(label) + r"\s+([-0-9.e+]+)", stdout).group(1))


def test_paper_case_prints_the_shape_its_own_vtu_files_show(tmp_path):
    out = _run("paper_case.py", "0.6", str(tmp_path))
    # the deformed shell read back from nucleus.vtu by meshio (not by nucdeform): its
    # radial and axial extents are the printed semiaxes
    mesh = meshio.read(tmp_path / "nucleus.vtu")
    deformed = mesh.points[:, :2] + mesh.point_data["displacement_um"][:, :2]
    a = deformed[:, 0].max()
    c = 0.5 * (deformed[:, 1].max() - deformed[:, 1].min())
    assert _printed(out, "a (equatorial semiaxis)") == pytest.approx(a, rel=1e-3)
    assert _printed(out, "c (polar semiaxis)") == pytest.approx(c, rel=1e-3)
    assert _printed(out, "c/a") == pytest.approx(c / a, rel=1e-3)
    # and the hoop stress is the file's too
    assert _printed(out, "largest hoop stress in the shell") == pytest.approx(mesh.point_data["stress_tt_kPa"].max(),
                                                                               abs=0.1)  # fmt: skip


def test_fit_modulus_finds_an_E_s_at_which_a_solve_gives_the_observed_aspect_ratio(tmp_path):
    import nucdeform

    _run("fit_modulus.py", str(tmp_path))
    fit = json.loads((tmp_path / "fit.json").read_text())
    # a forward solve at the fitted modulus, on the example's mesh, gives c/a = 2 to within
    # the interpolation of the sweep's four points (30-120 kPa)
    check = nucdeform.solve(nucleus__youngs_modulus_kPa=fit["youngs_modulus_kPa"], mesh__size_um=0.6)
    assert check.quantities.aspect_ratio == pytest.approx(2.0, abs=0.02)
    low, high = fit["interval_kPa"]
    assert low < fit["youngs_modulus_kPa"] < high


def test_measure_image_recovers_the_synthetic_truth(tmp_path):
    out = _run("measure_image.py", str(tmp_path))
    # the script draws nuclei of aspect ratio 2.0 and 1.5 and a band 400 nm wide
    ratios = sorted(float(v) for v in re.findall(r"aspect ratio ([0-9.]+)", out))
    assert ratios == pytest.approx([1.5, 2.0], rel=0.02)
    widths = [float(v) for v in re.findall(r"actin layer FWHM ([0-9.]+) nm", out)]
    assert len(widths) == 2 and np.all(np.abs(np.array(widths) - 400.0) <= 50.0)  # one 50-nm pixel


@pytest.mark.slow
def test_interiors_prints_fits_consistent_with_each_interior_s_law(tmp_path):
    _run("interiors.py", "0.6", str(tmp_path), "--no-path")
    rows = {r["interior"]: r for r in json.loads((tmp_path / "interiors.json").read_text())["rows"]}
    assert (tmp_path / "interiors_ca_vs_E.png").stat().st_size > 10_000
    for row in rows.values():
        assert row["aspect_ratio"] == pytest.approx(2.0, abs=0.02)  # solved at the fitted E_s: the observation
        low, high = row["interval_kPa"]
        assert low < row["youngs_modulus_kPa"] < high
    incompressible = rows["fluid, incompressible"]
    assert abs(incompressible["nucleus_volume_ratio"] - 1) <= 1e-8
    for K in (2.0, 10.0):  # the printed pressure is the fluid's law at the printed volume
        row = rows[f"fluid, K = {K:g} kPa"]
        assert row["interior_pressure_kPa"] == pytest.approx(K * (1 / row["nucleus_volume_ratio"] - 1), rel=1e-8)
    assert rows["empty (the paper's)"]["interior_pressure_kPa"] == 0.0
    # the more the interior keeps its volume, the less a given shell elongates: the fit moves to softer shells
    fitted = [rows[k]["youngs_modulus_kPa"] for k in ("empty (the paper's)", "fluid, K = 2 kPa", "fluid, K = 10 kPa")]
    assert fitted[0] > fitted[1] > fitted[2] > incompressible["youngs_modulus_kPa"]


@pytest.mark.slow
def test_kinetics_prints_times_and_densities_consistent_with_the_laws(tmp_path):
    _run("kinetics.py", "0.6", str(tmp_path))
    record = json.loads((tmp_path / "kinetics.json").read_text())
    assert (tmp_path / "minimal_density_vs_E.png").stat().st_size > 10_000
    base_nm2 = 6.48e6  # pi (1.75^2 - 1^2) um^2
    for row in record["times"]:
        if row["law"] == "ratchet":  # never stalls; faster with v0 (at a fixed density, exactly 1/v0)
            assert row["time_to_full_engulfment_s"] > 0 and row["stall_position_um"] is None
    ratchet = {(r["density"], r["free_velocity_um_per_s"]): r["time_to_full_engulfment_s"] for r in record["times"]
               if r["law"] == "ratchet"}  # fmt: skip
    assert ratchet[("paper's", 0.05)] == pytest.approx(2 * ratchet[("paper's", 0.1)], rel=1e-9)
    for label, curve in record["minimal_density_per_nm2"].items():
        for E, density in curve.items():
            if label.startswith("linear"):  # above the stall threshold f_max / (N f1) per area
                assert density > 1e3 * record["f_max_nN"][E] / base_nm2


def test_layer_width_shows_the_fwhm_bias_that_the_fit_removes(tmp_path):
    _run("layer_width.py", str(tmp_path))
    rows = json.loads((tmp_path / "layer_width.json").read_text())
    for true in sorted({r["true_width_nm"] for r in rows}):
        fitted = np.mean([r["width_nm"] for r in rows if r["true_width_nm"] == true])
        fwhm = np.mean([r["fwhm_nm"] for r in rows if r["true_width_nm"] == true])
        if true >= 125:  # 0.5x to 4x the PSF's FWHM: the target, max(10 %, 25 nm)
            assert abs(fitted - true) <= max(0.1 * true, 25), (true, fitted)
        if true <= 250:  # the FWHM of a box blurred by a Gaussian exceeds the box's width
            assert fwhm > true + 50


@pytest.mark.slow
def test_indentation_tends_to_hertz_and_reads_a_shell_far_softer_than_its_material(tmp_path):
    _run("indentation.py", "0.6", str(tmp_path), "8")
    record = json.loads((tmp_path / "indentation.json").read_text())
    # the homogeneous sphere against Hertz's formula, written out here from its statement
    R, Rt, E_star = 2.8, 2.5, 1.0 / (1 - 0.3**2)
    compliance = (R * Rt / (R + Rt)) ** (-1 / 3) + R ** (-1 / 3)
    first = record["hertz_limit"][0]
    hertz = 4 / 3 * E_star * first["depth_um"] ** 1.5 / compliance**1.5
    assert first["contact_radius_over_radius"] < 0.06
    assert first["force_nN"] == pytest.approx(hertz, rel=0.03)
    # every interior's curve reached its depth and, where no snap released energy on the
    # way (the empty shell's dimpled cap snaps on a coarse mesh), stored the work done on it
    smooth = [i for i in record["interiors"] if i["snaps"] == 0]
    assert len(smooth) >= 2
    for interior in record["interiors"]:
        assert interior["completed"] and interior["hertz_modulus_kPa"] < interior["youngs_modulus_kPa"]
    for interior in smooth:
        assert abs(interior["work_energy_error"]) < 0.01


@pytest.mark.slow
def test_population_maximum_reads_the_single_fit_back_from_a_direct_solve(tmp_path):
    pytest.importorskip("numpyro")
    out = _run("population_maximum.py", str(tmp_path), "--mesh-um", "0.5")
    lines = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    single = lines[0]["E_pop_kPa"]
    # the paper's reading (one modulus, exact c/a): a direct solve there gives c/a = 2.0
    import nucdeform

    solved = nucdeform.solve(overrides={"mesh.size_um": 0.5, "nucleus.youngs_modulus_kPa": single})
    assert solved.converged, solved.message
    assert solved.quantities.aspect_ratio == pytest.approx(2.0, abs=0.01)
    # a wider spread of moduli needs a stiffer typical cell for the same largest c/a
    moduli = [line["E_pop_kPa"] for line in lines[1:]]
    assert all(b > a for a, b in zip(moduli, moduli[1:]))
    assert (tmp_path / "population_maximum.png").stat().st_size > 10_000


@pytest.mark.slow
def test_population_indentation_recovers_the_population_it_drew(tmp_path):
    pytest.importorskip("numpyro")
    out = _run("population_indentation.py", str(tmp_path / "surrogate"), str(tmp_path))
    # the surrogate against a curve it never saw, solved in the script by run_indentation
    pattern = r"max force ([0-9.]+) nN solved, ([0-9.]+) nN predicted \(held-out rms ([0-9.e-]+) nN\)"
    solved, predicted, error = (float(v) for v in re.search(pattern, out).groups())
    assert predicted == pytest.approx(solved, abs=3 * error + 1e-5)
    # the sampler against the quadrature, and the truth (40 kPa) inside a generous band
    nuts, quadrature, sd = (float(v) for v in re.search(
        r"quadrature ([0-9.]+), NUTS ([0-9.]+) \(sd ([0-9.]+)\)", out).groups())  # fmt: skip
    assert abs(nuts - quadrature) < 0.2 * sd
    assert abs(quadrature - np.log(40.0)) < 3 * sd
    assert (tmp_path / "fit" / "population.json").is_file()
