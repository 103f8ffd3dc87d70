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

Two more Pinocchio models share the chain, each so that one Pinocchio call gives a result:

* the *pinned chain*, whose configuration is q itself: torso pitch and stance hip are two
  massless joints at the stance foot, and the chain's stance knee and hip mimic them (scaling
  −1, ``pin.transformJointIntoMimic``), so that CRBA returns M(q) and the gravity call G(q)
  with no coordinate change. Pinocchio 4.1.0 supports mimic joints in CRBA (in its WORLD
  convention only: the default LOCAL one is right on a fresh data only), RNEA and gravity,
  not in ABA, and its Coriolis matrix of a mimic chain is wrong (C q̇ differs from RNEA's):
  C and the forward dynamics stay on the rooted chain;
* the *free chain*, the rooted chain under a planar translation (x, z) of the stance foot: the
  extended model of the impact (12) rooted at the stance foot. Its pre-impact velocity is
  (0, 0, T q̇), so the impact is one ``pin.impulseDynamics`` call with no Jacobian, and the
  trailing foot's post-impact velocity is the root's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..conventions import leg_joints, other_leg
from ..errors import InvalidInputError
from .contacts import point_contacts

__all__ = ["StanceRootedModel"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_WORLD = pin.Convention.WORLD
_coriolis = pin.computeCoriolisMatrix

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

_T_INV = np.linalg.inv(_T)

_CONGRUENCE = np.einsum("ji,kl->iljk", _T, _T).reshape(25, 25)
"""Tᵀ A T of a 5 × 5 matrix A as one product on A's 25 entries (row-major)."""

Chain = tuple[tuple[str, int, Any, Any], ...]
"""(name, parent index in the chain (0 the chain's root), placement in the parent joint's
frame, inertia in the joint's frame) of each RY joint of the rooted chain."""


def _require_planar(placement: Any, what: str) -> None:
    if not np.allclose(placement.rotation, np.eye(3), atol=1e-12):
        raise InvalidInputError(what, "a rotated frame", "frames aligned with the torso's")


def _empty_model(name: str, gravity: Any) -> pin.Model:
    model = pin.Model()
    model.name = name
    model.gravity = gravity
    return model


def _add_joint(model: pin.Model, parent: int, joint: Any, placement: Any, name: str, body: Any):
    joint_id = model.addJoint(parent, joint, placement, name)
    model.appendBodyToJoint(joint_id, body, pin.SE3.Identity())
    return joint_id


def _add_chain(model: pin.Model, root: int, chain: Chain) -> list[int]:
    """Append ``chain`` below joint ``root``; returns the joint ids, ``[root, *chain's]``."""
    ids = [root]
    for name, parent, placement, body in chain:
        ids.append(_add_joint(model, ids[parent], pin.JointModelRY(), placement, name, body))
    return ids


def _pinned_chain(chain: Chain, name: str, gravity: Any, armature: np.ndarray) -> pin.Model:
    """The rooted chain with q as its configuration (see the module): massless joints for the
    torso pitch and the stance hip at the foot, the shank's joint carrying the stance knee, and
    the chain's stance knee and hip mimicking the knee and the hip (θ2 = −q2, θ3 = −q1)."""
    model = _empty_model(f"{name}_pinned", gravity)
    massless, origin = pin.Inertia.Zero(), pin.SE3.Identity()
    pitch = _add_joint(model, 0, pin.JointModelRY(), origin, "torso_pitch", massless)
    hip = _add_joint(model, pitch, pin.JointModelRY(), origin, "stance_hip_angle", massless)
    ids = _add_chain(model, hip, chain)
    model = pin.transformJointIntoMimic(model, ids[1], ids[2], -1.0, 0.0)
    model = pin.transformJointIntoMimic(model, hip, ids[3], -1.0, 0.0)
    model.armature = armature[[0, 2, 1, 3, 4]]  # θ order → q order (θ2 = −q2, θ3 = −q1)
    return model


class StanceRootedModel:
    """The pinned model of a biped as a Pinocchio chain rooted at its stance foot.

    Args:
        model: the extended Pinocchio model of :func:`~pedexo.dynamics.biped.sagittal_model`
            (planar root at the hip; joints ``{leg}_hip``, ``{leg}_knee``, frames
            ``{leg}_foot``; armature on the actuated joints is carried over).
        stance_leg: ``"left"`` or ``"right"``.

    Attributes:
        model, data: the rooted Pinocchio model (nq = nv = 5) and its data.
        pinned_model: the same chain with q as its configuration (mimic joints, see the module).
        free_model: the rooted chain under the stance foot's planar translation (nq = nv = 7:
            foot x, foot z, θ), the extended model of the impact.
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
        inertia = model.inertias
        chain: Chain = (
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
        name = f"{model.name}_rooted_at_{stance_leg}_foot"
        armature = np.array(model.armature, dtype=float)
        armature = np.array(
            [0.0, *(armature[model.joints[j].idx_v] for j in (knee_s, hip_s, hip_w, knee_w))]
        )
        rooted = _empty_model(name, model.gravity)
        ids = _add_chain(rooted, 0, chain)
        self.swing_foot_frame = rooted.addFrame(
            pin.Frame("swing_foot", ids[5], foot_w.placement, pin.FrameType.OP_FRAME)
        )
        rooted.armature = armature
        self.model = rooted
        self.data = rooted.createData()
        self.pinned_model = _pinned_chain(chain, name, model.gravity, armature)
        self.pinned_data = self.pinned_model.createData()
        self._free_setup(chain, name, model.gravity, armature, foot_w.placement, P_hs.inverse())
        self.T = _T
        self.T_inv = _T_INV
        self.total_mass = float(sum(i.mass for i in rooted.inertias))
        self._gravity = np.array(rooted.gravity.linear, dtype=float)
        self._B_theta = np.ascontiguousarray(_T_INV.T[:, 1:])
        """T⁻ᵀ B (5 × 4): the actuator torques as generalized forces of θ."""

    def _free_setup(
        self, chain: Chain, name: str, gravity: Any, armature: np.ndarray, foot: Any, root: Any
    ) -> None:
        free = _empty_model(f"{name}_free", gravity)
        massless, origin = pin.Inertia.Zero(), pin.SE3.Identity()
        x = _add_joint(free, 0, pin.JointModelPX(), origin, "stance_foot_x", massless)
        z = _add_joint(free, x, pin.JointModelPZ(), origin, "stance_foot_z", massless)
        ids = _add_chain(free, z, chain)
        landing = free.addFrame(pin.Frame("swing_foot", ids[5], foot, pin.FrameType.OP_FRAME))
        self._root_frame = free.addFrame(pin.Frame("root", ids[3], root, pin.FrameType.OP_FRAME))
        free.armature = np.concatenate([np.zeros(2), armature])
        self.free_model = free
        self.free_data = free.createData()
        self._landing, self._landing_data = point_contacts(free, self.free_data, [landing])
        self._prox = pin.ProximalSettings(1e-12, 1e-12, 1)
        self._qf, self._vf = np.zeros(7), np.zeros(7)
        self._qf_theta, self._vf_theta = self._qf[2:], self._vf[2:]  # views: θ, θ̇ of the chain
        self._post_impact = np.zeros((9, 7))
        """Rows: the root's (hip's) velocity (its Jacobian, set per call), q̇ = T⁻¹ θ̇, the
        stance foot's velocity, as linear maps of the free chain's velocity (x, z, θ̇)."""
        self._post_impact[2:7, 2:] = _T_INV
        self._post_impact[7:9, 0:2] = np.eye(2)

    def M(self, q: np.ndarray) -> np.ndarray:
        """M(q) (5 × 5) of the pinned model [kg·m²]: CRBA on the pinned chain, Tᵀ M_r(Tq) T."""
        # WORLD: in Pinocchio 4.1.0 the default (LOCAL) CRBA of a model with mimic joints is
        # right on a fresh data only; from the second call on it is off by up to ~4 kg·m².
        return pin.crba(self.pinned_model, self.pinned_data, q, _WORLD)

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) (5 × 5) of the pinned model, Tᵀ C_r(Tq, Tq̇) T; Ṁ − 2C is skew-symmetric."""
        Cr = _coriolis(self.model, self.data, _T.dot(q), _T.dot(dq))
        return _CONGRUENCE.dot(Cr.ravel()).reshape(5, 5)

    def G(self, q: np.ndarray) -> np.ndarray:
        """G(q) (5,) of the pinned model [N·m]: the pinned chain's gravity, Tᵀ G_r(Tq)."""
        return pin.computeGeneralizedGravity(self.pinned_model, self.pinned_data, q)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """q̈ (5,) [rad/s²] under actuator torques u (4,) [N·m] (hips and knees, B of (10)): one
        ABA call on the rooted chain."""
        ddth = pin.aba(self.model, self.data, _T.dot(q), _T.dot(dq), self._B_theta.dot(u))
        return _T_INV.dot(ddth)

    def stance_force(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Ground force on the stance foot (F_x, F_z) [N] of the motion (q, q̇, q̈):
        m (a_com − g), the rate of the total linear momentum less gravity."""
        pin.centerOfMass(self.model, self.data, _T @ q, _T @ dq, _T @ ddq)
        a = self.data.acom[0] - self._gravity
        return self.total_mass * np.array([a[0], a[2]])

    def post_impact_rates(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The post-impact rates (7,) of the free chain (stance foot x, z [m/s], then θ̇
        [rad/s]) of the landing (12): the impulse-dynamics call alone (a view of the data)."""
        np.dot(_T, q, out=self._qf_theta)
        np.dot(_T, dq, out=self._vf_theta)
        return pin.impulseDynamics(
            self.free_model,
            self.free_data,
            self._qf,
            self._vf,
            self._landing,
            self._landing_data,
            0.0,
            self._prox,
        )

    def impact(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The perfectly inelastic landing of the swing foot (12), before relabelling: one
        impulse-dynamics call on the free chain.

        Returns:
            (q̇_e⁺ (7,): the post-impact extended velocities in the pre-impact labels (hip x,
            z [m/s], then q̇ [rad/s]); the landing foot's impulse (F^T, F^N) [N·s]; the
            trailing (former stance) foot's velocity (2,) [m/s]), in world x and z.
        """
        v = self.post_impact_rates(q, dq)
        # impulseDynamics leaves the joint Jacobians of the configuration in the data
        J = pin.getFrameJacobian(self.free_model, self.free_data, self._root_frame, _LWA)
        post = self._post_impact
        post[0:2] = J[0:3:2]
        y = post.dot(v)  # one product, so that each result owns its numbers
        return y[:7], self.free_data.impulse_c[0:3:2].copy(), y[7:]
