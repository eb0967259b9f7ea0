"""The drivers of the fully engulfed state: the coupled solve by the growth path
(:func:`run_full_engulfment`), its mesh check (:func:`check_mesh`), the paper's
segregated method (:func:`run_segregated`), and the one dispatch on the method
(:func:`run_method`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..mechanics.solver import SolveResult
from ..model.analysis import analyse
from ..model.engulfment import EngulfmentModel, solve_full_engulfment
from ..model.parameters import Parameters
from ..model.quantities import Quantities
from ..model.segregated import SegregatedModel, segregated_quantities
from ..validation import ParameterError
from .results import FullEngulfmentResult, Result, SegregatedResult

__all__ = [
    "run_method",
    "run_full_engulfment",
    "engulfment_result",
    "run_segregated",
    "check_mesh",
    "refined_parameters",
    "discretisation_error",
    "contact_ellipsoid",
]


def run_method(parameters: Parameters, on_step=None, on_point=None) -> Result:
    """The fully engulfed state by the parameters' method: the coupled solve
    (``on_step(t, x)`` after each load step) or the segregated method (``on_point`` per
    point of its energy curve)."""
    if parameters.method == "segregated":
        parameters.check_method("segregated")
        return run_segregated(parameters, on_point=on_point)
    return run_full_engulfment(parameters, on_step=on_step)


# quantities whose value is a force balance (~0) or a tolerance, not a discretised field:
# a relative change of them says nothing about the mesh
_NOT_DISCRETISED = ("nucleus_holding_force_nN", "base_reaction_nN", "max_penetration_nm", "energy_contact_penalty_fJ",
                    "work_energy_error")  # fmt: skip


def refined_parameters(parameters: Parameters) -> Parameters:
    """The same cell on a mesh half the size: half the element length, twice the
    elements through each wall."""
    m = parameters.mesh
    return parameters.with_values(
        {
            "mesh.size_um": 0.5 * m.size_um,
            "mesh.nucleus_wall_elements": 2 * m.nucleus_wall_elements,
            "mesh.actin_wall_elements": 2 * m.actin_wall_elements,
        }
    )


def discretisation_error(coarse: dict[str, float], fine: dict[str, float]) -> dict[str, float]:
    """A-posteriori discretisation error of each quantity: |q_fine - q| / |q_fine|,
    the relative change when the mesh is halved (quantities that are balances or
    tolerances left out)."""
    out = {}
    for key, value in coarse.items():
        if key in _NOT_DISCRETISED or key not in fine:
            continue
        reference = fine[key]
        if np.isfinite(value) and np.isfinite(reference) and reference != 0:
            out[key] = float(abs(reference - value) / abs(reference))
    return out


def check_mesh(result: "FullEngulfmentResult", on_step=None) -> "FullEngulfmentResult":
    """Solve ``result``'s cell again on a mesh half the size and store each quantity's
    relative change in ``result.discretisation_error`` (with the refined mesh's size,
    its dofs and, where the refined solve fails, why). Returns the refined result."""
    refined = run_full_engulfment(refined_parameters(result.parameters), on_step=on_step)
    info: dict[str, Any] = {
        "refined_mesh_size_um": refined.parameters.mesh.size_um,
        "refined_dofs": refined.solve.dofs,
        "refined_converged": refined.converged,
    }
    if result.converged and refined.converged:
        info["relative_change"] = discretisation_error(result.quantities, refined.quantities)
    else:
        info["message"] = refined.solve.message
    result.discretisation_error = info
    return refined


def run_full_engulfment(parameters: Parameters, on_step=None) -> FullEngulfmentResult:
    """Solve the full-engulfment growth path and analyse the converged state.

    A path that does not converge gives a result with ``converged = False``,
    its solver message, and no quantities.
    """
    model, solved = solve_full_engulfment(parameters, on_step=on_step)
    return engulfment_result(parameters, model, solved)


def engulfment_result(parameters: Parameters, model: EngulfmentModel, solved: SolveResult) -> FullEngulfmentResult:
    """The result of a solve of ``model``: analysed where it converged."""
    result = FullEngulfmentResult(parameters, solved, model)
    if solved.converged:
        quantities, result.profile = analyse(model, solved)
        result.quantities = Quantities(quantities)
    return result


def run_segregated(parameters: Parameters, on_point=None, model=None) -> SegregatedResult:
    """The segregated method at the parameters' E_s (``model``: a SegregatedModel to reuse)."""
    model = SegregatedModel(parameters) if model is None else model
    equilibrium = model.equilibrium(parameters.nucleus.youngs_modulus_kPa, on_point=on_point)
    result = SegregatedResult(parameters, equilibrium, model)
    if equilibrium.converged:
        result.quantities = Quantities(segregated_quantities(model, equilibrium))
    return result


def contact_ellipsoid(parameters: Parameters, a: float, c: float) -> dict[str, Any]:
    """The paper's two subproblems at one contact ellipsoid (a, c) (um): the nucleus
    squeezed inside it, the tube expanded by it, their energies, contact extents and
    forces (the record ``nucdeform contact-ellipsoid`` prints and writes). The ellipsoid
    must lie between the tube's lumen and the nucleus (a) and be prolate inside the tube (c)."""
    if not parameters.actin.inner_radius_um < a < parameters.nucleus.outer_radius_um:
        raise ParameterError(
            f"--a = {a!r} um must lie between actin.inner_radius_um = "
            f"{parameters.actin.inner_radius_um!r} and nucleus.outer_radius_um = "
            f"{parameters.nucleus.outer_radius_um!r}"
        )
    if not a <= c < 0.5 * parameters.actin.length_um:
        raise ParameterError(
            f"--c = {c!r} um must lie between --a = {a!r} and half the tube's length "
            f"{0.5 * parameters.actin.length_um!r} um (a prolate ellipsoid inside the tube)"
        )
    model = SegregatedModel(parameters)
    n, t = model.subproblems(a, c)
    finite = lambda v: None if v is None else float(v)  # numpy scalars as floats; NaN stays, for strict_json_data
    data = {
        "converged": bool(n.converged and t.converged),
        "message": "; ".join(r.message for r in (n, t)),
        "equatorial_semiaxis_um": a,
        "polar_semiaxis_um": c,
        "energy_nucleus_fJ": finite(n.energy_fJ),
        "energy_actin_fJ": finite(t.energy_fJ),
        "energy_total_fJ": finite(n.energy_fJ + t.energy_fJ),
        "actin_thickness_min_nm": finite(t.actin_thickness_min_nm),
        "contact_extent_nucleus_z_min_um": finite(n.contact_z_min_um),
        "contact_extent_nucleus_z_max_um": finite(n.contact_z_max_um),
        "contact_extent_actin_z_min_um": finite(t.contact_z_min_um),
        "contact_extent_actin_z_max_um": finite(t.contact_z_max_um),
        "contact_force_nucleus_nN": finite(n.contact_force_nN),
        "contact_force_actin_nN": finite(t.contact_force_nN),
        "parameters": parameters.to_json_dict(),
    }
    return data
