"""Result objects of a run, and writing them: JSON, VTU fields, a PNG figure.

``result.json`` holds ``converged``, ``parameters`` (enough to rerun:
``nucdeform solve --config`` accepts the same values), ``versions``,
``solver`` and ``quantities`` (units in the names). Fields go to one VTU file
per body (reference coordinates (r, z, 0) with the displacement as a
3-component vector, so ParaView's "Warp By Vector" shows the deformed state).
"""

from __future__ import annotations

import json
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .parameters import Parameters
from .scenarios import EngulfmentModel
from .solver import SolveResult

__all__ = ["FullEngulfmentResult", "SegregatedResult", "run_full_engulfment", "run_segregated", "segregated_quantities", "versions", "write_body_fields"]


def versions() -> dict[str, str]:
    import felupe
    import scipy

    from . import __version__

    return {"nucdeform": __version__, "felupe": felupe.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


@dataclass
class FullEngulfmentResult:
    """A full-engulfment solve: converged or not, and, only if converged, its quantities."""

    parameters: Parameters
    solve: SolveResult
    model: EngulfmentModel
    quantities: dict[str, float] = field(default_factory=dict)
    profile: dict[str, np.ndarray] = field(default_factory=dict)
    discretisation_error: dict[str, Any] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.solve.converged

    def to_dict(self) -> dict[str, Any]:
        return {
            "converged": self.converged,
            "message": self.solve.message,
            "scenario": "full_engulfment",
            "parameters": self.parameters.to_dict(),
            "versions": versions(),
            "solver": self.solve.summary(),
            "instability": self.solve.instability,
            "state_written": ("converged full engulfment" if self.converged else
                              f"last converged state before the instability, growth factor "
                              f"{self.solve.load_factor:.6g}" if self.solve.instability else None),
            "quantities": self.quantities if self.converged else {},
            **({"discretisation_error": self.discretisation_error} if self.discretisation_error else {}),
            "contact_profile": {k: v.tolist() if v.dtype == bool else np.round(v, 9).tolist()
                                for k, v in self.profile.items()}
            if self.converged else {},
        }

    # ------------------------------------------------------------------ files
    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "result.json").write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        (directory / "parameters.toml").write_text(self.parameters.to_toml())
        # an instability keeps the last converged state before it: written, and labelled so
        state_written = self.converged or self.solve.instability is not None
        if state_written and fields:
            self.write_fields(directory)
        if state_written and figure:
            from .figures import cross_section_figure

            title = _title(self) if self.converged else (
                f"instability: last converged state, growth factor {self.solve.load_factor:.4g} (not engulfed)")
            cross_section_figure(self.body_states(), directory / "cross_section.png", title=title)
        return directory

    def body_states(self) -> list[tuple]:
        return list(zip(self.model.assembly.bodies, self.model.assembly.split(self.solve.x)))

    def write_fields(self, directory: Path) -> list[Path]:
        return write_body_fields(directory, self.body_states())


def write_body_fields(directory: Path, body_states) -> list[Path]:
    """One VTU per body: displacement (3 components), energy density and Cauchy stresses (kPa)."""
    import meshio

    written = []
    for body, u in body_states:
        mesh = body.mesh
        u_rz = mesh.to_rz(u)
        psi = body.energy_density(u)
        sigma = body.cauchy_stress(u)  # (z, r, theta) order
        point_data = {
            "displacement_um": np.column_stack([u_rz, np.zeros(mesh.npoints)]),
            "energy_density_kPa": body.project_to_nodes(psi).ravel(),
            "stress_rr_kPa": body.project_to_nodes(sigma[1, 1]).ravel(),
            "stress_zz_kPa": body.project_to_nodes(sigma[0, 0]).ravel(),
            "stress_tt_kPa": body.project_to_nodes(sigma[2, 2]).ravel(),
            "stress_rz_kPa": body.project_to_nodes(sigma[0, 1]).ravel(),
        }
        points = np.column_stack([mesh.points_rz, np.zeros(mesh.npoints)])
        path = Path(directory) / f"{mesh.name}.vtu"
        meshio.write(path, meshio.Mesh(points, [("quad9", mesh.cells)], point_data=point_data))
        written.append(path)
    return written


def _title(result) -> str:
    n = result.parameters.nucleus
    q = result.quantities
    return (f"{result.parameters.method}, E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}: "
            f"a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um, "
            f"c/a = {q['aspect_ratio']:.2f}")


# quantities whose value is a force balance (~0) or a tolerance, not a discretised field:
# a relative change of them says nothing about the mesh
_NOT_DISCRETISED = ("nucleus_holding_force_nN", "base_reaction_nN", "max_penetration_nm",
                    "energy_contact_penalty_fJ")


def refined_parameters(parameters: Parameters) -> Parameters:
    """The same cell on a mesh half the size: half the element length, twice the
    elements through each wall."""
    m = parameters.mesh
    return parameters.with_values({"mesh.size_um": 0.5 * m.size_um,
                                   "mesh.nucleus_wall_elements": 2 * m.nucleus_wall_elements,
                                   "mesh.actin_wall_elements": 2 * m.actin_wall_elements})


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
    info: dict[str, Any] = {"refined_mesh_size_um": refined.parameters.mesh.size_um,
                            "refined_dofs": refined.solve.dofs, "refined_converged": refined.converged}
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
    from .analysis import analyse_full_engulfment, contact_profile
    from .scenarios import solve_full_engulfment

    model, solved = solve_full_engulfment(parameters, on_step=on_step)
    result = FullEngulfmentResult(parameters, solved, model)
    if solved.converged:
        holding = solved.multipliers_nN["nucleus_mean_axial_displacement"]
        result.quantities = analyse_full_engulfment(model, solved.x, holding)
        result.profile = contact_profile(model, solved.x)
    return result


# --------------------------------------------------------------------------- segregated
@dataclass
class SegregatedResult:
    """The paper's segregated method for one E_s: the energy curve, its minimum and the
    two subproblems' states there. Quantities use the full-engulfment names: the shape
    is the shell's in its scaffold, the wall the tube's on the ellipsoid."""

    parameters: Parameters
    equilibrium: Any
    model: Any
    quantities: dict[str, float] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.equilibrium.converged

    def body_states(self) -> list[tuple]:
        eq = self.equilibrium
        return [(self.model.nucleus.body, eq.nucleus.x), (self.model.actin.body, eq.actin.x)]

    def solver_summary(self) -> dict[str, Any]:
        eq, model = self.equilibrium, self.model
        results = list(model.nucleus.cache.values()) + list(model.actin.cache.values())
        return {
            "converged": eq.converged,
            "message": eq.message,
            "steps": len(eq.curve),
            "subproblem_solves": eq.subproblem_solves,
            "newton_iterations": int(sum(r.newton_iterations for r in results)),
            "wall_time_s": round(eq.wall_time_s, 3),
            "dofs": model.nucleus.body.ndof + model.actin.body.ndof,
        }

    def to_dict(self) -> dict[str, Any]:
        eq = self.equilibrium
        return {
            "converged": self.converged,
            "message": eq.message,
            "scenario": "full_engulfment",
            "method": "segregated",
            "parameters": self.parameters.to_dict(),
            "versions": versions(),
            "solver": self.solver_summary(),
            "quantities": self.quantities if self.converged else {},
            "segregated": {
                "coincidence": self.parameters.segregated.coincidence,
                "curve": [p.to_dict() for p in eq.curve],
                "nucleus_subproblem": eq.nucleus.summary() if eq.nucleus else None,
                "actin_subproblem": eq.actin.summary() if eq.actin else None,
            },
        }

    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "result.json").write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        (directory / "parameters.toml").write_text(self.parameters.to_toml())
        if figure:
            from .figures import energy_curves_figure

            E = self.parameters.nucleus.youngs_modulus_kPa
            minima = {E: self.quantities["contact_ellipsoid_equatorial_semiaxis_um"]} if self.converged else None
            energy_curves_figure({E: self.equilibrium.curve}, directory / "energy_curve.png",
                                 title=f"segregated method, nu_s = {self.parameters.nucleus.poisson_ratio:g}",
                                 minima=minima)
        if self.converged and fields:
            write_body_fields(directory, self.body_states())
        if self.converged and figure:
            from .figures import cross_section_figure

            cross_section_figure(self.body_states(), directory / "cross_section.png", title=_title(self))
        return directory


def segregated_quantities(model, equilibrium) -> dict[str, float]:
    """The full-engulfment quantities from the segregated method's two subproblems."""
    from .analysis import indirect_force_nN, shell_shape, tube_wall

    n, t, point = equilibrium.nucleus, equilibrium.actin, equilibrium.point
    # the contacts' multipliers belong to the states analysed, not to the last solve
    model.nucleus.contact.multipliers_kPa = n.multipliers_kPa.copy()
    model.actin.contact.multipliers_kPa = t.multipliers_kPa.copy()
    shape = shell_shape(model.nucleus.body, n.x)
    in_contact = model.actin.contact.pressure_kPa(t.x) > 0
    wall = tube_wall(model.actin.body, t.x, in_contact)
    scale = equilibrium.youngs_modulus_kPa / model.reference_modulus_kPa
    pressure_n = scale * model.nucleus.contact.pressure_kPa(n.x)
    return {
        **{k: shape[k] for k in ("equatorial_semiaxis_um", "polar_semiaxis_um", "aspect_ratio",
                                 "equatorial_semiaxis_fit_um", "polar_semiaxis_fit_um", "aspect_ratio_fit")},
        "contact_ellipsoid_equatorial_semiaxis_um": point.equatorial_semiaxis_um,
        "contact_ellipsoid_polar_semiaxis_um": point.polar_semiaxis_um,
        "contact_ellipsoid_aspect_ratio": point.polar_semiaxis_um / point.equatorial_semiaxis_um,
        "area_preserving_polar_semiaxis_um": point.area_preserving_polar_semiaxis_um,
        "actin_thickness_at_contact_nm": wall["actin_thickness_at_contact_nm"],
        "actin_thickness_at_base_nm": wall["actin_thickness_at_base_nm"],
        "energy_nucleus_fJ": point.energy_nucleus_fJ,
        "energy_actin_fJ": point.energy_actin_fJ,
        "energy_total_fJ": point.energy_total_fJ,
        "nucleus_area_ratio": shape["nucleus_area_ratio"],
        # the scaffold's axial force on the shell, balanced by its holding constraint
        "nucleus_holding_force_nN": -scale * float(model.nucleus.contact.gradient(n.x)[0][0::2].sum()),
        "base_reaction_nN": wall["base_reaction_nN"],
        "max_penetration_nm": max(n.max_penetration_nm, t.max_penetration_nm),
        "indirect_force_nN": indirect_force_nN(model.centre_z_um, model.actin.contact.slave_points(t.x)[:, 1],
                                               -model.actin.contact.gradient(t.x)[0][2 * model.actin.contact.slave_nodes]),
        "max_contact_pressure_nucleus_kPa": float(pressure_n.max()),
        "max_contact_pressure_actin_kPa": float(model.actin.contact.pressure_kPa(t.x).max()),
        "contact_extent_nucleus_z_min_um": n.contact_z_min_um,
        "contact_extent_nucleus_z_max_um": n.contact_z_max_um,
        "contact_extent_actin_z_min_um": t.contact_z_min_um,
        "contact_extent_actin_z_max_um": t.contact_z_max_um,
        "nucleus_centre_z_um": shape["nucleus_centre_z_um"],
    }


def run_segregated(parameters: Parameters, on_point=None, model=None) -> SegregatedResult:
    """The segregated method at the parameters' E_s (``model``: a SegregatedModel to reuse)."""
    from .segregated import SegregatedModel

    model = SegregatedModel(parameters) if model is None else model
    equilibrium = model.equilibrium(parameters.nucleus.youngs_modulus_kPa, on_point=on_point)
    result = SegregatedResult(parameters, equilibrium, model)
    if equilibrium.converged:
        result.quantities = segregated_quantities(model, equilibrium)
    return result
