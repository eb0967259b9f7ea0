"""Indentation: Hertz's limit for a homogeneous sphere, action = reaction, the work the
indenter does stored as energy, every interior, the files and the command."""

import math

import numpy as np
import pytest

import nucdeform
from nucdeform.cli import main
from nucdeform.model.assays import contact_radius_um
from nucdeform.model.parameters import Parameters
from nucdeform.model.standard import hertz_force_nN, hertz_modulus_kPa
from nucdeform.orchestration.assay_curves import work_energy_errors
from nucdeform.orchestration.indentation import run_indentation
from nucdeform.orchestration.results import SavedIndentation
from nucdeform.validation import ParameterError

# a homogeneous sphere: the shell and a bonded core of the same law
HOMOGENEOUS = {"nucleus.youngs_modulus_kPa": 1.0, "nucleus.poisson_ratio": 0.3, "nucleus.interior": "solid",
               "nucleus.core_youngs_modulus_kPa": 1.0, "nucleus.core_poisson_ratio": 0.3}  # fmt: skip
COARSE = {"mesh.size_um": 0.6, "mesh.pole_size_um": 0.03}


# ---------------------------------------------------------------- the standard formulas
def test_hertz_for_two_contacts_adds_their_approaches():
    # each contact alone: F = (4/3) E* sqrt(R*) d_i^(3/2); the same F on both, d = d_top + d_bottom
    E, nu, R, Rt, F = 2.0, 0.3, 2.8, 2.5, 0.01
    Es = E / (1 - nu**2)
    approach = lambda r_star: (3 * F / (4 * Es * math.sqrt(r_star))) ** (2 / 3)  # noqa: E731
    depth = approach(R * Rt / (R + Rt)) + approach(R)
    assert hertz_force_nN(depth, E, nu, R, Rt) == pytest.approx(F, rel=1e-12)
    plate = 2 * approach(R)  # a plate: both contacts alike, each half the depth
    assert hertz_force_nN(plate, E, nu, R, None) == pytest.approx(F, rel=1e-12)


def test_a_hertz_fit_of_a_hertz_curve_returns_its_modulus():
    depth = np.linspace(0.01, 0.5, 12)
    force = hertz_force_nN(depth, 3.7, 0.5, 2.8, 2.5)
    assert hertz_modulus_kPa(depth, force, 0.5, 2.8, 2.5) == pytest.approx(3.7, rel=1e-12)
    assert math.isnan(hertz_modulus_kPa([0.0], [0.0], 0.5, 2.8, 2.5))


def test_the_contact_radius_is_found_between_nodes_from_a_hertz_pressure():
    # p = p0 sqrt(1 - r^2/a^2) sampled at nodes 0.05 um apart: the edge from p^2's linear extrapolation
    a = 0.337
    r = np.arange(0.0, 1.0, 0.05)
    p = np.where(r < a, np.sqrt(np.clip(1 - (r / a) ** 2, 0, None)), 0.0)
    assert contact_radius_um(r, p, "top") == pytest.approx(a, rel=1e-9)
    assert contact_radius_um(r[::-1], p[::-1], "bottom") == pytest.approx(a, rel=1e-9)
    ring = np.where((r > 0.1) & (r < a), 1.0, 0.0)  # a dimpled cap touches in a ring
    assert 0.3 <= contact_radius_um(r, ring, "top") <= 0.35
    assert contact_radius_um(r, np.zeros_like(r), "top") == 0.0


def test_the_work_energy_check_is_exact_for_a_power_law_curve():
    depth = np.linspace(0.1, 1.0, 10)
    errors = work_energy_errors(2.0 * depth**2, depth, 2.0 * depth**3 / 3)  # F = 2 d^2, E = int F
    assert np.max(np.abs(errors)) < 1e-12
    assert len(work_energy_errors(depth[:2], depth[:2], depth[:2])) == 0  # too short to check


# ---------------------------------------------------------------- the curve
def test_a_homogeneous_sphere_tends_to_hertz_as_the_contact_shrinks():
    # a sphere probe on a sphere on a flat substrate: Hertz's two contacts. The departure
    # from the small-strain limit grows with a/R (here like (a/R)^2) and is within 2 % at
    # a/R < 0.05
    parameters = Parameters().with_values({**HOMOGENEOUS, **COARSE, "indenter.max_depth_um": 0.06,
                                           "indenter.points": 3})  # fmt: skip
    curve = run_indentation(parameters)
    assert curve.completed, curve.message
    R = parameters.nucleus.outer_radius_um
    ratio = np.array([p.values["contact_radius_top_um"] / R for p in curve.points])
    depth = curve.column("depth_um")
    error = curve.column("force_nN") / hertz_force_nN(depth, 1.0, 0.3, R, 2.5) - 1
    assert ratio[0] < 0.05 and 0 < error[0] < 0.02
    assert np.all(np.diff(error) > 0)  # falling as the contact shrinks
    power = np.polyfit(np.log(ratio), np.log(error), 1)[0]
    assert 1.0 < power < 3.0  # a power of a/R: it vanishes in the limit
    # the contact radius is Hertz's, a^2 = R* d_top, with d_top from the force
    star = R * 2.5 / (R + 2.5)
    d_top = (3 * curve.points[0].values["force_nN"] / (4 / (1 - 0.3**2) * math.sqrt(star))) ** (2 / 3)
    assert curve.points[0].values["contact_radius_top_um"] == pytest.approx(math.sqrt(star * d_top), rel=0.05)


CONTACTS = {
    "node_to_segment": {},
    "mortar_exact": {"contact.formulation": "segment_to_segment", "contact.multipliers": "active_set"},
}


@pytest.mark.parametrize("contact", CONTACTS.values(), ids=CONTACTS.keys())
def test_the_indenter_and_the_substrate_carry_the_same_force_and_the_work_is_stored(contact):
    # the paper's empty shell: no hold, so the substrate's reaction is the indenter's force;
    # with exact multipliers the pole's node carries its share (the weights at the axis)
    parameters = Parameters().with_values({"indenter.max_depth_um": 0.6, "indenter.points": 8, **contact})
    curve = run_indentation(parameters)
    assert curve.completed, curve.message
    for point in curve.points:
        assert point.values["substrate_force_nN"] == pytest.approx(-point.values["force_nN"], rel=1e-6)
    assert abs(curve.quantities.work_energy_error) < 0.01  # dE/d(depth) = F along the curve
    forces = curve.column("force_nN")
    assert np.all(np.diff(forces) > 0)
    # the shell is far softer than a sphere of its material: the Hertz analysis reads a
    # modulus a hundred times below E_s
    assert curve.quantities.hertz_modulus_kPa < 0.05 * parameters.nucleus.youngs_modulus_kPa


INTERIORS = {"incompressible": {"nucleus.interior": "fluid"},
             "fluid": {"nucleus.interior": "fluid", "nucleus.interior_bulk_modulus_kPa": 10.0},
             "solid": {"nucleus.interior": "solid"}}  # fmt: skip


def test_the_state_at_a_depth_does_not_depend_on_the_steps_that_reached_it():
    # frictionless and elastic, with no snap on the way: one equilibrium at each depth. Two
    # steps to 0.25 um once stored 3.5 times the energy of four (a fold at the inner pole that
    # Newton reached from a tangent predictor thrown 0.7 um by a 0.01 um step of the probe)
    ends = {}
    for points in (2, 4):
        settings = {**COARSE, "nucleus.interior": "fluid", "indenter.max_depth_um": 0.25, "indenter.points": points}
        curve = run_indentation(Parameters().with_values(settings))
        assert curve.completed and not curve.events
        ends[points] = curve.points[-1].values
    assert ends[2]["energy_total_fJ"] == pytest.approx(ends[4]["energy_total_fJ"], rel=1e-3)
    assert ends[2]["force_nN"] == pytest.approx(ends[4]["force_nN"], rel=3e-3)


@pytest.mark.parametrize("interior", INTERIORS.values(), ids=INTERIORS.keys())
def test_every_interior_stiffens_the_shell_under_a_flat_plate(interior):
    common = {**COARSE, "indenter.shape": "flat", "indenter.max_depth_um": 0.3, "indenter.points": 3}
    empty = run_indentation(Parameters().with_values(common))
    filled = run_indentation(Parameters().with_values({**common, **interior}))
    assert empty.completed and filled.completed, (empty.message, filled.message)
    assert filled.points[-1].values["force_nN"] > empty.points[-1].values["force_nN"]
    assert abs(filled.quantities.work_energy_error) < 0.02


@pytest.mark.slow
def test_the_homogeneous_sphere_curve_converges_under_mesh_refinement():
    values = {**HOMOGENEOUS, "indenter.max_depth_um": 0.2, "indenter.points": 4}
    coarse = run_indentation(Parameters().with_values({**values, "mesh.size_um": 0.3, "mesh.pole_size_um": 0.02}))
    fine = run_indentation(Parameters().with_values({**values, "mesh.size_um": 0.15, "mesh.pole_size_um": 0.01}))
    change = np.abs(fine.column("force_nN") / coarse.column("force_nN") - 1)
    assert max(change) < 0.01


# ---------------------------------------------------------------- files and command
def test_the_indent_command_writes_its_curve_and_it_loads_back(tmp_path, capsys):
    out = tmp_path / "indent"
    code = main(["indent", "--set", "indenter.points=3", "--set", "indenter.max_depth_um=0.3",
                 "--set", "mesh.size_um=0.6", "--out", str(out)])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert "Hertz modulus" in printed and "kPa" in printed
    loaded = nucdeform.load(out)
    assert isinstance(loaded, SavedIndentation) and loaded.converged
    table = loaded.to_dataframe()
    assert list(table.columns[:2]) == ["depth_um", "force_nN"] and len(table) == 3
    assert loaded.quantities.max_force_nN == pytest.approx(table["force_nN"].max())


BAD = [("indenter.shape", "cone"), ("indenter.max_depth_um", "3.0"), ("indenter.points", "1"),
       ("indenter.radius_um", "-1"), ("indenter.hertz_poisson_ratio", "0.6"),
       ("mesh.pole_size_um", "-0.1")]  # fmt: skip


@pytest.mark.parametrize("setting, value", BAD)
def test_bad_indenter_settings_are_refused_by_name(setting, value):
    with pytest.raises(ParameterError, match=setting.replace(".", r"\.")):
        Parameters().with_values({setting: value}).check_assay("indenter")


def test_an_assays_tool_does_not_refuse_a_cell_it_is_not_run_on():
    # a small nucleus: the default probe's depth and the default pipette and channel are
    # too large for it, which only their own assays check
    small = Parameters().with_values({"nucleus.inner_radius_um": 0.6, "nucleus.outer_radius_um": 0.8,
                                      "actin.inner_radius_um": 0.5, "actin.length_um": 4.0})  # fmt: skip
    for section in ("indenter", "pipette", "channel"):
        with pytest.raises(ParameterError, match=section):
            small.check_assay(section)
    with pytest.raises(ParameterError, match="indenter.max_depth_um"):
        run_indentation(small)  # refused before anything is meshed
    with pytest.raises(ParameterError, match="method"):
        Parameters().with_values({"method": "segregated"}).check_assay("indenter")


def test_check_mesh_runs_the_curve_on_half_the_mesh_and_reports_the_change(tmp_path, capsys):
    settings = {**COARSE, "indenter.max_depth_um": 0.3, "indenter.points": 3}
    args = [f"--set={k}={v}" for k, v in settings.items()]
    assert main(["indent", *args, "--check-mesh", "--out", str(tmp_path / "i")]) == 0
    check = nucdeform.load(tmp_path / "i").data["discretisation_error"]
    assert check["refined_mesh_size_um"] == 0.3 and check["refined_pole_size_um"] == 0.015
    refined = run_indentation(Parameters().with_values({**settings, "mesh.size_um": 0.3, "mesh.pole_size_um": 0.015,
                                                         "mesh.nucleus_wall_elements": 4}))  # fmt: skip
    coarse = nucdeform.load(tmp_path / "i").quantities.max_force_nN
    fine = refined.summary["max_force_nN"]
    assert check["relative_change"]["max_force_nN"] == pytest.approx(abs(fine - coarse) / fine, rel=1e-6)
    assert check["relative_change"]["max_force_nN"] < 0.05  # the force converges under refinement
    assert "mesh error" in capsys.readouterr().out
