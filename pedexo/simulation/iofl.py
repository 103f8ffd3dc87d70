"""Input–output feedback linearization (IOFL) of the virtual constraints y = q_a − h(s).

:class:`IOFL` is a :class:`~pedexo.simulation.controllers.ManifoldController`: the torques that
make ``ÿ = −k_p y − k_d ẏ`` exactly on the model, i.e. the closed loop the optimization's zero
dynamics assume (the controller protocol is in :mod:`pedexo.simulation.controllers`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics import BipedModel
from ..errors import InvalidInputError, PedexoError
from ..gait import Gait
from .controllers import ManifoldController, diagonal_gain

__all__ = ["IOFL"]


class IOFL(ManifoldController):
    """Input–output feedback linearization of the virtual constraints ``y = q_a − h(s(q))``.

    The outputs have relative degree two: ``ÿ = L_f² y + L_g L_f y · u``. The controller
    solves ``L_g L_f y · u = −k_p y − k_d ẏ − L_f² y`` with the decoupling matrix
    ``L_g L_f y = (H₀ − dh/ds · ∂s/∂q) M⁻¹ B`` (4 × 4) from the model's pinned dynamics
    (M, and C q̇ + G through Pinocchio's constrained dynamics with the stance foot a point
    contact). The defaults ``k_p = 1/ε²``, ``k_d = 2/ε`` with ε = 0.05 s make each output a
    critically damped second-order system with a double pole at −1/ε = −20 1/s (settling in
    ~4ε = 0.2 s, less than half a step).

    The manifold is the C² one (``smooth=True``, see :class:`Manifold`) by default, because the
    law feeds d²h/ds² forward: on the gait's C¹ cubic pieces the torques would jump at every
    knot.

    Args:
        gait: the gait whose manifold is tracked.
        model: the model used for the decoupling (default ``gait.model``).
        kp: proportional gain [1/s²] (number or 4 numbers); kd: derivative gain [1/s].
        epsilon: time constant ε [s] of the defaults, used when kp/kd are not given.
        smooth: which interpolation of the manifold.

    Raises:
        PedexoError: when called at a state where the decoupling matrix is singular.
    """

    name = "iofl"
    min_hadamard = 1e-10
    """Decoupling matrices with |det L| / Π‖L_j‖ below this count as singular."""

    def __init__(
        self,
        gait: Gait,
        model: BipedModel | None = None,
        kp: Any = None,
        kd: Any = None,
        *,
        epsilon: float = 0.05,
        smooth: bool = True,
    ):
        super().__init__(gait, model, smooth)
        self._init_kwargs = {
            "gait": gait,
            "model": model,
            "kp": kp,
            "kd": kd,
            "epsilon": epsilon,
            "smooth": smooth,
        }
        if not epsilon > 0:
            raise InvalidInputError("epsilon", epsilon, "a positive time constant [s]")
        self.epsilon = float(epsilon)
        self.kp = diagonal_gain("kp", kp, 1.0 / self.epsilon**2)
        self.kd = diagonal_gain("kd", kd, 2.0 / self.epsilon)
        self._zero4 = np.zeros(4)
        self._B = np.vstack([np.zeros((1, 4)), np.eye(4)])

    def decoupling(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(L_g L_f y (4 × 4), L_f² y (4,)) at the state."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        return self._decoupling(q, dq)[:2]

    def _decoupling(self, q, dq, phase=None):
        dyn = self.dynamics
        theta, theta_dot = dyn.set_state(q, dq)
        if phase is not None:  # the phase its model measures, given (θ, θ̇)
            theta, theta_dot = phase
        s = (theta - self.theta_min) / self._span
        s_dot = theta_dot / self._span
        h, dh, d2h = self.manifold.evaluate(s)
        a0 = dyn.acceleration(self._zero4)  # extended accelerations at u = 0
        M, Jphi, _ = dyn.mass_matrix()
        A = np.linalg.solve(M, self._B)  # ∂q̈/∂u (5 × 4)
        hip_x = Jphi[0] @ A  # ∂ẍ_hip/∂u; θ̈ = ẍ_hip because the stance foot is pinned
        # ÿ = q̈_a − dh/ds s̈ − d²h/ds² ṡ², s̈ = θ̈/Δθ
        LgLf = A[1:] - np.outer(dh / self._span, hip_x)
        Lf2 = a0[3:] - dh * (a0[0] / self._span) - d2h * s_dot**2
        return LgLf, Lf2, h, dh, s_dot

    def torque_at_phase(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """u (4,) [N·m] at x = (q, dq) (10,) with the phase θ [m] and its rate θ̇ [m/s]."""
        q, dq = x[:5], x[5:]
        LgLf, Lf2, h, dh, s_dot = self._decoupling(q, dq, (theta, theta_dot))
        y = q[1:] - h
        dy = dq[1:] - dh * s_dot
        v = -self.kp * y - self.kd * dy - Lf2
        norms = np.prod(np.linalg.norm(LgLf, axis=0))
        ratio = abs(np.linalg.det(LgLf)) / norms if norms > 0 else 0.0
        if not ratio > self.min_hadamard:
            raise PedexoError(
                f"IOFL: decoupling matrix singular (|det|/Π‖col‖ = {ratio:.3g}) at q = "
                f"{np.round(q, 4).tolist()}"
            )
        return np.linalg.solve(LgLf, v)

    def describe(self) -> dict[str, Any]:
        """Name and gains, JSON-ready."""
        return {
            "name": self.name,
            "kp": self.kp.tolist(),
            "kd": self.kd.tolist(),
            "epsilon": self.epsilon,
            "smooth_manifold": self.manifold.smooth,
        }

    def __repr__(self) -> str:
        return f"IOFL(kp={self.kp.tolist()}, kd={self.kd.tolist()})"
