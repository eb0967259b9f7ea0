"""The nucleus as bodies: its shell, and what fills it (nothing, a fluid, a bonded solid
core), built the same way for every scenario: the engulfment by actin and the assays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mechanics.bodies import ElasticBody
from ..mechanics.geometry import core_mesh, shell_mesh
from ..mechanics.interior import PENALTY_PER_MODULUS, CompressibleFluid, IncompressibleFluid
from ..mechanics.materials import NeoHookean
from .parameters import Parameters

__all__ = ["NucleusBodies", "nucleus_bodies", "interior_text", "INCOMPRESSIBLE_VOLUME_TOLERANCE"]

# an incompressible interior's volume is held to |V/V0 - 1| <= this: the Newton solves'
# own accuracy (residual tolerance 1e-8) bounds how well an augmented Lagrangian can hold
# it (finer tolerances stall at ~1e-8, measured on the paper's cell)
INCOMPRESSIBLE_VOLUME_TOLERANCE = 1e-8


@dataclass
class NucleusBodies:
    """The shell, and its interior: a core body (solid) or a fluid term (fluid), or neither."""

    shell: ElasticBody
    core: ElasticBody | None = None
    fluid: CompressibleFluid | IncompressibleFluid | None = None


def nucleus_bodies(
    parameters: Parameters,
    centre_z_um: float,
    pole_size_um: float | None = None,
    fine_arcs_um: tuple[float, float] = (0.0, 0.0),
) -> NucleusBodies:
    """The nucleus of ``parameters`` centred on the axis at ``centre_z_um``; ``pole_size_um``
    and ``fine_arcs_um``: its meridian refined at the poles
    (:func:`~nucdeform.mechanics.geometry.meridian_angles`), where an assay's tools touch it."""
    nuc, mesh = parameters.nucleus, parameters.mesh
    refinement = (pole_size_um, fine_arcs_um)
    shell = ElasticBody(shell_mesh(nuc, mesh, centre_z_um, *refinement),
                        NeoHookean(nuc.youngs_modulus_kPa, nuc.poisson_ratio), parameters.solver)  # fmt: skip
    if nuc.interior == "solid":
        material = NeoHookean(nuc.core_youngs_modulus_kPa, nuc.core_poisson_ratio)
        core = ElasticBody(core_mesh(nuc, mesh, centre_z_um, *refinement), material, parameters.solver)
        return NucleusBodies(shell, core=core)
    if nuc.interior == "fluid":
        if np.isinf(nuc.interior_bulk_modulus_kPa):
            penalty = PENALTY_PER_MODULUS * nuc.youngs_modulus_kPa
            fluid = IncompressibleFluid(shell, penalty, tolerance=INCOMPRESSIBLE_VOLUME_TOLERANCE)
        else:
            fluid = CompressibleFluid(shell, nuc.interior_bulk_modulus_kPa)
        return NucleusBodies(shell, fluid=fluid)
    return NucleusBodies(shell)


def interior_text(nucleus) -> str:
    """What fills the nucleus, in words (for messages)."""
    if nucleus.interior == "fluid":
        bulk = nucleus.interior_bulk_modulus_kPa
        return "an incompressible fluid" if np.isinf(bulk) else f"a fluid of bulk modulus {bulk:g} kPa"
    if nucleus.interior == "solid":
        return f"a solid core of {nucleus.core_youngs_modulus_kPa:g} kPa"
    return "an empty shell"
