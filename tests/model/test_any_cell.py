"""Any plausible cell, not only the paper's: settings checked for the method that uses
them, the coupled solve over the corners of the box of plausible cells (converged,
each to its expected outcome, with the physical reason), the mesh guards and the a-posteriori
discretisation error, and impossible observations refused at once."""

import json
import time

import numpy as np
import pytest

import nucdeform
from nucdeform.mechanics.geometry import shell_mesh, tube_mesh
from nucdeform.model.parameters import MAX_SIZE_FRACTION, ParameterError, Parameters, estimated_dofs
from nucdeform.orchestration.engulfment import discretisation_error, run_full_engulfment
from nucdeform.orchestration.fitting import Observation


def cell(outer_um, shell_um, tube_ratio, wall_um, actin_kPa, actin_nu, shell_kPa, shell_nu):
    """A cell of the box (README, "Any cell"): tube radius as a fraction of the nucleus's."""
    return {
        "nucleus.outer_radius_um": outer_um,
        "nucleus.inner_radius_um": outer_um - shell_um,
        "actin.inner_radius_um": tube_ratio * outer_um,
        "actin.thickness_um": wall_um,
        "actin.length_um": max(12.0, 4.4 * outer_um),
        "actin.youngs_modulus_kPa": actin_kPa,
        "actin.poisson_ratio": actin_nu,
        "nucleus.youngs_modulus_kPa": shell_kPa,
        "nucleus.poisson_ratio": shell_nu,
    }


CORNERS = {
    "small_wide_thin_stiff": cell(2.0, 0.05, 0.6, 0.3, 30, 0.2, 300, 0.05),
    "large_wide_thick_soft": cell(4.0, 0.4, 0.6, 1.5, 2, 0.45, 10, 0.45),
    "small_narrow_thick_soft": cell(2.0, 0.4, 0.2, 1.5, 30, 0.2, 10, 0.45),
    "large_wide_thin_soft_stiff_tube": cell(4.0, 0.05, 0.6, 1.5, 30, 0.2, 10, 0.45),
    "small_narrow_thin_soft": cell(2.0, 0.05, 0.2, 0.3, 2, 0.45, 10, 0.05),
    "middle": cell(3.0, 0.2, 0.4, 0.9, 16, 0.33, 55, 0.25),
}
# each corner's outcome, and why: a tube as wide as 0.6 R_n squeezes any shell gently; a
# shell a fifth of its radius thick carries the narrow tube's squeeze by bending (its
# bending stiffness goes as h^3); the thin shell (h / R_n = 2.5 %), soft, in a tube of
# 0.2 R_n, must fold its equator's circumference by 80 %: it wrinkles there (the README's
# instabilities are all of this kind), an instability the growth path reports
EXPECTED = {
    "small_wide_thin_stiff": "converged",
    "large_wide_thick_soft": "converged",
    "small_narrow_thick_soft": "converged",
    "large_wide_thin_soft_stiff_tube": "converged",
    "small_narrow_thin_soft": "instability",
    "middle": "converged",
}
SLOW_CORNERS = {"large_narrow_thin_stiff": cell(4.0, 0.05, 0.2, 0.3, 2, 0.45, 300, 0.05)}


# ----------------------------------------------------------------- settings per method
def test_a_coupled_run_does_not_check_the_segregated_settings():
    # a 5 um nucleus and a 1.5 um tube: outside the old fixed segregated range 1.2-2.6 um
    params = Parameters().with_values(
        {"nucleus.outer_radius_um": 2.5, "nucleus.inner_radius_um": 2.4, "actin.inner_radius_um": 1.5}
    )
    params.check_method("coupled")
    low, high = params.segregated_semiaxis_range_um()
    assert 1.5 < low < high < 2.5  # the derived range lies strictly inside (R_i, R_n)
    params.check_method("segregated")


def test_the_derived_segregated_range_is_the_papers_grid_for_its_cell():
    # the paper's cell: a from 1.2 to 2.6 um (the range of the earlier fixed default)
    assert Parameters().segregated_semiaxis_range_um() == pytest.approx((1.2, 2.6))


def test_explicit_segregated_settings_are_checked_when_that_method_runs():
    params = Parameters().with_values({"actin.inner_radius_um": 1.5, "segregated.equatorial_semiaxis_min_um": 1.2})
    params.check_method("coupled")  # accepted for the coupled method
    with pytest.raises(ParameterError, match="segregated.equatorial_semiaxis_min_um"):
        params.check_method("segregated")
    with pytest.raises(ParameterError, match="segregated"):
        params.with_values({"method": "segregated"}).check_method()


def test_an_absent_derived_setting_round_trips_through_toml(tmp_path):
    params = Parameters().with_values({"actin.inner_radius_um": 1.2})
    path = params.save_toml(tmp_path / "p.toml")
    assert "equatorial_semiaxis_min_um =" not in path.read_text()  # absent: derived
    from nucdeform.model.parameters import load_parameters

    assert load_parameters(path) == params
    assert Parameters().with_values({"segregated.equatorial_semiaxis_min_um": "auto"}) == Parameters()


# ----------------------------------------------------------------- the box
def _assert_reached_or_reported(result):
    s = result.solve
    if s.converged:
        q = result.quantities
        assert q["max_penetration_nm"] <= result.parameters.contact.penetration_tolerance_nm
        assert q["aspect_ratio"] > 1.0  # squeezed radially: prolate
        scale = np.abs(result.profile["force_nN"]).sum()
        assert abs(q["base_reaction_nN"] + q["nucleus_holding_force_nN"]) < 1e-6 * scale  # action = reaction
    else:
        # never a bare "no convergence": an instability, said so, with where it happened
        assert s.instability is not None, s.message
        assert s.message.startswith("instability")
        assert result.quantities == {} and result.to_dict()["quantities"] == {}  # no result dressed as one
        assert s.instability["load_factor_before"] == s.load_factor < 1.0
        assert s.instability["body"] in ("nucleus", "actin")


@pytest.mark.parametrize("name", sorted(CORNERS))
def test_a_corner_of_the_box_reaches_its_expected_outcome(name):
    result = run_full_engulfment(Parameters().with_values(CORNERS[name]))
    _assert_reached_or_reported(result)
    assert ("converged" if result.converged else result.solve.instability["kind"]) == EXPECTED[name], result.message
    if EXPECTED[name] == "instability":  # the thin shell wrinkles where the tube squeezes it: at its equator
        assert result.solve.instability["body"] == "nucleus"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SLOW_CORNERS))
def test_a_slow_corner_of_the_box_reaches_full_engulfment(name):
    # the thin shell is 150 times stiffer than the tube: the soft tube bulges around it, and
    # the shell, squeezed less than it would fold under, reaches full engulfment
    result = run_full_engulfment(Parameters().with_values(SLOW_CORNERS[name]))
    _assert_reached_or_reported(result)
    assert result.converged, result.message


def test_the_narrow_tube_instability_is_reported_with_where_and_the_last_state_written(tmp_path, capsys):
    # the paper's cell in a tube of inner radius 0.7 um: the one-pass contact let the
    # shell's squeezed equator pierce the tube; with both passes the thin shell
    # wrinkles at its equator and loses stability before full engulfment
    out = tmp_path / "narrow"
    result = nucdeform.solve(actin__inner_radius_um=0.7)
    assert not result.converged and result.instability is not None
    assert "no convergence in" not in result.instability.message
    result.save(out)
    data = json.loads((out / "result.json").read_text())
    assert data["converged"] is False and data["quantities"] == {}
    event = data["instability"]
    assert event["kind"] == "instability" and 0.9 < event["load_factor_before"] < 1.0
    centre = 0.5 * Parameters().actin.length_um
    assert abs(event["where_z_um"] - centre) < 2.8  # on the squeezed nucleus, not at the tube's ends
    assert "last converged state" in data["state_written"]
    for name in ("nucleus.vtu", "actin.vtu", "cross_section.png"):
        assert (out / name).stat().st_size > 0


# ----------------------------------------------------------------- mesh guards
def test_a_mesh_too_coarse_for_the_cell_is_refused_naming_the_largest_allowed():
    with pytest.raises(ParameterError, match=r"mesh.size_um = 100.0 is too coarse.*<= 0.75 um.*actin.thickness_um"):
        Parameters().with_values({"mesh.size_um": 100})
    # the limit follows the cell's smallest length: a thin wall tightens it
    limit = MAX_SIZE_FRACTION * 0.4
    with pytest.raises(ParameterError, match="too coarse"):
        Parameters().with_values({"actin.thickness_um": 0.4, "mesh.size_um": 1.01 * limit})
    Parameters().with_values({"actin.thickness_um": 0.4, "mesh.size_um": limit})


def test_a_mesh_too_fine_for_the_machine_is_refused_before_meshing_with_its_estimate():
    start = time.perf_counter()
    with pytest.raises(ParameterError) as error:
        Parameters().with_values({"mesh.size_um": 0.001})
    assert time.perf_counter() - start < 1.0  # nothing was meshed
    text = str(error.value)
    for part in ("mesh.size_um = 0.001", "degrees of freedom", "GiB", "min", "mesh.max_dofs"):
        assert part in text
    # asked for explicitly, it is accepted
    Parameters().with_values({"mesh.size_um": 0.001, "mesh.max_dofs": 10**9})


@pytest.mark.parametrize(
    "values",
    [
        {},
        {"mesh.size_um": 0.13},
        CORNERS["large_wide_thick_soft"],
        {**CORNERS["small_narrow_thin_soft"], "mesh.actin_grading": 1.0},
    ],
)
def test_the_dof_estimate_counts_the_meshes_exactly(values):
    params = Parameters().with_values(values)
    nuc, act = params.nucleus, params.actin
    half = 1.6 * nuc.outer_radius_um
    middle = 0.5 * act.length_um
    meshes = [shell_mesh(nuc, params.mesh), tube_mesh(act, params.mesh, fine_zone_um=(middle - half, middle + half))]
    assert estimated_dofs(nuc, act, params.mesh) == sum(2 * m.npoints for m in meshes)


def test_the_discretisation_error_is_the_relative_change_of_each_quantity():
    coarse = {"aspect_ratio": 2.0, "energy_total_fJ": 60.0, "base_reaction_nN": 1e-3, "max_penetration_nm": 0.05}
    fine = {"aspect_ratio": 1.9, "energy_total_fJ": 61.0, "base_reaction_nN": -2e-3, "max_penetration_nm": 0.01}
    error = discretisation_error(coarse, fine)
    assert error == {"aspect_ratio": pytest.approx(0.1 / 1.9), "energy_total_fJ": pytest.approx(1 / 61)}


# ----------------------------------------------------------------- impossible observations
def test_an_aspect_ratio_below_one_is_refused_at_once(capsys):
    with pytest.raises(ParameterError, match="impossible in this model"):
        Observation(0.5, 0.1)
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="must be > 1"):
        nucdeform.fit(0.5, 0.1)
    assert time.perf_counter() - start < 2.0  # refused before any solve


def test_a_sweep_point_that_meets_an_instability_has_that_status(tmp_path, monkeypatch):
    # the solve itself is replaced by one that reports an instability (a real one takes
    # half a minute, see the narrow-tube test): the status, not the physics, is tested here
    import nucdeform.orchestration.engulfment as results
    import nucdeform.orchestration.sweeps as sweeps
    from nucdeform.mechanics.events import Event, EventKind
    from nucdeform.mechanics.solver import SolveResult

    real = results.run_full_engulfment

    def unstable_above_100_kPa(parameters, on_step=None):
        if parameters.nucleus.youngs_modulus_kPa < 100:
            return real(parameters, on_step)
        event = Event(
            EventKind.INSTABILITY,
            "instability at load factor 0.9: the shell wrinkles",
            load_factor_before=0.9,
            body="nucleus",
        )
        solved = SolveResult(False, event.message, np.zeros(1), 0.9, instability=event)
        return results.FullEngulfmentResult(parameters, solved, model=None)

    monkeypatch.setattr(sweeps, "run_full_engulfment", unstable_above_100_kPa)
    base = Parameters().with_values({"mesh.size_um": 0.6})
    summary = sweeps.run_sweep(base, [("nucleus.youngs_modulus_kPa", [60.0, 120.0])], tmp_path, workers=1)
    status = {row["nucleus.youngs_modulus_kPa"]: (row["status"], row["reason"]) for row in summary.rows}
    assert status[60.0] == ("converged", "")
    assert status[120.0][0] == "instability" and status[120.0][1].startswith("instability at load factor")
