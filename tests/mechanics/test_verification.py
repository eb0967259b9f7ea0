"""Large-strain verification against an independent radial BVP (scipy solve_bvp),
the small-load limit against Lame's linear solution, and the observed rate of
convergence under mesh refinement."""

import numpy as np
import pytest
from radial_bvp import radial_solution
from setups import deformed_radius_errors, pressurised_cylinder, pressurised_sphere


def test_nuclear_shell_inflation_matches_radial_bvp():
    # nucleus geometry 2.7/2.8; 0.8 kPa gives a hoop stretch of 1.27 at the inner face,
    # below the pressure maximum of the thin neo-Hookean shell (~0.91 kPa)
    body, result = pressurised_sphere(2.7, 2.8, 60.0, 0.3, 0.8, "inside", size_um=0.2, wall_elements=2)
    assert result.converged, result.message
    reference = radial_solution("sphere", 2.7, 2.8, 60.0, 0.3, p_inner=0.8)
    assert reference(2.7) / 2.7 >= 1.25
    assert deformed_radius_errors(body, result.x, reference, "sphere") < 1e-4


def test_thick_sphere_inflation_matches_radial_bvp():
    # the tube's radii 1.0/1.75 as a thick sphere, internal pressure
    p = 2.0  # hoop stretch 1.36 at the inner face
    reference = radial_solution("sphere", 1.0, 1.75, 10.0, 0.4, p_inner=p)
    assert reference(1.0) / 1.0 >= 1.25
    body, result = pressurised_sphere(1.0, 1.75, 10.0, 0.4, p, "inside", size_um=0.15, wall_elements=4)
    assert result.converged, result.message
    assert deformed_radius_errors(body, result.x, reference, "sphere") < 1e-3


@pytest.mark.parametrize("inner, outer, E, nu, p", [(1.0, 1.75, 10.0, 0.4, 3.0), (2.7, 2.8, 60.0, 0.3, 0.05)])
def test_sphere_under_external_pressure_matches_radial_bvp(inner, outer, E, nu, p):
    reference = radial_solution("sphere", inner, outer, E, nu, p_outer=p)
    body, result = pressurised_sphere(inner, outer, E, nu, p, "outside", size_um=0.15, wall_elements=4)
    assert result.converged, result.message
    assert deformed_radius_errors(body, result.x, reference, "sphere") < 1e-3


def test_thick_cylinder_plane_strain_inflation_matches_radial_bvp():
    p = 1.0
    reference = radial_solution("cylinder", 1.0, 1.75, 10.0, 0.4, p_inner=p)
    assert reference(1.0) / 1.0 >= 1.25
    body, result = pressurised_cylinder(1.0, 1.75, 10.0, 0.4, p, size_um=0.25, wall_elements=6)
    assert result.converged, result.message
    assert deformed_radius_errors(body, result.x, reference, "cylinder") < 1e-3


def lame_sphere_displacement(R, a, b, E, nu, p):
    """Linear elastic thick sphere under internal pressure p (Lame)."""
    return p * a**3 / (E * (b**3 - a**3)) * ((1 - 2 * nu) * R + (1 + nu) * b**3 / (2 * R**2))


def lame_cylinder_displacement(R, a, b, E, nu, p):
    """Linear elastic thick cylinder, plane strain, internal pressure p (Lame)."""
    return p * a**2 * (1 + nu) / (E * (b**2 - a**2)) * ((1 - 2 * nu) * R + b**2 / R)


def test_small_load_limit_matches_lame_sphere():
    E, nu, p = 10.0, 0.4, 1e-4 * 10.0
    body, result = pressurised_sphere(1.0, 1.75, E, nu, p, "inside", size_um=0.2, wall_elements=3, steps=1)
    assert result.converged, result.message
    X, y = body.mesh.points_rz, body.deformed_points_rz(result.x)
    u = np.hypot(*y.T) - np.hypot(*X.T)
    exact = lame_sphere_displacement(np.hypot(*X.T), 1.0, 1.75, E, nu, p)
    assert np.max(np.abs(u - exact)) / np.max(np.abs(exact)) < 1e-3


def test_small_load_limit_matches_lame_cylinder():
    E, nu, p = 10.0, 0.4, 1e-4 * 10.0
    body, result = pressurised_cylinder(1.0, 1.75, E, nu, p, size_um=0.25, wall_elements=4, steps=1)
    assert result.converged, result.message
    X, y = body.mesh.points_rz, body.deformed_points_rz(result.x)
    exact = lame_cylinder_displacement(X[:, 0], 1.0, 1.75, E, nu, p)
    assert np.max(np.abs((y - X)[:, 0] - exact)) / np.max(np.abs(exact)) < 1e-3


def observed_rates(errors, sizes):
    e, h = np.log(errors), np.log(sizes)
    return (e[:-1] - e[1:]) / (h[:-1] - h[1:])


def sphere_refinement_errors(levels):
    reference = radial_solution("sphere", 1.0, 1.75, 10.0, 0.4, p_inner=2.0)
    errors, sizes = [], []
    for level in levels:
        size, wall = 0.6 / 2**level, 2**level
        body, result = pressurised_sphere(1.0, 1.75, 10.0, 0.4, 2.0, "inside", size_um=size, wall_elements=wall)
        assert result.converged, result.message
        errors.append(deformed_radius_errors(body, result.x, reference, "sphere"))
        sizes.append(size)
    return np.array(errors), np.array(sizes)


def test_observed_convergence_rate_of_quadratic_elements():
    # quadratic elements: nodal displacement error O(h^3) or better
    errors, sizes = sphere_refinement_errors([0, 1, 2])
    rates = observed_rates(errors, sizes)
    print("errors", errors, "rates", rates)
    assert np.all(rates > 2.5), (errors, rates)


@pytest.mark.slow
def test_observed_convergence_rate_fine_meshes():
    errors, sizes = sphere_refinement_errors([1, 2, 3])
    rates = observed_rates(errors, sizes)
    print("errors", errors, "rates", rates)
    assert np.all(rates > 2.5), (errors, rates)
