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

__all__ = ["FullEngulfmentResult", "run_full_engulfment", "versions"]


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
            "quantities": self.quantities if self.converged else {},
            "contact_profile": {k: np.round(v, 9).tolist() for k, v in self.profile.items()}
            if self.converged else {},
        }

    # ------------------------------------------------------------------ files
    def save(self, directory: str | Path, fields: bool = True, figure: bool = True) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "result.json").write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        (directory / "parameters.toml").write_text(self.parameters.to_toml())
        if self.converged and fields:
            self.write_fields(directory)
        if self.converged and figure:
            from .figures import cross_section_figure

            cross_section_figure(self.model, self.solve.x, directory / "cross_section.png",
                                 title=_title(self))
        return directory

    def write_fields(self, directory: Path) -> list[Path]:
        import meshio

        written = []
        for body, u in zip(self.model.assembly.bodies, self.model.assembly.split(self.solve.x)):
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
            path = directory / f"{mesh.name}.vtu"
            meshio.write(path, meshio.Mesh(points, [("quad9", mesh.cells)], point_data=point_data))
            written.append(path)
        return written


def _title(result: FullEngulfmentResult) -> str:
    n = result.parameters.nucleus
    q = result.quantities
    return (f"E_s = {n.youngs_modulus_kPa:g} kPa, nu_s = {n.poisson_ratio:g}: "
            f"a = {q['equatorial_semiaxis_um']:.2f} um, c = {q['polar_semiaxis_um']:.2f} um, "
            f"c/a = {q['aspect_ratio']:.2f}")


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
