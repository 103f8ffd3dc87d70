"""pedexo: gait controllers for an adjustable pediatric hip-knee exoskeleton.

Fitted child + exoskeleton URDF, Pinocchio dynamics, HZD gait optimization, closed-loop
hybrid simulation and meshcat playback. Heavy dependencies load on first use.
"""

from __future__ import annotations

from .biped import BipedModel, Impact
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
from .gait import Gait
from .gait_optimization import GaitOptions, optimize_gait
from .reference_gait import SPEEDS, ReferenceGait, reference_gait
from .rigid_body import RigidPart, combine
from .spatiotemporal import Spatiotemporal, spatiotemporal
from .urdf import build_urdf, xacro_args

__version__ = "0.1.0"

__all__ = [
    "SPEEDS",
    "Actuator",
    "BipedModel",
    "Child",
    "FrameFit",
    "Gait",
    "GaitOptions",
    "Impact",
    "InvalidInputError",
    "OutOfRangeError",
    "PedexoError",
    "ReferenceGait",
    "RigidPart",
    "SolverError",
    "Spatiotemporal",
    "__version__",
    "actuator",
    "build_urdf",
    "combine",
    "combined_links",
    "exoskeleton_components",
    "fit_exoskeleton",
    "optimize_gait",
    "reference_gait",
    "spatiotemporal",
    "thigh_subassembly",
    "xacro_args",
]
