"""The neo-Hookean law exactly as MODEL.md, and homogeneous deformations against
closed-form Cauchy stresses (through a real solve)."""

import numpy as np
import pytest

from nucdeform.mechanics.bodies import ElasticBody
from nucdeform.mechanics.geometry import tube_mesh
from nucdeform.mechanics.materials import GrownMaterial, NeoHookean, lame_parameters
from nucdeform.mechanics.problem import Assembly, Problem
from nucdeform.mechanics.solver import solve
from nucdeform.model.parameters import Actin, MeshSettings, SolverSettings

E, NU = 10.0, 0.4
MU, LAM = lame_parameters(E, NU)


def psi_reference(F):
    C = F.T @ F
    J = np.linalg.det(F)
    return MU / 2 * (np.trace(C) - 3) - MU * np.log(J) + LAM / 2 * np.log(J) ** 2


def random_F(seed):
    rng = np.random.default_rng(seed)
    F = np.eye(3) + 0.3 * rng.standard_normal((3, 3))
    F[0, 2] = F[1, 2] = F[2, 0] = F[2, 1] = 0.0  # axisymmetric structure
    if np.linalg.det(F) < 0.2:
        F[2, 2] = abs(F[2, 2]) + 1.0
    return F


def test_energy_is_zero_undeformed_and_felupe_differs_by_the_constant():
    material = NeoHookean(E, NU)
    F = np.eye(3)[:, :, None]
    assert material.strain_energy_density(F)[0] == 0.0
    for seed in range(5):
        F = random_F(seed)
        ours = material.strain_energy_density(F[:, :, None])[0]
        assert ours == pytest.approx(psi_reference(F), rel=1e-12)
        felupe_psi = material.felupe().function([F[:, :, None]])[0][0]
        assert felupe_psi - ours == pytest.approx(1.5 * MU, rel=1e-12)


def test_stress_is_the_derivative_of_the_energy():
    material = NeoHookean(E, NU)
    F = random_F(7)
    P = material.first_piola_kirchhoff(F[:, :, None])[..., 0]
    h = 1e-6
    for i in range(3):
        for j in range(3):
            dF = np.zeros((3, 3))
            dF[i, j] = h
            fd = (psi_reference(F + dF) - psi_reference(F - dF)) / (2 * h)
            assert P[i, j] == pytest.approx(fd, abs=1e-6)


def test_grown_material_energy_is_psi_of_elastic_part_times_det_growth():
    material = NeoHookean(E, NU)
    growth = np.array([1.0, 0.8, 0.5])[:, None, None]
    grown = GrownMaterial(material, growth)
    F = random_F(3)[:, :, None, None]
    Fe = F[..., 0, 0] @ np.diag(1 / growth.ravel())
    expected = np.prod(growth) * psi_reference(Fe)
    assert grown.strain_energy_density(F)[0, 0] == pytest.approx(expected, rel=1e-12)
    P = grown.gradient([F, np.zeros(0)])[0][..., 0, 0]
    h = 1e-6
    dF = np.zeros((3, 3))
    dF[1, 0] = h
    fd = (
        np.prod(growth)
        * (
            psi_reference((F[..., 0, 0] + dF) @ np.diag(1 / growth.ravel()))
            - psi_reference((F[..., 0, 0] - dF) @ np.diag(1 / growth.ravel()))
        )
        / (2 * h)
    )
    assert P[1, 0] == pytest.approx(fd, rel=1e-6)


def block(stretch_z, stretch_r, free_axial_interior):
    """Ring block 1 <= r <= 2, 0 <= z <= 1: prescribed homogeneous boundary motion, solved interior."""
    mesh = tube_mesh(
        Actin(inner_radius_um=1.0, thickness_um=1.0, length_um=1.0), MeshSettings(size_um=0.5, actin_wall_elements=2)
    )
    body = ElasticBody(mesh, NeoHookean(E, NU))
    r, z = mesh.points_rz.T
    boundary = np.unique(np.concatenate([mesh.boundary_nodes(n) for n in ("inner", "outer", "free_edge", "base")]))
    target = np.stack([(stretch_z - 1) * z, (stretch_r - 1) * r], axis=1).ravel()  # (u_z, u_r)
    fixed = np.concatenate([2 * boundary + 1, 2 * boundary])
    if free_axial_interior:  # uniaxial strain: u_z prescribed on the ends only
        ends = np.concatenate([mesh.boundary_nodes("free_edge"), mesh.boundary_nodes("base")])
        fixed = np.concatenate([2 * boundary + 1, 2 * ends])
    problem = Problem(Assembly([body]), fixed, lambda t: t * target[fixed])
    result = solve(problem, SolverSettings(initial_steps=4))
    assert result.converged, result.message
    assert np.allclose(result.x, target, atol=1e-10)
    return body, result


def test_hydrostatic_stretch_gives_closed_form_cauchy_stress():
    lam = 1.3
    body, result = block(lam, lam, free_axial_interior=False)
    sigma = body.cauchy_stress(result.x)
    expected = (MU * (lam**2 - 1) + LAM * np.log(lam**3)) / lam**3
    for i in range(3):
        assert np.allclose(sigma[i, i], expected, rtol=1e-10)
    assert np.allclose(sigma[0, 1], 0.0, atol=1e-10)


def test_uniaxial_strain_gives_closed_form_cauchy_stress_and_reaction():
    lam = 1.5
    body, result = block(lam, 1.0, free_axial_interior=True)
    sigma = body.cauchy_stress(result.x)
    assert np.allclose(sigma[0, 0], (MU * (lam**2 - 1) + LAM * np.log(lam)) / lam, rtol=1e-10)
    assert np.allclose(sigma[1, 1], LAM * np.log(lam) / lam, rtol=1e-10)
    assert np.allclose(sigma[2, 2], LAM * np.log(lam) / lam, rtol=1e-10)
    # axial reaction on the top face = sigma_zz x ring area (the lateral faces do not move radially)
    top = body.mesh.boundary_nodes("base")
    reaction = body.gradient(result.x)[2 * top].sum()
    area = np.pi * (2.0**2 - 1.0**2)
    assert reaction == pytest.approx((MU * (lam**2 - 1) + LAM * np.log(lam)) / lam * area, rel=1e-10)
