"""Measurements on microscope images: nuclear semiaxes and actin layer widths.

Independent of the mechanics; imports only :mod:`nucdeform.validation`.
"""

from .measure import *  # noqa: F403  (the public names of measure, listed once there)
from .measure import __all__  # noqa: F401
