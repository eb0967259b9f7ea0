"""The suction of a pipette: the volume it pulls on is the cap beyond its plane, and its
residual and tangent are the derivatives of its potential."""

import math

import numpy as np
import pytest

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.geometry import shell_mesh
from nucdeform.mechanics.loads import Suction, smoothstep
from nucdeform.mechanics.materials import NeoHookean
from nucdeform.model.parameters import MeshSettings, Nucleus
from tests.setups import check_derivatives

NUCLEUS = Nucleus(inner_radius_um=2.7, outer_radius_um=2.8)


def _shell(pole_size_um=0.01):
    mesh = shell_mesh(NUCLEUS, MeshSettings(size_um=0.3), 0.0, pole_size_um, (1.5, 1.5))
    return ElasticBody(mesh, NeoHookean(10.0, 0.3))


def test_the_smooth_step_is_a_c2_step():
    u, h = np.linspace(-0.5, 1.5, 2001), 1e-5
    H, H1, H2 = smoothstep(u)
    assert H[0] == 0 and H[-1] == 1 and np.all(np.diff(H) >= 0)
    np.testing.assert_allclose((smoothstep(u + h)[0] - smoothstep(u - h)[0]) / (2 * h), H1, atol=1e-6)
    np.testing.assert_allclose((smoothstep(u + h)[1] - smoothstep(u - h)[1]) / (2 * h), H2, atol=1e-3)
    # C2: the derivatives vanish where the step meets its constant ends
    np.testing.assert_allclose(smoothstep(np.array([0.0, 1.0]))[1:], 0.0, atol=1e-12)


@pytest.mark.parametrize("height_um, width_um, tolerance", [(0.3, 0.002, 1e-4), (0.8, 0.05, 2e-3)])
def test_the_suctions_volume_is_the_spherical_cap_beyond_its_plane(height_um, width_um, tolerance):
    # a cap of height h on a sphere of radius R: pi h^2 (3 R - h) / 3. Where the rim lies in
    # the fine zone a 2 nm edge is resolved; beyond it (h = 0.8 um, elements ~0.15 um) the
    # Gauss points resolve an edge of 50 nm
    body = _shell()
    R = NUCLEUS.outer_radius_um
    wide = Suction(body, "outer", 1.0, R - height_um, 3.0, 4.0, edge_width_um=width_um, points_per_edge=10)
    exact = math.pi * height_um**2 * (3 * R - height_um) / 3
    assert wide.volume(np.zeros(body.ndof)) == pytest.approx(exact, rel=tolerance)


def test_the_suctions_volume_is_the_part_of_the_body_inside_the_bore():
    # a bore of radius b narrower than the cap's rim: the cap within the cylinder r < b,
    # pi b^2 (z_b - z0) + the cap above z_b = sqrt(R^2 - b^2), where the sphere meets the bore
    body = _shell()
    R, b, z0 = NUCLEUS.outer_radius_um, 0.6, 2.4
    suction = Suction(body, "outer", 1.0, z0, b, 4.0, edge_width_um=0.002, points_per_edge=10)
    z_b = math.sqrt(R**2 - b**2)
    cap = math.pi * (R - z_b) ** 2 * (3 * R - (R - z_b)) / 3
    assert suction.volume(np.zeros(body.ndof)) == pytest.approx(math.pi * b**2 * (z_b - z0) + cap, rel=2e-4)
    # moved up rigidly by d, the body fills the bore at the mouth: V_in grows by pi b^2 d, and
    # the suction's net axial pull is dP pi b^2 (the residual is minus the load); an edge
    # 20 nm wide, resolved by the Gauss points of the 10 nm elements it crosses
    smooth = Suction(body, "outer", 1.0, z0, b, 4.0, edge_width_um=0.02, points_per_edge=10)
    d = 0.05
    u = np.zeros(body.ndof)
    u[0::2] = d
    grown = smooth.volume(u) - smooth.volume(np.zeros(body.ndof))
    assert grown == pytest.approx(math.pi * b**2 * d, rel=1e-3)
    pull = -smooth.gradient(np.zeros(body.ndof))[0][0::2].sum()
    assert pull == pytest.approx(math.pi * b**2, rel=1e-3)


def test_the_suctions_residual_and_tangent_are_its_potentials_derivatives():
    body = _shell(0.03)
    suction = Suction(body, "outer", 2.5, 2.4, 0.6, 1.2, edge_width_um=0.05)
    u = 0.01 * np.random.default_rng(3).standard_normal(body.ndof)

    def gradient(x):
        return suction.gradient(x)[0]

    def hessian(x):
        return suction.hessian(x)[0][0]

    check_derivatives(suction.energy, gradient, hessian, u, seed=4, rel=1e-5)
