"""Stage 1, fitting: the child (Tables 1–2), the frame fitted to it (Tables 3–4), the combined
links (Table 6) and the URDF rendered from the xacro templates in ``urdf/``.

Data flow: :class:`Child` → :func:`fit_exoskeleton` → :class:`FrameFit` →
:func:`build_urdf` → URDF text (the input of :mod:`pedexo.dynamics`).
"""

from __future__ import annotations

from .child import Child, knee_to_ankle_ratio
from .exoskeleton import (
    Actuator,
    FrameFit,
    actuator,
    actuator_friction,
    actuator_friction_slope,
    combined_links,
    exoskeleton_components,
    fit_exoskeleton,
    thigh_subassembly,
)
from .rigid_body import RigidPart, combine
from .urdf import build_urdf, xacro_args

__all__ = [
    "Actuator",
    "Child",
    "FrameFit",
    "RigidPart",
    "actuator",
    "actuator_friction",
    "actuator_friction_slope",
    "build_urdf",
    "combine",
    "combined_links",
    "exoskeleton_components",
    "fit_exoskeleton",
    "knee_to_ankle_ratio",
    "thigh_subassembly",
    "xacro_args",
]
