"""Aspiration: the suction balanced by the pipette, the work it does stored, the tongue
growing with the suction, and the nucleus drawn in past a limit pressure."""

import math

import numpy as np
import pytest

import nucdeform
from nucdeform.cli import main
from nucdeform.model.parameters import Parameters
from nucdeform.model.standard import theret_modulus_kPa
from nucdeform.orchestration.aspiration import resting_centre_z_um, run_aspiration
from nucdeform.orchestration.results import SavedAspiration
from nucdeform.validation import ParameterError

COARSE = {"mesh.size_um": 0.6, "mesh.pole_size_um": 0.03}


def test_theret_reads_the_modulus_back_from_its_own_law():
    # L / R_p = 3 Phi dP / (2 pi E)
    E, Phi, Rp, dP = 4.0, 2.1, 1.2, 0.3
    length = Rp * 3 * Phi * dP / (2 * math.pi * E)
    assert theret_modulus_kPa(dP, length, Rp, Phi) == pytest.approx(E, rel=1e-12)
    assert math.isnan(theret_modulus_kPa(dP, 0.0, Rp, Phi))


def test_the_resting_nucleus_touches_the_inner_lip():
    parameters = Parameters()
    R, rho, Rp = 2.8, 0.1, 1.0
    z = resting_centre_z_um(parameters)
    assert math.hypot(Rp + rho, rho - z) == pytest.approx(R + rho, rel=1e-12)  # the fillet's circle, externally


CONTACTS = {
    "node_to_segment": {},
    "mortar_exact": {"contact.formulation": "segment_to_segment", "contact.multipliers": "active_set"},
}


@pytest.mark.parametrize("contact", CONTACTS.values(), ids=CONTACTS.keys())
def test_the_pipette_holds_the_nucleus_against_the_suction_and_the_work_is_stored(contact):
    parameters = Parameters().with_values({**COARSE, "pipette.max_pressure_kPa": 2.0, "pipette.points": 4, **contact})
    curve = run_aspiration(parameters)
    assert curve.completed, curve.message
    for point in curve.points:
        # nothing else holds the nucleus: the suction's pull is the pipette's push, and it is
        # dP pi R_p^2 (the nucleus fills the bore at the mouth)
        pull = point.values["suction_force_nN"]
        assert point.values["pipette_force_nN"] == pytest.approx(pull, rel=1e-5)
        assert pull == pytest.approx(point.load * math.pi * 1.0**2, rel=1e-4)
    length = curve.column("aspirated_length_um")
    assert np.all(np.diff(length) > 0) and length[0] > curve.resting_length_um
    assert np.all(curve.column("nucleus_volume_ratio") < 1)  # the empty shell's cavity shrinks
    assert abs(curve.quantities.work_energy_error) < 0.02  # int dP dV_in = the energy stored
    assert 0 < curve.quantities.theret_modulus_kPa < parameters.nucleus.youngs_modulus_kPa


def test_a_nucleus_pressed_flat_on_a_narrow_pipettes_face_is_pulled_by_dp_pi_rp2():
    # 40 times wider than the bore, the nucleus lies nearly flat on the pipette's face, the
    # tongue's rim within a lip radius of the mouth plane: a suction stepped across that
    # plane sucked the rim only in part (the pull was 0.52-0.62 dP pi R_p^2 here)
    bore = 2.8 / 40
    parameters = Parameters().with_values({"mesh.size_um": 0.6, "mesh.pole_size_um": bore / 10,
                                           "pipette.inner_radius_um": bore, "pipette.wall_um": bore / 2,
                                           "pipette.lip_radius_um": bore / 10, "pipette.max_pressure_kPa": 0.4,
                                           "pipette.points": 2})  # fmt: skip
    curve = run_aspiration(parameters)
    assert curve.completed, curve.message
    for point in curve.points:
        assert point.values["suction_force_nN"] == pytest.approx(point.load * math.pi * bore**2, rel=1e-3)
        assert point.values["pipette_force_nN"] == pytest.approx(point.values["suction_force_nN"], rel=1e-5)


@pytest.mark.slow
def test_past_a_limit_suction_the_nucleus_is_drawn_in():
    curve = run_aspiration(Parameters().with_values({**COARSE, "pipette.max_pressure_kPa": 8.0, "pipette.points": 4}))
    assert not curve.completed and curve.converged
    assert curve.instability is not None and curve.instability.cause == "drawn_in"
    assert "drawn in" in curve.message


def test_the_aspirate_command_writes_its_curve_and_it_loads_back(tmp_path, capsys):
    out = tmp_path / "aspirate"
    code = main(["aspirate", "--set", "pipette.points=2", "--set", "pipette.max_pressure_kPa=1",
                 "--set", "mesh.size_um=0.6", "--out", str(out)])  # fmt: skip
    assert code == 0
    assert "Theret modulus" in capsys.readouterr().out
    loaded = nucdeform.load(out)
    assert isinstance(loaded, SavedAspiration) and loaded.converged
    table = loaded.to_dataframe()
    assert list(table.columns[:2]) == ["pressure_kPa", "aspirated_length_um"] and len(table) == 2


BAD = [("pipette.inner_radius_um", "2.7"), ("pipette.lip_radius_um", "0.3"), ("pipette.max_pressure_kPa", "0"),
       ("pipette.points", "1"), ("pipette.theret_wall_function", "5")]  # fmt: skip


@pytest.mark.parametrize("setting, value", BAD)
def test_bad_pipette_settings_are_refused_by_name(setting, value):
    with pytest.raises(ParameterError, match=setting.replace(".", r"\.")):
        Parameters().with_values({setting: value}).check_assay("pipette")


def test_a_bore_is_refused_below_five_pole_elements_across_its_tongue():
    # 0.04 um against the default 0.02 um pole elements; the same bore with 8 nm elements
    # is resolved (R/R_p = 70)
    with pytest.raises(ParameterError, match=r"pipette\.inner_radius_um.*mesh\.pole_size_um"):
        Parameters().with_values({"pipette.inner_radius_um": 0.04}).check_assay("pipette")
    Parameters().with_values(
        {
            "pipette.inner_radius_um": 0.04,
            "pipette.wall_um": 0.02,
            "pipette.lip_radius_um": 0.004,
            "mesh.pole_size_um": 0.008,
        }
    ).check_assay("pipette")


def test_a_suction_whose_plane_meets_the_surface_in_the_bore_is_an_error(monkeypatch):
    # the suction's plane below the whole nucleus: its bottom inside the bore's cylinder is
    # sucked too and the pull is not dP pi R_p^2; that is refused, not returned as a curve
    from nucdeform.orchestration import aspiration
    from nucdeform.validation import ComputationError

    monkeypatch.setattr(aspiration, "SUCTION_FLOOR_RADII", 2.5)
    parameters = Parameters().with_values({**COARSE, "pipette.max_pressure_kPa": 0.5, "pipette.points": 2})
    with pytest.raises(ComputationError, match="not dP pi R_p"):
        run_aspiration(parameters)


@pytest.mark.slow
def test_a_homogeneous_sphere_tends_to_the_half_space_reference_as_its_depth_is_refined():
    """The FE sphere (R = 10 R_p, nu 0.49, a shell 3 R_p thick tied to a core of the same
    material) against the boundary-integral half-space with the sphere's gap, sucked into
    the same pipette (wall R_p / 2, lip R_p / 10): 6 elements through the 3 R_p leave it
    5-12 % stiff, 24 bring it within 2 % from dP / E = 0.02 (measured 0.991)."""
    from nucdeform.orchestration.theret_limit import homogeneous_sphere_values
    from nucdeform.verification.halfspace import halfspace_aspiration

    nu, ratio, bore = 0.49, 10, 0.28
    pressures = [0.01, 0.02, 0.03, 0.04, 0.05]

    def fe_over_reference(elements):
        values = homogeneous_sphere_values(ratio, lip_over_bore=0.1, wall_elements=elements, pressures=pressures)
        curve = run_aspiration(Parameters().with_values(values))
        assert curve.completed, curve.message
        length = (curve.column("aspirated_length_um") - curve.resting_length_um) / bore
        reference = halfspace_aspiration(curve.column("pressure_kPa"), 0.5, 0.1, ratio, nu).length_over_bore
        return length / reference

    coarse, fine = fe_over_reference(6), fe_over_reference(24)
    assert np.all(coarse < 0.96) and np.all(np.abs(fine[1:] - 1.0) < 0.02)
    assert np.all(np.abs(fine - 1.0) < np.abs(coarse - 1.0))
