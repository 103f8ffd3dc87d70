"""Derivatives of the closed loop's pieces: the swing phase's right-hand side and the impact map.

:class:`ClosedLoopJacobian` gives f(x) and A = ∂f/∂x (10 × 10) of a
:class:`~pedexo.simulation.closed_loop.ClosedLoop`'s swing phase (10) from Pinocchio's
derivatives of the constrained dynamics with the stance foot pinned
(``computeConstraintDynamicsDerivatives``), taken through the extended velocity
v_e = J_φ(q) q̇, plus the controller's derivative through the phase θ(q), θ̇(q, q̇) (the
controller's ``torque_derivatives_at_phase`` or ``jacobian``, else finite differences).
:class:`ImpactJacobian` gives DΔ of the impact map (12) with the relabelling from Pinocchio's
impulse-dynamics derivatives (``computeImpulseDynamicsDerivatives``). Point feet only (rocker
feet roll: another constraint). Used by :mod:`pedexo.simulation.sensitivity`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..dynamics import BipedModel, point_contacts
from ..errors import InvalidInputError, PedexoError, SolverError
from ..fitting import actuator_friction_slope
from .closed_loop import ClosedLoop
from .controllers import PhaseController

__all__ = [
    "ClosedLoopJacobian",
    "ImpactJacobian",
    "StanceKinematics",
    "controller_jacobian_fd",
    "phase_torque_derivatives_fd",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _require_point_feet(biped: BipedModel) -> None:
    if biped.foot_radius:
        raise InvalidInputError(
            "model",
            f"rocker feet (R = {biped.foot_radius:g} m)",
            "point feet for exact sensitivities",
        )


class StanceKinematics:
    """θ = hip x over the stance foot, θ̇, and J, J̇ of (stance foot − hip) of one model."""

    def __init__(self, biped: BipedModel):
        self.pm = biped.model
        self.data = self.pm.createData()
        idx = biped.pin_index
        self.iq, self.ih = idx[2:], idx[:2]
        self.identity = bool(np.all(idx == np.arange(7)))
        self.frame = biped.stance_foot_frame
        self.qz, self.v = np.zeros(7), np.zeros(7)

    def update(self, q: np.ndarray, dq: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
        """(θ [m], θ̇ [m/s], J (2 × 5), J̇ (2 × 5)); leaves qz and v (hip velocity −J q̇) set.

        J̇ does not depend on the hip's translation velocity, so one call computes both with
        the hip at rest; ∂(J q̇)/∂q = J̇ because J is a gradient (the derivatives of its
        columns are symmetric second derivatives of the foot position).
        """
        pm, data, qz, v, frame = self.pm, self.data, self.qz, self.v, self.frame
        if self.identity:
            qz[2:] = q
            v[:2] = 0.0
            v[2:] = dq
        else:
            qz[self.iq] = q
            v[self.ih] = 0.0
            v[self.iq] = dq
        pin.computeJointJacobiansTimeVariation(pm, data, qz, v)
        foot = pin.updateFramePlacement(pm, data, frame).translation
        Jf = pin.getFrameJacobian(pm, data, frame, _LWA)
        dJf = pin.getFrameJacobianTimeVariation(pm, data, frame, _LWA)
        if self.identity:
            J, dJ = Jf[0:3:2, 2:], dJf[0:3:2, 2:]
        else:
            J, dJ = Jf[0:3:2][:, self.iq], dJf[0:3:2][:, self.iq]
        vh = J @ dq
        if self.identity:
            v[:2] = -vh
        else:
            v[self.ih] = -vh
        return -float(foot[0]), -float(vh[0]), J, dJ


def controller_jacobian_fd(
    controller: Callable[[np.ndarray, np.ndarray], np.ndarray], x: np.ndarray, step: float = 1e-6
) -> np.ndarray:
    """du/dx (4 × 10) of ``u = controller(q, dq)`` by central differences with the step
    ``step`` × max(1, |x_i|): the fallback for a controller without derivatives."""
    x = np.asarray(x, dtype=float)
    out = np.empty((4, 10))
    for i in range(10):
        h = step * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        up = np.asarray(controller(xp[:5], xp[5:]), dtype=float)
        um = np.asarray(controller(xm[:5], xm[5:]), dtype=float)
        out[:, i] = (up - um) / (2 * h)
    return out


def phase_torque_derivatives_fd(
    torque: Callable[[np.ndarray, float, float], np.ndarray],
    x: np.ndarray,
    theta: float,
    theta_dot: float,
    theta_range: tuple[float, float] | None = None,
    step: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(∂u/∂x at fixed θ, θ̇ (4 × 10), ∂u/∂θ (4,), ∂u/∂θ̇ (4,)) of ``u = torque(x, θ, θ̇)``
    by central differences (step ``step`` × max(1, |·|)); the θ difference stays inside
    ``theta_range`` (one-sided at its ends): the fallback for a phase controller without
    ``torque_derivatives_at_phase``."""
    x = np.asarray(x, dtype=float)
    du_dx = np.empty((4, 10))
    for i in range(10):
        h = step * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        du_dx[:, i] = (torque(xp, theta, theta_dot) - torque(xm, theta, theta_dot)) / (2 * h)
    h = step * max(1.0, abs(theta))
    lo, hi = theta - h, theta + h
    if theta_range is not None:
        lo, hi = max(lo, theta_range[0]), min(hi, theta_range[1])
    du_dth = (torque(x, hi, theta_dot) - torque(x, lo, theta_dot)) / (hi - lo)
    h = step * max(1.0, abs(theta_dot))
    du_dthd = (torque(x, theta, theta_dot + h) - torque(x, theta, theta_dot - h)) / (2 * h)
    return du_dx, du_dth, du_dthd


def _controller_failure(error: Exception) -> SolverError:
    return SolverError(f"Poincaré map: controller error: {error}", status="controller_error")


class ClosedLoopJacobian:
    """f(x) and A = ∂f/∂x (10 × 10) of a :class:`ClosedLoop`'s swing phase (point feet).

    ``f = (q̇, q̈)`` with q̈ the pinned rows of Pinocchio's constrained dynamics a(q_e, v_e, τ)
    at v_e = (−J q̇, q̇) (the hip moves so that the stance foot stays; the hip position does
    not enter). With D_q, D_v, D_τ Pinocchio's derivatives, the chain rule gives
    ``∂q̈/∂q = D_q − D_v,hip J̇``, ``∂q̈/∂q̇ = D_v,q − D_v,hip J``, plus ``D_τ ∂τ/∂x``.
    The torque is the loop's (:meth:`ClosedLoop.command` and :meth:`ClosedLoop.joint_torque`:
    controller, saturation, actuator friction). Its derivative comes from the controller's
    ``torque_derivatives_at_phase`` through ∂θ/∂q = −J_x, ∂θ̇/∂q = −J̇_x, ∂θ̇/∂q̇ = −J_x
    (``"analytic"``); for a phase controller without it, from central differences of its
    ``torque_at_phase`` in x, θ and θ̇ (``"finite differences (of the torque by phase)"``,
    one-sided in θ at a knot); for another controller from its ``jacobian(q, dq)``
    (``"controller jacobian"``), else from central differences of ``controller(q, dq)``
    (``"finite differences"``, blind to its kinks): :attr:`controller_derivative` says which.

    Attributes:
        loop: the closed loop; evaluations: calls so far; controller_derivative: see above.
    """

    def __init__(self, loop: ClosedLoop):
        biped = loop.model
        _require_point_feet(biped)
        self.loop = loop
        self.evaluations = 0
        self.kin = StanceKinematics(biped)
        pm = biped.model
        self.pm, self.data = pm, pm.createData()
        self.contacts, self.contact_datas = point_contacts(pm, self.data, [biped.stance_foot_frame])
        # as PinnedDynamics: the planar model makes the 3D contact rank 2
        self.prox = pin.ProximalSettings(1e-14, 1e-12, 2)
        idx = biped.pin_index
        self.rows, self.ih, self.ia = idx[2:], idx[:2], idx[3:]
        self.identity = bool(np.all(idx == np.arange(7)))
        self.tau = np.zeros(7)
        self.A = np.zeros((10, 10))
        self.A[:5, 5:] = np.eye(5)
        o = loop.options
        self.saturate, self.friction, self.peak = o.saturate, o.friction, loop.peak
        controller = loop.controller
        self._phase_derivatives: Callable[..., tuple[np.ndarray, ...]] | None = None
        self._controller_kin: StanceKinematics | None = None
        self._jacobian = None
        self._fd_phase = False
        derivatives = getattr(controller, "torque_derivatives_at_phase", None)
        if isinstance(controller, PhaseController):
            if callable(derivatives):
                self._phase_derivatives = derivatives
                self.controller_derivative = "analytic"
            else:
                torque = controller.torque_at_phase

                def derivatives(x, theta, theta_dot, theta_range=None):
                    return phase_torque_derivatives_fd(torque, x, theta, theta_dot, theta_range)

                self._phase_derivatives = derivatives
                self._fd_phase = True
                self.controller_derivative = "finite differences (of the torque by phase)"
            if not controller.model.same_kinematics(biped):
                self._controller_kin = StanceKinematics(controller.model)
        elif callable(getattr(controller, "jacobian", None)):
            self._jacobian = getattr(controller, "jacobian")  # noqa: B009  # optional hook
            self.controller_derivative = "controller jacobian"
        else:
            self.controller_derivative = "finite differences"

    def __call__(
        self, x: np.ndarray, theta_range: tuple[float, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(f(x) (10,), ∂f/∂x (10 × 10)) at the state x = (q, dq).

        ``theta_range`` (θ_lo, θ_hi) [m]: the phase handed to a phase controller is held in
        it (one-sided evaluation at a knot: the piece of the interval, continued by its end
        value; a phase controller measuring the loop's own θ only).
        """
        self.evaluations += 1
        q, dq = x[:5], x[5:]
        kin = self.kin
        theta, theta_dot, J, dJ = kin.update(q, dq)
        if theta_range is not None and self._phase_derivatives is not None:
            theta = min(max(theta, theta_range[0]), theta_range[1])
        loop = self.loop
        try:
            u = loop.command(x, theta, theta_dot)
        except InvalidInputError:
            raise
        except PedexoError as error:
            raise _controller_failure(error) from None
        except Exception as error:  # the loop's OutcomeError (a controller's failure)
            raise _controller_failure(error) from None
        tau = self.tau
        tau[self.ia] = loop.joint_torque(x, u)
        pm, data = self.pm, self.data
        a = pin.constraintDynamics(
            pm, data, kin.qz, kin.v, tau, self.contacts, self.contact_datas, self.prox
        )
        f = np.empty(10)
        f[:5] = dq
        pin.computeConstraintDynamicsDerivatives(
            pm, data, self.contacts, self.contact_datas, self.prox
        )
        if self.identity:
            f[5:] = a[2:]
            Dq, Dv, Dt = data.ddq_dq[2:, 2:], data.ddq_dv[2:], data.ddq_dtau[2:, 3:]
            Dvh, Dvq = Dv[:, :2], Dv[:, 2:]
        else:
            rows = self.rows
            f[5:] = a[rows]
            Dq = data.ddq_dq[np.ix_(rows, rows)]
            Dv = data.ddq_dv[rows]
            Dt = data.ddq_dtau[np.ix_(rows, self.ia)]
            Dvh, Dvq = Dv[:, self.ih], Dv[:, rows]
        A = self.A.copy()
        A[5:, :5] = Dq - Dvh @ dJ
        A[5:, 5:] = Dvq - Dvh @ J
        A[5:] += Dt @ self.torque_jacobian(x, u, theta, theta_dot, J, dJ, theta_range)
        return f, A

    def torque_jacobian(
        self,
        x: np.ndarray,
        u: np.ndarray,
        theta: float,
        theta_dot: float,
        J: np.ndarray,
        dJ: np.ndarray,
        theta_range: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """dτ/dx (4 × 10) of the joint torque (controller, saturation, friction) at x, with the
        loop's θ, θ̇ [m, m/s], the stance Jacobian J and its rate J̇ (2 × 5), and the phase
        interval of the evaluation (see :meth:`__call__`)."""
        if self._phase_derivatives is not None:
            if self._controller_kin is not None:
                theta, theta_dot, J, dJ = self._controller_kin.update(x[:5], x[5:])
                if theta_range is not None:
                    theta = min(max(theta, theta_range[0]), theta_range[1])
            if self._fd_phase:
                du_dx, du_dth, du_dthd = self._phase_derivatives(x, theta, theta_dot, theta_range)
            else:
                du_dx, du_dth, du_dthd = self._phase_derivatives(x, theta, theta_dot)
            D = np.array(du_dx, dtype=float)
            a, b = du_dth[:, None], du_dthd[:, None]
            D[:, :5] -= a * J[0] + b * dJ[0]
            D[:, 5:] -= b * J[0]
        elif self._jacobian is not None:
            D = np.array(self._jacobian(x[:5], x[5:]), dtype=float).reshape(4, 10)
        else:
            D = controller_jacobian_fd(self.loop.controller, x)
        if self.saturate:
            D[np.abs(u) >= self.peak] = 0.0
        if self.friction:
            D[:, 6:] -= np.diag(actuator_friction_slope(x[6:]))
        return D


class ImpactJacobian:
    """DΔ (10 × 10) of the impact map (12) + relabelling at a pre-impact state (point feet).

    Pinocchio's impulse dynamics at the landing foot give v_e⁺(q_e, v_e⁻) and its derivatives
    (``computeImpulseDynamicsDerivatives``: ∂v⁺/∂q and ∂v⁺/∂v⁻ − I). With v_e⁻ = J_φ(q) q̇⁻,
    ``∂v⁺/∂q = D_q − (D_v + I)_hip J̇`` and ``∂v⁺/∂q̇ = (D_v + I) J_φ``; then
    ``q⁺ = Δ_q q⁻`` and ``q̇⁺ = Δ_q v⁺`` (pinned rows).
    """

    def __init__(self, biped: BipedModel):
        _require_point_feet(biped)
        self.biped = biped
        self.kin = StanceKinematics(biped)
        pm = biped.model
        self.pm, self.data = pm, pm.createData()
        self.contacts, self.contact_datas = point_contacts(pm, self.data, [biped.swing_foot_frame])
        self.prox = pin.ProximalSettings(1e-12, 1e-12, 1)  # as BipedModel.impact
        idx = biped.pin_index
        self.rows, self.ih = idx[2:], idx[:2]
        self.R = biped.relabel_matrix

    def __call__(self, x_minus: np.ndarray) -> np.ndarray:
        """DΔ (10 × 10) at x⁻ = (q⁻, dq⁻)."""
        x_minus = np.asarray(x_minus, dtype=float)
        kin = self.kin
        _, _, J, dJ = kin.update(x_minus[:5], x_minus[5:])
        pm, data = self.pm, self.data
        pin.impulseDynamics(
            pm, data, kin.qz, kin.v, self.contacts, self.contact_datas, 0.0, self.prox
        )
        # Pinocchio 4.1.0 adds into data.dvc_dq instead of overwriting it: a second call at
        # the same state would return a different ∂v⁺/∂q
        data.dvc_dq[...] = 0.0
        pin.computeImpulseDynamicsDerivatives(
            pm, data, self.contacts, self.contact_datas, 0.0, self.prox
        )
        rows = self.rows
        Dv = np.array(data.ddq_dv)
        Dv[np.diag_indices(7)] += 1.0  # the binding gives ∂v⁺/∂v⁻ − I
        Dv = Dv[rows]
        Dq = np.array(data.ddq_dq)[rows][:, rows]
        Dvh = Dv[:, self.ih]
        R = self.R
        out = np.zeros((10, 10))
        out[:5, :5] = R
        out[5:, :5] = R @ (Dq - Dvh @ dJ)
        out[5:, 5:] = R @ (Dv[:, rows] - Dvh @ J)
        return out
