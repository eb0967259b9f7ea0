"""The nucleus's interior in the full-engulfment model: settings, and the states each
interior reaches on a coarse mesh (converged, in equilibrium, consistent with the
interior's law and with the empty shell in the limits)."""

import dataclasses
import math

import numpy as np
import pytest

from nucdeform.model.parameters import ParameterError, Parameters, estimated_dofs, load_parameters
from nucdeform.orchestration.engulfment import run_full_engulfment
from nucdeform.orchestration.path import move_nucleus, run_engulfment_path

COARSE = {"mesh.size_um": 0.6}


def solved(**values):
    result = run_full_engulfment(Parameters().with_values({**COARSE, **values}))
    assert result.converged, result.solve.message
    return result


@pytest.fixture(scope="module")
def empty():
    return solved()


@pytest.fixture(scope="module")
def incompressible():
    return solved(**{"nucleus.interior": "fluid"})


@pytest.fixture(scope="module")
def soft_fluid():
    return solved(**{"nucleus.interior": "fluid", "nucleus.interior_bulk_modulus_kPa": 0.5})


@pytest.fixture(scope="module")
def core():
    return solved(**{"nucleus.interior": "solid", "nucleus.core_youngs_modulus_kPa": 0.5})


# --------------------------------------------------------------------------- settings
def test_interior_settings_are_validated_before_meshing():
    with pytest.raises(ParameterError, match="nucleus.interior = 'gel' is not allowed"):
        Parameters().with_values({"nucleus.interior": "gel"})
    with pytest.raises(ParameterError, match="nucleus.interior_bulk_modulus_kPa = -1.0"):
        Parameters().with_values({"nucleus.interior_bulk_modulus_kPa": -1.0})
    with pytest.raises(ParameterError, match="nucleus.core_poisson_ratio = 0.5"):
        Parameters().with_values({"nucleus.core_poisson_ratio": 0.5})
    with pytest.raises(ParameterError, match="segregated method"):
        Parameters().with_values({"nucleus.interior": "fluid", "method": "segregated"}).check_method()


def test_an_infinite_bulk_modulus_reads_from_the_command_line_toml_and_json(tmp_path):
    p = Parameters().with_values({"nucleus.interior": "fluid", "nucleus.interior_bulk_modulus_kPa": "inf"})
    assert math.isinf(p.nucleus.interior_bulk_modulus_kPa)
    file = p.save_toml(tmp_path / "cell.toml")
    assert load_parameters(file) == p
    assert Parameters.from_dict(p.to_json_dict()) == p
    assert p.to_json_dict()["nucleus"]["interior_bulk_modulus_kPa"] == "inf"


def test_a_solid_core_counts_in_the_mesh_guard():
    p = Parameters()
    solid = p.with_values({"nucleus.interior": "solid"})
    assert estimated_dofs(solid.nucleus, solid.actin, solid.mesh) > estimated_dofs(p.nucleus, p.actin, p.mesh)


# --------------------------------------------------------------------------- states
@pytest.mark.parametrize("name", ["empty", "incompressible", "soft_fluid", "core"])
def test_every_interior_is_in_global_equilibrium(name, request):
    result = request.getfixturevalue(name)
    q = result.quantities
    scale = np.abs(result.profile["force_nN"]).sum()
    assert abs(q["base_reaction_nN"] + q["nucleus_holding_force_nN"]) < 1e-6 * scale
    assert q["energy_total_fJ"] == pytest.approx(q["energy_nucleus_fJ"] + q["energy_actin_fJ"] + q["energy_core_fJ"])


def test_the_empty_shell_loses_volume_and_carries_no_interior_pressure(empty):
    q = empty.quantities
    assert q["interior_pressure_kPa"] == 0.0 and q["energy_core_fJ"] == 0.0
    assert q["nucleus_volume_ratio"] < q["nucleus_area_ratio"] < 1.0  # the paper: area shrinks, volume more


def test_an_incompressible_nucleus_keeps_its_volume_and_is_less_elongated(incompressible, empty):
    q, e = incompressible.quantities, empty.quantities
    assert abs(q["nucleus_volume_ratio"] - 1.0) <= 1e-8  # the augmented Lagrangian's tolerance
    assert q["interior_pressure_kPa"] > 0
    assert abs(q["energy_core_fJ"]) < 1e-6 * q["energy_total_fJ"]  # an incompressible fluid stores nothing
    # keeping its volume, the shell must keep more area: it cannot elongate as much
    assert q["nucleus_area_ratio"] > e["nucleus_area_ratio"]
    assert q["aspect_ratio"] < e["aspect_ratio"]
    assert q["equatorial_semiaxis_um"] > e["equatorial_semiaxis_um"]


def test_a_compressible_fluid_s_pressure_follows_its_law_and_lies_between_the_limits(soft_fluid, incompressible, empty):
    q = soft_fluid.quantities
    assert q["interior_pressure_kPa"] == pytest.approx(0.5 * (1 / q["nucleus_volume_ratio"] - 1), rel=1e-10)
    ratio = q["nucleus_volume_ratio"]
    stored = 0.5 * 4 / 3 * math.pi * 2.7**3 * (ratio - 1 - math.log(ratio))
    assert q["energy_core_fJ"] == pytest.approx(stored, rel=1e-4)  # V0 of the quadratic meridian
    assert e_ratio(empty) < ratio < e_ratio(incompressible)
    assert incompressible.quantities["aspect_ratio"] < q["aspect_ratio"] < empty.quantities["aspect_ratio"]


def e_ratio(result):
    return result.quantities["nucleus_volume_ratio"]


def test_a_solid_core_is_compressed_and_stores_energy(core, empty):
    q = core.quantities
    assert q["interior_pressure_kPa"] > 0 and q["energy_core_fJ"] > 0
    assert e_ratio(empty) < q["nucleus_volume_ratio"] < 1.0
    # the core is held by its bonds alone: the forces it exerts on the shell balance
    model, x = core.model, core.solve.x
    u_core = x[model.assembly.slice(model.core)]
    internal = model.core.gradient(u_core)
    assert abs(internal[0::2].sum()) < 1e-8 * np.abs(internal).sum()


@pytest.mark.parametrize(
    "values",
    [
        {"nucleus.interior": "fluid", "nucleus.interior_bulk_modulus_kPa": 1e-4},
        {"nucleus.interior": "solid", "nucleus.core_youngs_modulus_kPa": 1e-4},
    ],
    ids=["fluid K -> 0", "core E -> 0"],
)
def test_a_vanishing_interior_recovers_the_empty_shell(values, empty):
    q, e = solved(**values).quantities, empty.quantities
    for name in ("aspect_ratio", "nucleus_volume_ratio", "actin_thickness_at_contact_nm", "indirect_force_nN"):
        assert q[name] == pytest.approx(e[name], rel=1e-3), name


@pytest.mark.slow
def test_along_the_path_the_holding_force_is_the_derivative_of_the_stored_energy_with_a_fluid():
    # conservation with the fluid's energy in the balance: f = dE/dz, E the bodies' strain
    # energy plus the fluid's U (a compressible interior stores energy as the nucleus moves)
    parameters = Parameters().with_values(
        {**COARSE, "path.step_um": 0.5, "nucleus.interior": "fluid", "nucleus.interior_bulk_modulus_kPa": 2.0}
    )
    path = run_engulfment_path(parameters)
    assert path.converged, path.stop_reason
    model, holding = path.model, path.holding
    contact = model.problem.augmentations[0]
    tolerance, contact.tolerance_um = contact.tolerance_um, 1e-6  # the contact does no work
    try:
        point = max(path.points, key=lambda p: abs(p.holding_force_nN))
        d, h = float(holding.weights @ point.x[holding.dofs]), 0.02
        settings = dataclasses.replace(parameters.solver, initial_steps=1, max_step_fraction=1.0)
        energies = []
        for target in (d - h, d + h):
            moved = move_nucleus(model, holding, point.x, d, target, settings)
            assert moved.converged, moved.message
            energies.append(model.stored_energy(moved.x))
        centre = move_nucleus(model, holding, point.x, d, d, settings)
        assert centre.converged, centre.message
        force = centre.multipliers_nN[holding.name]
    finally:
        contact.tolerance_um = tolerance
    assert point.quantities["interior_pressure_kPa"] > 0
    assert (energies[1] - energies[0]) / (2 * h) == pytest.approx(force, rel=0.01, abs=0.01)
