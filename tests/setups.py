"""Verification set-ups built through nucdeform's own API (shared by the tests)."""

import numpy as np
import pytest

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.geometry import shell_mesh, tube_mesh
from nucdeform.mechanics.loads import FollowerPressure
from nucdeform.mechanics.materials import NeoHookean
from nucdeform.mechanics.problem import Assembly, Problem
from nucdeform.mechanics.solver import solve
from nucdeform.model.parameters import Actin, MeshSettings, Nucleus, SolverSettings


def pressurised_sphere(inner, outer, E, nu, pressure, side, size_um, wall_elements, steps=8):
    """Hollow sphere (half annulus, poles on the axis) under follower pressure.

    side 'inside': pressure on the inner surface; 'outside': on the outer one.
    u_r = 0 on the axis; u_z = 0 on the equator (the symmetric solution has it).
    Returns (body, SolveResult).
    """
    nucleus = Nucleus(inner_radius_um=inner, outer_radius_um=outer, youngs_modulus_kPa=E, poisson_ratio=nu)
    mesh = shell_mesh(nucleus, MeshSettings(size_um=size_um, nucleus_wall_elements=wall_elements))
    body = ElasticBody(mesh, NeoHookean(E, nu))
    load = FollowerPressure(body, "inner" if side == "inside" else "outer", pressure, side)
    axis = mesh.boundary_nodes("axis")
    equator = np.flatnonzero(np.isclose(mesh.points_rz[:, 1], 0.0))
    fixed = np.concatenate([2 * axis + 1, 2 * equator])
    problem = Problem(
        Assembly([body], [load]), fixed, lambda t: np.zeros(len(fixed)), set_load=lambda t: setattr(load, "scale", t)
    )
    return body, solve(problem, SolverSettings(initial_steps=steps))


def pressurised_cylinder(inner, outer, E, nu, pressure, size_um, wall_elements, steps=8):
    """Thick-walled cylinder in plane strain: axisymmetric ring with u_z = 0 at both ends."""
    actin = Actin(
        inner_radius_um=inner, thickness_um=outer - inner, length_um=0.5, youngs_modulus_kPa=E, poisson_ratio=nu
    )
    mesh = tube_mesh(actin, MeshSettings(size_um=size_um, actin_wall_elements=wall_elements))
    body = ElasticBody(mesh, NeoHookean(E, nu))
    load = FollowerPressure(body, "inner", pressure, "inside")
    ends = np.concatenate([mesh.boundary_nodes("free_edge"), mesh.boundary_nodes("base")])
    fixed = 2 * ends
    problem = Problem(
        Assembly([body], [load]), fixed, lambda t: np.zeros(len(fixed)), set_load=lambda t: setattr(load, "scale", t)
    )
    return body, solve(problem, SolverSettings(initial_steps=steps))


def deformed_radius_errors(body, x, reference, kind):
    """Max relative error of the deformed radial position of every node against
    reference(R): distance from the centre for kind 'sphere', r for 'cylinder'."""
    X = body.mesh.points_rz
    y = body.deformed_points_rz(x)
    if kind == "cylinder":
        R, r = X[:, 0], y[:, 0]
    else:
        R, r = np.hypot(*X.T), np.hypot(*y.T)
    exact = reference(R)
    return float(np.max(np.abs(r - exact) / exact))


def check_derivatives(energy, gradient, hessian, x, seed, h=1e-6, rel=1e-6):
    """Residual against central differences of the energy, tangent against central
    differences of the residual, along a random direction (zero where x is zero)."""
    direction = np.where(x == 0.0, 0.0, np.random.default_rng(seed).standard_normal(len(x)))
    fd_energy = (energy(x + h * direction) - energy(x - h * direction)) / (2 * h)
    assert gradient(x) @ direction == pytest.approx(fd_energy, rel=rel)
    fd_gradient = (gradient(x + h * direction) - gradient(x - h * direction)) / (2 * h)
    exact = hessian(x) @ direction
    assert np.linalg.norm(exact - fd_gradient) <= rel * np.linalg.norm(exact)
