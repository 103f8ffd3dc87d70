"""The pinned swing-phase dynamics (10) evaluated straight by Pinocchio, for inner loops.

:class:`PinnedDynamics` is the one fast evaluator of the swing phase that the simulator, the
controllers and the stability analysis share. It works on a :class:`~pedexo.BipedModel`'s
Pinocchio model (with its armature, if any) and solves the stance foot as a bilateral point
contact with :func:`pinocchio.constraintDynamics`, which returns the extended accelerations
(hip x, hip z, pitch, joints) and the contact force together. The hip position does not enter
the dynamics, so Pinocchio runs with the hip at the origin.

Usage: :meth:`~PinnedDynamics.set_state` first (it returns the phase θ and its rate), then
:meth:`~PinnedDynamics.acceleration` any number of times, :meth:`~PinnedDynamics.contact_force`
and :meth:`~PinnedDynamics.swing_foot`. :meth:`~PinnedDynamics.make_rhs` binds the whole
sequence into one closure, the integrator's right-hand side.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .biped import BipedModel
from .contacts import point_contacts
from .rocker import contact_acceleration, sole_offset

__all__ = ["PhaseTorque", "PinnedDynamics"]

PhaseTorque = Callable[[np.ndarray, float, float], np.ndarray]
"""``torque(x, θ, θ̇) -> τ (4,)`` [N·m]: joint torques at the state x = (q, dq) (10,) with
the phase θ [m] and its rate θ̇ [m/s] already computed."""


class PinnedDynamics:
    """Swing-phase dynamics of one :class:`~pedexo.BipedModel` from Pinocchio (see the module).

    Attributes:
        biped: the model (its armature is part of the dynamics).
        leg_length: hip height with straight legs and upright trunk [m].
        hip_height: hip height of the prepared state [m].
        state: the state x (10,) the Pinocchio data were last prepared for by the right-hand
            side of :meth:`make_rhs` (``None`` once anything else used the data).
        phase_rate: θ̇ of that state [m/s].
    """

    def __init__(self, biped: BipedModel):
        self.biped = biped
        pm = biped.model
        self.pin_model = pm
        self.data = pm.createData()
        self._idx = biped.pin_index
        self._identity = bool(np.all(self._idx == np.arange(7)))
        self._qidx = self._idx[2:]
        self._aidx = self._idx[3:]
        self._stance = biped.stance_foot_frame
        self._swing = biped.swing_foot_frame
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._contacts, self._contact_datas = point_contacts(pm, self.data, [self._stance])
        self._contact_data = self._contact_datas[0]
        # The planar model makes the 3D contact rank 2: a tiny proximal term regularizes the
        # lateral row (its force is zero); two iterations reach machine precision.
        self._prox = pin.ProximalSettings(1e-14, 1e-12, 2)
        self._oMf = self.data.oMf
        self._qz = np.zeros(7)
        self._v = np.zeros(7)
        self._tau = np.zeros(7)
        self._J = np.zeros((2, 5))
        self._Jphi = np.vstack([np.zeros((2, 5)), np.eye(5)])
        self._ix, self._iz = int(self._idx[0]), int(self._idx[1])
        # rocker feet (pedexo.dynamics.biped.foot_radius): the foot frame is the arc's centre C,
        # at O + o(φ) over the foot's ground origin, φ = k·q the stance shank's absolute pitch:
        # (R φ, R) while it rolls, the heel or toe held beyond (pedexo.dynamics.rocker)
        self.R = float(biped.foot_radius)
        self._sole = biped.sole_pitch_range
        self._offset = sole_offset(0.0, self.R, self._sole)
        self._rate = 0.0
        self._k = np.asarray(biped.stance_pitch_gradient, dtype=float)
        self._k_sw = np.asarray(biped.swing_pitch_gradient, dtype=float)
        self._force = np.zeros(2)
        self.state: np.ndarray | None = None
        self.phase_rate = 0.0
        self.hip_height = 0.0
        self.set_state(np.zeros(5), np.zeros(5))
        self.leg_length = self.hip_height

    def __getstate__(self) -> dict[str, object]:
        """A pickle keeps the model only; the Pinocchio data are rebuilt on load."""
        return {"biped": self.biped}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__init__(state["biped"])  # type: ignore[misc]

    # -- one state at a time ---------------------------------------------------------------
    def set_state(self, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
        """Prepare the state; returns (θ, θ̇): hip x relative to the stance foot and its rate."""
        qz, v = self._qz, self._v
        self.state = None
        if self._identity:
            qz[2:] = q
            v[2:] = dq
            J = pin.computeFrameJacobian(self.pin_model, self.data, qz, self._stance, self._lwa)
            Jq = J[0:3:2, 2:]
        else:
            qz[self._qidx] = q
            v[self._qidx] = dq
            J = pin.computeFrameJacobian(self.pin_model, self.data, qz, self._stance, self._lwa)
            Jq = J[0:3:2][:, self._qidx]
        self._J = Jq
        vh = Jq @ dq
        foot = self._oMf[self._stance].translation
        if self.R:
            self._rate = rate = float(self._k @ dq)
            self._offset = (o, slope, _) = sole_offset(float(self._k @ q), self.R, self._sole)
            v[self._ix] = slope[0] * rate - vh[0]
            v[self._iz] = slope[1] * rate - vh[1]
            self.hip_height = o[1] - foot[2]
            return o[0] - foot[0], slope[0] * rate - vh[0]
        v[self._ix] = -vh[0]
        v[self._iz] = -vh[1]
        self.hip_height = -foot[2]
        return -foot[0], -vh[0]

    @property
    def stance_jacobian(self) -> np.ndarray:
        """∂(stance foot − hip)/∂q (2 × 5) of the prepared state [m/rad]."""
        return self._J

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Extended accelerations (7,) under actuated torques ``tau`` (4,) [N·m].

        Order (x_hip, z_hip, pitch, stance hip, stance knee, swing hip, swing knee); the pinned
        accelerations are ``[2:]``. The stance-foot force is then :meth:`contact_force`.
        """
        t = self._tau
        if self._identity:
            t[3:] = tau
        else:
            t[self._aidx] = tau
        if self.R:
            return self._rolling_acceleration()
        a = pin.constraintDynamics(
            self.pin_model,
            self.data,
            self._qz,
            self._v,
            t,
            self._contacts,
            self._contact_datas,
            self._prox,
        )
        return a if self._identity else a[self._idx]

    def _rolling_acceleration(self) -> np.ndarray:
        """Extended accelerations of rocker feet: KKT with the contact constraint
        d²/dt² (C − o(φ)) = 0 on M_e q̈_e + h_e = B_e u + J_cᵀ F, J_c = J_C − o'(φ) ∂φ/∂q_e
        (rolling: (C̈_x − R φ̈, C̈_z) = 0), its drift J̇_C q̇_e − o''(φ) φ̇²."""
        pm, data, idx = self.pin_model, self.data, self._idx
        Me = pin.crba(pm, data, self._qz)
        h = pin.nonLinearEffects(pm, data, self._qz, self._v)
        J = pin.computeFrameJacobian(pm, data, self._qz, self._stance, self._lwa)
        slope = self._offset[1]
        Jc = J[0:3:2].copy()
        Jc[0] -= slope[0] * J[4]
        Jc[1] -= slope[1] * J[4]
        pin.forwardKinematics(pm, data, self._qz, self._v, np.zeros(7))
        drift = pin.getFrameClassicalAcceleration(pm, data, self._stance, self._lwa).linear
        ax, az = contact_acceleration(drift, 0.0, self._rate, self._offset)
        K = np.zeros((9, 9))
        K[:7, :7] = Me
        K[:7, 7:] = -Jc.T
        K[7:, :7] = Jc
        rhs = np.concatenate([self._tau - h, [-ax, -az]])
        sol = np.linalg.solve(K, rhs)
        self._force = sol[7:]
        a = sol[:7]
        return a if self._identity else a[idx]

    def contact_force(self) -> tuple[float, float]:
        """Stance-foot ground force (F_x, F_z) [N] of the last :meth:`acceleration`."""
        if self.R:
            return float(self._force[0]), float(self._force[1])
        f = self._contact_data.contact_force.linear
        return float(f[0]), float(f[2])

    def free_foot_acceleration(self) -> tuple[float, float]:
        """(a_x, a_z) [m/s²] of the stance foot with its contact removed, at the prepared state
        under the torques of the last :meth:`acceleration`.

        The extended model's forward dynamics without the contact, q̈_e = M_e⁻¹ (B_e u − h_e)
        (Pinocchio's ABA), and the foot's classical acceleration J q̈_e + J̇ q̇_e. When a_z > 0
        the foot would accelerate away from the ground on its own: the pinned solution is then
        not the only consistent contact mode (lift-off is one too), and a compliant foot lifts.
        """
        pm, data = self.pin_model, self.data
        ddq = pin.aba(pm, data, self._qz, self._v, self._tau)
        pin.forwardKinematics(pm, data, self._qz, self._v, ddq)
        acc = pin.getFrameClassicalAcceleration(pm, data, self._stance, self._lwa)
        if not self.R:
            return float(acc.linear[0]), float(acc.linear[2])
        return contact_acceleration(acc.linear, float(acc.angular[1]), self._rate, self._offset)

    def swing_foot(self) -> tuple[float, float]:
        """(E_h, E_v) of the prepared state [m]: swing foot relative to the stance foot."""
        pm, data = self.pin_model, self.data
        pin.forwardKinematics(pm, data, self._qz)
        pin.updateFramePlacement(pm, data, self._swing)
        pin.updateFramePlacement(pm, data, self._stance)
        sw = self._oMf[self._swing].translation
        st = self._oMf[self._stance].translation
        if not self.R:
            return float(sw[0] - st[0]), float(sw[2] - st[2])
        q = self._qz[self._qidx]
        o_st = sole_offset(float(self._k @ q), self.R, self._sole)[0]
        o_sw = sole_offset(float(self._k_sw @ q), self.R, self._sole)[0]
        return float(sw[0] - st[0] + o_st[0] - o_sw[0]), float(sw[2] - st[2] + o_st[1] - o_sw[1])

    def mass_matrix(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M (5 × 5) of the pinned model, J_φ (7 × 5), M_e (7 × 7)) at the prepared state
        (armature included); J_φ = ∂q_e/∂q with the stance foot pinned."""
        Me = pin.crba(self.pin_model, self.data, self._qz)  # symmetric from Python
        if not self._identity:
            Me = Me[np.ix_(self._idx, self._idx)]
        Jphi = self._Jphi
        Jphi[:2] = -self._J
        if self.R:
            slope = self._offset[1]
            Jphi[0] += slope[0] * self._k
            Jphi[1] += slope[1] * self._k
        return Jphi.T @ Me @ Jphi, Jphi.copy(), Me.copy()

    # -- many states -------------------------------------------------------------------------
    def phases(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(θ (n,), θ̇ (n,)) of the states X (n, 10)."""
        n = len(X)
        theta, theta_dot = np.empty(n), np.empty(n)
        for k in range(n):
            theta[k], theta_dot[k] = self.set_state(X[k, :5], X[k, 5:])
        return theta, theta_dot

    def contact_states(self, X: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stance-foot forces (n, 2) [N] and free foot accelerations (n, 2) [m/s²] (see
        :meth:`free_foot_acceleration`) at the states X (n, 10) under torques tau (n, 4)."""
        F, A = np.empty((len(X), 2)), np.empty((len(X), 2))
        for k in range(len(X)):
            self.set_state(X[k, :5], X[k, 5:])
            self.acceleration(tau[k])
            F[k] = self.contact_force()
            A[k] = self.free_foot_acceleration()
        return F, A

    # -- the integrator's right-hand side ------------------------------------------------------
    def make_rhs(
        self, torque: PhaseTorque, *, remember: bool = False
    ) -> Callable[[float, np.ndarray], np.ndarray]:
        """``rhs(t, x) -> dx/dt`` (10,) of the swing phase under ``torque(x, θ, θ̇)``.

        With ``remember``, every call leaves :attr:`state` = x and :attr:`phase_rate` = θ̇, so
        that a caller can reuse the prepared data (contact force, swing foot) at that state
        (the integrator's first-same-as-last stage). Every Pinocchio object is bound locally:
        this is the simulator's inner loop.
        """
        if not self._identity or self.R:
            return self._generic_rhs(torque, remember)
        pm, data, stance, lwa = self.pin_model, self.data, self._stance, self._lwa
        cfj, cd, oMf = pin.computeFrameJacobian, pin.constraintDynamics, self._oMf
        qz, v, tau = self._qz, self._v, self._tau
        contacts, contact_datas, prox = self._contacts, self._contact_datas, self._prox
        qz_q, v_root, v_q, tau_a = qz[2:], v[:2], v[2:], tau[3:]
        negative, concatenate = np.negative, np.concatenate
        dyn = self

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            qz_q[:] = x[:5]
            dq = x[5:]
            J = cfj(pm, data, qz, stance, lwa)
            dyn._J = Jq = J[0:3:2, 2:]
            vh = Jq @ dq
            negative(vh, out=v_root)
            v_q[:] = dq
            foot = oMf[stance].translation
            dyn.hip_height = -foot[2]
            theta_dot = -vh[0]
            tau_a[:] = torque(x, -foot[0], theta_dot)
            a = cd(pm, data, qz, v, tau, contacts, contact_datas, prox)
            if remember:
                dyn.state = x
                dyn.phase_rate = theta_dot
            else:
                dyn.state = None
            return concatenate((dq, a[2:]))

        return rhs

    def _generic_rhs(self, torque: PhaseTorque, remember: bool):
        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            theta, theta_dot = self.set_state(x[:5], x[5:])
            a = self.acceleration(torque(x, theta, theta_dot))
            out = np.empty(10)
            out[:5] = x[5:]
            out[5:] = a[2:]
            if remember:
                self.state = x
                self.phase_rate = theta_dot
            return out

        return rhs
