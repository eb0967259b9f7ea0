"""Transit: the hold's force is the channel's reaction, the work it does is stored, the
nucleus passes a wide channel and the entry force is reported with its pressure."""

import math

import numpy as np
import pytest

import nucdeform
from nucdeform.cli import main
from nucdeform.mechanics.tools import FilletedChannel
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.results import SavedTransit
from nucdeform.orchestration.transit import resting_centre_z_um, run_transit
from nucdeform.validation import ParameterError

COARSE = {"mesh.size_um": 0.6, "mesh.pole_size_um": 0.1, "nucleus.interior": "solid", "channel.step_um": 0.5}


def test_the_channel_keeps_a_point_out_of_its_wall_and_lets_it_into_the_bore():
    channel = FilletedChannel(1.5, 0.5, 10.0)
    points = np.array([[0.5, 3.0], [3.0, -0.2], [1.55, 3.0], [3.0, 0.2]])
    gap = channel.project(points).gap
    assert gap[0] == pytest.approx(1.0)  # inside the bore, 1 um from its wall
    assert gap[1] == pytest.approx(0.2)  # below the face
    assert gap[2] < 0 and gap[3] < 0  # in the wall: past the bore's radius, above the face


def test_the_resting_nucleus_touches_the_entrance():
    z = resting_centre_z_um(Parameters())
    assert math.hypot(1.5 + 0.5, 0.5 - z) == pytest.approx(2.8 + 0.5, rel=1e-12)


def test_the_holds_force_is_the_channels_reaction_and_its_work_is_stored():
    curve = run_transit(Parameters().with_values(COARSE), max_positions=4)
    assert len(curve.points) == 4 and not curve.passes and "first 4 positions" in curve.message
    force = curve.column("force_nN")
    for point in curve.points:  # nothing but the hold and the channel act on the nucleus
        assert point.values["channel_force_nN"] == pytest.approx(point.values["force_nN"], rel=1e-4, abs=1e-6)
    assert abs(curve.quantities.work_energy_error) < 0.02  # int F dz = the energy stored
    entry = curve.quantities.entry_force_nN
    assert entry == pytest.approx(force.max()) and entry > 0
    assert curve.quantities.entry_pressure_kPa == pytest.approx(entry / (math.pi * 1.5**2))
    assert np.all(np.diff(force) > 0)  # pushed into the entrance, harder and harder


@pytest.mark.slow
def test_a_cored_nucleus_passes_a_channel_elongated():
    curve = run_transit(Parameters().with_values(COARSE))
    assert curve.passes, curve.message
    assert curve.points[-1].values["aspect_ratio"] > 1.2  # elongated in the bore
    assert curve.quantities.entry_force_nN > curve.points[-1].values["force_nN"]  # past the barrier


def test_the_transit_command_writes_its_curve_and_it_loads_back(tmp_path, capsys):
    # a wide channel: the paper's empty shell slips in
    out = tmp_path / "transit"
    args = ["transit", "--out", str(out), "--set", "channel.radius_um=2.5", "--set", "channel.step_um=0.7",
            "--set", "mesh.size_um=0.6", "--set", "mesh.pole_size_um=0.05"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "entry force" in printed and "passes: yes" in printed
    loaded = nucdeform.load(out)
    assert isinstance(loaded, SavedTransit) and loaded.data["passes"] is True
    assert list(loaded.to_dataframe().columns[:2]) == ["nucleus_position_um", "force_nN"]


BAD = [("channel.radius_um", "2.8"), ("channel.length_um", "5"), ("channel.step_um", "1.0"),
       ("channel.entrance_radius_um", "0")]  # fmt: skip


@pytest.mark.parametrize("setting, value", BAD)
def test_bad_channel_settings_are_refused_by_name(setting, value):
    with pytest.raises(ParameterError, match=setting.replace(".", r"\.")):
        Parameters().with_values({setting: value}).check_assay("channel")


@pytest.mark.slow
def test_the_engulfment_path_through_a_stiff_tube_tends_to_the_transit():
    # the push-in path through an actin tube of the channel's bore and entrance (1.5 um,
    # rounded 0.5 um), 170 times stiffer than the shell and wide enough (2.8 um wall) that
    # the nucleus bulging outside meets only its end face, as it meets the channel's wall:
    # both held by their volume-weighted mean position, a fluid interior (a hollow shell's
    # leading cap inverts at the mouth). The tube's deformable contact is segment-to-segment,
    # the channel's is against its analytic surface; mesh 0.3 um
    from scipy.interpolate import CubicSpline

    from nucdeform.orchestration.path import run_engulfment_path

    common = {"mesh.size_um": 0.3, "mesh.pole_size_um": 0.1, "nucleus.interior": "fluid"}
    channel_settings = {"channel.radius_um": 1.5, "channel.entrance_radius_um": 0.5, "channel.step_um": 0.2}
    transit = run_transit(Parameters().with_values({**common, **channel_settings}))
    assert transit.points, transit.message
    position = transit.column("nucleus_position_um")
    channel = CubicSpline(position, transit.column("force_nN"))
    energy = CubicSpline(position, transit.column("energy_total_fJ"))

    def path_through_the_tube(master_spline):
        path = run_engulfment_path(Parameters().with_values({
            **common, "actin.inner_radius_um": 1.5, "actin.thickness_um": 2.8, "actin.free_edge_radius_um": 0.5,
            "actin.youngs_modulus_kPa": 1e4, "path.direction": "push_in", "path.hold": "mean_position",
            "contact.formulation": "segment_to_segment", "contact.master_spline": master_spline,
            "path.step_um": 0.4, "path.on_instability": "stop"}))  # fmt: skip
        assert path.converged, path.message
        z = np.array([p.z_nuc_um for p in path.points])
        force = np.array([p.direct_force_nN for p in path.points])
        stored = np.array([path.model.stored_energy(p.x) for p in path.points])
        inside = (z >= -0.85) & (z <= position[-1])
        assert inside.sum() >= 10
        return z[inside], force[inside], stored[inside], force.max()

    # the nucleus's surface as a C2 cubic B-spline (contact.master_spline): the force along
    # the whole curve within 4 % of the transit's past the barrier (measured 0.978-1.018),
    # 6 % + 0.3 nN before it (the barrier 39.1 against 38.4 nN, at z = -0.05 against -0.32)
    z, force, stored, barrier = path_through_the_tube("b_spline")
    assert barrier == pytest.approx(transit.quantities.entry_force_nN, rel=0.05)
    past = z > 0.2
    assert past.sum() >= 8
    np.testing.assert_allclose(force[past], channel(z[past]), rtol=0.04)
    np.testing.assert_allclose(force[~past], channel(z[~past]), rtol=0.06, atol=0.3)
    np.testing.assert_allclose(stored, energy(z), rtol=0.02)
    # the default C1 Catmull-Rom surface reaches the same states (the energy within 2 %,
    # measured 0.985-1.001) and the same barrier (39.4 nN), but past 2.7 um its force stands
    # 7-15 % above the transit's: its curvature jumps at the nodes make the force a sawtooth
    # within the node spacing, which each forward move samples on its rising side
    # (docs/assays.md; issue 28's contact is to remove it)
    z, force, stored, barrier = path_through_the_tube("catmull_rom")
    assert barrier == pytest.approx(transit.quantities.entry_force_nN, rel=0.05)
    np.testing.assert_allclose(stored, energy(z), rtol=0.02)


def test_a_nucleus_longer_than_the_channel_stops_where_its_tip_would_leave_the_bore():
    # a fluid nucleus (92 um^3) needs 13 um of a 1.5 um bore: past the 6.2 um channel's far
    # end its tip would swell free, a state of no channel of that length. The curve ends at
    # the last position inside, not passed, and says why
    parameters = Parameters().with_values({**COARSE, "nucleus.interior": "fluid", "channel.length_um": 6.2})
    curve = run_transit(parameters)
    assert not curve.passes and curve.instability is None
    assert "beyond the channel's far end" in curve.message and "channel.length_um = 6.2" in curve.message
    assert curve.points and max(p.values["leading_pole_z_um"] for p in curve.points) <= 6.2
    assert curve.column("nucleus_position_um")[-1] < 6.2 - 2.8
