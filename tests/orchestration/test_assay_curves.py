"""The assays' driver (:func:`~nucdeform.orchestration.assay_curves.follow_curve`) on a
model whose equilibria are given: a step that stores more energy than the load supplied is
solved again in smaller steps, and a curve that keeps doing so ends there, said."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from nucdeform.model.parameters import Parameters
from nucdeform.orchestration import assay_curves
from nucdeform.orchestration.assay_curves import RETRY_PIECES, AssayCurve, CurvePoint, follow_curve


@dataclass
class _State:
    x: np.ndarray
    converged: bool = True
    message: str = "converged"
    total_newton_iterations: int = 1
    snaps: list = field(default_factory=list)


class _Spring:
    """A linear spring, E = k v^2 / 2, F = k v: its work and energy agree exactly. A step
    longer than ``spurious_above`` lands on a branch holding ``extra_fJ`` more."""

    def __init__(self, spurious_above: float, extra_fJ: float):
        self.spurious_above, self.extra_fJ = spurious_above, extra_fJ
        self.load, self.steps = 0.0, []
        self.problem = lambda load, constraints: load
        self.linear = None

    def solve(self, problem, settings, x0=None, linear=None):
        start = self.load
        problem(1.0)  # the step's end
        self.steps.append((start, self.load))
        jumped = self.load - start > self.spurious_above
        return _State(np.array([self.load, self.extra_fJ if jumped else 0.0]))


class _Curve(AssayCurve):
    summary = {}


def _follow(monkeypatch, spring: _Spring, values):
    monkeypatch.setattr(assay_curves, "solve", spring.solve)

    def apply(v):
        spring.load = v

    def point_at(v, state):
        return CurvePoint(v, {"energy_total_fJ": 0.5 * v**2 + state.x[1], "force_nN": v}, 1, state.x)

    def work(before, after):
        v0 = 0.0 if before is None else before.load
        return 0.5 * (v0 + after.load) * (after.load - v0)

    curve = _Curve(Parameters(), spring)
    return follow_curve(curve, np.asarray(values), apply, point_at, work, lambda v: f"load {v:g}")


def test_a_step_that_gains_energy_is_solved_again_in_pieces(monkeypatch):
    spring = _Spring(spurious_above=0.3, extra_fJ=1.0)
    curve = _follow(monkeypatch, spring, [0.25, 0.5, 1.0])
    assert curve.completed and not curve.events
    energies = curve.column("energy_total_fJ")
    assert energies == pytest.approx(0.5 * np.array([0.25, 0.5, 1.0]) ** 2, rel=1e-12)
    # the 0.5 -> 1.0 step jumped and was solved again in RETRY_PIECES steps of 0.125
    retried = [(a, b) for a, b in spring.steps if a >= 0.5 and b - a == pytest.approx(0.5 / RETRY_PIECES)]
    assert len(retried) == RETRY_PIECES


def test_a_curve_that_keeps_gaining_energy_ends_there_said(monkeypatch):
    spring = _Spring(spurious_above=0.1, extra_fJ=1.0)
    curve = _follow(monkeypatch, spring, [0.05, 0.1, 1.0, 1.5])
    assert not curve.completed and [p.load for p in curve.points] == [0.05, 0.1]
    assert curve.instability.cause == "energy_gain" and "higher-energy equilibrium" in curve.message
    assert spring.load == pytest.approx(0.1)  # the load back where the curve ends


def test_round_off_in_the_energy_is_neither_a_snap_nor_a_jump(monkeypatch):
    # a nucleus sliding free (no force, no work) stores the same energy to round-off
    spring = _Spring(spurious_above=1.0, extra_fJ=0.0)
    monkeypatch.setattr(assay_curves, "solve", spring.solve)
    noise = iter([0.0, 1e-14, -1e-14, 2e-14])

    def point_at(v, state):
        return CurvePoint(v, {"energy_total_fJ": 5.0 + next(noise), "force_nN": 0.0}, 1, state.x)

    curve = follow_curve(_Curve(Parameters(), spring), np.array([0.1, 0.2, 0.3, 0.4]), lambda v: None, point_at,
                         lambda before, after: 0.0, lambda v: f"load {v:g}")  # fmt: skip
    assert curve.completed and not curve.events
