"""pedexo: gait controllers for an adjustable pediatric hip-knee exoskeleton.

Fitted child + exoskeleton URDF, Pinocchio dynamics, HZD gait optimization, closed-loop
hybrid simulation and meshcat playback. Heavy dependencies load on first use.
"""

from __future__ import annotations

from .child import Child
from .errors import InvalidInputError, OutOfRangeError, PedexoError, SolverError
from .exoskeleton import (
    Actuator,
    FrameFit,
    actuator,
    combined_links,
    exoskeleton_components,
    fit_exoskeleton,
    thigh_subassembly,
)
from .rigid_body import RigidPart, combine
from .urdf import build_urdf, xacro_args

__version__ = "0.1.0"

__all__ = [
    "Actuator",
    "Child",
    "FrameFit",
    "InvalidInputError",
    "OutOfRangeError",
    "PedexoError",
    "RigidPart",
    "SolverError",
    "__version__",
    "actuator",
    "build_urdf",
    "combine",
    "combined_links",
    "exoskeleton_components",
    "fit_exoskeleton",
    "thigh_subassembly",
    "xacro_args",
]
