"""The result of the impact map (12): the post-impact state and the conditions of a valid
landing (:meth:`pedexo.BipedModel.impact`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Impact"]


@dataclass(frozen=True)
class Impact:
    """Result of the impact map (12) with the leg relabelling Δ_q.

    Attributes:
        q, dq: post-impact pinned state, relabelled (the former swing leg is the stance leg).
        impulse: ground impulse on the landing foot (F^T, F^N) [N·s], world x and z.
        dq_extended: post-impact extended velocities before relabelling (7,).
        trailing_foot_velocity: velocity of the former stance foot just after impact (2,) [m/s].
        normal_ok: F^N > 0.
        friction_ok: |F^T| <= μ F^N.
        liftoff_ok: the trailing foot leaves the ground (its vertical velocity > 0).
    """

    q: np.ndarray
    dq: np.ndarray
    impulse: np.ndarray
    dq_extended: np.ndarray
    trailing_foot_velocity: np.ndarray
    normal_ok: bool
    friction_ok: bool
    liftoff_ok: bool

    @property
    def valid(self) -> bool:
        """All three impact conditions hold."""
        return self.normal_ok and self.friction_ok and self.liftoff_ok
