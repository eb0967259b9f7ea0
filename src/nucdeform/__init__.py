"""nucdeform: mechanics of the cell nucleus squeezed by an actin tube.

Implements the model of Fabrikant, Gupta, Shivashankar & Kozlov, Biophys J
105:1316 (2013): a hollow neo-Hookean nuclear shell and a hollow neo-Hookean
actin cylinder in frictionless contact, in axisymmetry. Units: um, kPa, nN, fJ.

The API (:mod:`nucdeform.api`): ``solve``, ``engulfment_path``, ``sweep``,
``fit``, ``measure_nuclei``, ``load``, ``surrogate`` and ``fit_cells`` (a population);
the parameters (``Parameters`` and its sections); the quantities' registry (``QUANTITIES``, ``Quantities``).

The layers, imports flowing downwards only:

- :mod:`nucdeform.cli`, :mod:`nucdeform.api` (top)
- :mod:`nucdeform.orchestration`: every driver and its result object: the engulfed state
  (coupled, segregated, the mesh check), the engulfment path, the kinetics, sweeps, fits,
  the reproduction of the paper
- :mod:`nucdeform.io`: reading and writing: strict JSON and atomic folders, result.json
  and its schema, the VTU fields, the figures
- :mod:`nucdeform.verification` (beside io): the finite elements against radial
  boundary-value solutions, Lame, finite differences and limits (``nucdeform verify``)
- :mod:`nucdeform.model`: parameters, quantities, the engulfment scenario, segregated,
  the paper's reference values
- :mod:`nucdeform.kinetics` (beside the model): force-velocity laws, z(t), fits to movies
- :mod:`nucdeform.mechanics`: meshes, materials, bodies, loads, the interior, contact, solver
- :mod:`nucdeform.imaging` (beside the model): measurements on images
- :mod:`nucdeform.validation` (bottom): the errors and checks of user-set values

``import nucdeform`` loads only the parameters; the rest loads on first use
(so the command line starts fast and no plotting library is imported until
something is plotted).
"""

from __future__ import annotations

import importlib

from .model.parameters import (
    Actin,
    ContactSettings,
    KineticsSettings,
    MeshSettings,
    Nucleus,
    Parameters,
    PathSettings,
    SegregatedSettings,
    SolverSettings,
    load_parameters,
)
from .validation import ParameterError, ParameterTypeError

__version__ = "0.1.0"

# name -> the module that defines it, imported on first access (PEP 562)
_LAZY = {
    "solve": "nucdeform.api",
    "engulfment_path": "nucdeform.api",
    "assay": "nucdeform.api",
    "sweep": "nucdeform.api",
    "fit": "nucdeform.api",
    "measure_nuclei": "nucdeform.api",
    "measure_images": "nucdeform.api",
    "load": "nucdeform.api",
    "FitResult": "nucdeform.api",
    "surrogate": "nucdeform.api",
    "Surrogate": "nucdeform.api",
    "fit_cells": "nucdeform.api",
    "PopulationFit": "nucdeform.api",
    "Result": "nucdeform.orchestration.results",
    "BodyFields": "nucdeform.io.fields",
    "QUANTITIES": "nucdeform.model.quantities",
    "Quantities": "nucdeform.model.quantities",
}

__all__ = [
    "Actin",
    "ContactSettings",
    "KineticsSettings",
    "MeshSettings",
    "Nucleus",
    "Parameters",
    "PathSettings",
    "SegregatedSettings",
    "SolverSettings",
    "ParameterError",
    "ParameterTypeError",
    "load_parameters",
    "__version__",
    "verification",
    "kinetics",
    *_LAZY,
]


# subpackages reachable as attributes (``nucdeform.verification.pressurised_sphere``),
# imported on first access too
_SUBPACKAGES = ("verification", "kinetics")


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        module = importlib.import_module(f"nucdeform.{name}")
        globals()[name] = module
        return module
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'nucdeform' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
