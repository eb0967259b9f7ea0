"""The solver: step cutting, the det F guard, honest failure."""

import numpy as np
import pytest
import scipy.sparse as sp
from setups import pressurised_sphere


def test_load_past_the_pressure_maximum_is_reported_as_an_instability():
    # the thin shell's pressure has a maximum near 0.91 kPa (a limit point): 1.5 kPa has
    # no equilibrium, and relaxing past the maximum the shell keeps inflating
    body, result = pressurised_sphere(2.7, 2.8, 60.0, 0.3, 1.5, "inside", size_um=0.4, wall_elements=1)
    assert not result.converged
    assert result.message.startswith("instability at load factor")
    assert result.instability["kind"] == "instability" and result.instability["largest_jump_um"] > 0.05
    assert 0.45 < result.load_factor < 0.7  # 0.91 / 1.5 = 0.61
    assert result.step_cuts > 0
    assert np.all(np.isfinite(result.x))


def test_result_records_steps_iterations_and_residuals():
    body, result = pressurised_sphere(2.7, 2.8, 60.0, 0.3, 0.5, "inside", size_um=0.4, wall_elements=1, steps=4)
    assert result.converged
    assert result.load_factors[-1] == 1.0
    assert len(result.newton_iterations) == result.steps == len(result.residual_history)
    assert result.dofs == body.ndof
    summary = result.summary()
    assert summary["newton_iterations"] == sum(result.newton_iterations)
    # Newton's method converges quadratically: the observed order
    # log(r_k+1 / r_k) / log(r_k / r_k-1) of the last three residuals above the
    # round-off floor (~1e-12 nN here) is about 2 in every step
    orders = []
    for history in result.residual_history:
        above = [r for r in history if r > 1e-10]
        if len(above) >= 3:
            r0, r1, r2 = above[-3:]
            orders.append(np.log(r2 / r1) / np.log(r1 / r0))
    assert len(orders) == result.steps  # every step measured, none skipped
    assert min(orders) > 1.8


def test_the_tangent_restricted_to_the_free_dofs_is_the_full_tangent_sliced():
    from nucdeform.model.engulfment import build_full_engulfment
    from nucdeform.model.parameters import Parameters

    model = build_full_engulfment(Parameters().with_values({"mesh.size_um": 0.6}))
    asm, free = model.assembly, model.problem.free_dofs
    x = 1e-3 * np.random.default_rng(2).normal(size=asm.ndof)
    full = asm.hessian(x)
    assert abs(asm.hessian(x, free) - full[free][:, free]).max() == 0.0
    # and the assembled tangent is the derivative of the gradient (central differences)
    direction = np.random.default_rng(3).normal(size=asm.ndof)
    h = 1e-6
    difference = (asm.gradient(x + h * direction) - asm.gradient(x - h * direction)) / (2 * h)
    assert np.linalg.norm(full @ direction - difference) < 1e-5 * np.linalg.norm(difference)


@pytest.mark.parametrize("n, m", [(50, 1), (200, 3)])
def test_the_saddle_matrix_is_scipy_s_block_matrix(n, m):
    from nucdeform.mechanics.linear import _saddle_matrix

    A = sp.random(n, n, density=0.1, random_state=1)
    K = (A + A.T + sp.eye(n)).tocsr()  # symmetric, as an energy's tangent is
    C = sp.random(m, n, density=0.3, random_state=2).tocsr()
    built = _saddle_matrix(K, C)
    assert built.format == "csc"
    assert np.array_equal(built.toarray(), sp.bmat([[K, C.T], [C, None]]).toarray())


@pytest.mark.parametrize("n, m", [(50, 0), (50, 1), (200, 3)])
def test_the_ldl_input_is_the_regularised_saddle_s_upper_triangle_with_its_diagonal(n, m):
    from nucdeform.mechanics.linear import SaddleSolver

    A = sp.random(n, n, density=0.1, random_state=1)
    K = (A + A.T).tocsr()
    K.setdiag(np.r_[np.zeros(5), np.ones(n - 5)])  # some diagonal entries stored as zeros
    K.sort_indices()
    C = sp.random(m, n, density=0.3, random_state=2, format="csr") if m else None
    upper = SaddleSolver().upper_triangle(K, C)
    # the constraints' zero block regularised by -1e-8 of each constraint's Jacobi estimate
    # of its Schur complement, sum_j C_ij^2 / |K_jj| (a zero K_jj counts as 1)
    scale = np.abs(K.diagonal())
    scale[scale == 0] = 1.0
    delta = [] if C is None else 1e-8 * (C.toarray() ** 2 / scale).sum(axis=1)
    full = K if C is None else sp.bmat([[K, C.T], [C, -sp.diags(delta)]])
    assert np.array_equal(upper.toarray(), np.triu(full.toarray()))
    # every column stores its diagonal, as its last entry (QDLDL needs it)
    assert np.array_equal(upper.indices[upper.indptr[1:] - 1], np.arange(n + m))


def test_ldl_solves_the_saddle_system_and_superlu_takes_over_where_it_cannot_pivot(monkeypatch):
    from nucdeform.mechanics import linear

    solver = linear.SaddleSolver()
    rng = np.random.default_rng(4)
    n, m = 120, 2
    A = sp.random(n, n, density=0.05, random_state=5)
    K = (A @ A.T + sp.eye(n)).tocsr()  # positive definite: LDL^T without pivoting is exact
    C = sp.random(m, n, density=0.5, random_state=6, format="csr")
    rhs, c_rhs = rng.normal(size=n), rng.normal(size=m)
    dense = sp.bmat([[K, C.T], [C, None]]).toarray()
    expected = np.linalg.solve(dense, np.r_[rhs, c_rhs])
    calls, splu = [], linear.spla.splu
    monkeypatch.setattr(linear.spla, "splu", lambda *a, **k: calls.append(1) or splu(*a, **k))
    dx, lam = solver.solve(K, rhs, C, c_rhs)
    assert np.allclose(np.r_[dx, lam], expected, rtol=1e-10, atol=1e-12) and not calls
    # a constraint on one dof, the kind that makes an unregularised zero pivot: still
    # LDL^T, refined to the exact saddle solution
    C1 = sp.csr_matrix(([1.0], ([0], [7])), shape=(1, n))
    dense = sp.bmat([[K, C1.T], [C1, None]]).toarray()
    dx, lam = solver.solve(K, rhs, C1, c_rhs[:1])
    assert np.allclose(np.r_[dx, lam], np.linalg.solve(dense, np.r_[rhs, c_rhs[:1]]), rtol=1e-10, atol=1e-12)
    assert not calls
    # an indefinite K whose leading pivot is zero needs pivoting: LDL^T meets a zero
    # pivot, and SuperLU solves instead (the answer is the same)
    K = sp.csr_matrix(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 2.0], [0.0, 2.0, 3.0]]))
    b = np.array([1.0, 2.0, 3.0])
    x, _ = solver.solve(K, b, None, None)
    assert np.allclose(K @ x, b, rtol=1e-12) and calls == [1]
    assert (solver.factorisations, solver.superlu_factorisations) == (3, 1)


def test_ldl_accepts_an_ill_conditioned_tangent_solved_to_round_off_without_superlu(monkeypatch):
    """A chain of springs spanning 12 decades (elements of nm beside um ones, nearly
    incompressible): no solver's residual gets near 1e-10 of b's, but LDL^T's solution has a
    backward error at round-off, as a pivoted LU's, and SuperLU is not called for it (it
    took 48 s a system on the aspiration at R/R_p = 40)."""
    from nucdeform.mechanics import linear

    rng = np.random.default_rng(11)
    n = 300
    springs = 10.0 ** rng.uniform(-6.0, 6.0, n)
    main = springs + np.r_[springs[1:], 0.0]
    K = sp.diags([main, -springs[1:], -springs[1:]], [0, 1, -1], format="csr")
    C = sp.csr_matrix((np.ones(2), ([0, 0], [n // 3, 2 * n // 3])), shape=(1, n))
    rhs, c_rhs = rng.normal(size=n), np.zeros(1)
    calls, splu = [], linear.spla.splu
    monkeypatch.setattr(linear.spla, "splu", lambda *a, **k: calls.append(1) or splu(*a, **k))
    dx, lam = linear.SaddleSolver().solve(K, rhs, C, c_rhs)
    x, b = np.r_[dx, lam], np.r_[rhs, c_rhs]
    A = sp.bmat([[K, C.T], [C, None]]).tocsr()
    residual = b - A @ x
    assert np.linalg.norm(residual) > linear.LDL_RESIDUAL * np.linalg.norm(b)  # the residual criterion alone refuses it
    norm = abs(A).sum(axis=1).max()
    backward = np.abs(residual).max() / (norm * np.abs(x).max() + np.abs(b).max())
    assert backward <= linear.LDL_BACKWARD_ERROR and not calls
    # the same system by SuperLU: the same solution within its conditioning
    lu = np.concatenate(linear.SaddleSolver("superlu").solve(K, rhs, C, c_rhs))
    assert np.linalg.norm(lu - x) <= 1e-3 * np.linalg.norm(x)


def test_superlu_alone_gives_the_ldl_solution_to_round_off():
    import nucdeform
    from nucdeform.mechanics.linear import SaddleSolver

    rng = np.random.default_rng(8)
    A = sp.random(80, 80, density=0.05, random_state=9)
    K = (A @ A.T + sp.eye(80)).tocsr()
    C = sp.random(2, 80, density=0.5, random_state=10, format="csr")
    rhs, c_rhs = rng.normal(size=80), rng.normal(size=2)
    ldl = np.concatenate(SaddleSolver("ldl").solve(K, rhs, C, c_rhs))
    lu = np.concatenate(SaddleSolver("superlu").solve(K, rhs, C, c_rhs))
    assert np.allclose(ldl, lu, rtol=1e-10, atol=1e-12)
    with pytest.raises(nucdeform.ParameterError, match="solver.linear_solver"):
        nucdeform.Parameters().with_values({"solver.linear_solver": "cholmod"})


def test_a_relaxation_s_whole_shifted_step_is_doubled_while_the_energy_falls():
    from nucdeform.mechanics.solver import MAX_EXTENSION, _extended_step

    x, dx = np.zeros(1), np.ones(1)

    def bowl(y):  # from x = 0 the steps 1 and 2 lower it (9 -> 4 -> 1), 4 does not (1)
        return float((y[0] - 3.0) ** 2)

    trial, e_trial, alpha = _extended_step(bowl, x, dx, bowl(x), -6.0, bowl(x + dx))
    assert alpha == 2.0 and trial[0] == 2.0 and e_trial == 1.0

    def ridge(y):  # negative curvature: the energy keeps falling, up to the cap
        return float(-(y[0] ** 2) - y[0])

    assert _extended_step(ridge, x, dx, ridge(x), -1.0, ridge(x + dx))[2] == MAX_EXTENSION

    def shallow(y):  # lower at 2 than at 1, but by far less than Armijo's 2e-4 asks
        return float(-1e-9 * y[0] - (1e-9 if y[0] > 1.5 else 0.0))

    assert _extended_step(shallow, x, dx, 0.0, -1.0, shallow(x + dx))[2] == 1.0


def test_the_reference_numerics_give_the_same_equilibrium_to_the_solver_s_tolerance():
    # FElupe's own assembly, nothing kept between calls and SuperLU: the integrals, the
    # projections and the factorisation the fast ones replace; the converged state is the
    # same one, so every quantity agrees far below the printed digits
    import nucdeform

    coarse = {"mesh.size_um": 0.6}
    fast = nucdeform.solve(coarse)
    reference = nucdeform.solve(
        {**coarse, "solver.assembly": "felupe", "solver.state_cache": "false", "solver.linear_solver": "superlu"}
    )
    assert fast.converged and reference.converged
    for key in ("aspect_ratio", "actin_thickness_at_contact_nm", "indirect_force_nN", "energy_total_fJ"):
        assert reference.quantities[key] == pytest.approx(fast.quantities[key], rel=1e-7), key
    assert reference.parameters.solver.state_cache is False


def test_a_stiff_bodys_residual_at_its_round_off_is_converged():
    # E = 10^7 kPa: the nodal forces cannot be summed finer than ~1e-8 nN, above the absolute
    # tolerance (1e-9 nN); Newton stalled there until its iterations ran out. The answer is
    # Lame's to the strain's own precision (u / R ~ 5e-7)
    from nucdeform import verification
    from nucdeform.verification.suite import lame_sphere_displacement

    sphere = verification.pressurised_sphere(2.7, 2.8, 1e7, 0.3, inner_pressure_kPa=0.5, size_um=0.3,
                                             wall_elements=2)  # fmt: skip
    assert sphere.converged, sphere.message
    exact = 2.8 + lame_sphere_displacement(2.8, 2.7, 2.8, 1e7, 0.3, 0.5)
    assert sphere.outer_radius_um - 2.8 == pytest.approx(exact - 2.8, rel=1e-2)
