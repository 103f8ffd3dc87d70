"""pedexo: gait controllers for an adjustable pediatric hip-knee exoskeleton.

The pipeline, one subpackage per stage (see ``docs/architecture.md``):

1. :mod:`pedexo.fitting`: child → fitted frame → URDF (xacro);
2. :mod:`pedexo.dynamics`: URDF → :class:`BipedModel` on Pinocchio (and its CasADi twin);
3. :mod:`pedexo.gait`: :class:`GaitOptions` → :func:`optimize_gait` → :class:`Gait`;
4. :mod:`pedexo.simulation`: :class:`SimOptions` → :func:`simulate` → :class:`Simulation`,
   with the controllers and the Poincaré analysis;
5. :mod:`pedexo.viz`: playback in the browser and figures (loaded on first use).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._lazy import viz
from ._version import __version__

if TYPE_CHECKING:  # the names below load on first use (see __getattr__)
    from .dynamics import (
        BipedModel,
        Impact,
    )
    from .errors import (
        InvalidInputError,
        OutOfRangeError,
        PedexoError,
        SolverError,
    )
    from .fitting import (
        Actuator,
        Child,
        FrameFit,
        RigidPart,
        actuator,
        build_urdf,
        combine,
        combined_links,
        exoskeleton_components,
        fit_exoskeleton,
        thigh_subassembly,
        xacro_args,
    )
    from .gait import (
        MODE_FEET,
        MODES,
        SPEEDS,
        Assistance,
        Gait,
        GaitOptions,
        GaitProblem,
        MotorBudget,
        NormativeComparison,
        NormativeOptions,
        ReferenceGait,
        assistance,
        compare_to_normative,
        normative_torque_weights,
        optimize_gait,
        reference_gait,
    )
    from .gait.spatiotemporal import Spatiotemporal, spatiotemporal
    from .library import Library, LibraryOptions, library
    from .simulation import (
        IOFL,
        Controller,
        FeedforwardPD,
        PhaseController,
        PhasePD,
        PoincareResult,
        SimOptions,
        Simulation,
        default_controller,
        poincare_analysis,
        simulate,
    )

_STAGES: dict[str, tuple[str, ...]] = {
    "pedexo.dynamics": (
        "BipedModel",
        "Impact",
    ),
    "pedexo.errors": (
        "InvalidInputError",
        "OutOfRangeError",
        "PedexoError",
        "SolverError",
    ),
    "pedexo.fitting": (
        "Actuator",
        "Child",
        "FrameFit",
        "RigidPart",
        "actuator",
        "build_urdf",
        "combine",
        "combined_links",
        "exoskeleton_components",
        "fit_exoskeleton",
        "thigh_subassembly",
        "xacro_args",
    ),
    "pedexo.gait": (
        "MODES",
        "MODE_FEET",
        "SPEEDS",
        "Assistance",
        "Gait",
        "GaitOptions",
        "GaitProblem",
        "MotorBudget",
        "NormativeComparison",
        "NormativeOptions",
        "ReferenceGait",
        "Spatiotemporal",
        "assistance",
        "compare_to_normative",
        "normative_torque_weights",
        "optimize_gait",
        "reference_gait",
        "spatiotemporal",
    ),
    "pedexo.library": (
        "Library",
        "LibraryOptions",
        "library",
    ),
    "pedexo.simulation": (
        "IOFL",
        "Controller",
        "FeedforwardPD",
        "PhaseController",
        "PhasePD",
        "PoincareResult",
        "SimOptions",
        "Simulation",
        "default_controller",
        "poincare_analysis",
        "simulate",
    ),
}
_EXPORTS = {name: module for module, names in _STAGES.items() for name in names}
"""Where each public name lives; ``pedexo.<name>`` imports its stage on first use, so that
``import pedexo`` (and the command line's start) stays fast."""


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pedexo' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


def play(result: Gait | Simulation, **options: Any) -> Any:
    """Play a gait or simulation live in the browser; see :func:`pedexo.viz.play`."""
    return viz().play(result, **options)


def export_html(result: Gait | Simulation, path: str, **options: Any) -> Any:
    """Write a self-contained playback page; see :func:`pedexo.viz.export_html`."""
    return viz().export_html(result, path, **options)


__all__ = [
    "IOFL",
    "MODES",
    "MODE_FEET",
    "SPEEDS",
    "Actuator",
    "Assistance",
    "BipedModel",
    "Child",
    "Controller",
    "FeedforwardPD",
    "FrameFit",
    "Gait",
    "GaitOptions",
    "GaitProblem",
    "Impact",
    "InvalidInputError",
    "Library",
    "LibraryOptions",
    "MotorBudget",
    "NormativeComparison",
    "NormativeOptions",
    "OutOfRangeError",
    "PedexoError",
    "PhaseController",
    "PhasePD",
    "PoincareResult",
    "ReferenceGait",
    "RigidPart",
    "SimOptions",
    "Simulation",
    "SolverError",
    "Spatiotemporal",
    "__version__",
    "actuator",
    "assistance",
    "build_urdf",
    "combine",
    "combined_links",
    "compare_to_normative",
    "default_controller",
    "exoskeleton_components",
    "export_html",
    "fit_exoskeleton",
    "library",
    "normative_torque_weights",
    "optimize_gait",
    "play",
    "poincare_analysis",
    "reference_gait",
    "simulate",
    "spatiotemporal",
    "thigh_subassembly",
    "xacro_args",
]
