"""Where a rocker stands on its sole: rolling on the arc, or pivoting about its heel or toe.

A rocker foot (:mod:`pedexo.dynamics.rocker`) touches the ground R sin φ in front of its arc's
centre along the foot (φ the shank's pitch) while φ is in the sole's range (the URDF's visual
box ``<side>_sole``, ``urdf/config/child.yaml``); past the toe it pivots about its toe (the
heel rises), behind the heel about the heel. Every engine models both: the rigid model's
contact constraint (:func:`~pedexo.dynamics.rocker.sole_offset`) and MuJoCo's sole, a convex
mesh of the arc from heel to toe (:func:`~pedexo.simulation.mujoco_engine.sole_arc_vertices`).
So a walk whose foot stands on an edge is a walk like any other, judged by its contact forces;
these functions say where each sample stands (older pedexo ended such walks with the outcome
``off_sole``, when its engines rolled the arc on past the sole).
"""

from __future__ import annotations

import numpy as np

from ..dynamics import BipedModel

__all__ = ["EDGE_TOLERANCE", "HEEL", "ROLLING", "TOE", "contact_along_sole", "sole_contact_mode"]

HEEL, ROLLING, TOE = -1, 0, 1
"""The values of :func:`sole_contact_mode`: on the heel's edge, rolling on the arc, on the toe's
edge."""

EDGE_TOLERANCE = 1e-6
"""[rad] of shank pitch: within this of its sole's toe or heel a rocker stands on that edge, for
a state an event's root finder put there (the contact force jumps at the edge, so the root lies
on it, on either side)."""


def _pitch(model: BipedModel, q: np.ndarray, pitch_gradient: np.ndarray | None) -> np.ndarray:
    k = model.stance_pitch_gradient if pitch_gradient is None else pitch_gradient
    return np.asarray(q, dtype=float).reshape(-1, 5) @ k


def contact_along_sole(
    model: BipedModel, q: np.ndarray, pitch_gradient: np.ndarray | None = None
) -> np.ndarray:
    """Where a rocker touches the ground along its foot [m], from the arc's centre (forward
    positive), at the pinned configurations ``q`` (N, 5): R sin φ with φ the shank's pitch of
    ``pitch_gradient`` (default the stance leg's, ``model.stance_pitch_gradient``) clipped to
    the sole's range, so the heel or toe where the foot pivots."""
    heel, toe = model.sole_pitch_range
    return model.foot_radius * np.sin(np.clip(_pitch(model, q, pitch_gradient), heel, toe))


def sole_contact_mode(
    model: BipedModel,
    q: np.ndarray,
    pitch_gradient: np.ndarray | None = None,
    *,
    tolerance: float = 0.0,
) -> np.ndarray:
    """:data:`HEEL`, :data:`ROLLING` or :data:`TOE` (N,) per configuration ``q`` (N, 5): how the
    foot of ``pitch_gradient`` (default the stance leg's) stands, an edge counting from
    ``tolerance`` [rad] before it (e.g. :data:`EDGE_TOLERANCE`); all :data:`ROLLING` for point
    feet or a URDF without a sole."""
    heel, toe = model.sole_pitch_range
    phi = _pitch(model, q, pitch_gradient)
    on_toe, on_heel = phi > toe - tolerance, phi < heel + tolerance
    return np.where(on_toe, TOE, np.where(on_heel, HEEL, ROLLING)).astype(int)
