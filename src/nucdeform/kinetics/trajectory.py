"""The time course of engulfment: dz/dt = v(f(z)) along a computed push-in path.

Quasi-statics is the assumption: the elastic bodies relax (seconds) much faster
than the layer polymerises (hundreds of seconds), so the state at time t is the
equilibrium at the current position z(t) along the engulfment path, and

    t(z) = int_{z_start}^{z} dz' / v(f(z')).

The path is followed in the push-in direction (the tube advancing over the
nucleus: z, where the nucleus is held, measured from the free edge, grows
from before the mouth to the full engulfment at the tube's mid-length; the
tube's advance over the nucleus is the change of z). Between the
path's positions the load is interpolated linearly, and each interval's time
is integrated in closed form (:meth:`ForceVelocity.segment_time_s`), so the
only approximation is the path's own sampling. A snap of the path (a jump of
the state past a limit point) is instantaneous: across the interval that holds
it (the hold's small move past the limit point) the load stays on the old
branch (its last sampled value), then the state jumps to the new branch and
time does not advance during the jump.

Under the linear law the layer stalls where f first reaches N f1: it
approaches that position and never passes it (the time to it diverges).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .laws import ForceVelocity

__all__ = ["ForceProfile", "Trajectory", "trajectory", "time_to_engulf_s", "minimal_filament_density"]

# samples per path interval in the written time course (the ends included once): enough
# for smooth curves, the times at them exact
SAMPLES_PER_INTERVAL = 4


@dataclass(frozen=True)
class ForceProfile:
    """The load and the shape along a push-in path, positions increasing.

    ``position_um``: where the nucleus is held, from the free edge (the path's
    ``hold_z_um``; its change is the tube's advance over the nucleus, which the
    centre z_nuc is not: the centre moves with the shape and jumps at a snap);
    ``force_nN``: the axial force on the bead there; ``jumps``: indices k where the state jumps
    between sample k and k + 1 (a snap); ``base_area_um2``: the tube's base ring.
    """

    position_um: np.ndarray
    force_nN: np.ndarray
    equatorial_semiaxis_um: np.ndarray
    polar_semiaxis_um: np.ndarray
    base_area_um2: float
    jumps: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        z = np.asarray(self.position_um, dtype=float)
        if len(z) < 2 or np.any(np.diff(z) <= 0):
            raise ValueError("a force profile needs at least two positions, strictly increasing (a push-in path)")
        for name in ("position_um", "force_nN", "equatorial_semiaxis_um", "polar_semiaxis_um"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))

    @classmethod
    def from_path_record(cls, rows: list[dict], snaps: list[dict], direction: str, base_area_um2: float):
        """From a path's rows (``z_nuc_um``, ``direct_force_nN``, the semiaxes) and snaps, as
        :meth:`nucdeform.orchestration.path.EngulfmentPath.save` writes them."""
        if direction != "push_in":
            raise ValueError(
                f"the kinetics follows a push-in path (path.direction = push_in); this one is {direction!r}: "
                "the branches of the two directions differ at their snaps"
            )
        centre = np.array([float(r["z_nuc_um"]) for r in rows])
        jumps = []
        for snap in snaps:
            # the path records the state the snap lands in (its centre z_after): the jump
            # ends at that sample
            if "z_after_um" in snap:
                jumps.append(int(np.argmin(np.abs(centre[1:] - float(snap["z_after_um"])))))
        # the tube advances over the nucleus by the change of where it is held (the centre
        # moves with the shape too, and jumps at a snap)
        held = np.array([float(r.get("hold_z_um", "nan")) for r in rows])
        return cls(
            held if np.all(np.isfinite(held)) else centre,
            np.array([float(r["direct_force_nN"]) for r in rows]),
            np.array([float(r["equatorial_semiaxis_um"]) for r in rows]),
            np.array([float(r["polar_semiaxis_um"]) for r in rows]),
            base_area_um2,
            tuple(sorted(set(jumps))),
        )

    def interval(self, k: int) -> tuple[float, float, float]:
        """Length (um) and the loads at both ends of interval k (the old branch's load held
        across a jump)."""
        length = float(self.position_um[k + 1] - self.position_um[k])
        start = float(self.force_nN[k])
        end = start if k in self.jumps else float(self.force_nN[k + 1])
        return length, start, end


@dataclass
class Trajectory:
    """z(t) along the path under one force-velocity law.

    ``time_s`` etc.: the time course (the path's positions and
    ``SAMPLES_PER_INTERVAL`` per interval); ``time_to_full_engulfment_s``: the time to
    the path's end (None where the layer stalls); ``stall_position_um``.
    """

    law: ForceVelocity
    time_s: np.ndarray
    position_um: np.ndarray
    force_nN: np.ndarray
    velocity_um_per_s: np.ndarray
    equatorial_semiaxis_um: np.ndarray
    polar_semiaxis_um: np.ndarray
    time_to_full_engulfment_s: float | None
    stalled: bool
    stall_position_um: float | None
    jump_times_s: list[float] = field(default_factory=list)

    @property
    def aspect_ratio(self) -> np.ndarray:
        return self.polar_semiaxis_um / self.equatorial_semiaxis_um

    def rows(self) -> list[dict[str, float]]:
        columns = {
            "time_s": self.time_s,
            "position_um": self.position_um,
            "force_nN": self.force_nN,
            "velocity_um_per_s": self.velocity_um_per_s,
            "equatorial_semiaxis_um": self.equatorial_semiaxis_um,
            "polar_semiaxis_um": self.polar_semiaxis_um,
            "aspect_ratio": self.aspect_ratio,
        }
        return [{k: float(v[i]) for k, v in columns.items()} for i in range(len(self.time_s))]


def time_to_engulf_s(profile: ForceProfile, law: ForceVelocity) -> float:
    """The time (s) from the path's start to its end (inf where the layer stalls)."""
    total = 0.0
    for k in range(len(profile.position_um) - 1):
        total += law.segment_time_s(*profile.interval(k))
        if math.isinf(total):
            return math.inf
    return total


def trajectory(profile: ForceProfile, law: ForceVelocity) -> Trajectory:
    """The time course along ``profile`` under ``law`` (see the module docstring)."""
    out: dict[str, list[float]] = {k: [] for k in ("t", "z", "f", "a", "c")}
    t, jump_times = 0.0, []
    z, a, c = profile.position_um, profile.equatorial_semiaxis_um, profile.polar_semiaxis_um

    def add(time, k, s, force):
        out["t"].append(time)
        out["z"].append(z[k] + s * (z[k + 1] - z[k]))
        out["f"].append(force)
        jumped = k in profile.jumps
        # the shape follows the old branch up to a jump, like the load
        out["a"].append(a[k] if jumped else a[k] + s * (a[k + 1] - a[k]))
        out["c"].append(c[k] if jumped else c[k] + s * (c[k + 1] - c[k]))

    stall = None
    for k in range(len(z) - 1):
        length, f0, f1 = profile.interval(k)
        where = law.stall_within(length, f0, f1)
        for s in np.linspace(0.0, 1.0, SAMPLES_PER_INTERVAL + 1)[:-1]:
            if where is not None and s * length >= where:
                break
            add(t + law.segment_time_s(s * length, f0, f0 + s * (f1 - f0)), k, s, f0 + s * (f1 - f0))
        if where is not None:  # approached, never reached
            stall = float(z[k] + where)
            add(math.inf, k, where / length, law.stall_force_nN)
            break
        t += law.segment_time_s(length, f0, f1)
        if k in profile.jumps:
            jump_times.append(t)
    else:
        out["t"].append(t)
        out["z"].append(z[-1])
        out["f"].append(profile.force_nN[-1])
        out["a"].append(a[-1])
        out["c"].append(c[-1])
    force = np.array(out["f"])
    return Trajectory(
        law,
        np.array(out["t"]),
        np.array(out["z"]),
        force,
        np.asarray(law.velocity(force), dtype=float).reshape(force.shape),
        np.array(out["a"]),
        np.array(out["c"]),
        None if stall is not None else t,
        stall is not None,
        stall,
        jump_times,
    )


def minimal_filament_density(
    profile: ForceProfile, settings, observation_time_s: float, bounds_per_nm2: tuple[float, float] = (1e-6, 1.0)
) -> float | None:
    """The smallest filament density (nm^-2) with which the layer (``settings``' law and
    v0) completes the path within ``observation_time_s``; None where even the free
    velocity is too slow (the path's length over v0 exceeds the time). The time falls
    monotonically with the density, so the root is bracketed in log density."""

    def excess(log_density: float) -> float:
        law = ForceVelocity.from_settings(
            settings, profile.base_area_um2, filament_density_per_nm2=math.exp(log_density)
        )
        time = time_to_engulf_s(profile, law)
        return math.log(time / observation_time_s) if math.isfinite(time) else 50.0

    low, high = (math.log(b) for b in bounds_per_nm2)
    if excess(high) > 0:
        return None
    if excess(low) <= 0:
        return bounds_per_nm2[0]
    return math.exp(brentq(excess, low, high, xtol=1e-10, rtol=1e-10))
