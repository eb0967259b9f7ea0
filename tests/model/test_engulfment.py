"""The coupled full-engulfment equilibrium on a coarse mesh: converged, in global
equilibrium, insensitive to the penalty; mesh convergence as a slow test."""

import json

import numpy as np
import pytest

from nucdeform.model.engulfment import HOLD
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment

COARSE = {"mesh.size_um": 0.6}


@pytest.fixture(scope="module")
def coarse():
    result = run_full_engulfment(Parameters().with_values(COARSE))
    assert result.converged, result.solve.message
    return result


def test_full_engulfment_converges_to_a_prolate_nucleus(coarse):
    q = coarse.quantities
    # squeezed radially into the tube: the equator lies between the tube's stress-free inner
    # radius and the free nucleus's, and the poles are pushed out along the axis
    params = coarse.parameters
    assert params.actin.inner_radius_um < q["equatorial_semiaxis_um"] < params.nucleus.outer_radius_um
    assert q["aspect_ratio"] > 1.5
    assert q["equatorial_semiaxis_um"] < 2.8 and q["polar_semiaxis_um"] > 2.8
    assert q["nucleus_area_ratio"] < 1.0  # the outer area shrinks (MODEL.md)
    assert q["actin_thickness_at_contact_nm"] < q["actin_thickness_at_base_nm"]
    # the base is clamped at its physical radii (750 nm apart); the normal there
    # tilts with the inner surface next to the clamp, by a few 1e-4
    assert q["actin_thickness_at_base_nm"] == pytest.approx(750.0, rel=1e-3)
    assert 0 <= q["max_penetration_nm"] <= coarse.parameters.contact.penetration_tolerance_nm


def test_the_coarse_mesh_is_within_the_mesh_guard_s_error_of_one_twice_as_fine(coarse):
    # convergence under refinement: the 0.6 um mesh (within mesh.size_um <= L_min) against 0.3 um
    finer = run_full_engulfment(Parameters().with_values({"mesh.size_um": 0.3}))
    assert finer.converged, finer.message
    for name, tolerance in (
        ("aspect_ratio", 0.015),
        ("actin_thickness_at_contact_nm", 0.015),
        ("energy_total_fJ", 5e-3),
    ):
        assert coarse.quantities[name] == pytest.approx(finer.quantities[name], rel=tolerance), name


def test_global_equilibrium_base_reaction_balances_holding_force(coarse):
    q = coarse.quantities
    scale = np.abs(coarse.profile["force_nN"]).sum()
    assert abs(q["base_reaction_nN"] + q["nucleus_holding_force_nN"]) < 1e-6 * scale


def test_contact_forces_balance_on_the_nucleus(coarse):
    # the contact's axial force on the nucleus (both passes) equals minus the holding force
    from nucdeform.mechanics.contact import contact_force_nN

    model, x = coarse.model, coarse.solve.x
    force = contact_force_nN(model.contacts, model.assembly, x, model.nucleus)
    assert -force[0::2].sum() == pytest.approx(coarse.quantities["nucleus_holding_force_nN"], rel=1e-6, abs=1e-9)


def test_contact_action_equals_reaction_over_both_passes(coarse):
    from nucdeform.mechanics.contact import contact_force_nN

    model, x = coarse.model, coarse.solve.x
    assert len(model.contacts) == 2
    on_nucleus = contact_force_nN(model.contacts, model.assembly, x, model.nucleus)
    on_actin = contact_force_nN(model.contacts, model.assembly, x, model.actin)
    scale = np.abs(on_actin).sum()
    for component in (0, 1):  # z, r: the sums over each body's nodes cancel
        assert abs(on_nucleus[component::2].sum() + on_actin[component::2].sum()) < 1e-9 * scale


def test_neither_surface_penetrates_the_other_beyond_the_tolerance(coarse):
    model, x = coarse.model, coarse.solve.x
    tolerance_um = 1e-3 * coarse.parameters.contact.penetration_tolerance_nm
    for contact in model.contacts:  # tube nodes into the nucleus, nucleus nodes into the tube
        states = [x[model.assembly.slice(b)] for b in contact.bodies]
        assert contact.penetration_um(*states) <= tolerance_um


def test_converged_residual_history_ends_below_tolerance(coarse):
    # the residual of the returned state, recomputed here, meets the solver's criterion
    # ||g_f - C^T lambda|| <= rtol ||f_int|| + atol and is the last one recorded
    import scipy.sparse.linalg as spla

    solve, settings, problem = coarse.solve, coarse.parameters.solver, coarse.model.problem
    assert solve.load_factors[-1] == 1.0
    g, internal = problem.assembly.gradient_and_internal_force(solve.x)
    C, g_free = problem.constraint_matrix(), g[problem.free_dofs]
    residual = np.linalg.norm(g_free - C.T @ spla.lsqr(C.T, g_free, atol=1e-14, btol=1e-14)[0])
    assert residual <= settings.residual_tolerance * np.linalg.norm(internal) + settings.absolute_tolerance_nN
    assert solve.residual_history[-1][-1] == pytest.approx(residual, rel=1e-6, abs=1e-12)


def test_penalty_four_times_larger_moves_shape_and_thickness_by_less_than_half_a_percent(coarse):
    stiff = run_full_engulfment(
        Parameters().with_values({**COARSE, "contact.penalty_kPa_per_um": 4 * Parameters().contact.penalty_kPa_per_um})
    )
    assert stiff.converged, stiff.solve.message
    for key in ("aspect_ratio", "actin_thickness_at_contact_nm"):
        assert stiff.quantities[key] == pytest.approx(coarse.quantities[key], rel=5e-3)


def test_result_json_has_the_documented_schema(coarse, tmp_path):
    coarse.save(tmp_path)
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["converged"] is True
    for key in ("steps", "newton_iterations", "wall_time_s", "dofs"):
        assert key in data["solver"]
    for key in (
        "equatorial_semiaxis_um",
        "polar_semiaxis_um",
        "aspect_ratio",
        "actin_thickness_at_contact_nm",
        "actin_thickness_at_base_nm",
        "energy_nucleus_fJ",
        "energy_actin_fJ",
        "energy_total_fJ",
        "nucleus_area_ratio",
        "nucleus_holding_force_nN",
        "base_reaction_nN",
        "max_penetration_nm",
    ):
        assert np.isfinite(data["quantities"][key])
    assert Parameters.from_dict(data["parameters"]) == coarse.parameters
    for name in ("nucleus.vtu", "actin.vtu", "cross_section.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_vtu_fields_read_back_in_r_z_order_with_the_deformed_shape(coarse, tmp_path):
    # ParaView reads the points as (x, y, z) = (r, z, 0) and warps them by the 3-component
    # displacement: reading the files back must give the solver's deformed shape
    import meshio

    coarse.save(tmp_path, figure=False)
    for body, u in coarse.body_states():
        mesh = meshio.read(tmp_path / f"{body.mesh.name}.vtu")
        assert mesh.points.shape == (body.mesh.npoints, 3)
        assert np.allclose(mesh.points[:, :2], body.mesh.points_rz) and np.all(mesh.points[:, 2] == 0)
        assert mesh.points[:, 0].min() >= 0.0  # the first coordinate is the radius
        displacement = mesh.point_data["displacement_um"]
        assert displacement.shape == (body.mesh.npoints, 3) and np.all(displacement[:, 2] == 0)
        assert np.allclose(mesh.points[:, :2] + displacement[:, :2], body.deformed_points_rz(u), atol=1e-9)
        for field in ("energy_density_kPa", "stress_rr_kPa", "stress_zz_kPa", "stress_tt_kPa", "stress_rz_kPa"):
            assert mesh.point_data[field].shape == (body.mesh.npoints,)
            assert np.all(np.isfinite(mesh.point_data[field]))
        assert mesh.cells[0].type == "quad9" and len(mesh.cells[0].data) == len(body.mesh.cells)


@pytest.mark.slow
def test_mesh_convergence_of_aspect_ratio_and_thickness():
    default = Parameters().mesh.size_um
    values = {}
    for size in (default, 0.15, 0.1):
        result = run_full_engulfment(Parameters().with_values({"mesh.size_um": size}))
        assert result.converged, result.solve.message
        values[size] = result.quantities
    for key in ("aspect_ratio", "actin_thickness_at_contact_nm"):
        # the two finest meshes agree, and the default resolution is as close to the finest
        assert values[0.1][key] == pytest.approx(values[0.15][key], rel=5e-3)
        assert values[default][key] == pytest.approx(values[0.1][key], rel=5e-3)


def test_symmetric_set_up_gives_a_symmetric_answer():
    # both ends of the tube clamped: the problem is symmetric about the mid-length
    from nucdeform.mechanics.solver import solve
    from nucdeform.model.engulfment import build_full_engulfment

    params = Parameters().with_values(COARSE)
    model = build_full_engulfment(params, supports=("base", "free_edge"))
    tube_z = model.actin.mesh.points_rz[:, 1]
    assert np.allclose(np.sort(tube_z), np.sort(params.actin.length_um - tube_z))  # a symmetric mesh
    result = solve(model.problem, params.solver)
    assert result.converged, result.message
    u_nucleus, _ = model.assembly.split(result.x)
    outer = model.nucleus.deformed_points_rz(u_nucleus)[model.nucleus.mesh.boundary_nodes("outer")]
    mirrored = outer[::-1] * [1.0, -1.0] + [0.0, 2 * model.centre_z_um]  # the chain runs pole to pole
    assert np.ptp(outer[:, 1]) > 2 * 1.2 * params.nucleus.outer_radius_um  # elongated
    assert np.abs(outer - mirrored).max() < 1e-6  # um
    scale = np.abs(model.contact.gradient(*model.assembly.split(result.x)[::-1])[0]).sum()
    assert abs(result.multipliers_nN[HOLD]) < 1e-8 * scale


@pytest.mark.slow
@pytest.mark.parametrize("modulus_kPa", [10.0, 200.0])
@pytest.mark.parametrize("poisson_ratio", [0.05, 0.49])
def test_full_engulfment_converges_over_the_modulus_and_poisson_range(modulus_kPa, poisson_ratio):
    result = run_full_engulfment(
        Parameters().with_values({"nucleus.youngs_modulus_kPa": modulus_kPa, "nucleus.poisson_ratio": poisson_ratio})
    )
    assert result.converged, result.solve.message
    q = result.quantities
    assert q["max_penetration_nm"] <= Parameters().contact.penetration_tolerance_nm
    assert 1.0 < q["aspect_ratio"] < 4.0
    assert abs(q["base_reaction_nN"] + q["nucleus_holding_force_nN"]) < 1e-6 * max(1.0, abs(q["base_reaction_nN"]))


def test_a_failed_resolve_after_a_contact_update_is_retried_relaxed(caplog):
    # coarse mesh, E_s = 150 kPa, one contact pass: the plain update's re-solve fails, the
    # relaxed one converges (with both passes the plain update goes through here)
    import logging

    with caplog.at_level(logging.INFO, logger="nucdeform.mechanics.solver"):
        result = run_full_engulfment(
            Parameters().with_values({**COARSE, "nucleus.youngs_modulus_kPa": 150, "contact.passes": 1})
        )
    assert result.converged, result.solve.message
    assert any("relaxation 1 failed" in r.getMessage() for r in caplog.records)
    assert result.quantities["max_penetration_nm"] <= Parameters().contact.penetration_tolerance_nm


def test_a_newton_budget_too_small_for_any_step_stops_the_path_and_names_the_setting():
    # with one Newton iteration no step converges: each is cut to the smallest and relaxed
    # on the same branch (a hard step); three of them in a row stop the path, rather
    # than crawling through it 1e-3 of the load at a time (a minute at this mesh)
    result = run_full_engulfment(Parameters().with_values({**COARSE, "solver.max_newton_iterations": 1}))
    assert not result.converged and result.quantities == {}
    solve = result.solve
    assert "3 hard steps in a row" in solve.message and "solver.max_newton_iterations = 1" in solve.message
    assert [event["kind"] for event in solve.snaps[-3:]] == ["hard_step"] * 3
    assert solve.load_factor < 0.2


# ----------------------------------------------------------------- the mortar contact
def test_the_mortar_contact_gives_the_nodal_contact_s_shape_within_its_mesh_error():
    # the same equilibrium by another discretisation of the contact: at mesh 0.6 um the
    # nodal contact's c/a moves by 0.8 % when the mesh is halved (--check-mesh), so the two
    # formulations must agree to that; the tube's force balance holds in both
    import nucdeform

    coarse = {"mesh.size_um": 0.6}
    nodal = nucdeform.solve(overrides=coarse)
    mortar = nucdeform.solve(overrides={**coarse, "contact.formulation": "segment_to_segment"})
    assert nodal.converged and mortar.converged, mortar.message
    assert len(mortar.model.contacts) == 1  # one pass: the quadrature points see the whole surface
    assert mortar.quantities.aspect_ratio == pytest.approx(nodal.quantities.aspect_ratio, rel=0.008)
    q = mortar.quantities
    assert abs(q.base_reaction_nN + q.nucleus_holding_force_nN) < 1e-3 * abs(q.indirect_force_nN)


@pytest.mark.slow
def test_the_mortar_contact_s_pressure_and_force_converge_under_refinement_faster_than_the_nodal():
    # the issue the mortar contact answers: the nodal contact samples the pressure at the
    # nodes, so its peak and the indirect force move by percents when the mesh is halved
    import nucdeform

    errors = {}
    for formulation in ("node_to_segment", "segment_to_segment"):
        result = nucdeform.solve(overrides={"mesh.size_um": 0.6, "contact.formulation": formulation},
                                 check_mesh_error=True)  # fmt: skip
        errors[formulation] = result.discretisation_error["relative_change"]
    for key in ("max_contact_pressure_kPa", "indirect_force_nN", "aspect_ratio"):
        assert errors["segment_to_segment"][key] < errors["node_to_segment"][key], key
    assert errors["segment_to_segment"]["max_contact_pressure_kPa"] < 0.01
