"""The hybrid model of the child + exoskeleton on Pinocchio: Section 4.2, equations (8)-(14).

Coordinates (angles in rad, Figure 4 of the paper: hip extension, knee flexion and forward
trunk pitch positive):

* extended, ``q_e = (x_hip, z_hip, torso_pitch, stance_hip, stance_knee, swing_hip,
  swing_knee)`` ∈ R⁷: the URDF under a sagittal planar root joint (x, z, pitch about +y);
* pinned, ``q = q_e[2:]`` ∈ R⁵: the stance foot pinned at the origin, so that the hip position
  follows from q by the stance leg's kinematics.

The pinned swing-phase model (10) is the extended model (11) restricted to the pinned
submanifold: with ``q_e = φ(q)`` and ``J_φ = ∂φ/∂q``, ``M = J_φᵀ M_e J_φ``,
``C = J_φᵀ (C_e J_φ + M_e J̇_φ)``, ``G = J_φᵀ G_e``, ``B = J_φᵀ B_e``. Every number comes from
Pinocchio (crba, Coriolis matrix, generalized gravity, frame Jacobians and their time
variation, impulse dynamics) on the model built from the URDF.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..conventions import (
    ACTUATED,
    COORDINATES,
    DEFAULT_GROUND_FRICTION,
    EXTENDED_COORDINATES,
    LEGS,
    leg_joints,
    other_leg,
)
from ..errors import InvalidInputError
from ..fitting import Child, FrameFit, build_urdf
from .impact import Impact
from .rocker import (
    contact_acceleration,
    contact_point_jacobian,
    foot_radius,
    inelastic_impact,
    sole_extent,
    sole_offset,
    sole_pitch_range,
)
from .rooted import StanceRootedModel
from .sagittal import sagittal_model

__all__ = ["BipedModel", "Impact"]  # Impact: pedexo.dynamics.impact


_XZ = slice(0, 3, 2)  # rows x and z of a 6-row Jacobian, components x and z of a 3-vector


class BipedModel:
    """Planar five-link biped from the fitted URDF, with Pinocchio doing the rigid-body work.

    Build with :meth:`from_urdf` or :meth:`from_child`. ``stance_leg`` names the physical leg
    that the pinned coordinates call "stance"; :meth:`relabel` (Δ_q) swaps the legs'
    coordinates at impact, so one model serves every step of a symmetric biped.
    """

    coordinate_names: tuple[str, ...] = COORDINATES
    extended_coordinate_names: tuple[str, ...] = EXTENDED_COORDINATES
    actuated_names: tuple[str, ...] = ACTUATED

    def __init__(
        self,
        model: pin.Model,
        *,
        stance_leg: str = "left",
        urdf: str | None = None,
        armature: float = 0.0,
    ):
        if stance_leg not in LEGS:
            raise InvalidInputError("stance_leg", stance_leg, "'left' or 'right'")
        if model.nq != 7 or model.nv != 7:
            raise InvalidInputError("model", f"nq={model.nq}, nv={model.nv}", "nq = nv = 7")
        swing_leg = other_leg(stance_leg)
        order = [0, 1, 2]  # the planar root comes first (sagittal_model)
        for name in leg_joints(stance_leg):
            if not model.existJointName(name):
                raise InvalidInputError("model", f"no joint {name!r}", "a pedexo URDF")
            order.append(model.joints[model.getJointId(name)].idx_v)
        self.armature = float(armature)
        self._base_model = model
        if self.armature:
            model = pin.Model(model)
            extra = np.array(model.armature, dtype=float)
            extra[order[3:]] += self.armature
            model.armature = extra
        self.model = model
        self.data = model.createData()
        self.urdf = urdf
        self.stance_leg = stance_leg
        self.swing_leg = swing_leg
        self.pin_index = np.array(order)
        """Pinocchio velocity index of each extended coordinate (7,)."""
        self._order = self.pin_index
        self._identity = bool(np.all(self._order == np.arange(7)))
        # Pinocchio columns of the pinned coordinates, and the index grid of a 7 × 7 matrix.
        self._qcols = slice(2, 7) if self._identity else self._order[2:]
        self._grid = np.ix_(self._order, self._order)
        self.stance_foot_frame = model.getFrameId(f"{stance_leg}_foot")
        """Pinocchio frame id of the stance foot's contact point."""
        self.swing_foot_frame = model.getFrameId(f"{swing_leg}_foot")
        """Pinocchio frame id of the swing foot's contact point."""
        self._stance_foot = self.stance_foot_frame
        self._swing_foot = self.swing_foot_frame
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self.B_e = np.vstack([np.zeros((3, 4)), np.eye(4)])
        self.B = self.B_e[2:]
        self.g = float(-model.gravity.linear[2])
        self.total_mass = float(sum(i.mass for i in model.inertias))
        self._pin = pin
        self._posv = lapack.dposv
        self._qz = np.zeros(7)
        self._zeros7 = np.zeros(7)
        self._relabel_index = np.array([0, 3, 4, 1, 2])
        self._Jphi_template = np.vstack([np.zeros((2, 5)), np.eye(5)])
        self.foot_radius = foot_radius(urdf)
        """R [m] of the rocker feet (0: point feet), see :func:`foot_radius`."""
        self.sole = sole_extent(urdf) if self.foot_radius else None
        """(x_heel, x_toe) [m] of a rocker's sole from the arc's centre (:func:`sole_extent`)."""
        self.sole_pitch_range = sole_pitch_range(self.sole, self.foot_radius)
        """Shank pitch range [rad] that keeps a rocker's contact on its sole (heel to toe)."""
        self.stance_pitch_gradient, self.swing_pitch_gradient = self._pitch_gradients()
        """∂φ/∂q (5,) of each shank's absolute pitch (constant on a planar chain)."""
        self._stance_offset = sole_offset(0.0, self.foot_radius, self.sole_pitch_range)
        self.rooted = None if self.foot_radius else StanceRootedModel(model, stance_leg)
        """The pinned model as a chain rooted at the stance foot (point feet; ``None`` for
        rocker feet): M, C, G and the forward dynamics in one Pinocchio call each."""

    # -- construction -------------------------------------------------------------------
    def __getstate__(self) -> dict[str, object]:
        """What a pickle keeps: the URDF (or the Pinocchio model), the stance leg and the
        armature; Pinocchio's data and the contact models are rebuilt on load."""
        return {
            "urdf": self.urdf,
            "stance_leg": self.stance_leg,
            "armature": self.armature,
            "model": self._base_model if self.urdf is None else None,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        urdf = state["urdf"]
        base = sagittal_model(urdf) if urdf is not None else state["model"]
        self.__init__(  # type: ignore[misc]
            base, stance_leg=state["stance_leg"], urdf=urdf, armature=state["armature"]
        )

    @classmethod
    def from_urdf(cls, urdf: str, *, stance_leg: str = "left") -> BipedModel:
        """The model of a pedexo URDF string under the sagittal planar root joint."""
        return cls(sagittal_model(urdf), stance_leg=stance_leg, urdf=urdf)

    @classmethod
    def from_child(
        cls,
        child: Child,
        fit: FrameFit | None = None,
        *,
        exo: bool = True,
        foot: str = "point",
        rocker_radius: float | None = None,
        rocker_offset: float | None = None,
    ) -> BipedModel:
        """Render the fitted URDF of ``child`` (see :func:`pedexo.build_urdf`) and load it."""
        urdf = build_urdf(
            child, fit, exo=exo, foot=foot, rocker_radius=rocker_radius, rocker_offset=rocker_offset
        )
        return cls.from_urdf(urdf)

    def with_armature(self, armature: float) -> BipedModel:
        """The same biped with ``armature`` [kg·m²] added to the inertia of each actuated joint
        (the reflected inertia of the drives); ``self`` when it already has that armature."""
        if float(armature) == self.armature:
            return self
        return BipedModel(
            self._base_model, stance_leg=self.stance_leg, urdf=self.urdf, armature=armature
        )

    def same_kinematics(self, other: BipedModel) -> bool:
        """True when ``other`` has the same geometry and stance leg, so that both give the same
        phase θ(q), foot positions and Jacobians (the same object, or the same URDF text; the
        armature does not matter)."""
        if other is self:
            return True
        return (
            self.urdf is not None
            and other.urdf == self.urdf
            and other.stance_leg == self.stance_leg
        )

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) position limits of the actuated joints (4,) each [rad], from the URDF."""
        index = self.pin_index[3:]
        return (
            np.array(self.model.lowerPositionLimit[index], dtype=float),
            np.array(self.model.upperPositionLimit[index], dtype=float),
        )

    def _pitch_gradients(self) -> tuple[np.ndarray, np.ndarray]:
        pin, model, data = self._pin, self.model, self.data
        pin.computeJointJacobians(model, data, np.zeros(7))
        out = []
        for frame in (self._stance_foot, self._swing_foot):
            J = pin.getFrameJacobian(model, data, frame, self._lwa)
            out.append(np.array(J[4, self._qcols], dtype=float))
        return out[0], out[1]

    # -- coordinate maps ----------------------------------------------------------------
    def _to_pin(self, x: np.ndarray) -> np.ndarray:
        if self._identity:
            return x
        out = np.empty(7)
        out[self._order] = x
        return out

    def _from_pin(self, x: np.ndarray) -> np.ndarray:
        return x if self._identity else x[self._order]

    def _from_pin_matrix(self, A: np.ndarray) -> np.ndarray:
        return A if self._identity else A[self._grid]

    @functools.cached_property
    def relabel_matrix(self) -> np.ndarray:
        """Δ_q (5 × 5): swaps stance and swing legs, keeps the torso pitch; Δ_q Δ_q = I."""
        D = np.zeros((5, 5))
        D[0, 0] = 1.0
        D[1, 3] = D[2, 4] = D[3, 1] = D[4, 2] = 1.0
        return D

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Apply Δ_q to pinned coordinates or velocities (..., 5)."""
        return np.asarray(x, dtype=float)[..., self._relabel_index]

    def _prepare(self, q: np.ndarray) -> np.ndarray:
        """Kinematics at the hip-origin configuration; returns J_φ (7 × 5).

        M_e, C_e, G_e and the foot Jacobians do not depend on the hip position, so Pinocchio
        runs at (0, 0, q); positions are shifted afterwards so that the stance foot is at 0
        (:meth:`_extended_q`).
        """
        pin, model, data = self._pin, self.model, self.data
        self._qz[self._qcols] = q
        pin.computeJointJacobians(model, data, self._qz)
        Jf = pin.getFrameJacobian(model, data, self._stance_foot, self._lwa)
        Jphi = self._Jphi_template.copy()
        Jphi[:2] = -Jf[_XZ, self._qcols]
        if self.foot_radius:
            self._add_stance_slope(Jphi, q)
        return Jphi

    def foot_offset(self, q: np.ndarray, pitch_gradient: np.ndarray):
        """(o, o', o'') of :func:`~pedexo.dynamics.rocker.sole_offset` for the foot whose
        shank pitch is ``pitch_gradient`` · q: where its arc's centre sits over the foot's
        ground origin, rolling on the sole or pivoting about its heel or toe."""
        phi = float(np.dot(pitch_gradient, q))
        return sole_offset(phi, self.foot_radius, self.sole_pitch_range)

    def _add_stance_slope(self, Jphi: np.ndarray, q: np.ndarray) -> None:
        """Jphi's hip rows += o'(φ) ∂φ/∂q of the stance foot (remembered for q_e, drift)."""
        self._stance_offset = offset = self.foot_offset(q, self.stance_pitch_gradient)
        k = self.stance_pitch_gradient
        Jphi[0] += offset[1][0] * k
        if offset[1][1]:
            Jphi[1] += offset[1][1] * k

    def _extended_q(self, q: np.ndarray) -> np.ndarray:
        """q_e (7,) of the prepared configuration q."""
        foot = self._pin.updateFramePlacement(self.model, self.data, self._stance_foot).translation
        qe = np.empty(7)
        o = self._stance_offset[0] if self.foot_radius else (0.0, 0.0)
        qe[0] = o[0] - foot[0]
        qe[1] = o[1] - foot[2]
        qe[2:] = q
        return qe

    def _mass_matrix_pin(self) -> np.ndarray:
        """M_e at the prepared configuration, our index order.

        Pinocchio's Python ``crba`` returns a symmetric copy (its binding fills the lower
        triangle), so no symmetrisation or copy is needed here.
        """
        return self._from_pin_matrix(self._pin.crba(self.model, self.data, self._qz))

    def extended(self, q: np.ndarray) -> np.ndarray:
        """q_e (7,) of pinned q (5,): the hip position puts the stance foot at the origin [m]."""
        q = np.asarray(q, dtype=float)
        self._prepare(q)
        return self._extended_q(q)

    def extended_state(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_e, dq_e) of the pinned state (q, dq)."""
        q = np.asarray(q, dtype=float)
        Jphi = self._prepare(q)
        return self._extended_q(q), Jphi @ np.asarray(dq, dtype=float)

    # -- extended model (11) ------------------------------------------------------------
    def M_e(self, qe: np.ndarray) -> np.ndarray:
        """Extended inertia matrix M_e(q_e) (7 × 7), symmetric [kg, kg·m, kg·m²]."""
        M = self._pin.crba(self.model, self.data, self._to_pin(np.asarray(qe, dtype=float)))
        return self._from_pin_matrix(M)

    def C_e(self, qe: np.ndarray, dqe: np.ndarray) -> np.ndarray:
        """Extended Coriolis matrix C_e(q_e, dq_e) (7 × 7) with Ṁ_e − 2 C_e skew-symmetric."""
        C = self._pin.computeCoriolisMatrix(
            self.model,
            self.data,
            self._to_pin(np.asarray(qe, float)),
            self._to_pin(np.asarray(dqe, float)),
        )
        return self._from_pin_matrix(C)

    def G_e(self, qe: np.ndarray) -> np.ndarray:
        """Extended gravity vector G_e(q_e) (7,) [N, N·m]."""
        g = self._pin.computeGeneralizedGravity(
            self.model, self.data, self._to_pin(np.asarray(qe, float))
        )
        return self._from_pin(g)

    # -- pinned swing-phase model (10) ---------------------------------------------------
    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix M(q) (5 × 5) of the pinned model [kg·m²]."""
        if self.rooted is not None:
            return self.rooted.M(np.asarray(q, dtype=float))
        Jphi = self._prepare(np.asarray(q, dtype=float))
        return Jphi.T @ self._mass_matrix_pin() @ Jphi

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis matrix C(q, dq) (5 × 5) of the pinned model; Ṁ − 2C is skew-symmetric."""
        if self.rooted is not None:
            return self.rooted.C(q, dq)
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        pin, model, data = self._pin, self.model, self.data
        self._qz[self._qcols] = q
        # J and J̇ of the stance foot in one pass: neither depends on the hip position or on
        # its rates (translations rotate nothing), so the joint rates alone are enough here.
        rates = np.zeros(7)
        rates[self._qcols] = dq
        pin.computeJointJacobiansTimeVariation(model, data, self._qz, rates)
        Jf = pin.getFrameJacobian(model, data, self._stance_foot, self._lwa)
        dJf = pin.getFrameJacobianTimeVariation(model, data, self._stance_foot, self._lwa)
        Jphi = self._Jphi_template.copy()
        Jphi[:2] = -Jf[_XZ, self._qcols]
        Jphi_dot = np.zeros((7, 5))
        Jphi_dot[:2] = -dJf[_XZ, self._qcols]
        if self.foot_radius:
            self._add_stance_slope(Jphi, q)
            k = self.stance_pitch_gradient
            curvature = self._stance_offset[2]
            Jphi_dot[:2] += np.outer(curvature, k) * float(k @ dq)
        dqe_pin = self._to_pin(Jphi @ dq)
        Ce = self._from_pin_matrix(pin.computeCoriolisMatrix(model, data, self._qz, dqe_pin))
        Me = self._mass_matrix_pin()
        return Jphi.T @ (Ce @ Jphi + Me @ Jphi_dot)

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity vector G(q) (5,) of the pinned model [N·m]."""
        if self.rooted is not None:
            return self.rooted.G(np.asarray(q, dtype=float))
        Jphi = self._prepare(np.asarray(q, dtype=float))
        g = self._pin.computeGeneralizedGravity(self.model, self.data, self._qz)
        return Jphi.T @ self._from_pin(g)

    def _swing_terms(self, q: np.ndarray, dq: np.ndarray):
        """(M, n = C dq + G, M_e, h_e, J_φ, J̇_φ dq) at the pinned state."""
        pin, model, data = self._pin, self.model, self.data
        Jphi = self._prepare(q)
        dqe = Jphi @ dq
        vp = self._to_pin(dqe)
        Me = self._mass_matrix_pin()
        he = self._from_pin(pin.nonLinearEffects(model, data, self._qz, vp))
        # Drift of the stance-foot constraint, J̇_φ dq = (-J̇_f dq_e, 0): the foot's classical
        # acceleration at zero joint acceleration.
        pin.forwardKinematics(model, data, self._qz, vp, self._zeros7)
        drift = pin.getFrameClassicalAcceleration(model, data, self._stance_foot, self._lwa).linear
        ad = np.zeros(7)
        ad[0], ad[1] = -drift[0], -drift[2]
        if self.foot_radius:  # d/dt (o'(φ) φ̇) = o'' φ̇² + o' φ̈: pivoting about an edge
            rate = float(self.stance_pitch_gradient @ dq)
            ax, az = contact_acceleration(drift, 0.0, rate, self._stance_offset)
            ad[0], ad[1] = -ax, -az
        M = Jphi.T @ Me @ Jphi
        n = Jphi.T @ (Me @ ad + he)
        return M, n, Me, he, Jphi, ad

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """ddq (5,) of the swing phase: M ddq + C dq + G = B u, with u (4,) [N·m]."""
        if self.rooted is not None:
            return self.rooted.forward_dynamics(
                np.asarray(q, dtype=float), np.asarray(dq, dtype=float), np.asarray(u, dtype=float)
            )
        M, n, *_ = self._swing_terms(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        n[1:] -= u
        return self._solve_spd(M, -n)

    def _solve_spd(self, M: np.ndarray, b: np.ndarray) -> np.ndarray:
        """M⁻¹ b for the symmetric positive definite M, by LAPACK's Cholesky solver (posv
        has a fraction of ``np.linalg.solve``'s call overhead on a 5 × 5 system)."""
        _, x, info = self._posv(M, b)
        if info != 0:
            raise np.linalg.LinAlgError(f"inertia matrix not positive definite (posv info {info})")
        return x

    def stance_force(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Ground reaction on the stance foot (F_x, F_z) [N] during the swing phase."""
        if self.rooted is not None:
            q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
            ddq = self.rooted.forward_dynamics(q, dq, np.asarray(u, dtype=float))
            return self.rooted.stance_force(q, dq, ddq)
        M, n, Me, he, Jphi, ad = self._swing_terms(
            np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        )
        n[1:] -= u
        ddqe = Jphi @ self._solve_spd(M, -n) + ad
        return Me[:2] @ ddqe + he[:2]

    def free_foot_acceleration(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The stance foot's acceleration (x, z) [m/s²] with its contact removed, under torques
        u (4,) [N·m]: Pinocchio's ABA on the extended model (foot free), then the foot's
        classical acceleration. a_z < 0: the foot presses on the ground; a_z > 0: it would lift
        off on its own, so the pinned (sticking) solution is not the only contact mode."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        pin_, model, data = self._pin, self.model, self.data
        Jphi = self._prepare(q)
        vp = self._to_pin(Jphi @ dq)
        tau = self._to_pin(self.B_e @ np.asarray(u, dtype=float))
        ddq = pin_.aba(model, data, self._qz, vp, tau)
        pin_.forwardKinematics(model, data, self._qz, vp, ddq)
        acc = pin_.getFrameClassicalAcceleration(model, data, self._stance_foot, self._lwa)
        if not self.foot_radius:
            return np.array([acc.linear[0], acc.linear[2]])
        rate = float(self.stance_pitch_gradient @ dq)
        return np.array(contact_acceleration(acc.linear, acc.angular[1], rate, self._stance_offset))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Generalized forces (5,) that produce ddq: M ddq + C dq + G (row 0 must be 0 = B u)."""
        M, n, *_ = self._swing_terms(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        return M @ np.asarray(ddq, dtype=float) + n

    # -- kinematics ---------------------------------------------------------------------
    def _frame_jacobian(self, frame: int) -> np.ndarray:
        """Linear x-z rows (2 × 7, our order) of a frame's Jacobian at the prepared state."""
        J = self._pin.getFrameJacobian(self.model, self.data, frame, self._lwa)[_XZ]
        return J if self._identity else J[:, self._order]

    def _stance_foot_position(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(stance foot's frame position (3,), q as floats) after the placements alone at the
        hip-origin configuration of q (no Jacobians)."""
        self._qz[self._qcols] = np.asarray(q, dtype=float)
        self._pin.forwardKinematics(self.model, self.data, self._qz)
        foot = self._pin.updateFramePlacement(self.model, self.data, self._stance_foot)
        return foot.translation, self._qz[self._qcols]

    def swing_foot(self, q: np.ndarray) -> np.ndarray:
        """Swing-foot position E(q) = (E_h, E_v) [m] relative to the stance foot."""
        foot, q = self._stance_foot_position(q)
        p = self._pin.updateFramePlacement(self.model, self.data, self._swing_foot).translation
        if not self.foot_radius:
            return np.array([p[0] - foot[0], p[2] - foot[2]])
        o_stance = self.foot_offset(q, self.stance_pitch_gradient)[0]
        o_swing = self.foot_offset(q, self.swing_pitch_gradient)[0]
        return np.array(
            [p[0] - foot[0] + o_stance[0] - o_swing[0], p[2] - foot[2] + o_stance[1] - o_swing[1]]
        )

    def swing_foot_jacobian(self, q: np.ndarray) -> np.ndarray:
        """∂E/∂q (2 × 5) of the pinned model."""
        Jphi = self._prepare(np.asarray(q, dtype=float))
        J = self._frame_jacobian(self._swing_foot) @ Jphi
        if self.foot_radius:
            slope = self.foot_offset(q, self.swing_pitch_gradient)[1]
            J -= np.outer(slope, self.swing_pitch_gradient)
        return J

    def swing_foot_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """dE/dt (2,) [m/s]."""
        return self.swing_foot_jacobian(q) @ np.asarray(dq, dtype=float)

    def hip(self, q: np.ndarray, dq: np.ndarray | None = None):
        """Hip position (x, z) [m]; with dq also its velocity (2,) [m/s]."""
        q = np.asarray(q, dtype=float)
        Jphi = self._prepare(q)
        hip = self._extended_q(q)[:2]
        if dq is None:
            return hip
        return hip, Jphi[:2] @ np.asarray(dq, dtype=float)

    def phase_variable(self, q: np.ndarray) -> float:
        """θ = c q_e: horizontal hip position relative to the stance foot [m] (Section 5);
        :meth:`extended`'s first entry, from the placements alone (no Jacobians)."""
        foot, q = self._stance_foot_position(q)
        if not self.foot_radius:
            return float(-foot[0])
        return float(self.foot_offset(q, self.stance_pitch_gradient)[0][0] - foot[0])

    def phase_gradient(self, q: np.ndarray) -> np.ndarray:
        """∂θ/∂q (5,) [m/rad]."""
        return self._prepare(np.asarray(q, dtype=float))[0]

    def center_of_mass(self, q: np.ndarray) -> np.ndarray:
        """Whole-body CoM (x, z) [m] relative to the stance foot."""
        qe = self.extended(q)
        com = self._pin.centerOfMass(self.model, self.data, self._to_pin(qe))
        return com[_XZ].copy()

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """Kinetic energy [J]."""
        qe, dqe = self.extended_state(q, dq)
        pin = self._pin
        return float(
            pin.computeKineticEnergy(self.model, self.data, self._to_pin(qe), self._to_pin(dqe))
        )

    def potential_energy(self, q: np.ndarray) -> float:
        """Potential energy m g z_CoM [J], zero at the stance-foot height."""
        qe = self.extended(q)
        return float(self._pin.computePotentialEnergy(self.model, self.data, self._to_pin(qe)))

    def energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """Total mechanical energy [J]."""
        return self.kinetic_energy(q, dq) + self.potential_energy(q)

    def angular_momentum(self, qe: np.ndarray, dqe: np.ndarray, point: np.ndarray) -> float:
        """Angular momentum about +y through ``point`` (x, z) in the world [kg·m²/s]."""
        qp, vp = self._to_pin(np.asarray(qe, float)), self._to_pin(np.asarray(dqe, float))
        h = self._pin.computeCentroidalMomentum(self.model, self.data, qp, vp)
        r = self.data.com[0][_XZ] - np.asarray(point, dtype=float)
        # About +y: L(point) = L(com) + (r × p)_y, and (r × p)_y = r_z p_x − r_x p_z.
        return float(h.angular[1] + r[1] * h.linear[0] - r[0] * h.linear[2])

    # -- impact (12) and switching surface (14) ------------------------------------------
    def switching_surface(self, q: np.ndarray) -> tuple[float, float]:
        """(E_v, E_h): S is E_v = 0 with E_h > 0 (equation (14))."""
        h, v = self.swing_foot(q)
        return float(v), float(h)

    def impact(
        self, q: np.ndarray, dq: np.ndarray, *, friction: float = DEFAULT_GROUND_FRICTION
    ) -> Impact:
        """The impact map: swing foot lands, velocities jump, legs are relabelled.

        Solves equation (12), a perfectly inelastic contact at the landing foot, then applies
        Δ_q: point feet with Pinocchio's impulse dynamics on the chain rooted at the stance
        foot (:meth:`StanceRootedModel.impact`), rocker feet with the KKT system of
        the arc's material contact point (:mod:`pedexo.dynamics.rocker`). ``friction`` is μ of
        the validity test.
        """
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        if self.rooted is not None:
            return self._impact_result(q, *self.rooted.impact(q, dq), friction)
        # rocker feet: the KKT system of the arc's material contact point
        Jphi = self._prepare(q)
        J_landing = self.contact_point_jacobian(self._swing_foot, self.swing_pitch_gradient)
        dqe_plus, impulse = inelastic_impact(self._mass_matrix_pin(), J_landing, Jphi @ dq)
        J_trailing = self.contact_point_jacobian(self._stance_foot, self.stance_pitch_gradient)
        return self._impact_result(q, dqe_plus, impulse, J_trailing @ dqe_plus, friction)

    def reset_map(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The hybrid model's reset map Δ: the post-impact state (q⁺, q̇⁺) (5,) each,
        relabelled, of the pre-impact state (q, q̇): what :meth:`impact` gives as ``q`` and
        ``dq``, without the impulse, the trailing foot and the checks (for a user's own
        hybrid simulator; the checks are then the user's)."""
        if self.rooted is None:
            result = self.impact(q, dq)
            return result.q, result.dq
        q = np.asarray(q, dtype=float)  # dq as it is: np.dot writes T q̇ into a buffer
        return q[self._relabel_index], self._reset_rates.dot(self.rooted.post_impact_rates(q, dq))

    @functools.cached_property
    def _reset_rates(self) -> np.ndarray:
        """Δ_q T⁻¹ on the free chain's rates (5 × 7): the relabelled pinned rates."""
        assert self.rooted is not None
        out = np.zeros((5, 7))
        out[:, 2:] = self.relabel_matrix @ self.rooted.T_inv
        return out

    def _impact_result(
        self,
        q: np.ndarray,
        dqe_plus: np.ndarray,
        impulse: np.ndarray,
        trailing: np.ndarray,
        friction: float,
    ) -> Impact:
        """The :class:`Impact` of a landing (post-impact extended velocities ``dqe_plus``):
        relabels the state and checks the conditions."""
        index = self._relabel_index
        tangential, normal = impulse.tolist()
        return Impact(
            q=q[index],
            dq=dqe_plus[2:][index],
            impulse=impulse,
            dq_extended=dqe_plus,
            trailing_foot_velocity=trailing,
            normal_ok=normal > 0,
            friction_ok=abs(tangential) <= friction * normal,
            liftoff_ok=trailing.item(1) > 0,
        )

    def contact_point_jacobian(self, frame: int, pitch_gradient: np.ndarray) -> np.ndarray:
        """∂(material contact point of a rocker foot)/∂q_e (2 × 7) at the prepared state
        (:func:`pedexo.dynamics.rocker.contact_point_jacobian`)."""
        slope = self.foot_offset(self._qz[self._qcols], pitch_gradient)[1]
        return contact_point_jacobian(self._frame_jacobian(frame), slope, pitch_gradient)
