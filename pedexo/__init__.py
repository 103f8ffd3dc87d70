"""pedexo: gait controllers for an adjustable pediatric hip-knee exoskeleton.

Fitted child + exoskeleton URDF, Pinocchio dynamics, HZD gait optimization, closed-loop
hybrid simulation and meshcat playback. Heavy dependencies load on first use.
"""

from __future__ import annotations

from .biped import BipedModel, Impact
from .child import Child
from .controllers import IOFL, PhasePD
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
from .simulation import Simulation, simulate
from .spatiotemporal import Spatiotemporal, spatiotemporal
from .stability import PoincareResult, poincare_analysis
from .urdf import build_urdf, xacro_args

__version__ = "0.1.0"


def play(result, **options):
    """Play a gait or simulation live in the browser; see :func:`pedexo.playback.play`."""
    from .playback import play as _play

    return _play(result, **options)


def export_html(result, path, **options):
    """Write a self-contained playback page; see :func:`pedexo.playback.export_html`."""
    from .playback import export_html as _export_html

    return _export_html(result, path, **options)


__all__ = [
    "IOFL",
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
    "PhasePD",
    "PoincareResult",
    "ReferenceGait",
    "RigidPart",
    "Simulation",
    "SolverError",
    "Spatiotemporal",
    "__version__",
    "actuator",
    "build_urdf",
    "combine",
    "combined_links",
    "exoskeleton_components",
    "export_html",
    "fit_exoskeleton",
    "optimize_gait",
    "play",
    "poincare_analysis",
    "reference_gait",
    "simulate",
    "spatiotemporal",
    "thigh_subassembly",
    "xacro_args",
]
