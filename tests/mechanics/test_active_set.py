"""Exact contact multipliers by the primal-dual active set (mechanics.active_set): the
Lagrangian term's derivatives, the constraint rows, and a solve against the penalty with
its Uzawa updates, an independent route to the same equilibrium."""

import numpy as np
import pytest
import scipy.sparse as sp
from setups import check_derivatives

from nucdeform.mechanics.active_set import ACTIVE_SET_PARAMETER_KPA_PER_UM
from nucdeform.model.engulfment import build_full_engulfment, solve_full_engulfment
from nucdeform.model.parameters import MeshSettings, Parameters
from nucdeform.orchestration.engulfment import run_full_engulfment
from nucdeform.validation import ParameterError

EXACT = {"contact.formulation": "segment_to_segment", "contact.multipliers": "active_set"}


@pytest.fixture(scope="module")
def exact_state():
    """The coarse model's tube pressed into the nucleus (as tests/mechanics/test_contact.py),
    with multipliers on some of the tube's nodes."""
    model = build_full_engulfment(Parameters(mesh=MeshSettings(size_um=0.6)).with_values(EXACT))
    u_nucleus = 1e-3 * np.random.default_rng(0).standard_normal(model.nucleus.ndof)
    u_nucleus[2 * model.nucleus.mesh.boundary_nodes("axis") + 1] = 0.0
    u_actin = np.zeros(model.actin.ndof)
    u_actin[1::2], u_actin[0::2] = -0.25, 0.05
    contact = model.contact
    lam = np.zeros(len(contact.slave_nodes))
    lam[::3] = np.linspace(0.5, 2.0, len(lam[::3]))
    contact.multipliers_kPa = lam
    return model, u_actin, u_nucleus


def test_the_lagrangian_term_has_the_exact_residual_and_tangent(exact_state):
    model, u_actin, u_nucleus = exact_state
    c = model.contact
    n = len(u_actin)
    X = np.concatenate([u_actin, u_nucleus])
    # its energy is -sum_j lambda_j g~_j, with g~ the weighted gaps
    assert c.energy(u_actin, u_nucleus) == pytest.approx(-c.multipliers_kPa @ c.weighted_gap(u_actin, u_nucleus))
    check_derivatives(
        lambda X: c.energy(X[:n], X[n:]),
        lambda X: np.concatenate(c.gradient(X[:n], X[n:])),
        lambda X: sp.bmat(c.hessian(X[:n], X[n:])).tocsr(),
        X,
        seed=4,
        h=1e-7,
        rel=1e-5,
    )


def test_the_constraint_rows_are_the_weighted_gaps_derivatives(exact_state):
    model, u_actin, u_nucleus = exact_state
    c = model.contact
    nodes = np.flatnonzero(c.mean_gap(u_actin, u_nucleus) < 0.1)
    assert len(nodes) >= 5
    B = c.constraint_rows(u_actin, (u_nucleus,), nodes)
    n = len(u_actin)
    X = np.concatenate([u_actin, u_nucleus])
    v = np.random.default_rng(5).standard_normal(len(X))
    h = 1e-6
    gap = lambda X: c.weighted_gap(X[:n], X[n:])[nodes]
    difference = (gap(X + h * v) - gap(X - h * v)) / (2 * h)
    assert np.allclose(B @ v, difference, rtol=1e-6, atol=1e-9 * np.abs(difference).max())


@pytest.fixture(scope="module")
def both_solves():
    coarse = Parameters(mesh=MeshSettings(size_um=0.6))
    exact = run_full_engulfment(coarse.with_values(EXACT))
    augmented = run_full_engulfment(coarse.with_values({"contact.formulation": "segment_to_segment"}))
    return exact, augmented


def test_exact_multipliers_reach_the_augmented_equilibrium_without_augmentations(both_solves):
    exact, augmented = both_solves
    assert exact.converged and augmented.converged
    assert exact.solve.augmentations == 0 and augmented.solve.augmentations > 0
    q, r = exact.quantities, augmented.quantities
    # the Uzawa updates stop at 0.1 nm of violation, on a 0.6 um mesh: the two answers agree
    # far inside the discretisation error (c/a's is 1e-3, README)
    assert q["aspect_ratio"] == pytest.approx(r["aspect_ratio"], rel=2e-4)
    assert q["energy_total_fJ"] == pytest.approx(r["energy_total_fJ"], rel=1e-4)
    assert q["indirect_force_nN"] == pytest.approx(r["indirect_force_nN"], rel=2e-3)
    # the exact Lagrangian term stores no energy at the solution (complementarity)
    assert abs(q["energy_contact_penalty_fJ"]) < 1e-6 < r["energy_contact_penalty_fJ"]


def test_the_exact_solution_meets_the_contact_conditions():
    params = Parameters(mesh=MeshSettings(size_um=0.6)).with_values(EXACT)
    model, result = solve_full_engulfment(params)
    assert result.converged
    c, asm = model.contact, model.assembly
    u_actin, u_nucleus = asm.term_states(c, result.x)
    lam, gbar = c.multipliers_kPa, c.mean_gap(u_actin, u_nucleus)
    loaded = lam > 0
    assert loaded.sum() >= 10
    assert lam.min() >= 0.0  # no node pulls
    assert gbar.min() >= -1e-9  # no weighted overlap (um)
    assert np.abs(gbar[loaded]).max() <= 1e-9  # a loaded node is closed
    # and the complementarity the iteration converged on is the one it states
    cN = ACTIVE_SET_PARAMETER_KPA_PER_UM
    assert np.abs(lam / cN - np.maximum(0, lam / cN - gbar)).max() <= 1e-9
    # action = reaction: the contact's forces on the two bodies cancel
    g_actin, g_nucleus = c.gradient(u_actin, u_nucleus)
    for component in (0, 1):
        assert abs(g_actin[component::2].sum()) > 1e-2
        assert g_actin[component::2].sum() == pytest.approx(-g_nucleus[component::2].sum(), rel=1e-9)


def test_exact_multipliers_need_the_segment_contact():
    with pytest.raises(ParameterError, match="contact.multipliers = 'active_set' needs contact.formulation"):
        Parameters().with_values({"contact.multipliers": "active_set"})
    with pytest.raises(ParameterError, match="contact.multipliers"):
        Parameters().with_values({"contact.multipliers": "exact"})


def test_the_energy_newton_refuses_exact_multipliers_by_name():
    """Called directly (as an assay's driver would), the energy-based Newton refuses them."""
    from nucdeform.mechanics.solver import newton

    model = build_full_engulfment(Parameters(mesh=MeshSettings(size_um=0.6)).with_values(EXACT))
    x = np.zeros(model.assembly.ndof)
    with pytest.raises(ParameterError, match="contact.multipliers = 'augmented'"):
        newton(model.problem, x, model.parameters.solver, 0.0)


@pytest.mark.parametrize("command", [["transit"], ["solve", "--set", "method=segregated"]])
def test_the_drivers_without_exact_multipliers_refuse_them_by_name(command, tmp_path, capsys):
    from nucdeform.cli import main

    sets = ["--set", "contact.formulation=segment_to_segment", "--set", "contact.multipliers=active_set"]
    code = main(command + sets + ["--set", "mesh.size_um=0.6", "--out", str(tmp_path)])
    assert code != 0
    assert "contact.multipliers = 'active_set' is not available for" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing written


def test_a_continuation_in_the_modulus_reaches_the_direct_solve():
    """The fits' and sweeps' continuation (continue_full_engulfment) with exact multipliers:
    from E_s to 1.5 E_s, the same state as the growth path at 1.5 E_s."""
    from nucdeform.model.engulfment import continue_full_engulfment

    params = Parameters(mesh=MeshSettings(size_um=0.6)).with_values(EXACT)
    stiffer = params.with_values({"nucleus.youngs_modulus_kPa": 1.5 * params.nucleus.youngs_modulus_kPa})
    model, first = solve_full_engulfment(params)
    continued = continue_full_engulfment(model, first.x, stiffer)
    direct_model, direct = solve_full_engulfment(stiffer)
    assert continued.converged and direct.converged
    assert np.abs(continued.x - direct.x).max() < 1e-6  # um
    assert np.allclose(model.contact.multipliers_kPa, direct_model.contact.multipliers_kPa, atol=1e-6)


def test_the_inertia_tells_a_stable_constrained_minimum_from_a_saddle():
    from nucdeform.mechanics.linear import SaddleSolver

    K = sp.csr_matrix(np.diag([1.0, -1.0]))
    # on x2 = 0 the energy curves up (one negative pivot, the constraint's); on x1 = 0, down
    assert SaddleSolver().negative_pivots(K, sp.csr_matrix([[0.0, 1.0]])) == 1
    assert SaddleSolver().negative_pivots(K, sp.csr_matrix([[1.0, 0.0]])) == 2


@pytest.mark.parametrize(
    "interior",
    [{"nucleus.interior": "fluid"}, {"nucleus.interior": "solid"}],
    ids=["incompressible_fluid", "solid_core"],
)
def test_exact_multipliers_with_an_interior_reach_the_augmented_equilibrium(interior):
    """An incompressible fluid keeps its own augmentation (the volume's), re-solved by the
    exact corrector; a solid core adds its bonds as linear constraints beside the contact's."""
    coarse = Parameters(mesh=MeshSettings(size_um=0.6)).with_values(interior)
    exact = run_full_engulfment(coarse.with_values(EXACT))
    augmented = run_full_engulfment(coarse.with_values({"contact.formulation": "segment_to_segment"}))
    assert exact.converged and augmented.converged
    assert exact.quantities["aspect_ratio"] == pytest.approx(augmented.quantities["aspect_ratio"], rel=2e-4)
    assert exact.quantities["energy_total_fJ"] == pytest.approx(augmented.quantities["energy_total_fJ"], rel=1e-4)


@pytest.mark.slow
def test_an_unstable_exact_state_past_a_limit_point_ends_as_an_instability():
    """A thin shell (78 nm) squeezed into a tube of 0.30 x its radius (the robustness box's
    cell 36, benchmarks/robustness.py): past the limit point near growth factor 0.956 the
    relaxed state, made exact, has directions of negative curvature on its contact
    constraints. That is reported as an instability, with the reason, not as a state and
    not as a failure of the solver (19 s)."""
    cell = {"nucleus.outer_radius_um": 3.8194, "nucleus.inner_radius_um": 3.7417, "actin.inner_radius_um": 1.148,
            "actin.thickness_um": 0.883, "actin.length_um": 16.8052, "actin.youngs_modulus_kPa": 6.4646,
            "actin.poisson_ratio": 0.2378, "nucleus.youngs_modulus_kPa": 51.1462,
            "nucleus.poisson_ratio": 0.2931}  # fmt: skip
    result = run_full_engulfment(Parameters().with_values({**cell, **EXACT, "contact.master_spline": "b_spline"}))
    assert not result.converged
    assert result.solve.instability is not None
    assert "unstable" in result.solve.message and "negative curvature" in result.solve.message


@pytest.mark.slow
def test_no_exact_equilibrium_beside_an_unstable_relaxed_one_ends_as_an_instability():
    """A thinner shell (64 nm, E_s 135 kPa) in a tube of 0.22 x its radius (the robustness
    box's cell 12): near growth factor 0.984 no step converges and the active-set iteration
    does not converge from the augmented Lagrangian's relaxed state either, whose tangent
    with every touching node held has a direction of negative curvature. That is an
    instability, as the penalty contact with Uzawa updates also reports for this cell
    (measured there at growth factor 0.915), not a failure of the solver (15 s + 30 s)."""
    cell = {"nucleus.outer_radius_um": 3.6696, "nucleus.inner_radius_um": 3.6059, "actin.inner_radius_um": 0.8239,
            "actin.thickness_um": 0.935, "actin.length_um": 16.1464, "actin.youngs_modulus_kPa": 22.2411,
            "actin.poisson_ratio": 0.3412, "nucleus.youngs_modulus_kPa": 135.3436,
            "nucleus.poisson_ratio": 0.3712}  # fmt: skip
    exact = run_full_engulfment(Parameters().with_values({**cell, **EXACT}))
    assert not exact.converged and exact.solve.instability is not None
    assert "negative curvature" in exact.solve.message and "touching node held" in exact.solve.message
    penalty = run_full_engulfment(Parameters().with_values({**cell, "contact.formulation": "segment_to_segment"}))
    assert not penalty.converged and penalty.solve.instability is not None


@pytest.mark.slow
def test_a_stalled_relaxation_made_exact_by_whole_steps_is_checked_for_stability():
    """The robustness box's cell 58 against the C2 master (shell 84 nm, E_s 107 kPa): past
    a hard step near growth factor 0.944 the damped iteration stalls 0.6 nm from
    complementarity; whole steps from the relaxed state reach an exact equilibrium with
    negative curvature on its contact constraints, so the path ends as an instability with
    that reason, not as a failure of the solver (~40 s)."""
    cell = {"nucleus.outer_radius_um": 2.9693, "nucleus.inner_radius_um": 2.8852, "actin.inner_radius_um": 0.8039,
            "actin.thickness_um": 0.3713, "actin.length_um": 13.065, "actin.youngs_modulus_kPa": 14.703,
            "actin.poisson_ratio": 0.2795, "nucleus.youngs_modulus_kPa": 107.256,
            "nucleus.poisson_ratio": 0.2839}  # fmt: skip
    result = run_full_engulfment(Parameters().with_values({**cell, **EXACT, "contact.master_spline": "b_spline"}))
    assert not result.converged and result.solve.instability is not None
    assert "unstable equilibrium" in result.solve.message and "negative curvature" in result.solve.message
