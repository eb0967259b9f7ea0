"""The kinetics of engulfment against closed forms: constant load, a linear law under a
load linear in z, the stall, time reversal, the minimal density, and a fit that
recovers the parameters a synthetic movie was made with."""

import json
import math

import numpy as np
import pytest

from nucdeform.cli import main
from nucdeform.kinetics import (
    ForceProfile,
    ForceVelocity,
    aspect_ratio_course,
    fit_movie,
    minimal_filament_density,
    thermal_energy_pN_nm,
    time_to_engulf_s,
    trajectory,
)
from nucdeform.model.parameters import KineticsSettings, Parameters
from nucdeform.orchestration.kinetics import profile_from_path
from nucdeform.orchestration.path import run_engulfment_path

BASE_AREA_UM2 = Parameters().actin.base_area_um2


def profile(z, force, ratio=None, jumps=()):
    z = np.asarray(z, dtype=float)
    ratio = np.ones_like(z) if ratio is None else np.asarray(ratio, dtype=float)
    a = np.full_like(z, 2.0)
    return ForceProfile(z, np.asarray(force, dtype=float), a, a * ratio, BASE_AREA_UM2, tuple(jumps))


def law(kind="ratchet", v0=0.1, density=0.0012, **settings):
    return ForceVelocity.from_settings(
        KineticsSettings(law=kind, free_velocity_um_per_s=v0, filament_density_per_nm2=density, **settings),
        BASE_AREA_UM2,
    )


def test_the_thermal_energy_and_the_filament_count_are_the_model_s():
    assert thermal_energy_pN_nm(37.0) == pytest.approx(4.28, abs=5e-3)  # MODEL.md: 4.28 pN nm at 37 C
    assert law().filaments == pytest.approx(0.0012 * BASE_AREA_UM2 * 1e6)


@pytest.mark.parametrize("kind", ["ratchet", "linear"])
def test_under_a_constant_load_the_time_is_the_length_over_the_velocity(kind):
    layer = law(kind)
    z = np.linspace(-3.0, 5.0, 9)
    force = 4.0  # nN
    exact = 8.0 / layer.velocity(force)
    assert time_to_engulf_s(profile(z, np.full_like(z, force)), layer) == pytest.approx(exact, rel=1e-12)
    if kind == "ratchet":  # the law itself, by hand
        scale = layer.filaments * thermal_energy_pN_nm(37.0) / 2.7 * 1e-3
        assert layer.velocity(force) == pytest.approx(0.1 * math.exp(-force / scale), rel=1e-12)


def test_the_linear_law_under_a_load_linear_in_z_gives_the_closed_form_logarithm():
    layer = law("linear")
    F = layer.stall_force_nN  # N f1
    f0, slope = 1.0, 0.8  # nN, nN/um: the load stays below F over the path
    z = np.linspace(0.0, 6.0, 7)
    # t = int dz / (v0 (1 - (f0 + s z)/F)) = -(F / (v0 s)) ln((F - f0 - s L)/(F - f0))
    exact = -(F / (0.1 * slope)) * math.log((F - f0 - slope * 6.0) / (F - f0))
    assert time_to_engulf_s(profile(z, f0 + slope * z), layer) == pytest.approx(exact, rel=1e-12)
    course = trajectory(profile(z, f0 + slope * z), layer)
    # and at every written sample, the partial closed form
    for t, position in zip(course.time_s, course.position_um):
        partial = -(F / (0.1 * slope)) * math.log((F - f0 - slope * position) / (F - f0))
        assert t == pytest.approx(partial, rel=1e-10, abs=1e-12)


def test_the_linear_law_stalls_exactly_where_the_load_first_reaches_n_f1():
    layer = law("linear", density=0.0012)
    F = layer.stall_force_nN
    z = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    force = np.array([0.0, 0.5 * F, 0.9 * F, 1.3 * F, 0.2 * F])  # crosses F between z = 2 and 3
    course = trajectory(profile(z, force), layer)
    expected = 2.0 + (F - 0.9 * F) / (1.3 * F - 0.9 * F)
    assert course.stalled and course.time_to_full_engulfment_s is None
    assert course.stall_position_um == pytest.approx(expected, rel=1e-12)
    assert math.isinf(time_to_engulf_s(profile(z, force), layer))
    # the ratchet never stalls: slow, not stopped
    assert math.isfinite(time_to_engulf_s(profile(z, force), law("ratchet")))


@pytest.mark.parametrize("kind", ["ratchet", "linear"])
def test_reversing_a_synthetic_path_takes_the_same_time(kind):
    z = np.linspace(-2.0, 4.0, 13)
    force = 6.0 * np.exp(-((z - 1.0) ** 2))  # a bump, 6 nN at most
    forward = time_to_engulf_s(profile(z, force), law(kind))
    mirrored = profile(-z[::-1], force[::-1])  # z' = -z, walked the other way
    assert time_to_engulf_s(mirrored, law(kind)) == pytest.approx(forward, rel=1e-12)


def test_a_snap_costs_no_time_and_the_shape_jumps_there():
    z = np.array([0.0, 1.0, 1.01, 2.0])
    force = np.array([2.0, 8.0, 1.0, 1.0])
    ratio = np.array([1.0, 1.5, 1.9, 2.0])
    layer = law("ratchet")
    jumped = trajectory(profile(z, force, ratio, jumps=(1,)), layer)
    # across the jump's interval the load stays at the old branch's 8 nN (0.01 um of advance)
    expected = layer.segment_time_s(1.0, 2.0, 8.0) + 0.01 / layer.velocity(8.0) + 0.99 / layer.velocity(1.0)
    assert jumped.time_to_full_engulfment_s == pytest.approx(expected, rel=1e-12)
    assert len(jumped.jump_times_s) == 1
    before = jumped.aspect_ratio[jumped.time_s < jumped.jump_times_s[0]]
    assert before.max() <= 1.5 + 1e-12  # the old branch's shape until the jump


def test_the_minimal_density_completes_the_path_in_the_observation_time():
    z = np.linspace(-3.0, 5.0, 17)
    force = 14.0 * np.exp(-((z - 2.0) ** 2) / 0.5)
    for kind in ("ratchet", "linear"):
        settings = KineticsSettings(law=kind, free_velocity_um_per_s=0.1)
        density = minimal_filament_density(profile(z, force), settings, 300.0)
        at = ForceVelocity.from_settings(settings, BASE_AREA_UM2, filament_density_per_nm2=density)
        assert time_to_engulf_s(profile(z, force), at) == pytest.approx(300.0, rel=1e-6)
        below = ForceVelocity.from_settings(settings, BASE_AREA_UM2, filament_density_per_nm2=0.9 * density)
        assert time_to_engulf_s(profile(z, force), below) > 300.0
    # 8 um at 0.02 um/s takes 400 s whatever the density: no density suffices
    slow = KineticsSettings(free_velocity_um_per_s=0.02)
    assert minimal_filament_density(profile(z, force), slow, 300.0) is None


def synthetic_movie(v0, density, contact_s, noise, seed=0):
    z = np.linspace(-3.0, 5.0, 41)
    force = 14.0 * np.exp(-((z - 2.0) ** 2) / 0.8)  # ~ the computed path's bump at the mouth
    ratio = 1.0 + 1.0 / (1.0 + np.exp(-(z - 1.0) / 0.6))  # 1 -> 2 while entering
    shape = profile(z, force, ratio)
    times = np.linspace(0.0, 150.0, 40)
    true = aspect_ratio_course(shape, law("ratchet", v0, density), times, contact_s)
    return shape, times, true + noise * np.random.default_rng(seed).standard_normal(len(times))


def test_a_synthetic_movie_is_fitted_back_to_its_parameters():
    shape, times, ratios = synthetic_movie(0.1, 0.0012, 12.0, noise=0.002)
    fitted = fit_movie(shape, KineticsSettings(), times, ratios)
    assert fitted.free_velocity_um_per_s == pytest.approx(0.1, rel=0.05)
    assert fitted.filament_density_per_nm2 == pytest.approx(0.0012, rel=0.05)
    assert fitted.contact_time_s == pytest.approx(12.0, abs=1.0)
    assert fitted.identified
    low, high = fitted.intervals["filament_density_per_nm2"]
    assert low < 0.0012 < high


def test_a_load_far_below_the_ratchet_scale_does_not_identify_the_density():
    # 100 x the density: the load slows nothing, c/a(t) says v0 only
    shape, times, ratios = synthetic_movie(0.1, 0.12, 12.0, noise=0.002)
    fitted = fit_movie(shape, KineticsSettings(filament_density_per_nm2=0.12), times, ratios)
    assert fitted.free_velocity_um_per_s == pytest.approx(0.1, rel=0.05)
    assert not fitted.identified and "do not identify" in fitted.message
    fixed = fit_movie(shape, KineticsSettings(filament_density_per_nm2=0.12), times, ratios, fix_filament_density=True)
    assert fixed.identified and fixed.free_velocity_um_per_s == pytest.approx(0.1, rel=0.02)


def _path_folder(tmp_path, shape):
    """A push-in path folder as nucdeform path writes it, from a synthetic profile."""
    folder = tmp_path / "path"
    folder.mkdir()
    rows = [
        {"z_nuc_um": z, "hold_z_um": z, "direct_force_nN": f, "equatorial_semiaxis_um": a, "polar_semiaxis_um": c}
        for z, f, a, c in zip(shape.position_um, shape.force_nN, shape.equatorial_semiaxis_um, shape.polar_semiaxis_um)
    ]
    data = {"scenario": "engulfment_path", "converged": True, "direction": "push_in", "snaps": [], "path": rows,
            "parameters": Parameters().to_json_dict()}  # fmt: skip
    (folder / "result.json").write_text(json.dumps(data))
    return folder


def test_the_kinetics_command_writes_the_time_course_and_fits_a_movie(tmp_path, capsys):
    shape, times, ratios = synthetic_movie(0.1, 0.0012, 12.0, noise=0.002)
    folder = _path_folder(tmp_path, shape)
    movie = tmp_path / "nuclei.csv"
    lines = ["track_id,frame,time_s,aspect_ratio"] + [f"1,{k},{t},{r}" for k, (t, r) in enumerate(zip(times, ratios))]
    lines += [f"2,{k},{t},1.0" for k, t in enumerate(times)]
    movie.write_text("\n".join(lines) + "\n")
    out = tmp_path / "kinetics"
    code = main(["kinetics", "--path-from", str(folder), "--fit-to", str(movie), "--track", "1", "--out", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "time to full engulfment" in printed and "minimal filament density" in printed
    result = json.loads((out / "result.json").read_text())
    assert result["time_to_full_engulfment_s"] == pytest.approx(time_to_engulf_s(shape, law()), rel=1e-9)
    assert result["kinetics"]["law"] == "ratchet" and result["stalled"] is False
    header = (out / "kinetics.csv").read_text().splitlines()[0].split(",")
    assert header == ["time_s", "position_um", "force_nN", "velocity_um_per_s", "equatorial_semiaxis_um",
                      "polar_semiaxis_um", "aspect_ratio"]  # fmt: skip
    fit = json.loads((out / "fit.json").read_text())
    assert fit["free_velocity_um_per_s"] == pytest.approx(0.1, rel=0.05)
    assert (out / "kinetics.png").stat().st_size > 10_000 and (out / "fit.png").exists()
    # two tracks and none chosen: a clear error
    assert main(["kinetics", "--path-from", str(folder), "--fit-to", str(movie), "--out", str(out)]) == 2
    assert "choose one with --track" in capsys.readouterr().err


def test_a_pull_out_path_and_bad_settings_are_refused(tmp_path, capsys):
    with pytest.raises(ValueError, match="push-in"):
        ForceProfile.from_path_record([], [], "pull_out", BASE_AREA_UM2)
    assert main(["kinetics", "--set", "kinetics.law=hill", "--out", str(tmp_path / "k")]) == 2
    assert "kinetics.law = 'hill' is not allowed" in capsys.readouterr().err


@pytest.mark.slow
def test_refining_the_path_s_step_changes_the_time_to_engulf_by_under_two_percent():
    # the computed push-in path (coarse mesh) at two steps: the kinetics' only approximation
    # is the path's sampling, interpolated linearly between positions
    times = {}
    for step in (0.4, 0.2):
        cell = Parameters().with_values({"mesh.size_um": 0.6, "path.direction": "push_in", "path.step_um": step})
        path = run_engulfment_path(cell)
        assert path.completed, path.stop_reason
        shape = profile_from_path(path)
        for kind in ("ratchet", "linear"):
            times[step, kind] = time_to_engulf_s(shape, law(kind, density=0.003))
    for kind in ("ratchet", "linear"):
        assert times[0.2, kind] == pytest.approx(times[0.4, kind], rel=0.02), times


def test_a_load_that_changes_sign_slows_the_layer_only_where_it_pushes():
    layer = law("ratchet")
    # from -2 to +2 nN over 2 um: 1 um at v0 (a pull does not speed the filaments), then the push
    expected = 1.0 / 0.1 + layer.segment_time_s(1.0, 0.0, 2.0)
    assert layer.segment_time_s(2.0, -2.0, 2.0) == pytest.approx(expected, rel=1e-12)
    assert layer.segment_time_s(1.0, -3.0, 0.0) == pytest.approx(1.0 / 0.1, rel=1e-12)
