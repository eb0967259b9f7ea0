"""The interior's pieces: the cavity's volume, the fluid terms, the core's mesh and bonds."""

import math

import numpy as np
import pytest

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.geometry import core_mesh, core_nodes, meridian_angles, shell_mesh
from nucdeform.mechanics.interior import CompressibleFluid, IncompressibleFluid, bonded_core
from nucdeform.mechanics.loads import EnclosedVolume
from nucdeform.mechanics.materials import NeoHookean
from nucdeform.mechanics.problem import Assembly
from nucdeform.model.parameters import MeshSettings, Nucleus

NUCLEUS = Nucleus()
MESH = MeshSettings(size_um=0.4)


@pytest.fixture(scope="module")
def shell():
    return ElasticBody(shell_mesh(NUCLEUS, MESH, centre_z_um=6.0), NeoHookean(60.0, 0.3))


def stretched(body, stretch, about_z=6.0):
    """The displacement of a homogeneous stretch about (0, about_z), FElupe order (u_z, u_r)."""
    r, z = body.mesh.points_rz.T
    return np.stack([(stretch - 1) * (z - about_z), (stretch - 1) * r], axis=1).ravel()


def test_the_cavity_volume_is_the_sphere_s_and_scales_exactly_with_a_stretch(shell):
    volume = EnclosedVolume(shell, "inner")
    exact = 4 / 3 * math.pi * NUCLEUS.inner_radius_um**3
    assert volume.reference_um3 == pytest.approx(exact, rel=1e-5)  # the quadratic meridian's interpolation
    # a homogeneous stretch maps the quadratic boundary onto itself scaled: V -> lambda^3 V, to round-off
    assert volume.value(stretched(shell, 0.9)) == pytest.approx(0.9**3 * volume.reference_um3, rel=1e-13)
    # and a rigid axial translation changes nothing: the cavity closes on the axis
    shift = np.zeros(shell.ndof)
    shift[0::2] = 1.3
    assert volume.value(shift) == pytest.approx(volume.reference_um3, rel=1e-13)


def test_a_compressible_fluid_stores_no_energy_at_rest_and_has_the_law_s_pressure(shell):
    fluid = CompressibleFluid(shell, bulk_modulus_kPa=2.0)
    rest = np.zeros(shell.ndof)
    assert fluid.energy(rest) == 0.0 and fluid.pressure_kPa(rest) == 0.0
    u = stretched(shell, 0.9)
    assert fluid.pressure_kPa(u) == pytest.approx(2.0 * (1 / 0.9**3 - 1), rel=1e-12)
    ratio = 0.9**3
    assert fluid.energy(u) == pytest.approx(2.0 * fluid.initial_volume_um3 * (ratio - 1 - math.log(ratio)), rel=1e-10)
    # convex: compressing and expanding both store energy
    assert fluid.energy(stretched(shell, 1.1)) > 0


def test_the_incompressible_fluid_s_multiplier_moves_to_its_pressure_and_back(shell):
    fluid = IncompressibleFluid(shell, penalty_kPa=100.0)
    u = stretched(shell, 0.99)
    pressure = fluid.pressure_kPa(u)
    assert pressure == pytest.approx(-100.0 * (0.99**3 - 1), rel=1e-12)  # the penalty's, lam = 0
    fluid.augment(u)
    assert fluid.multiplier_kPa == pytest.approx(pressure)
    assert fluid.pressure_kPa(u) == pytest.approx(2 * pressure)  # lam plus the penalty's
    fluid.augment(u, relaxation=0.5)
    assert fluid.multiplier_kPa == pytest.approx(1.5 * pressure)
    fluid.undo()
    assert fluid.multiplier_kPa == pytest.approx(pressure)
    assert fluid.violation(u) == pytest.approx(1 - 0.99**3)


@pytest.mark.parametrize("size_um", [0.6, 0.3, 0.15])
@pytest.mark.parametrize("radii", [(2.7, 2.8), (1.2, 1.5)])
def test_the_core_mesh_fills_the_cavity_without_degenerate_elements(size_um, radii):
    nucleus = Nucleus(inner_radius_um=radii[0], outer_radius_um=radii[1])
    settings = MeshSettings(size_um=size_um)
    shell_nodes = shell_mesh(nucleus, settings, 2.0)
    mesh = core_mesh(nucleus, settings, 2.0)
    assert mesh.npoints == core_nodes(nucleus, settings)  # the guard's count, without meshing
    # the meridian carries the shell's inner nodes, exactly
    np.testing.assert_array_equal(
        mesh.points_rz[mesh.boundary_nodes("outer")], shell_nodes.points_rz[shell_nodes.boundary_nodes("inner")]
    )
    body = ElasticBody(mesh, NeoHookean(1.0, 0.3))
    jacobians = body._reference_node_jacobians
    assert jacobians.min() > 0  # no element folded or flat
    assert jacobians.max() / jacobians.min() < 20  # nor one much smaller than another
    volume = body.nodal_volumes_um3.sum()
    assert volume == pytest.approx(4 / 3 * math.pi * radii[0] ** 3, rel=1e-4)
    assert np.all(mesh.points_rz[:, 0] >= 0)
    assert np.all(mesh.points_rz[mesh.boundary_nodes("axis"), 0] == 0)


@pytest.mark.parametrize("radii", [(2.7, 2.8), (1.2, 1.5)])
def test_a_mesh_refined_at_the_poles_keeps_shell_and_core_matched_and_the_cavity_filled(radii):
    nucleus = Nucleus(inner_radius_um=radii[0], outer_radius_um=radii[1])
    settings = MeshSettings(size_um=0.3)
    angles = meridian_angles(nucleus, settings, pole_size_um=0.02)
    ends = angles[0::2]
    lengths = np.diff(ends) * radii[1]  # the elements' arcs on the outer surface
    assert ends[0] == 0.0 and ends[-1] == math.pi and np.all(lengths > 0)
    assert lengths[0] == pytest.approx(0.02) and lengths[-1] == pytest.approx(0.02)
    assert np.all(lengths <= 0.3 + 1e-9)  # nowhere coarser than the rest of the mesh
    growth = lengths[1:] / lengths[:-1]
    np.testing.assert_allclose(growth[:5], 1.2)  # away from the pole by the grading
    assert np.max(np.maximum(growth, 1 / growth)) <= 2.0  # no abrupt jump where the ramp meets the rest
    np.testing.assert_allclose(angles[1::2], 0.5 * (ends[:-1] + ends[1:]))  # middle nodes half way
    shell = shell_mesh(nucleus, settings, 2.0, pole_size_um=0.02)
    mesh = core_mesh(nucleus, settings, 2.0, pole_size_um=0.02)
    assert mesh.npoints == core_nodes(nucleus, settings, pole_size_um=0.02)
    np.testing.assert_array_equal(
        mesh.points_rz[mesh.boundary_nodes("outer")], shell.points_rz[shell.boundary_nodes("inner")]
    )
    for body in (ElasticBody(mesh, NeoHookean(1.0, 0.3)), ElasticBody(shell, NeoHookean(1.0, 0.3))):
        assert body._reference_node_jacobians.min() > 0
    core_volume = ElasticBody(mesh, NeoHookean(1.0, 0.3)).nodal_volumes_um3.sum()
    assert core_volume == pytest.approx(4 / 3 * math.pi * radii[0] ** 3, rel=1e-4)


def test_bonds_tie_every_free_component_of_the_shared_nodes(shell):
    core = ElasticBody(core_mesh(NUCLEUS, MESH, centre_z_um=6.0), NeoHookean(1.0, 0.3))
    assembly = Assembly([shell, core])
    axis_r = np.concatenate(
        [
            2 * shell.mesh.boundary_nodes("axis") + 1,
            assembly.slice(core).start + 2 * core.mesh.boundary_nodes("axis") + 1,
        ]
    )
    bonds = bonded_core(assembly, shell, core, axis_r)
    shared = len(core.mesh.boundary_nodes("outer"))
    assert len(bonds) == 2 * shared - 2  # u_r of the two poles is held on both
    assert all(set(b.weights) == {1.0, -1.0} for b in bonds)
    moved = ElasticBody(core_mesh(NUCLEUS, MESH, centre_z_um=6.1), NeoHookean(1.0, 0.3))
    with pytest.raises(ValueError, match="do not coincide"):
        bonded_core(Assembly([shell, moved]), shell, moved, axis_r)
