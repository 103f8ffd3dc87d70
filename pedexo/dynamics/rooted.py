"""The pinned swing-phase model (10) as one fixed-base Pinocchio model rooted at the stance foot.

The extended model (11) hangs the biped from a planar root joint at the hip; pinning the stance
foot then needs the projection J_φ of :class:`~pedexo.dynamics.BipedModel` (a frame Jacobian and
matrix products around every Pinocchio call). Re-rooting the same kinematic tree at the stance
foot gives a 5-DoF fixed-base chain::

    stance foot (world origin) ─ankle θ1─ stance shank ─knee θ2─ stance thigh ─hip θ3─ torso
        ─swing hip θ4─ swing thigh ─swing knee θ5─ swing shank

whose coordinates are a constant linear map of the pinned ones, θ = T q, with θ1 the stance
shank's absolute pitch (torso pitch + hip + knee), θ2 = −knee, θ3 = −hip (the two stance joints
turned round), θ4, θ5 the swing hip and knee. So M(q) = Tᵀ M_r(θ) T, C(q, q̇) = Tᵀ C_r(θ, θ̇) T,
G(q) = Tᵀ G_r(θ) and the forward dynamics is one ABA call: q̈ = T⁻¹ ABA(θ, θ̇, T⁻ᵀ B u). The
ground force on the stance foot is the rate of the total linear momentum less gravity,
F = m (a_com − g).

Every body keeps its frame and its inertia from the URDF; only the tree's direction changes, so
this model is an independent second implementation of the pinned dynamics (tested against the
projection). Point feet only: a rocker foot rolls, which is not a fixed joint.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..conventions import leg_joints, other_leg
from ..errors import InvalidInputError

__all__ = ["StanceRootedModel"]

_T = np.array(
    [
        [1.0, 1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ]
)
"""θ = T q: rooted-chain coordinates of the pinned coordinates (torso pitch, stance hip, stance
knee, swing hip, swing knee)."""


def _require_planar(placement: Any, what: str) -> None:
    if not np.allclose(placement.rotation, np.eye(3), atol=1e-12):
        raise InvalidInputError(what, "a rotated frame", "frames aligned with the torso's")


class StanceRootedModel:
    """The pinned model of a biped as a Pinocchio chain rooted at its stance foot.

    Args:
        model: the extended Pinocchio model of :func:`~pedexo.dynamics.biped.sagittal_model`
            (planar root at the hip; joints ``{leg}_hip``, ``{leg}_knee``, frames
            ``{leg}_foot``; armature on the actuated joints is carried over).
        stance_leg: ``"left"`` or ``"right"``.

    Attributes:
        model, data: the rooted Pinocchio model (nq = nv = 5) and its data.
        T: θ = T q (5 × 5); ``T_inv`` its inverse.
        total_mass: [kg].
        swing_foot_frame: frame id of the swing foot in :attr:`model`.
    """

    def __init__(self, model: Any, stance_leg: str) -> None:
        swing_leg = other_leg(stance_leg)
        hip_s, knee_s, hip_w, knee_w = (model.getJointId(n) for n in leg_joints(stance_leg))
        torso = model.parents[hip_s]
        foot_s = model.frames[model.getFrameId(f"{stance_leg}_foot")]
        foot_w = model.frames[model.getFrameId(f"{swing_leg}_foot")]
        P_hs, P_ks = model.jointPlacements[hip_s], model.jointPlacements[knee_s]
        P_hw, P_kw = model.jointPlacements[hip_w], model.jointPlacements[knee_w]
        for name, placement in (
            ("stance hip", P_hs),
            ("stance knee", P_ks),
            ("swing hip", P_hw),
            ("swing knee", P_kw),
            ("stance foot", foot_s.placement),
            ("swing foot", foot_w.placement),
        ):
            _require_planar(placement, name)
        rooted = pin.Model()
        rooted.name = f"{model.name}_rooted_at_{stance_leg}_foot"
        rooted.gravity = model.gravity
        inertia = model.inertias
        chain = (
            # name, parent, placement in the parent joint's frame, inertia in the joint's frame
            (
                "stance_ankle",
                0,
                pin.SE3.Identity(),
                foot_s.placement.inverse().act(inertia[knee_s]),
            ),
            ("stance_knee", 1, foot_s.placement.inverse(), P_ks.inverse().act(inertia[hip_s])),
            ("stance_hip", 2, P_ks.inverse(), P_hs.inverse().act(inertia[torso])),
            ("swing_hip", 3, P_hs.inverse() * P_hw, inertia[hip_w]),
            ("swing_knee", 4, P_kw, inertia[knee_w]),
        )
        for name, parent, placement, body in chain:
            joint = rooted.addJoint(parent, pin.JointModelRY(), placement, name)
            rooted.appendBodyToJoint(joint, body, pin.SE3.Identity())
        self.swing_foot_frame = rooted.addFrame(
            pin.Frame("swing_foot", 5, foot_w.placement, pin.FrameType.OP_FRAME)
        )
        armature = np.array(model.armature, dtype=float)
        rooted.armature = np.array(
            [0.0, *(armature[model.joints[j].idx_v] for j in (knee_s, hip_s, hip_w, knee_w))]
        )
        self.model = rooted
        self.data = rooted.createData()
        self.T = _T
        self.T_inv = np.linalg.inv(_T)
        self.total_mass = float(sum(i.mass for i in rooted.inertias))
        self._gravity = np.array(rooted.gravity.linear, dtype=float)
        self._B_theta = np.ascontiguousarray(self.T_inv.T[:, 1:])
        """T⁻ᵀ B (5 × 4): the actuator torques as generalized forces of θ."""

    def M(self, q: np.ndarray) -> np.ndarray:
        """M(q) (5 × 5) of the pinned model [kg·m²]: Tᵀ M_r(Tq) T (CRBA)."""
        Mr = pin.crba(self.model, self.data, _T @ q)
        return _T.T @ Mr @ _T

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) (5 × 5) of the pinned model; Ṁ − 2C is skew-symmetric."""
        Cr = pin.computeCoriolisMatrix(self.model, self.data, _T @ q, _T @ dq)
        return _T.T @ Cr @ _T

    def G(self, q: np.ndarray) -> np.ndarray:
        """G(q) (5,) of the pinned model [N·m]."""
        return _T.T @ pin.computeGeneralizedGravity(self.model, self.data, _T @ q)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """q̈ (5,) [rad/s²] under actuator torques u (4,) [N·m] (hips and knees, B of (10)): one
        ABA call on the rooted chain."""
        ddth = pin.aba(self.model, self.data, _T @ q, _T @ dq, self._B_theta @ u)
        return self.T_inv @ ddth

    def stance_force(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Ground force on the stance foot (F_x, F_z) [N] of the motion (q, q̇, q̈):
        m (a_com − g), the rate of the total linear momentum less gravity."""
        pin.centerOfMass(self.model, self.data, _T @ q, _T @ dq, _T @ ddq)
        a = self.data.acom[0] - self._gravity
        return self.total_mass * np.array([a[0], a[2]])
