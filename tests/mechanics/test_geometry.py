"""Meshes: named boundaries, orientation, poles on the axis, FElupe's coordinate order."""

import numpy as np
import pytest

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.geometry import graded_coordinates, shell_mesh, tube_mesh
from nucdeform.mechanics.materials import NeoHookean
from nucdeform.model.parameters import Actin, MeshSettings, Nucleus


def test_shell_mesh_is_a_half_annulus_with_poles_on_the_axis():
    mesh = shell_mesh(Nucleus(), MeshSettings(size_um=0.3, nucleus_wall_elements=2), centre_z_um=6.0)
    r, z = mesh.points_rz.T
    rho = np.hypot(r, z - 6.0)
    assert rho.min() == pytest.approx(2.7) and rho.max() == pytest.approx(2.8)
    assert r.min() == 0.0
    axis = mesh.boundary_nodes("axis")
    assert np.all(r[axis] == 0.0)
    assert np.allclose(np.hypot(r, z - 6)[mesh.boundary_nodes("outer")], 2.8)
    assert np.allclose(np.hypot(r, z - 6)[mesh.boundary_nodes("inner")], 2.7)
    # 2 elements through the wall: 5 nodes on each polar cut
    assert len(axis) == 10


def test_tube_mesh_boundaries_and_grading():
    actin = Actin()
    mesh = tube_mesh(actin, MeshSettings(size_um=0.2, actin_wall_elements=3), fine_zone_um=(3.0, 9.0))
    r, z = mesh.points_rz.T
    assert np.allclose(r[mesh.boundary_nodes("inner")], 1.0)
    assert np.allclose(r[mesh.boundary_nodes("outer")], 1.75)
    assert np.allclose(z[mesh.boundary_nodes("free_edge")], 0.0)
    assert np.allclose(z[mesh.boundary_nodes("base")], 12.0)
    assert len(mesh.boundary_nodes("base")) == 7
    edges = np.unique(z[mesh.boundary_nodes("inner")][::2])
    lengths = np.diff(edges)
    inside = (edges[:-1] >= 3.0 - 1e-9) & (edges[1:] <= 9.0 + 1e-9)
    assert np.allclose(lengths[inside], lengths[inside][0]) and lengths[inside][0] <= 0.2 + 1e-12
    assert lengths.max() > 0.2  # graded outside the fine zone


def test_graded_coordinates_cover_the_interval_monotonically():
    x = graded_coordinates(0.0, 12.0, 4.0, 8.0, 0.25, 1.2)
    assert x[0] == 0.0 and x[-1] == 12.0 and np.all(np.diff(x) > 0)


@pytest.mark.parametrize("make", [lambda s: shell_mesh(Nucleus(), s), lambda s: tube_mesh(Actin(), s)])
def test_elements_have_positive_jacobians_in_felupe_coordinates(make):
    body = ElasticBody(make(MeshSettings(size_um=0.5)), NeoHookean(10.0, 0.3))
    assert np.all(body.region.dV > 0)


def test_felupe_takes_the_second_coordinate_as_radius():
    # a pure radial displacement u_r = 0.1 r must give the hoop stretch 1.1 (F_33 = 1 + u_r / R)
    mesh = tube_mesh(Actin(length_um=1.0), MeshSettings(size_um=0.5))
    body = ElasticBody(mesh, NeoHookean(10.0, 0.3))
    u = np.zeros((mesh.npoints, 2))
    u[:, 1] = 0.1 * mesh.points_rz[:, 0]  # FElupe order: column 1 is u_r
    F = body.deformation_gradient(u.ravel())
    assert np.allclose(F[2, 2], 1.1) and np.allclose(F[1, 1], 1.1) and np.allclose(F[0, 0], 1.0)
    assert np.allclose(body.quadrature_radius_um.min() >= 1.0, True)
    assert np.allclose(mesh.to_rz(u)[:, 0], 0.1 * mesh.points_rz[:, 0])


@pytest.mark.parametrize("radius", [0.2, 0.375])
def test_rounded_free_edge_follows_its_arcs_and_keeps_the_area(radius):
    actin = Actin(free_edge_radius_um=radius)
    mesh = tube_mesh(actin, MeshSettings(size_um=0.3, actin_wall_elements=4), fine_zone_um=(3.0, 9.0))
    r, z = mesh.points_rz[mesh.boundary_nodes("free_edge")].T
    inner, outer = actin.inner_radius_um, actin.outer_radius_um
    on_inner_arc = r < inner + radius - 1e-12
    on_outer_arc = r > outer - radius + 1e-12
    assert np.allclose(np.hypot(r - inner - radius, z - radius)[on_inner_arc], radius)
    assert np.allclose(np.hypot(r - outer + radius, z - radius)[on_outer_arc], radius)
    assert np.allclose(z[~on_inner_arc & ~on_outer_arc], 0.0)
    # the inner and outer surfaces stay straight and start where the arcs end
    for name, value in (("inner", inner), ("outer", outer)):
        rz = mesh.points_rz[mesh.boundary_nodes(name)]
        assert np.allclose(rz[:, 0], value) and rz[:, 1].min() == pytest.approx(radius)
    body = ElasticBody(mesh, NeoHookean(10.0, 0.4))
    assert np.all(body.region.dV > 0)
    # plane area: the rectangle less two corners of radius^2 (1 - pi/4) each
    exact = actin.thickness_um * actin.length_um - 2 * radius**2 * (1 - np.pi / 4)
    assert body.region.dV.sum() == pytest.approx(exact, rel=1e-4)


def test_free_edge_radius_above_half_the_thickness_is_refused():
    from nucdeform.model.parameters import ParameterError

    with pytest.raises(ParameterError, match="actin.free_edge_radius_um"):
        Actin(free_edge_radius_um=0.5)
