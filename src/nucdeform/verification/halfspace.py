"""An independent reference for aspiration: the linear-elastic half-space sucked into a
rigid pipette, by a boundary integral over its surface (no finite elements).

The half-space z < 0 (modulus E, Poisson ratio nu) carries a suction dP on the disc
r < R_p (pulling it up, into the bore) and the pipette's contact pressure p(r) >= 0 on
the annulus R_p <= r <= R_p + w under the wall. Its surface's upward displacement is
(Boussinesq, integrated round each ring: Johnson, *Contact Mechanics*, eq. 3.96)

    u(r) = 4 (1 - nu^2) / (pi E) int_0^inf q(t) t / (t + r) K(k) dt,  k^2 = 4 r t / (r + t)^2,

with q = dP on the disc and -p under the wall, and K the complete elliptic integral of
the first kind (a logarithmic singularity at t = r, integrated adaptively). The pipette
is rigid and moves down by delta (the far field fixed). Its face is flat; its lip is
rounded with radius rho at both edges of the wall, so its surface stands at h(r) above
the face's plane there. A body whose own surface is a sphere of radius R (not a plane)
leaves a gap r^2 / (2 R) more (Hertz's approximation, R >> R_p). Contact is unilateral:

    u(r) + delta <= g(r) = h(r) + r^2 / (2 R) - min(...),   p >= 0,   p (g - u - delta) = 0,

and the wall takes the suction's whole pull, int p 2 pi r dr = dP pi R_p^2. The pressure
is piecewise constant on panels clustered at the wall's edges (cosine spacing), the
conditions are collocated at the panels' midpoints, and the active set is found by the
classical exchange: solve with the panels in contact, drop the most negative pressure,
add the panels that penetrate, until neither happens. The aspirated length is the
tongue's tip above the pipette's face, L = u(0) + delta.

For a sharp lip (rho = 0) and a flat body (R = infinity) the problem is linear and
L / R_p = 3 Phi dP (1 - nu^2) / (1.5 pi E): :func:`theret_wall_function` is that Phi,
which Theret et al. (1988) tabulate as 2.0-2.1 for usual walls.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.integrate import IntegrationWarning, quad
from scipy.special import ellipkm1

__all__ = ["HalfSpaceAspiration", "halfspace_aspiration", "ring_displacement", "theret_wall_function"]

# the exchange of the active set adds or drops panels one by one: at most a few per panel
MAX_EXCHANGES_PER_PANEL = 4


def _ring_kernel(r: float, t: float) -> float:
    """t / (t + r) K(k^2 = 4 r t / (r + t)^2), K through 1 - k^2 for accuracy near t = r."""
    if r + t == 0.0:
        return 0.0
    complement = ((r - t) / (r + t)) ** 2
    return t / (t + r) * float(ellipkm1(max(complement, 1e-300)))


def ring_displacement(r: float, t0: float, t1: float) -> float:
    """int_t0^t1 t / (t + r) K(k) dt: the upward displacement at radius ``r`` of a unit
    suction on the annulus t0 < t < t1, in units of 4 (1 - nu^2) / (pi E)."""
    breaks = [r] if t0 < r < t1 else None
    with warnings.catch_warnings():
        # quad reports round-off on the panels that hold the logarithmic singularity, where its
        # own error estimate, not the integral (checked against exact loads: the tests), is poor
        warnings.simplefilter("ignore", IntegrationWarning)
        value, _ = quad(lambda t: _ring_kernel(r, t), t0, t1, points=breaks, limit=200)
    return value


@dataclass
class HalfSpaceAspiration:
    """:func:`halfspace_aspiration`'s curve: at each ``pressure_over_modulus`` (dP / E),
    the aspirated length over the bore, L / R_p, and the contact's inner and outer radii
    over the bore."""

    pressure_over_modulus: np.ndarray
    length_over_bore: np.ndarray
    contact_inner_over_bore: np.ndarray
    contact_outer_over_bore: np.ndarray


class _Pipette:
    """The panels under the wall and their influence coefficients (bore radius 1)."""

    def __init__(self, wall: float, lip_radius: float, sphere_radius: float, panels: int):
        spacing = 0.5 * (1.0 - np.cos(np.linspace(0.0, math.pi, panels + 1)))
        self.edges = 1.0 + wall * spacing
        self.mids = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.areas = math.pi * np.diff(self.edges**2)
        spans = list(zip(self.edges[:-1], self.edges[1:]))
        self.wall_influence = np.array([[ring_displacement(r, a, b) for a, b in spans] for r in self.mids])
        self.suction_influence = np.array([ring_displacement(r, 0.0, 1.0) for r in self.mids])
        self.tip_wall = np.array([ring_displacement(0.0, a, b) for a, b in spans])
        self.tip_suction = ring_displacement(0.0, 0.0, 1.0)
        rho, outer = lip_radius, 1.0 + wall
        lip = np.zeros(panels)
        inner_fillet, outer_fillet = self.mids < 1.0 + rho, self.mids > outer - rho
        lip[inner_fillet] = rho - np.sqrt(np.maximum(rho**2 - (1.0 + rho - self.mids[inner_fillet]) ** 2, 0.0))
        lip[outer_fillet] = rho - np.sqrt(np.maximum(rho**2 - (self.mids[outer_fillet] - outer + rho) ** 2, 0.0))
        gap = lip + (self.mids**2 / (2.0 * sphere_radius) if math.isfinite(sphere_radius) else 0.0)
        self.gap = gap - gap.min()

    def solve(self, pressure: float, compliance: float) -> tuple[float, np.ndarray]:
        """L / R_p and the contact pressures at suction ``pressure`` (over E)."""
        n = len(self.mids)
        active = self.gap <= 1e-12
        for _ in range(MAX_EXCHANGES_PER_PANEL * n):
            index = np.flatnonzero(active)
            k = len(index)
            system = np.zeros((k + 1, k + 1))
            system[:k, :k] = -compliance * self.wall_influence[np.ix_(index, index)]
            system[:k, k] = 1.0
            system[k, :k] = self.areas[index]
            rhs = np.concatenate([self.gap[index] - compliance * self.suction_influence[index] * pressure,
                                  [math.pi * pressure]])  # fmt: skip
            solution = np.linalg.solve(system, rhs)
            contact = np.zeros(n)
            contact[index] = solution[:k]
            approach = solution[k]
            lift = compliance * (self.suction_influence * pressure - self.wall_influence @ contact)
            penetrating = ~active & (self.gap - lift - approach < -1e-14)
            if contact.min() >= 0.0 and not penetrating.any():
                tip = compliance * (self.tip_suction * pressure - self.tip_wall @ contact)
                return tip + approach, contact
            if contact.min() < 0.0:
                active[np.argmin(contact)] = False
            active |= penetrating
        raise RuntimeError(f"the half-space's contact found no active set at dP/E = {pressure:.4g}")


def halfspace_aspiration(pressure_over_modulus, wall_over_bore: float = 0.5, lip_over_bore: float = 0.1,
                         sphere_over_bore: float = math.inf, poisson_ratio: float = 0.5,
                         panels: int = 160) -> HalfSpaceAspiration:  # fmt: skip
    """The half-space (or, through its gap, a sphere of radius ``sphere_over_bore``) sucked
    into a pipette of wall ``wall_over_bore`` and lip radius ``lip_over_bore`` (all over the
    bore's radius), at each suction over the modulus (see the module docstring)."""
    pressures = np.atleast_1d(np.asarray(pressure_over_modulus, float))
    pipette = _Pipette(wall_over_bore, lip_over_bore, sphere_over_bore, panels)
    compliance = 4.0 * (1.0 - poisson_ratio**2) / math.pi
    lengths, inner, outer = [], [], []
    for pressure in pressures:
        length, contact = pipette.solve(float(pressure), compliance)
        touching = pipette.mids[contact > 0.0]
        lengths.append(length)
        inner.append(touching.min())
        outer.append(touching.max())
    return HalfSpaceAspiration(pressures, np.array(lengths), np.array(inner), np.array(outer))


def theret_wall_function(wall_over_bore: float, panels: int = 160) -> float:
    """Theret's Phi for a sharp, flat wall of ``wall_over_bore`` on an incompressible
    half-space: L / R_p = 3 Phi dP / (2 pi E)."""
    curve = halfspace_aspiration([1e-3], wall_over_bore, 0.0, math.inf, 0.5, panels)
    return float(curve.length_over_bore[0] / 1e-3 * 2.0 * math.pi / 3.0)
