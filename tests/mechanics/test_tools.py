"""Rigid tools: the gap is the signed distance to the analytic surface, and a body's
contact with each has the exact residual and tangent (finite differences)."""

import math

import numpy as np
import pytest
from setups import check_derivatives

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.contact import AugmentedLagrangianContact, SegmentContact
from nucdeform.mechanics.geometry import shell_mesh
from nucdeform.mechanics.materials import NeoHookean
from nucdeform.mechanics.tools import FilletedPipette, RigidPlane, RigidSphere
from nucdeform.model.parameters import MeshSettings, Nucleus


def _dense(tool, samples=5001):
    """The tool's generating curve sampled densely, independently of its projection: each
    piece at many parameters (lines by their ends, arcs by their angles)."""
    points = []
    for piece in tool.pieces:
        t = np.linspace(0.0, 1.0, samples)
        if hasattr(piece, "radius"):
            theta = piece.start_rad + t * (piece.end_rad - piece.start_rad)
            points.append(np.asarray(piece.centre) + piece.radius * np.stack([np.cos(theta), np.sin(theta)], 1))
        else:
            a, b = np.asarray(piece.start), np.asarray(piece.end)
            points.append(a + t[:, None] * (b - a))
    return np.concatenate(points)


def _inside_wall(pipette, p):
    """Whether points lie in the pipette's wall material (the side the body must not be)."""
    ri, wall, rho, z0 = pipette.inner_radius_um, pipette.wall_um, pipette.lip_radius_um, pipette.mouth_z_um
    r, z = p[:, 0], p[:, 1]
    core = (r >= ri) & (r <= ri + wall) & (z >= z0 + rho)
    band = (r >= ri + rho) & (r <= ri + wall - rho) & (z >= z0)
    lips = [np.hypot(r - c, z - z0 - rho) <= rho for c in (ri + rho, ri + wall - rho)]
    return core | band | lips[0] | lips[1]


@pytest.mark.parametrize("tool", [RigidPlane(1.0, 6.0, "above"), RigidPlane(1.0, 6.0, "below"),
                                  FilletedPipette(1.0, 0.5, 0.1, 2.0, 4.0)], ids=["plane above", "plane below",
                                                                                   "pipette"])  # fmt: skip
def test_a_tool_s_gap_is_the_signed_distance_to_its_surface(tool):
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(0.0, 3.0, 600), rng.uniform(0.0, 5.0, 600)])
    if isinstance(tool, FilletedPipette):
        points = points[points[:, 1] < 5.8]
    gap = tool.project(points).gap
    curve = _dense(tool)
    distance = np.min(np.linalg.norm(points[:, None] - curve[None], axis=2), axis=1)
    if isinstance(tool, RigidPlane):
        wrong_side = (points[:, 1] < 1.0) if tool.side == "above" else (points[:, 1] > 1.0)
        distance = np.abs(points[:, 1] - 1.0)  # an infinite plane within r < 6 um
    else:
        wrong_side = _inside_wall(tool, points)
    assert np.allclose(np.abs(gap), distance, atol=2e-4)
    clear = distance > 1e-6
    assert np.all((gap[clear] < 0) == wrong_side[clear])


def test_a_sphere_s_gap_is_the_distance_from_its_surface():
    probe = RigidSphere(2.5, 7.0)
    points = np.array([[0.0, 4.0], [0.0, 4.6], [1.0, 9.0], [3.0, 7.0]])
    exact = np.hypot(points[:, 0], points[:, 1] - 7.0) - 2.5
    assert np.allclose(probe.project(points).gap, exact, atol=1e-9)


def _shell():
    nucleus = Nucleus()
    return ElasticBody(shell_mesh(nucleus, MeshSettings(size_um=0.6), centre_z_um=3.0), NeoHookean(60.0, 0.3))


# the shell (outer radius 2.8 um, centre z = 3 um) cut into by each tool
CASES = {
    "substrate": lambda: RigidPlane(0.4, 10.0, "above"),
    "flat punch": lambda: RigidPlane(5.6, 10.0, "below"),
    "sphere probe": lambda: RigidSphere(2.5, 8.0),
    "pipette": lambda: FilletedPipette(1.0, 0.5, 0.1, 5.0, 6.0),
}


@pytest.mark.parametrize("formulation", [AugmentedLagrangianContact, SegmentContact], ids=["nodes", "mortar"])
@pytest.mark.parametrize("case", CASES)
def test_contact_with_a_tool_has_the_exact_residual_and_tangent(case, formulation):
    body = _shell()
    contact = formulation(body, "outer", CASES[case](), penalty_kPa_per_um=1e3)
    u = 1e-3 * np.random.default_rng(5).standard_normal(body.ndof)
    u[body.mesh.dofs("axis", "r")] = 0.0
    assert (contact.state(u).gap < 0).sum() >= 2, "the test state must cut into the tool"
    check_derivatives(lambda x: contact.energy(x), lambda x: contact.gradient(x)[0],
                      lambda x: contact.hessian(x)[0][0], u, seed=6, h=1e-7, rel=1e-5)  # fmt: skip


def test_a_moved_tool_is_projected_anew():
    body = _shell()
    plate = RigidPlane(5.6, 10.0, "below")
    contact = AugmentedLagrangianContact(body, "outer", plate, penalty_kPa_per_um=1e3)
    u = np.zeros(body.ndof)
    before = contact.state(u).gap.min()
    plate.move_to(5.5)
    assert contact.state(u).gap.min() == pytest.approx(before - 0.1, abs=1e-9)
    assert math.isclose(-before, 0.2, abs_tol=1e-9)  # the pole at z = 5.8 um, 0.2 um past the plate


# ---------------------------------------------------------------- a solve between two plates
def _squeezed(formulation, depth_um):
    """The shell (radius 2.8 um, centre z = 3 um) squeezed between a substrate rising and
    a plate falling by ``depth_um`` each (symmetric about the equator, whose nodes are
    held axially), solved with the augmented-Lagrangian contacts against both plates."""
    from nucdeform.mechanics.contact import joint_augmentation
    from nucdeform.mechanics.problem import Assembly, Problem
    from nucdeform.mechanics.settings import SolverSettings
    from nucdeform.mechanics.solver import solve
    from nucdeform.model.parameters import ContactSettings

    body = _shell()
    below, above = RigidPlane(0.2, 10.0, "above"), RigidPlane(5.8, 10.0, "below")
    contacts = [formulation(body, "outer", plate, penalty_kPa_per_um=1e3) for plate in (below, above)]
    assembly = Assembly([body], contacts)
    equator = np.flatnonzero(np.isclose(body.mesh.points_rz[:, 1], 3.0, atol=1e-12))
    fixed = np.unique(np.concatenate([body.mesh.dofs("axis", "r"), 2 * equator]))  # u_r on the axis, u_z there

    def set_load(t):
        below.move_to(0.2 + t * depth_um)
        above.move_to(5.8 - t * depth_um)

    augmentation = joint_augmentation(contacts, assembly, ContactSettings(penetration_tolerance_nm=0.01))
    problem = Problem(assembly, fixed, lambda t: np.zeros(len(fixed)), set_load, [], augmentation)
    state = solve(problem, SolverSettings(initial_steps=4))
    assert state.converged, state.message
    forces = [float(c.gradient(state.x)[0][0::2].sum()) for c in contacts]  # dPi_c/du_z: the plates' push
    return body.energy(state.x), forces


@pytest.mark.parametrize("formulation", [AugmentedLagrangianContact, SegmentContact], ids=["nodes", "mortar"])
def test_a_shell_squeezed_between_plates_balances_their_forces_and_its_energy(formulation):
    # action = reaction between the plates (the equator's hold carries nothing by symmetry),
    # and the work the plates do is the elastic energy stored: dW/dd = 2 F (each plate
    # moves by d) by central differences
    d, h = 0.3, 0.01
    energy, (push_up, push_down) = _squeezed(formulation, d)
    assert push_up < 0 < push_down or push_down < 0 < push_up
    assert push_up == pytest.approx(-push_down, rel=1e-3)
    above, _ = _squeezed(formulation, d + h)
    below, _ = _squeezed(formulation, d - h)
    force = abs(push_up)
    assert (above - below) / (2 * h) == pytest.approx(2 * force, rel=0.01)
    assert energy > 0
