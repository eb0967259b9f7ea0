"""nucdeform: mechanics of the cell nucleus squeezed by an actin tube.

Implements the model of Fabrikant, Gupta, Shivashankar & Kozlov, Biophys J
105:1316 (2013): a hollow neo-Hookean nuclear shell and a hollow neo-Hookean
actin cylinder in frictionless contact, in axisymmetry. Units: um, kPa, nN, fJ.
"""

from .parameters import Actin, MeshSettings, Nucleus, Parameters, ParameterError, ParameterTypeError, SolverSettings

__version__ = "0.1.0"

__all__ = [
    "Actin",
    "MeshSettings",
    "Nucleus",
    "Parameters",
    "ParameterError",
    "ParameterTypeError",
    "SolverSettings",
    "__version__",
]
