"""The engulfment path: global equilibrium, force = dE/dz, reversibility, filaments, output."""

import dataclasses

import numpy as np
import pytest

import nucdeform
from nucdeform.model.parameters import Parameters
from nucdeform.orchestration.path import BISECTIONS_PER_STEP, filaments, move_nucleus, run_engulfment_path

COARSE_PATH = {"mesh.size_um": 0.6, "path.step_um": 0.5}


@pytest.fixture(scope="module")
def pulled():
    path = run_engulfment_path(Parameters().with_values(COARSE_PATH))
    assert path.converged, path.stop_reason
    assert len(path.points) >= 4
    return path


def test_the_path_reports_only_registered_quantities(pulled):
    from nucdeform.model.quantities import QUANTITIES

    assert set(pulled.summary) <= set(QUANTITIES)
    assert set(pulled.points[0].row()) <= set(QUANTITIES)


def test_base_reaction_balances_the_holding_force_at_every_position(pulled):
    for point in pulled.points:
        scale = np.abs(point.profile["force_nN"]).sum()
        assert abs(point.direct_force_nN - point.holding_force_nN) < 1e-6 * scale


def test_the_path_starts_fully_engulfed_and_moves_towards_the_free_edge(pulled):
    z = np.array([p.z_nuc_um for p in pulled.points])
    assert z[0] == pytest.approx(6.0, abs=0.05)
    assert np.all(np.diff(z) < 0)
    assert pulled.stop_reason  # it says why it stopped


def _inside(path):
    """The positions before the first snap-through (the nucleus inside the tube)."""
    if not path.snaps:
        return path.points
    return [p for p in path.points if p.z_nuc_um > path.snaps[0]["z_before_um"] - 1e-9]


def test_the_nucleus_leaves_the_tube_and_the_force_peaks_on_the_way(pulled):
    assert pulled.completed, pulled.stop_reason
    assert "left the tube" in pulled.stop_reason
    f_max, z_at = pulled.summary["f_max_nN"], pulled.summary["z_at_f_max_um"]
    ripple = max(abs(p.direct_force_nN) for p in _inside(pulled))
    assert f_max > 10 * ripple  # the partly engulfed nucleus is pushed out; inside it is not
    polar = pulled.points[0].quantities["polar_semiaxis_um"]
    assert -pulled.parameters.nucleus.outer_radius_um < z_at < polar  # partly engulfed
    assert pulled.points[-1].direct_force_nN < 0.2 * f_max  # and it falls off as the nucleus leaves


def test_the_snap_through_at_the_free_edge_is_recorded_with_its_released_energy(pulled):
    assert len(pulled.snaps) >= 1
    snap = pulled.snaps[0]
    assert snap["energy_released_fJ"] > 0.1
    assert snap["largest_jump_um"] > 0.1
    assert snap["holding_force_after_nN"] > snap["holding_force_before_nN"] + 1.0
    # it happens when the leading end reaches the free edge (z = 0)
    assert snap["z_before_um"] == pytest.approx(pulled.points[0].quantities["polar_semiaxis_um"], abs=0.6)


def test_a_path_told_to_stop_at_instabilities_stops_there_and_says_so():
    path = run_engulfment_path(Parameters().with_values({**COARSE_PATH, "path.on_instability": "stop"}))
    assert path.converged and not path.completed
    assert "limit point" in path.stop_reason or "snap-through" in path.stop_reason
    assert not path.snaps
    assert max(abs(p.direct_force_nN) for p in path.points) < 1.0  # all still inside


def test_force_vanishes_at_full_engulfment_to_within_the_discretisation(pulled):
    # the set-up is not symmetric (base clamped, free edge free), and the contact of
    # discrete nodes ripples the force; both are small against the forces of the path
    first = pulled.points[0]
    assert abs(first.direct_force_nN) < 0.1 * first.quantities["indirect_force_nN"]


def _settings(path):
    s = path.parameters.solver
    return dataclasses.replace(s, initial_steps=1, max_step_fraction=1.0)


def test_holding_force_equals_the_derivative_of_the_energy(pulled):
    augmentation = pulled.model.problem.augmentations[0]  # the contact's
    tolerance, augmentation.tolerance_um = augmentation.tolerance_um, 1e-6  # the contact does no work
    try:
        derivative, force = _energy_derivative_and_force(pulled)
    finally:
        augmentation.tolerance_um = tolerance
    assert derivative == pytest.approx(force, rel=0.01, abs=0.01)


def _energy_derivative_and_force(path, h=0.02):
    """At the path's largest force: dE/dd by central differences of the hold (+-h um) and
    the holding force there (nN)."""
    model, holding = path.model, path.holding
    point = max(path.points, key=lambda p: abs(p.holding_force_nN))
    d = float(holding.weights @ point.x[holding.dofs])
    energies = []
    for target in (d - h, d + h):
        moved = move_nucleus(model, holding, point.x, d, target, _settings(path))
        assert moved.converged, moved.message
        energies.append(sum(model.assembly.body_energies(moved.x)))
    centre = move_nucleus(model, holding, point.x, d, d, _settings(path))
    return (energies[1] - energies[0]) / (2 * h), centre.multipliers_nN[holding.name]


@pytest.mark.parametrize("where", ["inside", "partly_engulfed"])
def test_moving_back_reproduces_the_earlier_state(pulled, where):
    model, holding = pulled.model, pulled.holding
    if where == "inside":
        earlier, later = pulled.points[1], pulled.points[2]
    else:  # away from the snap, on the falling branch
        k = len(_inside(pulled)) + 2
        earlier, later = pulled.points[k], pulled.points[k + 1]
    d_earlier = float(holding.weights @ earlier.x[holding.dofs])
    d_later = float(holding.weights @ later.x[holding.dofs])
    back = move_nucleus(model, holding, later.x, d_later, d_earlier, _settings(pulled))
    assert back.converged, back.message
    nucleus = model.assembly.slice(model.nucleus)
    assert np.abs(back.x[nucleus] - earlier.x[nucleus]).max() < 1e-3  # um
    assert back.multipliers_nN[holding.name] == pytest.approx(earlier.holding_force_nN, abs=0.02)


def test_filament_arithmetic_matches_a_hand_calculation():
    # 7.6 nN at 1 pN per filament: 7600 ends on pi (1.75^2 - 1^2) um^2 = 6.4795e6 nm^2
    out = filaments(7.6, 1.0, np.pi * (1.75**2 - 1.0))
    assert out["filament_count"] == pytest.approx(7600)
    assert out["area_per_filament_nm2"] == pytest.approx(6.4795e6 / 7600, rel=1e-4)
    assert out["filament_density_per_nm2"] == pytest.approx(7600 / 6.4795e6, rel=1e-4)  # ~0.0012 (paper)
    assert filaments(7.6, 2.0, 6.4795)["filament_count"] == pytest.approx(3800)


def test_bad_path_settings_are_refused_before_any_meshing():
    with pytest.raises(nucdeform.ParameterError, match="path.direction"):
        nucdeform.engulfment_path(path__direction="sideways")


@pytest.mark.slow
def test_a_stiff_shell_s_path_passes_its_snap_at_the_mouth():
    # E_s = 150 kPa: past the limit point at the mouth the tangent is indefinite and the
    # shifted Newton steps are 0.3 nm long; taken as they are, the relaxation crawled for
    # 1500 iterations without settling and the path stopped at z_nuc = 3.125 um
    path = run_engulfment_path(Parameters().with_values({"nucleus.youngs_modulus_kPa": 150}))
    assert path.completed, path.stop_reason
    assert "left the tube" in path.stop_reason
    snap = path.snaps[0]
    assert snap["energy_released_fJ"] > 1.0 and snap["largest_jump_um"] > 0.1
    # where the leading end reaches the free edge, as for the softer shells
    assert snap["z_before_um"] == pytest.approx(path.points[0].quantities["polar_semiaxis_um"], abs=0.6)
    # the force after the snap is the path's largest, above the indirect estimate
    assert path.summary["f_max_nN"] > path.summary["indirect_force_nN"]
    assert path.summary["z_at_f_max_um"] < snap["z_before_um"]


@pytest.mark.slow
def test_pushing_in_meets_the_pulled_out_branch_with_the_same_maximum_force(pulled):
    # the tube advancing over the nucleus (its biological direction): the partly engulfed
    # states are the same equilibria, so the force's maximum agrees; the snaps differ
    # (hysteresis: the front snaps out at the mouth, the rear snaps in)
    pushed = run_engulfment_path(Parameters().with_values({**COARSE_PATH, "path.direction": "push_in"}))
    assert pushed.completed, pushed.stop_reason
    assert pushed.summary["f_max_nN"] == pytest.approx(pulled.summary["f_max_nN"], rel=0.03)
    assert pushed.snaps and pushed.snaps[0]["z_after_um"] > pushed.snaps[0]["z_before_um"]
    assert abs(pushed.points[-1].direct_force_nN) < 0.1 * pushed.summary["f_max_nN"]


def test_the_held_position_moves_by_the_hold_s_steps(pulled):
    # hold_z is where the nucleus is held: it changes by exactly the hold's moves (the
    # tube's advance over the nucleus), where the centre also moves with the shape
    held = np.array([p.hold_z_um for p in pulled.points])
    moves = np.diff(held)
    step = pulled.parameters.path.step_um
    assert np.all(moves < 0)  # pulled out towards the free edge
    regular = np.isclose(moves, -step, atol=1e-9)
    # the rest: moves bisected towards a snap (step / 2^k) and moves past a limit point
    halves = np.log2(-step / moves[~regular])
    bisected = np.isclose(halves, np.round(halves), atol=1e-6)
    assert (~bisected).sum() <= 2 * max(1, len(pulled.snaps))
    centre = np.array([p.z_nuc_um for p in pulled.points])
    assert np.max(np.abs(np.diff(centre)[regular] + step)) > 1e-3  # the centre does not follow the hold exactly


@pytest.fixture(scope="module")
def pulled_mortar():
    """The same path with the segment-to-segment contact (multipliers by Uzawa updates)."""
    path = run_engulfment_path(Parameters().with_values({**COARSE_PATH, "contact.formulation": "segment_to_segment"}))
    assert path.converged, path.stop_reason
    return path


def test_a_snap_inside_a_long_move_is_bisected_and_recorded(pulled, pulled_mortar):
    """With the mortar contact a 0.5 um move reaches the branch past the snap without a
    limit point on the way, and the trapezoid's work balances its energy change
    (measured: the force -0.11 -> 13.17 nN in one move, once passed as a branch). Its
    shape jumps, so it is bisected: the snap is recorded within a shorter move, where the
    node-to-segment contact's path meets its snap."""
    assert len(pulled_mortar.snaps) == 1
    snap = pulled_mortar.snaps[0]
    assert snap["cause"] == "jump within a move"
    assert snap["holding_force_after_nN"] > snap["holding_force_before_nN"] + 5.0
    z = np.array([p.z_nuc_um for p in pulled_mortar.points])
    holds = np.array([p.hold_z_um for p in pulled_mortar.points])
    before = int(np.argmin(np.abs(z - snap["z_before_um"])))
    step = pulled_mortar.parameters.path.step_um
    assert step / BISECTIONS_PER_STEP - 1e-9 <= holds[before] - holds[before + 1] <= step / 2 + 1e-9
    assert snap["z_before_um"] == pytest.approx(pulled.snaps[0]["z_before_um"], abs=step)


@pytest.fixture(scope="module")
def pulled_exact():
    """The same path with the segment-to-segment contact's multipliers exact (mechanics.active_set)."""
    exact = {"contact.formulation": "segment_to_segment", "contact.multipliers": "active_set"}
    path = run_engulfment_path(Parameters().with_values({**COARSE_PATH, **exact}))
    assert path.converged, path.stop_reason
    return path


def test_with_exact_multipliers_the_holding_force_is_the_energy_s_derivative(pulled_exact):
    """No augmentation tolerance to tighten: the contact stores no energy and does no work."""
    derivative, force = _energy_derivative_and_force(pulled_exact)
    assert derivative == pytest.approx(force, rel=0.01)


def test_with_exact_multipliers_the_path_meets_the_augmented_one(pulled_exact, pulled_mortar):
    """The same contact with its multipliers by Uzawa updates (to 0.1 nm): the same path
    (measured: the forces of the common positions within 0.01 nN, f_max 14.392 nN both)."""
    augmented = pulled_mortar
    assert pulled_exact.summary["f_max_nN"] == pytest.approx(augmented.summary["f_max_nN"], rel=5e-3)
    assert len(pulled_exact.snaps) == len(augmented.snaps)
    for exact_point, point in zip(pulled_exact.points, augmented.points):
        if abs(exact_point.z_nuc_um - point.z_nuc_um) < 0.01:  # the same position
            assert exact_point.direct_force_nN == pytest.approx(point.direct_force_nN, rel=0.01, abs=0.05)
