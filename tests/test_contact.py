"""Contact: derivatives against finite differences, action = reaction."""
import numpy as np
import pytest
import scipy.sparse as sp

from nucdeform.parameters import MeshSettings, Parameters
from nucdeform.scenarios import build_full_engulfment
from setups import check_derivatives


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


def test_contact_residual_and_tangent_match_finite_differences(penetrating_state):
    model, u_actin, u_nucleus = penetrating_state
    c = model.contact
    n = len(u_actin)
    X = np.concatenate([u_actin, u_nucleus])
    energy = lambda X: c.energy(X[:n], X[n:])
    gradient = lambda X: np.concatenate(c.gradient(X[:n], X[n:]))
    hessian = lambda X: sp.bmat(c.hessian(X[:n], X[n:])).tocsr()
    check_derivatives(energy, gradient, hessian, X, seed=1, h=1e-7, rel=1e-5)


def test_contact_action_equals_reaction(penetrating_state):
    model, u_actin, u_nucleus = penetrating_state
    g_actin, g_nucleus = model.contact.gradient(u_actin, u_nucleus)
    for component in (0, 1):  # z, r in FElupe order
        on_actin = g_actin[component::2].sum()
        on_nucleus = g_nucleus[component::2].sum()
        assert abs(on_actin) > 1e-3
        assert on_actin == pytest.approx(-on_nucleus, rel=1e-10, abs=1e-12)
