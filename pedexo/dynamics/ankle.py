"""The child's ankle under pedexo's rigid feet: the sagittal moment it must carry.

pedexo's feet are rigid: a rocker (or the paper's point) fixed to the shank stands in for the
child's ankle and foot, as their roll-over shape (``urdf/config/child.yaml``, rocker). A real
foot is a body of its own on the ankle joint: the ground's force F at the contact point P (the
centre of pressure) reaches the shank through the ankle A, and the child's ankle muscles must
hold the foot against it. The balance of a massless foot about A gives that internal moment on
the foot, about +y (plantarflexion positive, pedexo's sign for every sagittal joint, and the
sign of Schwartz et al. 2008's plantarflexor moment)::

    M_a = (P − A)_x F_z − (P − A)_z F_x        [N·m]

The foot's own weight and inertia are left out (Winter's foot is 1.45 % of the body mass, its
centre of mass within half a foot length of the ankle: m_f g × 0.08 H, about 0.5 N·m for the
8-year-old, against the 30–40 N·m of a child's push-off). A rigid foot holds the ankle's angle,
so this ankle does no work: its power is 0, where a child's ankle pushes off in late stance.

The ankle A lies on the shank's axis, the knee-to-ankle (lateral malleolus) length from the
knee: ``knee_to_ankle_fraction`` / the shank's ``length_fraction`` (Winter's heights 0.246 H
and 0.285 H) of the shank, knee to floor. P is where the stance foot touches the ground: the
point foot itself, or the rocker's contact R·clip(φ, φ_h, φ_t) ahead of the foot's ground
origin (rolling on its sole, or its heel or toe edge beyond it; :mod:`pedexo.dynamics.rocker`).
"""

from __future__ import annotations

import math

import numpy as np

from ..fitting import knee_to_ankle_ratio
from .biped import BipedModel
from .rocker import sole_offset

__all__ = ["ankle_in_foot", "ankle_moments", "knee_to_ankle"]


def knee_to_ankle(model: BipedModel) -> float:
    """Knee to ankle along the stance shank's axis [m]: Winter's ratio of the model's shank
    (knee to floor, from the URDF's foot frame: R above the sole and on the shank's tip)."""
    frame = model.model.frames[model.stance_foot_frame]
    shank = float(model.foot_radius) - float(frame.placement.translation[2])
    return knee_to_ankle_ratio() * shank


def ankle_in_foot(model: BipedModel) -> tuple[float, float]:
    """The ankle (x, z) [m] in the stance foot's frame (the rocker's arc centre, or the point
    foot; its axes are the shank's): the ankle on the shank's axis, less the frame's offset
    from the knee."""
    foot = model.model.frames[model.stance_foot_frame].placement.translation
    return -float(foot[0]), -knee_to_ankle(model) - float(foot[2])


def ankle_moments(model: BipedModel, q: np.ndarray, force: np.ndarray) -> np.ndarray:
    """M_a (n,) [N·m] of the stance foot's ankle (see the module) at pinned configurations
    q (n, 5) [rad] under the ground's force on the stance foot ``force`` (n, 2) (x, z) [N]
    (:attr:`pedexo.Gait.stance_force`); plantarflexor positive.

    From the arc's centre C, which the foot turns about with the shank's pitch φ: the ankle
    is A − C = R_y(φ) a (a: :func:`ankle_in_foot`), the contact P − C = (R e, 0) − o(φ) with
    e = clip(φ, φ_h, φ_t) and o the offset of :func:`~pedexo.dynamics.rocker.sole_offset`."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    force = np.atleast_2d(np.asarray(force, dtype=float))
    x, z = ankle_in_foot(model)
    radius, sole = float(model.foot_radius), model.sole_pitch_range
    pitches = (q @ model.stance_pitch_gradient).tolist()
    out = np.empty(len(pitches))
    for k, (phi, (fx, fz)) in enumerate(zip(pitches, force.tolist())):
        (ox, oz), _, _ = sole_offset(phi, radius, sole)
        c, s = math.cos(phi), math.sin(phi)
        edge = min(max(phi, sole[0]), sole[1])
        rx = radius * edge - ox - (x * c + z * s)  # (P − A)_x
        rz = -oz - (-x * s + z * c)  # (P − A)_z
        out[k] = rx * fz - rz * fx
    return out
