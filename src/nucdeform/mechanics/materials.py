"""The compressible neo-Hookean law of the paper (supplement, eq. 1).

    psi(F) = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2,
    I1 = tr(F^T F),  J = det F,
    mu = E / (2 (1 + nu)),  lambda = E nu / ((1 + nu)(1 - 2 nu)),

in kPa (= fJ/um^3). The first Piola-Kirchhoff stress and its derivative come
from FElupe's ``NeoHookeCompressible``, whose energy is the same law *without*
the constant -3 mu/2 (its ``function`` returns mu/2 I1 - mu ln J + ...): the
constant changes no stress, but every energy nucdeform reports uses the
formula above so that the undeformed state has zero energy (checked in
``tests/test_materials.py``).

Growth (for "shrink-fit" paths) enters multiplicatively, F = F_e F_g, with a
diagonal F_g in the (z, r, theta) frame of FElupe's axisymmetric kinematics:

    psi_g(F) = det(F_g) psi(F F_g^-1),
    P = det(F_g) P_e(F_e) F_g^-T,  A_iJkL = det(F_g) A_e,iJkL / (g_J g_L).
"""

from __future__ import annotations

from dataclasses import dataclass

import felupe as fem
import numpy as np

__all__ = ["lame_parameters", "NeoHookean", "GrownMaterial", "deformation_determinant"]


def deformation_determinant(F: np.ndarray) -> np.ndarray:
    """det F for F of shape (3, 3, ...)."""
    return (
        F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
        - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
        + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0])
    )


def lame_parameters(youngs_modulus_kPa: float, poisson_ratio: float) -> tuple[float, float]:
    """Lamé constants (mu, lambda) in kPa from E (kPa) and nu.

    mu = E / (2 (1 + nu)),  lambda = E nu / ((1 + nu)(1 - 2 nu))  (MODEL.md).
    """
    mu = youngs_modulus_kPa / (2.0 * (1.0 + poisson_ratio))
    lmbda = youngs_modulus_kPa * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio))
    return mu, lmbda


@dataclass(frozen=True)
class NeoHookean:
    """Compressible neo-Hookean solid with Young's modulus (kPa) and Poisson ratio."""

    youngs_modulus_kPa: float
    poisson_ratio: float

    @property
    def shear_modulus_kPa(self) -> float:
        return lame_parameters(self.youngs_modulus_kPa, self.poisson_ratio)[0]

    @property
    def lame_lambda_kPa(self) -> float:
        return lame_parameters(self.youngs_modulus_kPa, self.poisson_ratio)[1]

    def felupe(self) -> fem.NeoHookeCompressible:
        return fem.NeoHookeCompressible(mu=self.shear_modulus_kPa, lmbda=self.lame_lambda_kPa)

    def strain_energy_density(self, F: np.ndarray) -> np.ndarray:
        """psi(F) in kPa, for F of shape (3, 3, ...); +inf where det F <= 0."""
        mu, lmbda = self.shear_modulus_kPa, self.lame_lambda_kPa
        J = deformation_determinant(F)
        I1 = np.einsum("ij...,ij...->...", F, F)
        with np.errstate(invalid="ignore", divide="ignore"):
            lnJ = np.log(np.where(J > 0, J, np.nan))
        psi = 0.5 * mu * (I1 - 3.0) - mu * lnJ + 0.5 * lmbda * lnJ**2
        return np.where(J > 0, psi, np.inf)

    def first_piola_kirchhoff(self, F: np.ndarray) -> np.ndarray:
        """P = mu (F - F^-T) + lambda ln J F^-T, kPa."""
        return self.felupe().gradient([F, np.zeros(0)])[0]

    def cauchy_stress(self, F: np.ndarray) -> np.ndarray:
        """sigma = P F^T / J, kPa."""
        P = self.first_piola_kirchhoff(F)
        return np.einsum("iJ...,kJ...->ik...", P, F) / deformation_determinant(F)


class GrownMaterial:
    """A neo-Hookean material with a diagonal growth tensor F_g per quadrature point.

    Quacks like a FElupe constitutive material (``gradient``/``hessian`` on
    ``[F, statevars]``) so that ``felupe.SolidBody`` assembles it.
    ``growth`` has shape (3, q, c): the diagonal (g_zz, g_rr, g_tt); all ones
    means no growth.
    """

    def __init__(self, material: NeoHookean, growth: np.ndarray):
        self.material = material
        self.elastic = material.felupe()
        self.growth = np.asarray(growth, dtype=float)
        self.x = [np.eye(3), np.zeros(0)]

    @property
    def growth_determinant(self) -> np.ndarray:
        return np.prod(self.growth, axis=0)

    def elastic_deformation(self, F: np.ndarray) -> np.ndarray:
        return F / self.growth[None, :, ...]

    def strain_energy_density(self, F: np.ndarray) -> np.ndarray:
        """det(F_g) psi(F F_g^-1): energy per unit volume of the mesh's reference."""
        return self.growth_determinant * self.material.strain_energy_density(self.elastic_deformation(F))

    def gradient(self, x, **kwargs):
        F, statevars = x[0], x[-1]
        P = self.elastic.gradient([self.elastic_deformation(F), statevars])[0]
        return [P * (self.growth_determinant / self.growth[None, :, ...]), statevars]

    def hessian(self, x, **kwargs):
        F, statevars = x[0], x[-1]
        A = self.elastic.hessian([self.elastic_deformation(F), statevars])[0]
        g = self.growth
        scale = self.growth_determinant / (g[None, :, None, None] * g[None, None, None, :])
        return [A * scale]

    def hessian_components(self, F: np.ndarray, components) -> np.ndarray:
        """dP_iJ/dF_kL for the (i, J) and (k, L) in ``components`` only, shape
        (n, n, ...): of the elastic law

            A_iJkL = mu d_ik d_JL + (mu - lambda ln J) G_iL G_kJ + lambda G_iJ G_kL,

        G = F_e^-T, F_e = F F_g^-1, scaled by det F_g / (g_J g_L) (the growth's chain
        rule, as :meth:`hessian`). For the block-diagonal axisymmetric F the
        components that an axisymmetric displacement changes are all that the
        tangent needs (F must be block-diagonal: F_zt = F_rt = F_tz = F_tr = 0)."""
        mu, lmbda = self.material.shear_modulus_kPa, self.material.lame_lambda_kPa
        G, J = _axisymmetric_inverse_transpose(self.elastic_deformation(F))
        soft = mu - lmbda * np.log(J)
        g, det_g = self.growth, self.growth_determinant
        out = np.empty((len(components), len(components)) + F.shape[2:])
        for m, (i, Jc) in enumerate(components):
            for n, (k, L) in enumerate(components[m:], start=m):
                value = soft * G[i, L] * G[k, Jc] + lmbda * G[i, Jc] * G[k, L]
                if i == k and Jc == L:
                    value = value + mu
                out[m, n] = value * det_g / (g[Jc] * g[L])
                out[n, m] = out[m, n]  # A_iJkL = A_kLiJ (an energy's second derivative)
        return out

    def gradient_components(self, F: np.ndarray, components) -> np.ndarray:
        """P_iJ for the (i, J) in ``components`` only, shape (n, ...): of the elastic law
        P_e = mu (F_e - G) + lambda ln J G (G = F_e^-T), scaled by det F_g / g_J (as
        :meth:`gradient`); F block-diagonal, as for :meth:`hessian_components`."""
        mu, lmbda = self.material.shear_modulus_kPa, self.material.lame_lambda_kPa
        Fe = self.elastic_deformation(F)
        G, J = _axisymmetric_inverse_transpose(Fe)
        volumetric = lmbda * np.log(J)
        g, det_g = self.growth, self.growth_determinant
        return np.stack([(mu * (Fe[i, L] - G[i, L]) + volumetric * G[i, L]) * (det_g / g[L]) for i, L in components])


def _axisymmetric_inverse_transpose(Fe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F_e^-T and det F_e of a block-diagonal axisymmetric F_e: the (z, r) block's inverse
    transposed, and 1 / F_tt (no component couples theta to z or r)."""
    a, b, c, d = Fe[0, 0], Fe[0, 1], Fe[1, 0], Fe[1, 1]
    planar = a * d - b * c
    G = np.zeros_like(Fe)
    G[0, 0], G[0, 1], G[1, 0], G[1, 1] = d / planar, -c / planar, -b / planar, a / planar
    G[2, 2] = 1.0 / Fe[2, 2]
    return G, planar * Fe[2, 2]
