"""The paper's segregated contact-ellipsoid method: geometry, subproblems, the energy curve."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import nucdeform
from nucdeform.model.parameters import Parameters
from nucdeform.model.segregated import (
    SegregatedModel,
    area_preserving_polar_semiaxis_um,
    contact_edges_um,
    spheroid_area_um2,
)

COARSE = {"mesh.size_um": 0.6}
# the paper's Fig S7 case on a coarse mesh and a short grid
PAPER_CASE = {
    **COARSE,
    "nucleus.youngs_modulus_kPa": 50,
    "nucleus.poisson_ratio": 0.1,
    "segregated.equatorial_semiaxis_min_um": 1.5,
    "segregated.equatorial_semiaxis_max_um": 2.1,
    "segregated.grid_points": 4,
    "segregated.equatorial_semiaxis_tolerance_um": 0.01,
}


@pytest.mark.parametrize("a, c", [(1.7, 4.2), (2.0, 2.5), (1.0, 1.0 + 1e-9)])
def test_spheroid_area_matches_a_numerical_surface_integral(a, c):
    # r = a sin t, z = c cos t: dA = 2 pi r |x'(t)| dt
    integrand = lambda t: 2 * np.pi * a * np.sin(t) * np.hypot(a * np.cos(t), c * np.sin(t))
    assert spheroid_area_um2(a, c) == pytest.approx(quad(integrand, 0, np.pi, epsabs=1e-13)[0], rel=1e-10)


def test_area_preserving_polar_semiaxis_keeps_the_shells_area():
    for a in (1.2, 1.8, 2.6):
        c0 = area_preserving_polar_semiaxis_um(a, 2.8)
        assert c0 > 2.8 > a
        assert spheroid_area_um2(a, c0) == pytest.approx(4 * np.pi * 2.8**2, rel=1e-12)


def test_contact_edges_interpolate_where_the_gap_crosses_the_threshold():
    z = np.linspace(0.0, 10.0, 11)
    gap = np.maximum(0.0, np.abs(z - 5.0) - 2.5) * 1e-2  # zero on [2.5, 7.5], rising 10 nm/um outside
    low, high = contact_edges_um(z, gap, threshold_um=1e-3)
    # linear between the nodes at z = 2 (gap 5 nm) and z = 3 (gap 0): 1 nm at z = 2.8
    assert low == pytest.approx(2.8) and high == pytest.approx(7.2)
    # and it moves continuously with the state
    low2, _ = contact_edges_um(z, gap * 1.01, threshold_um=1e-3)
    assert abs(low2 - low) < 0.01
    assert all(math.isnan(v) for v in contact_edges_um(z, gap + 1.0))


def test_shell_in_a_rigid_scaffold_scales_with_its_modulus():
    # with a rigid scaffold the shell's displacement does not depend on E_s and its energy
    # is proportional to it: what lets one set of shell solves serve every E_s
    soft = SegregatedModel(Parameters().with_values({**COARSE, "nucleus.youngs_modulus_kPa": 30}))
    stiff = SegregatedModel(Parameters().with_values({**COARSE, "nucleus.youngs_modulus_kPa": 90}))
    a, c = 1.8, 4.2
    n_soft, n_stiff = soft.nucleus.solve(a, c), stiff.nucleus.solve(a, c)
    assert n_soft.converged and n_stiff.converged
    assert n_stiff.energy_fJ == pytest.approx(3 * n_soft.energy_fJ, rel=1e-4)
    assert np.abs(n_stiff.x - n_soft.x).max() < 1e-3 * np.abs(n_soft.x).max()


def test_subproblem_energies_converge_under_mesh_refinement():
    energies = {}
    for size in (0.6, 0.4, 0.3):
        n, t = SegregatedModel(Parameters().with_values({"mesh.size_um": size})).subproblems(1.8, 4.2)
        assert n.converged and t.converged, (n.message, t.message)
        energies[size] = (n.energy_fJ, t.energy_fJ)
    for body in (0, 1):
        coarse, middle, fine = (energies[s][body] for s in (0.6, 0.4, 0.3))
        assert abs(fine - middle) < abs(middle - coarse) or abs(fine - middle) < 1e-5 * fine
        assert fine == pytest.approx(middle, rel=2e-4)


def test_tube_subproblem_does_not_depend_on_the_path_to_its_ellipsoid():
    a, c = 1.8, 4.0
    direct = SegregatedModel(Parameters().with_values(COARSE)).actin.solve(a, c)
    model = SegregatedModel(Parameters().with_values(COARSE))
    for previous in ((1.5, 4.8), (a, 5.0)):
        model.actin.solve(*previous)
    continued = model.actin.solve(a, c)
    assert direct.energy_fJ == pytest.approx(continued.energy_fJ, rel=1e-4)


@pytest.fixture(scope="module")
def paper_case(tmp_path_factory):
    out = tmp_path_factory.mktemp("segregated")
    result = nucdeform.solve(overrides={"method": "segregated", **PAPER_CASE})
    result.save(out)
    return result, json.loads((out / "result.json").read_text()), out


def test_segregated_solve_writes_the_full_engulfment_schema_and_the_curve(paper_case):
    result, data, out = paper_case
    assert result.converged and data["converged"] is True and data["method"] == "segregated"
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
        assert np.isfinite(data["quantities"][key]), key
    for key in ("steps", "newton_iterations", "wall_time_s", "dofs"):
        assert key in data["solver"]
    curve = data["segregated"]["curve"]
    assert len(curve) >= 4
    for point in curve:
        assert set(point) >= {
            "equatorial_semiaxis_um",
            "polar_semiaxis_um",
            "energy_nucleus_fJ",
            "energy_actin_fJ",
            "energy_total_fJ",
        }
    for name in ("energy_curve.png", "cross_section.png", "nucleus.vtu", "actin.vtu"):
        assert (out / name).stat().st_size > 0


def test_energy_curve_has_an_interior_minimum_for_the_papers_case(paper_case):
    _, data, _ = paper_case
    curve = [p for p in data["segregated"]["curve"] if p["converged"]]
    a = np.array([p["equatorial_semiaxis_um"] for p in curve])
    energy = np.array([p["energy_total_fJ"] for p in curve])
    best = data["quantities"]["contact_ellipsoid_equatorial_semiaxis_um"]
    assert a.min() < best < a.max()
    assert energy.min() == pytest.approx(data["quantities"]["energy_total_fJ"])
    assert energy[a == a.min()][0] > energy.min() and energy[a == a.max()][0] > energy.min()


def test_the_segregated_minimum_is_the_papers_a_and_meets_its_coincidence_condition(paper_case):
    # independent targets: the paper's own result for this case (its Fig S7: a = 1.72 um at
    # E_s = 50 kPa, nu_s = 0.1, read to +-0.01 um; on this coarse mesh a further 0.02 um),
    # and the method's definition: at c the axial extents of contact on the shell and on the
    # tube coincide (to the c-tolerance plus the node spacing of the coarse mesh)
    q = paper_case[1]["quantities"]
    assert q["contact_ellipsoid_equatorial_semiaxis_um"] == pytest.approx(1.72, abs=0.03)
    spacing = PAPER_CASE["mesh.size_um"]
    for end in ("min", "max"):
        shell = q[f"contact_extent_nucleus_z_{end}_um"]
        tube = q[f"contact_extent_actin_z_{end}_um"]
        assert abs(shell - tube) <= spacing, (end, shell, tube)


def test_the_minimum_energy_is_that_of_the_two_subproblems_solved_again_at_a_and_c(paper_case):
    # the reported E_tot is the sum of the two scaffold problems at the reported (a, c),
    # recomputed here by a separate model instance from scratch (the curve's solves continue
    # from their neighbours: the two meet the contact's 0.1 nm tolerance differently, which
    # moves the energy by ~1e-5 of it, as in the continuation test above)
    params = Parameters().with_values({**PAPER_CASE, "method": "segregated"})
    q = paper_case[1]["quantities"]
    nucleus, actin = SegregatedModel(params).subproblems(
        q["contact_ellipsoid_equatorial_semiaxis_um"], q["contact_ellipsoid_polar_semiaxis_um"]
    )
    assert nucleus.converged and actin.converged
    assert nucleus.energy_fJ + actin.energy_fJ == pytest.approx(q["energy_total_fJ"], rel=1e-4)
