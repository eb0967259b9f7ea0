"""Contact: derivatives against finite differences, action = reaction."""

import numpy as np
import pytest
import scipy.sparse as sp
from setups import check_derivatives

from nucdeform.model.engulfment import build_full_engulfment
from nucdeform.model.parameters import MeshSettings, Parameters


@pytest.fixture(scope="module")
def penetrating_state():
    """Coarse model; the tube (meshed clear of the nucleus) moved radially inwards by
    0.25 um and axially by 0.05 um so that its inner surface cuts into the nucleus."""
    params = Parameters(mesh=MeshSettings(size_um=0.6))
    model = build_full_engulfment(params)
    u_nucleus = np.zeros(model.nucleus.ndof)
    u_actin = np.zeros(model.actin.ndof)
    u_actin[1::2] = -0.25
    u_actin[0::2] = 0.05
    rng = np.random.default_rng(0)
    u_nucleus += 1e-3 * rng.standard_normal(u_nucleus.shape)
    u_nucleus[2 * model.nucleus.mesh.boundary_nodes("axis") + 1] = 0.0
    return model, u_actin, u_nucleus


def test_contact_is_active_in_the_test_state(penetrating_state):
    model, u_actin, u_nucleus = penetrating_state
    gap = model.contact.state(u_actin, u_nucleus).gap
    assert (gap < 0).sum() >= 5


def _check_contact_derivatives(contact, u_actin, u_nucleus, seed):
    """The contact's residual and tangent against finite differences of its energy, in
    the stacked displacements of the tube and the nucleus."""
    n = len(u_actin)
    X = np.concatenate([u_actin, u_nucleus])
    energy = lambda X: contact.energy(X[:n], X[n:])
    gradient = lambda X: np.concatenate(contact.gradient(X[:n], X[n:]))
    hessian = lambda X: sp.bmat(contact.hessian(X[:n], X[n:])).tocsr()
    check_derivatives(energy, gradient, hessian, X, seed=seed, h=1e-7, rel=1e-5)


def test_contact_residual_and_tangent_match_finite_differences(penetrating_state):
    model, u_actin, u_nucleus = penetrating_state
    _check_contact_derivatives(model.contact, u_actin, u_nucleus, seed=1)


def test_contact_action_equals_reaction(penetrating_state):
    model, u_actin, u_nucleus = penetrating_state
    g_actin, g_nucleus = model.contact.gradient(u_actin, u_nucleus)
    for component in (0, 1):  # z, r in FElupe order
        on_actin = g_actin[component::2].sum()
        on_nucleus = g_nucleus[component::2].sum()
        assert abs(on_actin) > 1e-3
        assert on_actin == pytest.approx(-on_nucleus, rel=1e-10, abs=1e-12)


# ---------------------------------------------------------------- the spline master surface
def _shell(size):
    from nucdeform.mechanics.bodies import ElasticBody
    from nucdeform.mechanics.geometry import shell_mesh
    from nucdeform.mechanics.materials import NeoHookean
    from nucdeform.model.parameters import Nucleus

    return ElasticBody(shell_mesh(Nucleus(), MeshSettings(size_um=size), centre_z_um=6.0), NeoHookean(60.0, 0.3))


def _catmull_rom(t: np.ndarray):
    """The uniform Catmull-Rom basis on a span, t in [0, 1], written out (the reference the
    library's polynomial form is checked against): b, b', b'' of shape t.shape + (4,)."""
    t2, t3 = t * t, t * t * t
    b = np.stack([-t3 + 2 * t2 - t, 3 * t3 - 5 * t2 + 2, -3 * t3 + 4 * t2 + t, t3 - t2], axis=-1) / 2
    db = np.stack([-3 * t2 + 4 * t - 1, 9 * t2 - 10 * t, -9 * t2 + 8 * t + 1, 3 * t2 - 2 * t], axis=-1) / 2
    ddb = np.stack([-6 * t + 4, 18 * t - 10, -18 * t + 8, 6 * t - 2], axis=-1) / 2
    return b, db, ddb


def _spline_deviation_from_circle(size):
    """Largest distance (um) of the spline through the shell's outer nodes from the sphere."""
    from nucdeform.mechanics.contact import SplineSurface

    body = _shell(size)
    surface = SplineSurface(body, "outer")
    nodes = surface.positions(np.zeros(body.ndof))
    extended = np.einsum("ijc,jc->ic", surface.extension, nodes)
    basis = _catmull_rom(np.linspace(0.0, 1.0, 41))
    curve = np.concatenate([basis[0] @ extended[i : i + 4] for i in range(len(nodes) - 1)])
    deviation = np.abs(np.hypot(curve[:, 0], curve[:, 1] - 6.0) - 2.8).max()
    return deviation, surface, nodes, extended, basis


def test_spline_surface_interpolates_the_nodes_and_is_c1():
    _, surface, nodes, extended, (b, db, _) = _spline_deviation_from_circle(0.3)
    starts = np.array([b[0] @ extended[i : i + 4] for i in range(len(nodes) - 1)])
    assert np.allclose(starts, nodes[:-1], atol=1e-14)
    end_tangents = np.array([db[-1] @ extended[i : i + 4] for i in range(len(nodes) - 2)])
    start_tangents = np.array([db[0] @ extended[i + 1 : i + 5] for i in range(len(nodes) - 2)])
    assert np.allclose(end_tangents, start_tangents, atol=1e-14)
    # on the axis the mirror ghost makes the curve meet the axis at a right angle
    assert abs((db[0] @ extended[0:4])[1]) < 1e-14


def test_spline_surface_converges_to_the_sphere_at_fourth_order():
    coarse, *_ = _spline_deviation_from_circle(0.6)
    fine, *_ = _spline_deviation_from_circle(0.3)
    assert fine < 1e-6  # um: below 1e-3 nm at the default resolution
    assert np.log2(coarse / fine) > 3.5


def test_the_polynomial_form_of_the_catmull_rom_basis_is_the_basis():
    from nucdeform.mechanics.contact import CATMULL_ROM_POWERS

    t = np.linspace(0.0, 1.0, 17)
    b, db, ddb = _catmull_rom(t)
    powers = np.stack([np.ones_like(t), t, t**2, t**3], axis=1)
    d_powers = np.stack([np.zeros_like(t), np.ones_like(t), 2 * t, 3 * t**2], axis=1)
    dd_powers = np.stack([np.zeros_like(t), np.zeros_like(t), 2 * np.ones_like(t), 6 * t], axis=1)
    assert np.allclose(powers @ CATMULL_ROM_POWERS, b, atol=1e-15)
    assert np.allclose(d_powers @ CATMULL_ROM_POWERS, db, atol=1e-15)
    assert np.allclose(dd_powers @ CATMULL_ROM_POWERS, ddb, atol=1e-15)


def test_the_spline_projection_is_the_closest_point_of_the_curve():
    """Against an independent search: the curve sampled span by span from the basis, then
    scipy's bounded minimisation of the distance around the nearest sample."""
    from scipy.optimize import minimize_scalar

    _, surface, nodes, extended, _ = _spline_deviation_from_circle(0.3)
    samples = np.linspace(0.0, 1.0, 201)
    basis = _catmull_rom(samples)[0]
    spans = range(len(nodes) - 1)
    curve = np.stack([basis @ extended[i : i + 4] for i in spans])  # (span, sample, 2)
    rng = np.random.default_rng(3)
    # points within 0.4 um of the shell's outer surface (radius 2.8 um), both sides
    theta, radius = rng.uniform(0.05, np.pi - 0.05, 60), 2.8 + rng.uniform(-0.4, 0.4, 60)
    points = np.stack([radius * np.sin(theta), 6.0 - radius * np.cos(theta)], axis=1)
    projection = surface.project(points, np.zeros(surface.body.ndof))
    for p, found in zip(points, projection.point):
        span, sample = np.unravel_index(np.argmin(np.linalg.norm(curve - p, axis=-1)), curve.shape[:2])

        def distance(t, span=span, p=p):
            return np.linalg.norm(_catmull_rom(np.array([t]))[0][0] @ extended[span : span + 4] - p)

        lower, upper = samples[max(sample - 1, 0)], samples[min(sample + 1, len(samples) - 1)]
        best = minimize_scalar(distance, bounds=(lower, upper), method="bounded", options={"xatol": 1e-12})
        assert np.linalg.norm(found - p) <= best.fun + 1e-12
        assert np.linalg.norm(found - p) == pytest.approx(best.fun, abs=1e-10)


def test_a_kept_projection_serves_its_own_state_only(monkeypatch):
    import nucdeform.mechanics.contact as contact_module
    from nucdeform.mechanics.contact import AugmentedLagrangianContact, SplineSurface

    shell = _shell(0.6)
    tube = _shell(0.6)  # a second body as the slave: its outer nodes against the shell's spline
    pair = AugmentedLagrangianContact(tube, "outer", SplineSurface(shell, "outer"), 100.0)
    rng = np.random.default_rng(5)
    states = [(0.05 * rng.normal(size=tube.ndof), 0.05 * rng.normal(size=shell.ndof)) for _ in range(3)]
    kept = [(pair.energy(*s), pair.gradient(*s)[0], pair.hessian(*s)[0][0].toarray()) for s in states + states]
    monkeypatch.setattr(contact_module, "PROJECTIONS_KEPT", 0)
    pair._projections = []
    fresh = [(pair.energy(*s), pair.gradient(*s)[0], pair.hessian(*s)[0][0].toarray()) for s in states + states]
    for (e1, g1, h1), (e2, g2, h2) in zip(kept, fresh):
        assert e1 == e2 and np.array_equal(g1, g2) and np.array_equal(h1, h2)
    assert len({round(e, 12) for e, _, _ in kept}) == 3  # the three states differ


def test_a_kept_projection_on_a_rigid_ellipse_serves_its_own_shape_only():
    from nucdeform.mechanics.contact import AugmentedLagrangianContact, RigidEllipse

    shell = _shell(0.6)
    ellipse = RigidEllipse(2.9, 3.1, 0.0, "outside")
    pair = AugmentedLagrangianContact(shell, "outer", ellipse, 100.0)
    u = np.zeros(shell.ndof)
    gaps = []
    for a in (2.9, 2.6, 2.9):  # the shape a load path changes between solves
        ellipse.equatorial_semiaxis_um = a
        gaps.append(pair.state(u).gap)
        assert np.array_equal(gaps[-1], RigidEllipse(a, 3.1, 0.0, "outside").project(pair.slave_points(u)).gap)
    assert not np.array_equal(gaps[0], gaps[1]) and np.array_equal(gaps[0], gaps[2])


# ---------------------------------------------------------------- the rigid ellipse
def test_rigid_ellipse_gap_is_the_signed_distance():
    from nucdeform.mechanics.contact import RigidEllipse

    a, c, z0 = 1.7, 3.4, 6.0
    theta = np.linspace(0.0, np.pi, 200_001)
    dense = np.stack([a * np.sin(theta), z0 - c * np.cos(theta)], axis=1)
    rng = np.random.default_rng(3)
    angle = rng.uniform(0.05, np.pi - 0.05, 200)
    offset = rng.uniform(-0.3, 0.3, 200)
    base = np.stack([a * np.sin(angle), z0 - c * np.cos(angle)], axis=1)
    normal = np.stack([np.sin(angle) / a, -np.cos(angle) / c], axis=1)  # outward gradient of the implicit form
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    points = base + offset[:, None] * normal
    distance = np.array([np.linalg.norm(dense - p, axis=1).min() for p in points])
    for side, sign in (("inside", -1.0), ("outside", 1.0)):
        gap = RigidEllipse(a, c, z0, side).project(points).gap
        assert np.allclose(np.abs(gap), distance, atol=1e-6)
        assert np.all(np.sign(gap) == sign * np.sign(offset))


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_rigid_ellipse_contact_residual_and_tangent_match_finite_differences(side):
    from nucdeform.mechanics.contact import AugmentedLagrangianContact, RigidEllipse

    body = _shell(0.6)
    # inside: the shell (radius 2.8) in a scaffold narrower at its equator;
    # outside: the shell shrunk to radius 2.52 around an ellipse wider at its equator
    ellipse = RigidEllipse(2.6, 3.2 if side == "inside" else 2.4, 6.0, side)
    contact = AugmentedLagrangianContact(body, "outer", ellipse, penalty_kPa_per_um=1e3)
    u = 1e-3 * np.random.default_rng(4).standard_normal(body.ndof)
    if side == "outside":
        relative = body.mesh.points_rz - [0.0, 6.0]
        u += (-0.1 * relative[:, ::-1]).ravel()  # FElupe order (u_z, u_r)
    u[2 * body.mesh.boundary_nodes("axis") + 1] = 0.0
    assert (contact.state(u).gap < 0).sum() >= 5
    check_derivatives(
        lambda x: contact.energy(x),
        lambda x: contact.gradient(x)[0],
        lambda x: contact.hessian(x)[0][0],
        u,
        seed=5,
        h=1e-7,
        rel=1e-5,
    )


def test_uzawa_update_moves_the_multipliers_to_the_pressure_carried():
    from nucdeform.mechanics.contact import AugmentedLagrangianContact, RigidEllipse

    body = _shell(0.6)
    contact = AugmentedLagrangianContact(body, "outer", RigidEllipse(2.6, 3.2, 6.0), penalty_kPa_per_um=100.0)
    u = np.zeros(body.ndof)
    pressure = contact.pressure_kPa(u)
    gap = contact.state(u).gap
    deep = gap < -contact.delta
    assert np.allclose(pressure[deep], -100.0 * gap[deep])
    contact.augment(u)
    assert np.array_equal(contact.multipliers_kPa, pressure)
    # at the same state the pressure is now lambda - eps g: twice as large where deep
    assert np.allclose(contact.pressure_kPa(u)[deep], 2 * pressure[deep])


# ---------------------------------------------------------------- segment-to-segment
@pytest.fixture(scope="module")
def segment_state(penetrating_state):
    _, u_actin, u_nucleus = penetrating_state
    params = Parameters(mesh=MeshSettings(size_um=0.6)).with_values({"contact.formulation": "segment_to_segment"})
    return build_full_engulfment(params), u_actin, u_nucleus


def test_segment_contact_residual_and_tangent_match_finite_differences(segment_state):
    model, u_actin, u_nucleus = segment_state
    c = model.contact
    assert len(model.contacts) == 1 and (c.state(u_actin, u_nucleus).gap < 0).sum() >= 10
    _check_contact_derivatives(c, u_actin, u_nucleus, seed=2)


def test_segment_contact_action_equals_reaction_and_integrates_the_surface(segment_state):
    model, u_actin, u_nucleus = segment_state
    c = model.contact
    g_actin, g_nucleus = c.gradient(u_actin, u_nucleus)
    for component in (0, 1):
        assert abs(g_actin[component::2].sum()) > 1e-3
        assert g_actin[component::2].sum() == pytest.approx(-g_nucleus[component::2].sum(), rel=1e-10, abs=1e-12)
    # the quadrature points' areas sum to the surface of revolution's, as the nodes' do
    from nucdeform.mechanics.contact import tributary_areas

    nodal = tributary_areas(model.actin.mesh.points_rz, c.slave_edges)[c.slave_nodes].sum()
    assert c.areas_um2.sum() == pytest.approx(nodal, rel=1e-12)


# ---------------------------------------------------------------- the C2 master
def test_the_b_spline_master_is_c2_and_within_its_offset_of_the_sphere():
    from nucdeform.mechanics.contact import SplineSurface

    deviations = []
    for size in (0.6, 0.3):
        body = _shell(size)
        surface = SplineSurface(body, "outer", basis="b_spline")
        nodes = surface.positions(np.zeros(body.ndof))
        extended = np.einsum("ijc,jc->ic", surface.extension, nodes)
        # position, slope and curvature agree at both sides of every interior knot (C2)
        for k in range(1, len(nodes) - 1):
            D = surface.powers @ extended[k - 1 : k + 3]  # the span before the knot, at t = 1
            E = surface.powers @ extended[k : k + 4]  # the span after it, at t = 0
            assert np.allclose(D.sum(axis=0), E[0], atol=1e-12)
            assert np.allclose(D[1] + 2 * D[2] + 3 * D[3], E[1], atol=1e-12)
            assert np.allclose(2 * D[2] + 6 * D[3], 2 * E[2], atol=1e-12)
        t = np.linspace(0.0, 1.0, 41)
        powers = np.stack([t**0, t, t**2, t**3], axis=1) @ surface.powers
        curve = np.concatenate([powers @ extended[i : i + 4] for i in range(len(nodes) - 1)])
        deviations.append(np.abs(np.hypot(curve[:, 0], curve[:, 1] - 6.0) - 2.8).max())
    # inside the chain by ~h^2 / (6 R) (h the node spacing): second order, about 1-5 nm
    assert deviations[0] < 0.01 and deviations[1] < deviations[0] / 3


@pytest.mark.parametrize("formulation", ["node_to_segment", "segment_to_segment"])
def test_contact_on_the_b_spline_master_has_the_exact_residual_and_tangent(penetrating_state, formulation):
    _, u_actin, u_nucleus = penetrating_state
    params = Parameters(mesh=MeshSettings(size_um=0.6)).with_values(
        {"contact.formulation": formulation, "contact.master_spline": "b_spline"}
    )
    model = build_full_engulfment(params)
    assert model.contact.master.basis == "b_spline"
    _check_contact_derivatives(model.contact, u_actin, u_nucleus, seed=3)


# ---------------------------------------------------------------- the weights at the axis
def test_the_mortar_weights_give_the_axis_nodes_a_mean_gap():
    """In the measure 2 pi r ds, the shape function of an edge's end on the axis
    integrates to zero (int_0^1 s (1 - s) (1 - 2 s) ds = 0 on a straight edge): the pole's
    mean gap g~/A would be undefined. The weights' basis gives it a share of the middle
    function, and keeps the partition of unity."""
    from nucdeform.mechanics.contact import SegmentContact, tributary_areas
    from nucdeform.mechanics.tools import RigidPlane

    body = _shell(0.6)  # outer poles at z = 8.8 and 3.2 um, on the axis
    clearance = 0.02
    plane = RigidPlane(8.8 + clearance, side="below")
    contact = SegmentContact(body, "outer", plane, 100.0)
    u = np.zeros(body.ndof)
    # the nodes' areas still sum to the surface of revolution's (the partition of unity;
    # 4 Gauss points on the curved edges against the nodal areas' 3)
    nodal = tributary_areas(body.mesh.points_rz, contact.slave_edges)[contact.slave_nodes]
    assert contact.areas_um2.sum() == pytest.approx(nodal.sum(), rel=1e-7)
    pole, neighbour = contact.areas_um2[0], contact.areas_um2[1]
    assert nodal[0] < 1e-3 * nodal[1]  # the shape function's own weight: none, but for the edge's curvature
    assert pole > 0.1 * neighbour
    # the plane 20 nm above the pole: the pole's mean gap is the clearance plus the sphere's
    # drop r^2 / (2 R) averaged over the pole's weight s N^(s) (s = r / h on the first edge,
    # h its outer end's radius): <s^2> = int s^3 N^ / int s N^ = (1/100) / (1/15) = 0.15
    h = body.mesh.points_rz[contact.slave_edges[0][2], 0]
    gap = contact.mean_gap(u)
    assert gap[0] == pytest.approx(clearance + 0.15 * h**2 / (2 * 2.8), rel=0.02)


def test_a_mortar_contact_s_kept_derivatives_serve_their_own_state_and_points_only():
    """The gap derivatives of each quadrature point are kept per state and computed once:
    asked for in any order, over overlapping sets of nodes, they are those of a contact that
    keeps nothing (solver.state_cache = false)."""
    from nucdeform.mechanics.contact import SegmentContact, SplineSurface

    shell, tube = _shell(0.6), _shell(0.6)

    def pair(state_cache):
        contact = SegmentContact(tube, "outer", SplineSurface(shell, "outer"), 100.0, state_cache=state_cache,
                                 multipliers="active_set")  # fmt: skip
        contact.multipliers_kPa = np.where(np.arange(len(contact.slave_nodes)) % 3 == 0, 2.0, 0.0)
        return contact

    kept, fresh = pair(True), pair(False)
    rng = np.random.default_rng(7)
    states = [(0.05 * rng.normal(size=tube.ndof), 0.05 * rng.normal(size=shell.ndof)) for _ in range(3)]
    n = len(kept.slave_nodes)
    sets = [np.arange(0, n, 2), np.arange(1, n, 3), np.arange(n)]
    for state in states + states[::-1]:
        for nodes in sets:
            assert (kept.constraint_rows(*state[:1], state[1:], nodes)
                    != fresh.constraint_rows(*state[:1], state[1:], nodes)).nnz == 0  # fmt: skip
        for k in (0, 1):
            assert np.array_equal(kept.gradient(*state)[k], fresh.gradient(*state)[k])
        h1, h2 = kept.hessian(*state), fresh.hessian(*state)
        assert all((h1[i][j] != h2[i][j]).nnz == 0 for i in (0, 1) for j in (0, 1))
    assert len(fresh._projections) == 0 and len(kept._projections) > 0
