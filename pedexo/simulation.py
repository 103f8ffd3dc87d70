"""Closed-loop hybrid simulation of the walking child + exoskeleton (Section 6).

:func:`simulate` integrates the swing phase (10) under a controller, detects impacts on the
switching surface S (14) — swing-foot height E_v crossing zero downwards with the foot in front,
E_h > 0 — applies the impact map (12) with the leg relabelling, and continues until the
requested duration or a failure. Failures are outcomes, not exceptions (see ``OUTCOMES``).

Integration. The default integrator is an embedded Dormand–Prince 5(4) pair (the coefficients
of :class:`scipy.integrate.RK45`, the same step-size control and 4th-order dense output) run in
a lean loop of its own, with the hybrid events located by Brent's method on the dense output.
``integrator="DOP853"`` (or any :func:`scipy.integrate.solve_ivp` method) runs the same hybrid
system through solve_ivp instead: slower, kept as a cross-check and for very tight
tolerances. The swing-phase right-hand side calls Pinocchio's constrained dynamics (the stance
foot a bilateral point contact) on a copy of the model, which also gives the stance-foot force.

Samples (rows of :class:`Simulation`) are taken every ``sample_time`` (1 ms; the control period
when a discrete controller runs) and at both sides of every impact and push, so that a step's
rows run exactly from its post-impact state to its pre-impact state (equal times then appear
twice, at the impact). Coordinates are the pinned ones, relabelled at each impact.

Events, all located to 1e-13 s: the impact (E_v = 0 downwards with E_h > 0; the swing foot
starts each step on the ground behind the stance foot, so there is no spurious impact at the
step's start); scuffing (E_v < −``scuff_tolerance`` while E_h ≤ 0, or E_v < 0 as the foot
passes the stance foot); a fall (|torso pitch| > ``fall_pitch``, hip height below
``fall_height`` × leg length); the phase rate dθ/dt reaching ``min_phase_rate``; the stance
foot's normal force reaching 0 or its force leaving the friction cone (episodes shorter than
``contact_grace`` are tolerated and recorded). A controller is called at the integrator's
stages, at event-location points and at the samples: it must be a function of the state.
"""

from __future__ import annotations

import bisect
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._files import write_atomic
from .errors import InvalidInputError, OutOfRangeError, PedexoError

if TYPE_CHECKING:  # pragma: no cover
    from .biped import BipedModel
    from .gait import Gait

__all__ = [
    "DEFAULT_CONTROL_RATE",
    "OUTCOMES",
    "PAPER_RESULTS",
    "Simulation",
    "actuator_friction",
    "gait_world_trajectory",
    "simulate",
]

FORMAT = "pedexo-simulation"
FORMAT_VERSION = 1
DEFAULT_CONTROL_RATE = 1000.0
"""Rate of the discrete controller when ``control_rate=True`` [Hz]."""

OUTCOMES = {
    "completed": "ran for the whole duration (or the requested number of steps)",
    "fall": "torso pitch or hip height out of bounds",
    "scuffing": "swing foot below the ground (beyond the tolerance) before it is in front",
    "invalid_impact": "impact with F^N <= 0, |F^T| > mu F^N or a trailing foot not lifting",
    "stance_liftoff": "stance-foot normal force <= 0 for longer than contact_grace",
    "stance_slip": "stance-foot force outside the friction cone for longer than contact_grace",
    "phase_not_increasing": "phase rate d(theta)/dt <= 0",
    "push_contact": "the ground cannot supply the push's reaction impulse at the stance foot",
    "controller_error": "the controller raised an error (e.g. singular decoupling matrix)",
    "integration_error": "non-finite state or step size underflow",
}
"""Every ``Simulation.outcome`` with its meaning."""

PAPER_RESULTS = {
    "step_period_simulated": 0.538,
    "step_period_optimized": 0.518,
    "transient_steps": 3,
    "rms_reference_deg": (1.42, 1.07, 1.10, 0.77),
    "rms_reference_percent": (3.26, 3.74, 2.68, 1.20),
    "rms_optimized_deg": (1.30, 2.35, 1.05, 2.95),
    "rms_optimized_percent": (2.99, 8.21, 2.56, 4.59),
}
"""Section 6 of the paper (stance hip, stance knee, swing hip, swing knee) [s, deg, %]."""

JOINTS = ("stance_hip", "stance_knee", "swing_hip", "swing_knee")
_EVENT_NAMES = ("impact", "scuff", "pitch", "height", "phase", "normal", "friction")


# ---------------------------------------------------------------------------------------
# Actuator friction (Section 2.2)
# ---------------------------------------------------------------------------------------
def actuator_friction(
    omega: np.ndarray | float,
    *,
    viscous: float | None = None,
    coulomb: float | None = None,
    static: float | None = None,
    smoothing: float = 0.05,
    stribeck: float = 0.1,
) -> np.ndarray:
    """Friction torque of the actuator at joint speed ω [N·m], resisting the motion.

    ``τ_f = b ω + (τ_C + (τ_S − τ_C) exp(−(ω/ω_S)²)) tanh(ω/ω_ε)``: viscous b = 0.0188
    N·m·s/rad and Coulomb τ_C = 0.212 N·m of the paper; static friction τ_S = 0.403 N·m enters
    simply as a Stribeck bump (ω_S = ``stribeck`` [rad/s]) on the Coulomb level. The sign is
    smoothed by tanh over ω_ε = ``smoothing`` [rad/s] so that the integrator sees a smooth
    right-hand side: near rest the friction acts as a steep damper (slope τ_S/ω_ε) rather than
    holding the joint exactly still (no stick phase is modelled).
    """
    from .exoskeleton import actuator

    a = actuator()
    b = a.viscous_friction if viscous is None else viscous
    tc = a.coulomb_friction if coulomb is None else coulomb
    ts = a.static_friction if static is None else static
    w = np.asarray(omega, dtype=float)
    level = tc + (ts - tc) * np.exp(-((w / stribeck) ** 2))
    return b * w + level * np.tanh(w / smoothing)


# ---------------------------------------------------------------------------------------
# Pinned dynamics for the inner loop
# ---------------------------------------------------------------------------------------
class _PinnedDynamics:
    """The pinned swing-phase dynamics straight from Pinocchio, for the integrator's loop.

    Works on a copy of ``model.model`` (with ``armature`` [kg·m²] added on the four actuated
    joints when given: the reflected inertia of the drives). The stance foot is a bilateral
    point contact solved by :func:`pinocchio.constraintDynamics`, which returns the extended
    accelerations (hip x, hip z, pitch, joints) and the contact force together; the hip
    position does not enter the dynamics, so Pinocchio runs with the hip at the origin.

    Call :meth:`set_state` first, then :meth:`acceleration` (any number of times) and
    :meth:`swing_foot`.
    """

    def __init__(self, model: BipedModel, *, armature: float = 0.0):
        import pinocchio as pin

        self.biped = model
        pm = pin.Model(model.model)
        idx = []
        for name in ("root_x", "root_z", "root_pitch"):
            idx.append(pm.joints[pm.getJointId(name)].idx_v)
        for leg in (model.stance_leg, model.swing_leg):
            for part in ("hip", "knee"):
                idx.append(pm.joints[pm.getJointId(f"{leg}_{part}")].idx_v)
        self._idx = np.array(idx)  # our extended index -> Pinocchio index
        self._identity = bool(np.all(self._idx == np.arange(7)))
        self._qidx = self._idx[2:]
        self._aidx = self._idx[3:]
        self.armature = float(armature)
        if armature:
            arm = np.array(pm.armature, dtype=float)
            arm[self._aidx] += armature
            pm.armature = arm
        self.pin_model = pm
        self.data = pm.createData()
        self._stance = pm.getFrameId(f"{model.stance_leg}_foot")
        self._swing = pm.getFrameId(f"{model.swing_leg}_foot")
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        frame = pm.frames[self._stance]
        contact = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D, pm, frame.parentJoint, frame.placement, self._lwa
        )
        self._contacts = pin.StdVec_RigidConstraintModel()
        self._contacts.append(contact)
        self._contact_datas = pin.StdVec_RigidConstraintData()
        self._contact_datas.append(contact.createData())
        self._contact_data = self._contact_datas[0]
        pin.initConstraintDynamics(pm, self.data, self._contacts, self._contact_datas)
        # The planar model makes the 3D contact rank 2: a tiny proximal term regularizes the
        # lateral row (its force is zero); two iterations reach machine precision.
        self._prox = pin.ProximalSettings(1e-14, 1e-12, 2)
        self._pin = pin
        self._cfj = pin.computeFrameJacobian
        self._cd = pin.constraintDynamics
        self._oMf = self.data.oMf
        self._qz = np.zeros(7)
        self._v = np.zeros(7)
        self._tau = np.zeros(7)
        self._J = np.zeros((2, 5))
        self._lower = np.tril_indices(7, -1)
        self._Jphi = np.vstack([np.zeros((2, 5)), np.eye(5)])
        self._ix, self._iz = int(self._idx[0]), int(self._idx[1])
        self.hip_height = 0.0
        self.leg_length = 0.0
        self.set_state(np.zeros(5), np.zeros(5))
        self.leg_length = self.hip_height

    def set_state(self, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
        """Prepare the state; returns (θ, θ̇): hip x relative to the stance foot and its rate."""
        qz, v = self._qz, self._v
        if self._identity:
            qz[2:] = q
            v[2:] = dq
            J = self._cfj(self.pin_model, self.data, qz, self._stance, self._lwa)
            Jq = J[0:3:2, 2:]
        else:
            qz[self._qidx] = q
            v[self._qidx] = dq
            J = self._cfj(self.pin_model, self.data, qz, self._stance, self._lwa)
            Jq = J[0:3:2][:, self._qidx]
        self._J = Jq
        vh = Jq @ dq
        v[self._ix] = -vh[0]
        v[self._iz] = -vh[1]
        foot = self._oMf[self._stance].translation
        self.hip_height = -foot[2]
        return -foot[0], -vh[0]

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Extended accelerations (7,) under actuated torques ``tau`` (4,).

        Order (x_hip, z_hip, pitch, stance hip, stance knee, swing hip, swing knee); the pinned
        accelerations are ``[2:]``. The stance-foot force is then :meth:`contact_force`.
        """
        t = self._tau
        if self._identity:
            t[3:] = tau
        else:
            t[self._aidx] = tau
        a = self._cd(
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

    def contact_force(self) -> tuple[float, float]:
        """Stance-foot ground force (F_x, F_z) [N] of the last :meth:`acceleration`."""
        f = self._contact_data.contact_force.linear
        return float(f[0]), float(f[2])

    def swing_foot(self) -> tuple[float, float]:
        """(E_h, E_v) of the prepared state [m]: swing foot relative to the stance foot."""
        pin = self._pin
        pin.forwardKinematics(self.pin_model, self.data, self._qz)
        pin.updateFramePlacement(self.pin_model, self.data, self._swing)
        pin.updateFramePlacement(self.pin_model, self.data, self._stance)
        sw = self._oMf[self._swing].translation
        st = self._oMf[self._stance].translation
        return float(sw[0] - st[0]), float(sw[2] - st[2])

    def mass_matrix(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M (5 × 5) of the pinned model, J_φ (7 × 5), M_e (7 × 7)) at the prepared state
        (armature included); J_φ = ∂q_e/∂q with the stance foot pinned."""
        Me = self._pin.crba(self.pin_model, self.data, self._qz)
        Me[self._lower] = Me.T[self._lower]
        if not self._identity:
            Me = Me[np.ix_(self._idx, self._idx)]
        Jphi = self._Jphi
        Jphi[:2] = -self._J
        return Jphi.T @ Me @ Jphi, Jphi.copy(), Me.copy()

    def impact(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Equation (12) on this model (armature included): (dq_e⁺ (7,), impulse (2,), J_e).

        Solves ``[M_e, −Jᵀ; J, 0] [dq_e⁺; F] = [M_e dq_e⁻; 0]`` with J the swing foot's x-z
        Jacobian; the relabelling is left to the caller.
        """
        pin = self._pin
        self.set_state(q, dq)
        _, _, Me = self.mass_matrix()
        pin.computeJointJacobians(self.pin_model, self.data, self._qz)
        pin.updateFramePlacement(self.pin_model, self.data, self._swing)
        J = pin.getFrameJacobian(self.pin_model, self.data, self._swing, self._lwa)[0:3:2]
        J = J[:, self._idx]
        dqe = self._v[self._idx]
        K = np.zeros((9, 9))
        K[:7, :7] = Me
        K[:7, 7:] = -J.T
        K[7:, :7] = J
        rhs = np.concatenate((Me @ dqe, np.zeros(2)))
        sol = np.linalg.solve(K, rhs)
        return sol[:7], sol[7:], J


# ---------------------------------------------------------------------------------------
# Integrators
# ---------------------------------------------------------------------------------------
class _StopError(Exception):
    """Raised inside a segment to end the simulation (controller error, non-finite state)."""

    def __init__(self, outcome: str, detail: str):
        self.outcome = outcome
        self.detail = detail
        super().__init__(detail)


class _DormandPrince:
    """Dormand–Prince 5(4) with FSAL, scipy's RK45 step control and dense output, events.

    ``run`` integrates from (t0, x0) to t_end or to the first event: an entry of
    ``observe(t, x)`` going from ≥ 0 to < 0 within a step, located by Brent's method on the
    dense output. Samples at the grid times in [t0, t_stop) are passed to ``emit(t, x)``.
    """

    SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

    def __init__(self, fun: Callable, rtol: float, atol: float, max_step: float):
        from scipy.integrate import RK45

        self.fun = fun
        self.rtol, self.atol, self.max_step = rtol, atol, max_step
        self.A = [np.asarray(RK45.A[s, :s], dtype=float) for s in range(6)]
        self.B = np.asarray(RK45.B, dtype=float)
        self.C = np.asarray(RK45.C, dtype=float)
        self.E = np.asarray(RK45.E, dtype=float)
        self.P = np.asarray(RK45.P, dtype=float)
        self.h = None
        self.t = 0.0
        self.steps = 0
        self.rejected = 0
        self.evaluations = 0

    def run(self, t0, x0, t_end, observe, grid, emit):
        """Integrate; returns (t_stop, x_stop, index of the event that fired or −1)."""
        fun, rtol, atol = self.fun, self.rtol, self.atol
        A1, A2, A3, A4, A5 = self.A[1:]
        B, C, E = self.B, self.C, self.E
        n = len(x0)
        sqrt_n = math.sqrt(n)
        K = np.empty((7, n))
        t, y = float(t0), np.array(x0, dtype=float)
        f = fun(t, y)
        self.evaluations += 1
        g = observe(t, y)
        h = self.h if self.h is not None else 1e-3
        i_grid = bisect.bisect_left(grid, t)
        n_grid = len(grid)
        while True:
            if t >= t_end:
                self.t = t
                return t, y, -1
            h = min(h, self.max_step)
            rejected = False
            while True:
                h_use = min(h, t_end - t)
                last = h_use >= t_end - t
                K[0] = f
                K[1] = fun(t + C[1] * h_use, y + (h_use * A1[0]) * f)
                K[2] = fun(t + C[2] * h_use, y + h_use * (A2 @ K[:2]))
                K[3] = fun(t + C[3] * h_use, y + h_use * (A3 @ K[:3]))
                K[4] = fun(t + C[4] * h_use, y + h_use * (A4 @ K[:4]))
                K[5] = fun(t + C[5] * h_use, y + h_use * (A5 @ K[:5]))
                y_new = y + h_use * (B @ K[:6])
                t_new = t + h_use if not last else t_end
                f_new = fun(t_new, y_new)
                K[6] = f_new
                self.evaluations += 6
                err = (E @ K) * h_use / (atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol)
                err_norm = math.sqrt(float(err @ err)) / sqrt_n
                if not math.isfinite(err_norm):
                    raise _StopError("integration_error", f"non-finite state near t = {t:.6f} s")
                if err_norm < 1.0:
                    if err_norm == 0.0:
                        factor = self.MAX_FACTOR
                    else:
                        factor = min(self.MAX_FACTOR, self.SAFETY * err_norm**-0.2)
                    if rejected:
                        factor = min(1.0, factor)
                    h_next = h_use * factor if not last else max(h, h_use * factor)
                    break
                h = h_use * max(self.MIN_FACTOR, self.SAFETY * err_norm**-0.2)
                rejected = True
                self.rejected += 1
                if h < 1e-14 * max(1.0, abs(t)):
                    raise _StopError("integration_error", f"step size underflow at t = {t:.6f} s")
            self.steps += 1
            g_new = observe(t_new, y_new)
            fired = [i for i in range(len(g_new)) if g_new[i] < 0.0 <= g[i]]
            Q = None
            t_stop, event = t_new, -1
            if fired:
                from scipy.optimize import brentq

                Q = K.T @ self.P
                for i in fired:

                    def gi(tt, i=i, y=y, Q=Q, t=t, h_use=h_use):
                        return observe(tt, self._dense(y, Q, t, h_use, tt))[i]

                    root = brentq(
                        gi, t, t_new, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=200
                    )
                    # brentq returns a point within xtol; take the side past the crossing
                    while root < t_new and gi(root) >= 0:
                        root = min(t_new, root + 1e-13)
                    if event < 0 or root < t_stop:
                        t_stop, event = root, i
            # samples in [t, t_stop)
            if i_grid < n_grid and grid[i_grid] < t_stop:
                j = i_grid
                while j < n_grid and grid[j] < t_stop:
                    j += 1
                times = grid[i_grid:j]
                i_grid = j
                if times[0] < t:  # grid points before the segment start are skipped
                    times = [tg for tg in times if tg >= t]
                if times:
                    if Q is None:
                        Q = K.T @ self.P
                    S = np.empty((len(times), 4))
                    sig = S[:, 0]
                    sig[:] = times
                    sig -= t
                    sig /= h_use
                    np.multiply(sig, sig, out=S[:, 1])
                    np.multiply(S[:, 1], sig, out=S[:, 2])
                    np.multiply(S[:, 2], sig, out=S[:, 3])
                    X = y + h_use * (S @ Q.T)
                    for tg, xg in zip(times, X):
                        emit(tg, y if tg == t else xg)
            if event >= 0:
                x_stop = y_new if t_stop == t_new else self._dense(y, Q, t, h_use, t_stop)
                self.h = h_next
                self.t = t_stop
                return t_stop, x_stop, event
            t, y, f, g, h = t_new, y_new, f_new, g_new, h_next
            self.h = h
            self.t = t

    @staticmethod
    def _dense(y, Q, t, h, tt):
        x = (tt - t) / h
        p = np.array((x, x * x, x * x * x, x * x * x * x))
        return y + h * (Q @ p)


class _SolveIvp:
    """The same interface as :class:`_DormandPrince` on :func:`scipy.integrate.solve_ivp`."""

    def __init__(self, fun, method: str, rtol: float, atol: float, max_step: float):
        self.fun, self.method = fun, method
        self.rtol, self.atol, self.max_step = rtol, atol, max_step
        self.t = 0.0
        self.steps = 0
        self.rejected = 0
        self.evaluations = 0

    def run(self, t0, x0, t_end, observe, grid, emit):
        from scipy.integrate import solve_ivp

        cache: dict[str, Any] = {"t": None, "y": None, "g": None}

        def g_all(t, y):
            if cache["t"] == t and cache["y"] is not None and np.array_equal(cache["y"], y):
                return cache["g"]
            value = observe(t, y)
            cache.update(t=t, y=np.array(y), g=value)
            return value

        events = []
        for i in range(len(_EVENT_NAMES)):

            def ev(t, y, i=i):
                return g_all(t, y)[i]

            ev.terminal = True
            ev.direction = -1
            events.append(ev)
        if t_end <= t0:
            return t0, np.array(x0, float), -1
        self.t = t0
        result = solve_ivp(
            self.fun,
            (t0, t_end),
            np.array(x0, float),
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            max_step=self.max_step,
            events=events,
            dense_output=True,
        )
        self.steps += len(result.t) - 1
        self.evaluations += result.nfev
        if result.status < 0:
            raise _StopError("integration_error", f"solve_ivp: {result.message}")
        t_stop, event = float(result.t[-1]), -1
        if result.status == 1:
            times = [te[0] if len(te) else np.inf for te in result.t_events]
            event = int(np.argmin(times))
            t_stop = float(times[event])
            # the root is within a few ulps on either side: step past the crossing, as the
            # hybrid loop expects the event function to be negative at the event
            # (solve_ivp ends at the root: its last interpolant is extended by up to 1e-9 s)
            limit = t_stop + 1e-9
            step = 4 * np.finfo(float).eps * max(1.0, abs(t_stop))
            while t_stop < limit and observe(t_stop, result.sol(t_stop))[event] >= 0:
                t_stop = min(limit, t_stop + step)
                step *= 2
        x_stop = result.sol(t_stop) if event >= 0 else result.y[:, -1]
        lo = bisect.bisect_left(grid, t0)
        hi = bisect.bisect_left(grid, t_stop)
        for tg in grid[lo:hi]:
            emit(float(tg), x0 if tg == t0 else result.sol(tg))
        self.t = t_stop
        return t_stop, np.asarray(x_stop, dtype=float), event


# ---------------------------------------------------------------------------------------
# The closed loop
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Options:
    duration: float
    control_rate: float | None
    saturate: bool
    friction: bool
    reflected_inertia: bool
    push: tuple[float, float] | None
    ground_friction: float
    fall_pitch: float
    fall_height: float
    scuff_tolerance: float
    min_phase_rate: float
    check_stance_force: bool
    contact_grace: float
    sample_time: float
    integrator: str
    rtol: float
    atol: float
    max_step: float
    max_steps: int | None

    def to_dict(self) -> dict[str, Any]:
        out = dict(self.__dict__)
        out["push"] = list(self.push) if self.push is not None else None
        return out


class _ClosedLoop:
    """Swing-phase right-hand side, event functions and outputs of model + controller."""

    def __init__(self, model: BipedModel, controller, options: _Options):
        from .exoskeleton import actuator

        self.model = model
        self.controller = controller
        self.options = options
        act = actuator()
        self.peak = act.peak_torque
        self.dyn = _PinnedDynamics(
            model, armature=act.reflected_inertia if options.reflected_inertia else 0.0
        )
        self.h_min = options.fall_height * self.dyn.leg_length
        fast = getattr(controller, "_torque_state", None)
        cmodel = getattr(controller, "model", None)
        same = cmodel is model or (
            cmodel is not None
            and getattr(cmodel, "urdf", None) is not None
            and cmodel.urdf == model.urdf
            and cmodel.stance_leg == model.stance_leg
        )
        self._fast = fast if (fast is not None and same) else None
        self.u_hold = np.zeros(4)
        self.discrete = options.control_rate is not None
        self._g = [1.0] * 7
        self.sign = [1.0] * 7
        self._last = None
        self._last_phase_rate = 0.0
        self.fsal_cache = options.integrator == "dopri5"
        if (
            self._fast is not None
            and self.dyn._identity
            and not self.discrete
            and not options.friction
            and not options.saturate
        ):
            self.rhs = self._fused_rhs()
            if hasattr(controller, "_torque_batch"):
                self.batch_outputs = self._fused_outputs()

    def _fused_rhs(self) -> Callable[[float, np.ndarray], np.ndarray]:
        """:meth:`rhs` for the common case (continuous PD-like controller, ideal actuators)
        with every attribute bound locally: the integrator's inner loop."""
        dyn = self.dyn
        pm, data, stance, lwa = dyn.pin_model, dyn.data, dyn._stance, dyn._lwa
        cfj, cd, oMf = dyn._cfj, dyn._cd, dyn._oMf
        qz, v, tau = dyn._qz, dyn._v, dyn._tau
        contacts, contact_datas, prox = dyn._contacts, dyn._contact_datas, dyn._prox
        torque = self._fast
        concatenate = np.concatenate
        loop = self

        qz_q, v_root, v_q, tau_a = qz[2:], v[:2], v[2:], tau[3:]
        negative = np.negative
        cache = self.fsal_cache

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
            if cache:
                loop._last = x
                loop._last_phase_rate = theta_dot
            return concatenate((dq, a[2:]))

        return rhs

    def _fused_outputs(self) -> Callable[[list, list], tuple[np.ndarray, np.ndarray]]:
        """:meth:`batch_outputs` for the case of :meth:`_fused_rhs`: the phase of every
        sample, the PD torques of all samples at once, then the contact forces."""
        dyn = self.dyn
        pm, data, stance, lwa = dyn.pin_model, dyn.data, dyn._stance, dyn._lwa
        cfj, cd, oMf = dyn._cfj, dyn._cd, dyn._oMf
        qz, v, tau = dyn._qz, dyn._v, dyn._tau
        qz_q, v_root, v_q, tau_a = qz[2:], v[:2], v[2:], tau[3:]
        contacts, contact_datas, prox = dyn._contacts, dyn._contact_datas, dyn._prox
        contact = dyn._contact_data
        batch = self.controller._torque_batch

        def outputs(xs: list, holds: list) -> tuple[np.ndarray, np.ndarray]:
            n = len(xs)
            X = np.array(xs, dtype=float).reshape(n, 10)
            theta, vh = np.empty(n), np.empty((n, 2))
            for k in range(n):
                x = X[k]
                qz_q[:] = x[:5]
                J = cfj(pm, data, qz, stance, lwa)
                vh[k] = J[0:3:2, 2:] @ x[5:]
                theta[k] = -oMf[stance].translation[0]
            U = batch(X, theta, -vh[:, 0])
            F = np.empty((n, 2))
            for k in range(n):
                x = X[k]
                qz_q[:] = x[:5]
                np.negative(vh[k], out=v_root)
                v_q[:] = x[5:]
                tau_a[:] = U[k]
                cd(pm, data, qz, v, tau, contacts, contact_datas, prox)
                f = contact.contact_force.linear
                F[k, 0], F[k, 1] = f[0], f[2]
            self._last = None
            return U, F

        return outputs

    # -- control ----------------------------------------------------------------------
    def command(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """Controller torque (saturated if asked) at x; θ and θ̇ from this model."""
        try:
            if self._fast is not None:
                u = self._fast(x, theta, theta_dot)
            else:
                u = np.asarray(self.controller(x[:5], x[5:]), dtype=float)
                if u.shape != (4,):
                    raise InvalidInputError("controller output", u.shape, "4 torques")
        except PedexoError as error:
            if isinstance(error, InvalidInputError):
                raise
            raise _StopError("controller_error", str(error)) from None
        if self.options.saturate:
            p = self.peak
            u = np.minimum(np.maximum(u, -p), p)
        return u

    def torque(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """Actuator torque (the held one for a discrete controller)."""
        return self.u_hold if self.discrete else self.command(x, theta, theta_dot)

    def joint_torque(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        if self.options.friction:
            return u - actuator_friction(x[6:])
        return u

    # -- ODE --------------------------------------------------------------------------
    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """dx/dt (10,) of the swing phase."""
        dyn = self.dyn
        theta, theta_dot = dyn.set_state(x[:5], x[5:])
        u = self.u_hold if self.discrete else self.command(x, theta, theta_dot)
        if self.options.friction:
            u = u - actuator_friction(x[6:])
        a = dyn.acceleration(u)
        out = np.empty(10)
        out[:5] = x[5:]
        out[5:] = a[2:]
        if self.fsal_cache:
            self._last = x
            self._last_phase_rate = theta_dot
        return out

    def observe(self, t: float, x: np.ndarray) -> np.ndarray:
        """Event functions; each must stay ≥ 0 (order of ``_EVENT_NAMES``).

        At the state of the last right-hand side call (the integrator's step end, FSAL) the
        dynamics are not evaluated again.
        """
        o = self.options
        dyn = self.dyn
        if x is self._last:
            theta_dot = self._last_phase_rate
        else:
            theta, theta_dot = dyn.set_state(x[:5], x[5:])
            if o.check_stance_force:
                u = self.torque(x, theta, theta_dot)
                dyn.acceleration(self.joint_torque(x, u))
        g = self._g
        if o.check_stance_force:
            fx, fz = dyn.contact_force()
            g[5] = self.sign[5] * fz
            g[6] = self.sign[6] * (o.ground_friction * fz - abs(fx))
        eh, ev = dyn.swing_foot()
        g[0] = ev if eh > 0 else 1.0
        g[1] = ev + o.scuff_tolerance if eh <= 0 else 1.0
        g[2] = o.fall_pitch - abs(x[0])
        g[3] = dyn.hip_height - self.h_min
        g[4] = theta_dot - o.min_phase_rate
        self._last = None
        return list(g)

    def outputs(
        self,
        x: np.ndarray,
        u: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[float, float]]:
        """(u (4,), stance force (F_x, F_z)) at x; ``u``: the held torques, if any."""
        dyn = self.dyn
        theta, theta_dot = dyn.set_state(x[:5], x[5:])
        if u is None:
            u = self.command(x, theta, theta_dot)
        dyn.acceleration(self.joint_torque(x, u))
        self._last = None
        return u, dyn.contact_force()

    def batch_outputs(self, xs: list, holds: list) -> tuple[np.ndarray, np.ndarray]:
        """Torques (n, 4) and stance forces (n, 2) of the samples (held torques or None)."""
        U, F = np.empty((len(xs), 4)), np.empty((len(xs), 2))
        for k, (x, hold) in enumerate(zip(xs, holds)):
            U[k], F[k] = self.outputs(x, hold)
        return U, F

    def control_update(self, x: np.ndarray) -> None:
        theta, theta_dot = self.dyn.set_state(x[:5], x[5:])
        self.u_hold = self.command(x, theta, theta_dot)
        self._last = None

    def failure_detail(self, event: int, x: np.ndarray) -> tuple[str, str]:
        o = self.options
        dyn = self.dyn
        theta, theta_dot = dyn.set_state(x[:5], x[5:])
        name = _EVENT_NAMES[event]
        if name == "pitch":
            return "fall", f"torso pitch {x[0]:.3f} rad beyond ±{o.fall_pitch:g} rad"
        if name == "height":
            return "fall", (
                f"hip height {dyn.hip_height:.3f} m below {o.fall_height:g} × leg "
                f"length ({self.h_min:.3f} m)"
            )
        if name == "phase":
            return "phase_not_increasing", (
                f"dθ/dt = {theta_dot:.3g} m/s: the hip stopped moving forward over the stance foot"
            )
        u = self.torque(x, theta, theta_dot)
        dyn.acceleration(self.joint_torque(x, u))
        fx, fz = dyn.contact_force()
        if name == "normal":
            return "stance_liftoff", f"stance normal force {fz:.2f} N"
        if name == "friction":
            return "stance_slip", (
                f"|F_x|/F_z = {abs(fx) / max(fz, 1e-12):.3f} > μ = {o.ground_friction:g}"
            )
        eh, ev = dyn.swing_foot()
        return "scuffing", f"swing foot at height {ev * 1e3:.2f} mm, {eh * 1e3:.1f} mm ahead"


# ---------------------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------------------
def simulate(
    model: BipedModel,
    gait: Gait,
    controller: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    duration: float = 5.0,
    *,
    q0: Sequence[float] | None = None,
    dq0: Sequence[float] | None = None,
    control_rate: float | bool | None = None,
    saturate: bool = False,
    friction: bool = False,
    reflected_inertia: bool = False,
    push: tuple[float, float] | None = None,
    ground_friction: float = 0.6,
    fall_pitch: float = 1.0,
    fall_height: float = 0.6,
    scuff_tolerance: float = 0.005,
    min_phase_rate: float = 0.0,
    check_stance_force: bool = True,
    contact_grace: float = 0.01,
    sample_time: float = 1e-3,
    integrator: str = "dopri5",
    rtol: float = 1e-4,
    atol: float = 1e-6,
    max_step: float = 0.01,
    max_steps: int | None = None,
) -> Simulation:
    """Simulate the closed-loop hybrid system (13) from an initial state for ``duration``.

    Args:
        model: the simulated child + exoskeleton (may differ from ``gait.model``: mismatch;
            the default controller still measures the phase with the gait's model).
        gait: the gait whose manifold the controller tracks; its first sample is the default
            initial state (on the manifold, just after an impact).
        controller: ``controller(q, dq) -> u`` (4,) [N·m]; default :class:`PhasePD` (gait)
            with the paper's gains.
        duration: simulated time [s].
        q0, dq0: initial pinned state [rad, rad/s] (default ``gait.q[0]``, ``gait.dq[0]``).
        control_rate: ``None``: continuous controller; a rate [Hz] (``True``: 1000 Hz): the
            controller samples the state at that rate and its torques are held in between
            (zero-order hold). At an impact the held torques follow the physical motors
            (they are relabelled with the legs) until the next tick.
        saturate: clip the torques at the actuator's peak torque (21.1 N·m).
        friction: subtract the actuator friction of Section 2.2 (:func:`actuator_friction`)
            at each actuated joint; ``u`` then stays the motor-side torque.
        reflected_inertia: add the actuator's reflected inertia (1.45e-3 kg·m²) to the
            diagonal of the inertia matrix at the actuated joints (armature), in the swing
            phase, the impacts and the pushes.
        push: ``(time [s], impulse [N·s])``: an instantaneous horizontal impulse at the hip
            joint centre (on the HAT/pelvis); see ``Simulation.push_records``.
        ground_friction: friction coefficient μ of the contact checks.
        fall_pitch: |torso pitch| bound of a fall [rad]; fall_height: hip-height bound as a
            fraction of the leg length (hip height with straight legs).
        scuff_tolerance: how far the swing foot may dip below the ground before it passes the
            stance foot [m].
        min_phase_rate: dθ/dt must stay above this [m/s] (0: strictly increasing phase).
        check_stance_force: check that the stance foot pushes on the ground (F_z > 0) inside
            the friction cone (|F_x| <= μ F_z) during the swing phase (``False``: the paper's
            simulation, which does not look).
        contact_grace: violations of those contact conditions shorter than this [s] are
            recorded (``Simulation.contact_episodes``) but tolerated; a violation that lasts
            longer is a failure (``stance_liftoff`` / ``stance_slip``). ``0``: fail at once.
        sample_time: spacing of the rows [s] (the control period when discrete).
        integrator: ``"dopri5"`` (own Dormand–Prince 5(4) loop) or a solve_ivp method name
            (``"DOP853"``, ``"RK45"``, ``"Radau"``, ``"LSODA"``, ...).
        rtol, atol: integrator tolerances; max_step: largest step [s]. The defaults (1e-4,
            1e-6) keep the step periods within ~1e-4 s and the RMS tracking errors within
            1e-3 deg of a DOP853 run at 1e-11 (measured on the 8-year-old's gait, 5 s) at
            ≥ 20× real time; tighten them when the state itself must be accurate.
        max_steps: stop (as completed) after this many impacts.

    Returns:
        The :class:`Simulation`; ``outcome`` says whether it completed or what failed.
    """
    loop, x0 = _setup(
        model,
        gait,
        controller,
        duration,
        q0=q0,
        dq0=dq0,
        control_rate=control_rate,
        saturate=saturate,
        friction=friction,
        reflected_inertia=reflected_inertia,
        push=push,
        ground_friction=ground_friction,
        fall_pitch=fall_pitch,
        fall_height=fall_height,
        scuff_tolerance=scuff_tolerance,
        min_phase_rate=min_phase_rate,
        check_stance_force=check_stance_force,
        contact_grace=contact_grace,
        sample_time=sample_time,
        integrator=integrator,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        max_steps=max_steps,
    )
    record = _run(loop, x0, 0.0, loop.options.duration, max_impacts=loop.options.max_steps)
    return _make_simulation(record, model, gait, loop.controller, loop.options)


def simulation_defaults() -> dict[str, Any]:
    """The keyword options of :func:`simulate` with their default values."""
    import inspect

    return {
        name: p.default
        for name, p in inspect.signature(simulate).parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def _setup(
    model: BipedModel,
    gait: Gait,
    controller,
    duration: float,
    *,
    q0,
    dq0,
    control_rate,
    saturate: bool,
    friction: bool,
    reflected_inertia: bool,
    push,
    ground_friction: float,
    fall_pitch: float,
    fall_height: float,
    scuff_tolerance: float,
    min_phase_rate: float,
    check_stance_force: bool,
    contact_grace: float,
    sample_time: float,
    integrator: str,
    rtol: float,
    atol: float,
    max_step: float,
    max_steps: int | None,
) -> tuple[_ClosedLoop, np.ndarray]:
    """Validated options, the closed loop and the initial state of :func:`simulate`.

    Every option is required here: the defaults live in :func:`simulate`'s signature only
    (:func:`simulation_defaults` gives them to other callers).
    """
    from .controllers import PhasePD

    duration = OutOfRangeError.check("duration", float(duration), 0.0, 3600.0, "s")
    if control_rate is True:
        control_rate = DEFAULT_CONTROL_RATE
    if control_rate is False:
        control_rate = None
    if control_rate is not None:
        control_rate = OutOfRangeError.check("control_rate", float(control_rate), 1.0, 1e6, "Hz")
        sample_time = 1.0 / control_rate
    OutOfRangeError.check("sample_time", float(sample_time), 1e-5, 1.0, "s")
    OutOfRangeError.check("ground_friction", float(ground_friction), 0.0, 10.0, "")
    OutOfRangeError.check("contact_grace", float(contact_grace), 0.0, 10.0, "s")
    if push is not None:
        if len(push) != 2:
            raise InvalidInputError("push", push, "(time [s], impulse [N s])")
        push = (float(push[0]), float(push[1]))
    if integrator != "dopri5":
        from scipy.integrate._ivp.ivp import METHODS

        if integrator not in METHODS:
            raise InvalidInputError(
                "integrator", integrator, f"'dopri5' or one of {sorted(METHODS)}"
            )
    options = _Options(
        duration=duration,
        control_rate=control_rate,
        saturate=bool(saturate),
        friction=bool(friction),
        reflected_inertia=bool(reflected_inertia),
        push=push,
        ground_friction=float(ground_friction),
        fall_pitch=float(fall_pitch),
        fall_height=float(fall_height),
        scuff_tolerance=float(scuff_tolerance),
        min_phase_rate=float(min_phase_rate),
        check_stance_force=bool(check_stance_force),
        contact_grace=float(contact_grace),
        sample_time=float(sample_time),
        integrator=integrator,
        rtol=float(rtol),
        atol=float(atol),
        max_step=float(max_step),
        max_steps=max_steps,
    )
    if controller is None:
        controller = PhasePD(gait)
    x0 = np.concatenate(
        [
            np.asarray(gait.q[0] if q0 is None else q0, dtype=float),
            np.asarray(gait.dq[0] if dq0 is None else dq0, dtype=float),
        ]
    )
    if x0.shape != (10,) or not np.all(np.isfinite(x0)):
        raise InvalidInputError("q0, dq0", x0.tolist(), "5 finite angles and 5 rates")
    return _ClosedLoop(model, controller, options), x0


@dataclass
class _Record:
    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    u: list = field(default_factory=list)
    force: list = field(default_factory=list)
    step: list = field(default_factory=list)
    impacts: list = field(default_factory=list)
    pushes: list = field(default_factory=list)
    contact_episodes: list = field(default_factory=list)
    outcome: str = "completed"
    failure_time: float | None = None
    detail: str = ""
    stats: dict = field(default_factory=dict)


def _run(
    loop: _ClosedLoop,
    x0: np.ndarray,
    t0: float,
    t_end: float,
    max_impacts: int | None = None,
    record_samples: bool = True,
) -> _Record:
    """The hybrid loop: segments between control ticks, pushes, contact deadlines and events.

    Stance-contact violations (events 5, 6) shorter than ``contact_grace`` are recorded as
    episodes and tolerated: the event function's sign is flipped while the violation lasts,
    so that the recovery is the next event; at the deadline a lasting violation is a failure.
    """
    o = loop.options
    rec = _Record()
    if o.integrator == "dopri5":
        integ = _DormandPrince(loop.rhs, o.rtol, o.atol, o.max_step)
    else:
        integ = _SolveIvp(loop.rhs, o.integrator, o.rtol, o.atol, o.max_step)
    dt = o.sample_time
    n_grid = math.floor((t_end - t0) / dt + 1e-9) + 1
    grid = (t0 + dt * np.arange(n_grid)).tolist() if record_samples else []
    state = {"step": 0}
    episodes: dict[int, dict] = {}  # event index -> open violation episode
    kinds = {5: "stance_liftoff", 6: "stance_slip"}

    def emit(t, x):  # torques and forces of the samples are computed at the end
        rec.t.append(t)
        rec.x.append(x)  # fresh arrays from the integrator, never written again
        rec.u.append(loop.u_hold if discrete else None)
        rec.step.append(state["step"])

    def fail(t, x, outcome, detail):
        rec.outcome, rec.failure_time, rec.detail = outcome, float(t), detail
        for i in list(episodes):
            close(i, t)
        if record_samples:
            emit(t, x)

    def open_(i, t):
        episodes[i] = {"kind": kinds[i], "start": float(t), "end": None, "step": state["step"]}
        loop.sign[i] = -1.0

    def close(i, t):
        ep = episodes.pop(i)
        ep["end"] = float(t)
        rec.contact_episodes.append(ep)
        loop.sign[i] = 1.0

    def check(t, x, when) -> bool:
        """Handle violated event functions at a segment start; False: the run failed."""
        g = loop.observe(t, x)
        for i, value in enumerate(g):
            if value >= 0:
                continue
            if i in kinds and o.contact_grace > 0:
                if loop.sign[i] > 0:
                    open_(i, t)
                else:
                    close(i, t)
                continue
            outcome, detail = loop.failure_detail(i, x)
            fail(t, x, outcome, f"{when}: {detail}")
            return False
        return True

    t, x = float(t0), np.array(x0, dtype=float)
    pending_push = o.push is not None and o.push[0] >= t0
    tick = 0
    discrete = loop.discrete
    period = 1.0 / o.control_rate if discrete else math.inf
    loop.sign[:] = [1.0] * 7
    try:
        if discrete:
            loop.control_update(x)
            tick = 1
        if not check(t, x, "at the start"):
            return _finish(rec, integ, loop)
        while True:
            seg_end = t_end
            if discrete:
                seg_end = min(seg_end, t0 + tick * period)
            if pending_push:
                seg_end = min(seg_end, o.push[0])
            for ep in episodes.values():
                seg_end = min(seg_end, ep["start"] + o.contact_grace)
            t, x, event = integ.run(t, x, seg_end, loop.observe, grid, emit)
            if event == 0:
                loop.dyn.set_state(x[:5], x[5:])
                eh, ev = loop.dyn.swing_foot()
                if ev < -1e-7:
                    fail(
                        t,
                        x,
                        "scuffing",
                        f"swing foot {ev * 1e3:.2f} mm below the ground as it passes the "
                        "stance foot",
                    )
                    break
                if record_samples:
                    emit(t, x)
                for i in list(episodes):  # the stance foot lifts off: its episode ends
                    close(i, t)
                x, info = _impact(loop, x, o.ground_friction)
                info["time"] = t
                info["step_length"] = eh
                rec.impacts.append(info)
                state["step"] += 1
                if discrete:
                    loop.u_hold = loop.u_hold[[2, 3, 0, 1]].copy()
                if not info["valid"]:
                    failed = [k for k in ("normal_ok", "friction_ok", "liftoff_ok") if not info[k]]
                    fail(
                        t,
                        x,
                        "invalid_impact",
                        f"impact at t = {t:.4f} s violates {', '.join(failed)}: impulse "
                        f"{np.round(info['impulse'], 3).tolist()} N·s, trailing foot "
                        f"velocity {np.round(info['trailing_foot_velocity'], 3).tolist()} m/s",
                    )
                    break
                if max_impacts is not None and len(rec.impacts) >= max_impacts:
                    if record_samples:
                        emit(t, x)
                    break
                if record_samples:
                    emit(t, x)
                if not check(t, x, "just after the impact"):
                    break
                continue
            if event in kinds and o.contact_grace > 0:
                if loop.sign[event] > 0:
                    open_(event, t)
                else:
                    close(event, t)
                continue
            if event > 0:
                outcome, detail = loop.failure_detail(event, x)
                fail(t, x, outcome, detail)
                break
            lasting = [
                i for i, ep in episodes.items() if t >= ep["start"] + o.contact_grace - 1e-12
            ]
            if lasting:
                i = lasting[0]
                start = episodes[i]["start"]
                loop.sign[i] = 1.0
                _, detail = loop.failure_detail(i, x)
                loop.sign[i] = -1.0
                fail(
                    t,
                    x,
                    kinds[i],
                    f"{detail}, lasting since t = {start:.4f} s (longer than the "
                    f"{o.contact_grace * 1e3:g} ms grace)",
                )
                break
            if pending_push and t >= o.push[0]:
                pending_push = False
                if record_samples:
                    emit(t, x)
                x, info = _push(loop, x, o.push[1], o.ground_friction)
                info["time"] = t
                rec.pushes.append(info)
                if record_samples:
                    emit(t, x)
                if o.check_stance_force and not info["valid"]:
                    fail(
                        t,
                        x,
                        "push_contact",
                        f"push {o.push[1]:g} N·s needs a ground impulse "
                        f"{np.round(info['ground_impulse'], 3).tolist()} N·s",
                    )
                    break
                if not check(t, x, "just after the push"):
                    break
                continue
            if t >= t_end:
                for i in list(episodes):
                    close(i, t)
                if record_samples:
                    emit(t, x)
                break
            if discrete and t >= t0 + tick * period - 1e-12:
                loop.control_update(x)
                tick += 1
    except _StopError as stop:
        fail(integ.t, x, stop.outcome, stop.detail)
    return _finish(rec, integ, loop)


def _finish(rec: _Record, integ, loop: _ClosedLoop) -> _Record:
    rec.stats = {"steps": integ.steps, "rejected": integ.rejected, "evaluations": integ.evaluations}
    rec.u, rec.force = loop.batch_outputs(rec.x, rec.u)
    return rec


def _impact(loop: _ClosedLoop, x: np.ndarray, mu: float) -> tuple[np.ndarray, dict]:
    """Impact map (12) + relabelling at the pre-impact state x; returns (x⁺, record)."""
    q, dq = x[:5], x[5:]
    model = loop.model
    if loop.dyn.armature:
        dqe, impulse, _ = loop.dyn.impact(q, dq)
        # trailing (former stance) foot velocity: its Jacobian at q
        loop.dyn.set_state(q, dq)
        Jst = loop.dyn._J  # ∂(stance foot − hip)/∂q
        trailing = dqe[:2] + Jst @ dqe[2:]
        q_plus = model.relabel(q)
        dq_plus = model.relabel(dqe[2:])
        normal_ok = bool(impulse[1] > 0)
        friction_ok = bool(abs(impulse[0]) <= mu * impulse[1])
        liftoff_ok = bool(trailing[1] > 0)
    else:
        imp = model.impact(q, dq, friction=mu)
        q_plus, dq_plus, impulse = imp.q, imp.dq, imp.impulse
        trailing = imp.trailing_foot_velocity
        normal_ok, friction_ok, liftoff_ok = imp.normal_ok, imp.friction_ok, imp.liftoff_ok
    info = {
        "impulse": np.asarray(impulse, dtype=float),
        "trailing_foot_velocity": np.asarray(trailing, dtype=float),
        "normal_ok": bool(normal_ok),
        "friction_ok": bool(friction_ok),
        "liftoff_ok": bool(liftoff_ok),
        "valid": bool(normal_ok and friction_ok and liftoff_ok),
        "x_minus": np.array(x, dtype=float),
        "x_plus": np.concatenate([q_plus, dq_plus]),
    }
    return info["x_plus"].copy(), info


def _push(loop: _ClosedLoop, x: np.ndarray, impulse: float, mu: float) -> tuple[np.ndarray, dict]:
    """Horizontal impulse P at the hip joint centre with the stance foot pinned.

    ``dq⁺ = dq⁻ + M⁻¹ J_hipᵀ (P, 0)``, J_hip = ∂(hip x, hip z)/∂q (the first two rows of
    J_φ). The hip joint centre is a point of the HAT (pelvis), so the push acts on the trunk;
    the whole-body inertia (trunk included) is in M. The ground's reaction impulse at the stance
    foot follows from the extended momentum balance, ``Λ = (M_e Δq̇_e)[x, z] − (P, 0)``; the push
    is invalid when Λ pulls (Λ_z < 0) or leaves the friction cone (a failure, ``push_contact``,
    when the contact checks are on).
    """
    dyn = loop.dyn
    q, dq = x[:5], x[5:]
    dyn.set_state(q, dq)
    M, Jphi, Me = dyn.mass_matrix()
    P = np.array([impulse, 0.0])
    J_hip = Jphi[:2]
    ddq = np.linalg.solve(M, J_hip.T @ P)
    dq_plus = dq + ddq
    ground = (Me @ (Jphi @ ddq))[:2] - P
    valid = bool(ground[1] >= 0 and abs(ground[0]) <= mu * ground[1]) or bool(
        np.allclose(ground, 0.0, atol=1e-12)
    )
    info = {
        "impulse": float(impulse),
        "ground_impulse": ground,
        "valid": valid,
        "x_minus": np.array(x, dtype=float),
        "x_plus": np.concatenate([q, dq_plus]),
    }
    return info["x_plus"].copy(), info


def _make_simulation(rec: _Record, model, gait, controller, options: _Options) -> Simulation:
    from . import __version__

    n = len(rec.t)
    x = np.array(rec.x).reshape(n, 10)
    legs = ("left", "right")
    first = legs.index(model.stance_leg)
    step = np.array(rec.step, dtype=int)
    stance = np.array([legs[(first + k) % 2] for k in step], dtype="<U5")
    impacts = rec.impacts
    t_imp = np.array([i["time"] for i in impacts], dtype=float)
    starts = np.concatenate([[0.0], t_imp[:-1]]) if len(t_imp) else np.zeros(0)
    describe = getattr(controller, "describe", None)
    cinfo = (
        describe()
        if callable(describe)
        else {"name": getattr(controller, "__name__", type(controller).__name__)}
    )
    inputs = {
        "duration": options.duration,
        "options": options.to_dict(),
        "controller": cinfo,
        "gait": {
            "step_period": gait.step_period,
            "step_length": gait.step_length,
            "speed": gait.speed,
            "phase_range": list(gait.phase_range),
            "child": gait.child,
            "fit": gait.fit,
            "version": gait.version,
        },
        "model": {"stance_leg": model.stance_leg, "same_as_gait": model.urdf == gait.urdf},
        "initial_state": rec.x[0].tolist() if n else None,
    }
    return Simulation(
        t=np.array(rec.t, dtype=float),
        q=x[:, :5].copy(),
        dq=x[:, 5:].copy(),
        u=np.asarray(rec.u, dtype=float).reshape(n, 4),
        stance_force=np.asarray(rec.force, dtype=float).reshape(n, 2),
        stance_leg=stance,
        step=step,
        impact_times=t_imp,
        step_periods=t_imp - starts,
        step_lengths=np.array([i["step_length"] for i in impacts], dtype=float),
        impact_impulses=np.array([i["impulse"] for i in impacts], dtype=float).reshape(-1, 2),
        impact_flags=np.array(
            [[i["normal_ok"], i["friction_ok"], i["liftoff_ok"]] for i in impacts], dtype=bool
        ).reshape(-1, 3),
        trailing_foot_velocities=np.array(
            [i["trailing_foot_velocity"] for i in impacts], dtype=float
        ).reshape(-1, 2),
        pre_impact_states=np.array([i["x_minus"] for i in impacts], float).reshape(-1, 10),
        post_impact_states=np.array([i["x_plus"] for i in impacts], float).reshape(-1, 10),
        push_records=[
            {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in p.items()}
            for p in rec.pushes
        ],
        contact_episodes=list(rec.contact_episodes),
        outcome=rec.outcome,
        failure_time=rec.failure_time,
        failure_detail=rec.detail,
        inputs=inputs,
        stats=rec.stats,
        version=__version__,
        gait=gait,
        model=model,
    )


# ---------------------------------------------------------------------------------------
# Simulation result
# ---------------------------------------------------------------------------------------
@dataclass(eq=False)
class Simulation:
    """A closed-loop simulation: samples, steps, impacts, outcome and the inputs that made it.

    Attributes:
        t: sample times (N,) [s]; equal consecutive times at impacts and pushes (the states
            just before and just after).
        q, dq: pinned state (N, 5) [rad, rad/s] (torso pitch, stance hip, stance knee, swing
            hip, swing knee), relabelled at each impact.
        u: actuator torques (N, 4) [N·m] (stance hip, stance knee, swing hip, swing knee),
            after saturation, before friction; the held torques for a discrete controller.
        stance_force: stance-foot ground force (N, 2) [N] (x, z).
        stance_leg: physical stance leg per sample ("left"/"right").
        step: index of the step each sample belongs to (N,).
        impact_times, step_periods, step_lengths: per completed step (K,) [s, s, m]; step k
            runs from the previous impact (or t = 0) to ``impact_times[k]``.
        impact_impulses: (F^T, F^N) per impact (K, 2) [N·s]; impact_flags: (normal_ok,
            friction_ok, liftoff_ok) (K, 3); trailing_foot_velocities (K, 2) [m/s];
            pre_impact_states, post_impact_states: (K, 10) [rad, rad/s].
        push_records: the pushes (time, impulse, ground impulse, validity, states).
        contact_episodes: tolerated stance-contact violations (kind "stance_liftoff" or
            "stance_slip", start and end [s], step), see ``contact_grace`` of :func:`simulate`.
        outcome: one of ``OUTCOMES``; failure_time [s] (None when completed);
            failure_detail: what exactly failed.
        inputs: duration, options, controller (name, gains), gait summary, model facts.
        stats: integrator statistics. version: pedexo version.
        gait, model: the Gait and BipedModel (not saved; rebuilt from the file on load).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    stance_force: np.ndarray
    stance_leg: np.ndarray
    step: np.ndarray
    impact_times: np.ndarray
    step_periods: np.ndarray
    step_lengths: np.ndarray
    impact_impulses: np.ndarray
    impact_flags: np.ndarray
    trailing_foot_velocities: np.ndarray
    pre_impact_states: np.ndarray
    post_impact_states: np.ndarray
    push_records: list = field(default_factory=list)
    contact_episodes: list = field(default_factory=list)
    outcome: str = "completed"
    failure_time: float | None = None
    failure_detail: str = ""
    inputs: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    version: str = ""
    gait: Any = None
    model: Any = None

    # -- simple accessors ---------------------------------------------------------------
    @property
    def completed(self) -> bool:
        """True when the simulation ran to the end without a failure."""
        return self.outcome == "completed"

    @property
    def duration(self) -> float:
        """Simulated time [s] (up to the failure, if any)."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def step_speeds(self) -> np.ndarray:
        """Average speed per completed step (K,) [m/s]."""
        return self.step_lengths / self.step_periods

    @property
    def impacts(self) -> list[dict[str, Any]]:
        """One dict per impact: time, impulse, flags, validity, trailing-foot velocity."""
        out = []
        for k in range(len(self.impact_times)):
            flags = self.impact_flags[k]
            out.append(
                {
                    "time": float(self.impact_times[k]),
                    "impulse": self.impact_impulses[k].copy(),
                    "normal_ok": bool(flags[0]),
                    "friction_ok": bool(flags[1]),
                    "liftoff_ok": bool(flags[2]),
                    "valid": bool(flags.all()),
                    "trailing_foot_velocity": self.trailing_foot_velocities[k].copy(),
                }
            )
        return out

    def step_rows(self, k: int) -> np.ndarray:
        """Sample indices of step k, from its post-impact to its pre-impact row."""
        return np.flatnonzero(self.step == k)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return JOINTS

    # -- steady state -------------------------------------------------------------------
    def steady_state_period(self, last: int = 3) -> float:
        """Mean period of the last ``last`` completed steps [s] (NaN without steps)."""
        if len(self.step_periods) == 0:
            return math.nan
        return float(np.mean(self.step_periods[-last:]))

    def transient_steps(self, tolerance: float = 1e-3, last: int = 3) -> int | None:
        """Number of steps before |T_k − T_ss| < ``tolerance`` [s] holds for good.

        ``None`` when even the last steps are not within the tolerance of their mean (the
        simulation did not settle).
        """
        periods = self.step_periods
        if len(periods) < 2:
            return None
        ss = self.steady_state_period(last)
        ok = np.abs(periods - ss) < tolerance
        if not ok[-1]:
            return None
        bad = np.flatnonzero(~ok)
        return int(bad[-1] + 1) if bad.size else 0

    def steady_steps(self, tolerance: float = 1e-3, last: int = 3) -> np.ndarray:
        """Indices of the completed steps after the transient (the last ``last`` if none)."""
        k = self.transient_steps(tolerance, last)
        n = len(self.step_periods)
        if k is None:
            k = max(0, n - last)
        return np.arange(k, n)

    def steady_state_step(self, k: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(τ, q) of a completed step (default the last) in normalized time τ ∈ [0, 1]:
        τ (n,), q (n, 5) [rad], from its post-impact to its pre-impact row."""
        n = len(self.step_periods)
        if n == 0:
            raise PedexoError("the simulation has no completed step")
        if k is None:
            k = n - 1
        if not -n <= k < n:
            raise OutOfRangeError("step", k, -n, n - 1)
        rows = self.step_rows(k % n)
        tk = self.t[rows]
        return (tk - tk[0]) / (tk[-1] - tk[0]), self.q[rows].copy()

    # -- errors -------------------------------------------------------------------------
    def reference(self) -> np.ndarray:
        """h(s(q)) at the samples (N, 4) [rad], the phase measured on the gait's model."""
        from .controllers import Manifold

        gait = self.gait
        man = Manifold(gait)
        low, high = gait.phase_range
        theta = np.array([gait.model.phase_variable(q) for q in self.q])
        s = (theta - low) / (high - low)
        return np.array([man.evaluate(v)[0] for v in s]).reshape(-1, 4)

    def joint_ranges(self) -> np.ndarray:
        """Range of each actuated joint over the gait's step (4,) [deg] (percent base)."""
        qa = self.gait.q[:, 1:]
        return np.degrees(qa.max(axis=0) - qa.min(axis=0))

    def rms_errors(
        self,
        against: str = "reference",
        steps: Sequence[int] | None = None,
    ) -> dict[str, np.ndarray]:
        """RMS tracking errors of the actuated joints over steady-state steps.

        Args:
            against: ``"reference"``: e = h(s(q)) − q_a at the samples (time-weighted);
                ``"optimized"``: each step normalized to τ ∈ [0, 1] and compared with the
                gait's trajectory q_a(τ T_gait) (Figure 7 of the paper).
            steps: which completed steps (default :meth:`steady_steps`).

        Returns:
            ``{"deg": (4,), "percent": (4,)}``, percent of :meth:`joint_ranges`.
        """
        from scipy.integrate import trapezoid

        if steps is None:
            steps = self.steady_steps()
        steps = list(steps)
        if not steps:
            nan = np.full(4, np.nan)
            return {"deg": nan, "percent": nan}
        if against == "reference":
            ref = self.reference()
            num, den = np.zeros(4), 0.0
            for k in steps:
                rows = self.step_rows(k)
                e = ref[rows] - self.q[rows, 1:]
                num += trapezoid(e**2, self.t[rows], axis=0)
                den += self.t[rows[-1]] - self.t[rows[0]]
            rms = np.sqrt(num / den)
        elif against == "optimized":
            from scipy.interpolate import CubicHermiteSpline

            gait = self.gait
            spline = CubicHermiteSpline(
                gait.t / gait.step_period, gait.q[:, 1:], gait.dq[:, 1:] * gait.step_period
            )
            tau = np.linspace(0.0, 1.0, 1001)
            target = spline(tau)
            sq = []
            for k in steps:
                rows = self.step_rows(k)
                tk = self.t[rows]
                tn = (tk - tk[0]) / (tk[-1] - tk[0])
                tn, keep = np.unique(tn, return_index=True)
                sim = np.column_stack(
                    [np.interp(tau, tn, self.q[rows[keep], 1 + j]) for j in range(4)]
                )
                sq.append(trapezoid((sim - target) ** 2, tau, axis=0))
            rms = np.sqrt(np.mean(sq, axis=0))
        else:
            raise InvalidInputError("against", against, "'reference' or 'optimized'")
        deg = np.degrees(rms)
        return {"deg": deg, "percent": 100.0 * deg / self.joint_ranges()}

    # -- torques and contact --------------------------------------------------------------
    def torque_summary(self, steps: Sequence[int] | None = None) -> dict[str, Any]:
        """Peak and RMS torques against the actuator ratings.

        Per pinned joint (stance hip, stance knee, swing hip, swing knee) over the whole run
        (peak) and over the steady steps (RMS, time-weighted); per physical motor (left/right
        hip/knee) over the steady steps, each motor alternating between stance and swing.
        """
        from scipy.integrate import trapezoid

        from .exoskeleton import actuator

        act = actuator()
        if steps is None:
            steps = self.steady_steps()
        steps = list(steps)
        peak = np.max(np.abs(self.u), axis=0) if len(self.u) else np.full(4, np.nan)
        num, den = np.zeros(4), 0.0
        motors = {
            f"{leg}_{part}": [0.0, 0.0] for leg in ("left", "right") for part in ("hip", "knee")
        }
        for k in steps:
            rows = self.step_rows(k)
            tk = self.t[rows]
            sq = trapezoid(self.u[rows] ** 2, tk, axis=0)
            num += sq
            den += tk[-1] - tk[0]
            stance = self.stance_leg[rows[0]]
            swing = "right" if stance == "left" else "left"
            for j, (leg, part) in enumerate(
                ((stance, "hip"), (stance, "knee"), (swing, "hip"), (swing, "knee"))
            ):
                m = motors[f"{leg}_{part}"]
                m[0] = max(m[0], float(np.max(np.abs(self.u[rows, j]))))
                m[1] += float(sq[j])
        rms = np.sqrt(num / den) if den > 0 else np.full(4, np.nan)
        motor_rms = {k: (math.sqrt(v[1] / den) if den > 0 else math.nan) for k, v in motors.items()}
        return {
            "peak": peak,
            "rms": rms,
            "peak_rating": act.peak_torque,
            "continuous_rating": act.continuous_torque,
            "peak_ratio": peak / act.peak_torque,
            "rms_ratio": rms / act.continuous_torque,
            "motor_peak": {k: v[0] for k, v in motors.items()},
            "motor_rms": motor_rms,
        }

    def contact_margins(self, friction: float | None = None) -> dict[str, float]:
        """Stance-contact margins over the run.

        Smallest stance normal force [N], smallest friction margin μF_z − |F_x| [N], largest
        |F_x|/F_z over the samples that push (F_z > 0), the time with F_z ≤ 0 or outside the
        cone [s] (from the samples), and over the impacts the smallest normal impulse [N·s],
        impulse friction margin [N·s] and trailing-foot lift-off velocity [m/s].
        """
        mu = float(
            self.inputs.get("options", {}).get("ground_friction", 0.6)
            if friction is None
            else friction
        )
        out: dict[str, float] = {}
        if len(self.t):
            fx, fz = self.stance_force[:, 0], self.stance_force[:, 1]
            pushing = fz > 0
            bad = ~pushing | (np.abs(fx) > mu * fz)
            dt = np.diff(self.t)
            out["min_normal_force"] = float(fz.min())
            out["min_friction_margin"] = float(np.min(mu * fz - np.abs(fx)))
            out["max_friction_ratio"] = (
                float(np.max(np.abs(fx[pushing]) / fz[pushing])) if pushing.any() else math.inf
            )
            out["violation_time"] = float(np.sum(dt[bad[:-1]]))
        if len(self.impact_impulses):
            it, inn = self.impact_impulses[:, 0], self.impact_impulses[:, 1]
            out["min_impulse_normal"] = float(inn.min())
            out["min_impulse_friction_margin"] = float(np.min(mu * inn - np.abs(it)))
            out["min_trailing_liftoff_velocity"] = float(self.trailing_foot_velocities[:, 1].min())
        return out

    def metrics(self) -> dict[str, Any]:
        """Everything the command line prints (JSON-ready values)."""

        def plain(v):
            if isinstance(v, np.ndarray):
                return v.tolist()
            if isinstance(v, dict):
                return {k: plain(w) for k, w in v.items()}
            return v

        steady = self.steady_steps()
        out = {
            "outcome": self.outcome,
            "failure_time": self.failure_time,
            "failure_detail": self.failure_detail,
            "steps": len(self.step_periods),
            "step_periods": self.step_periods.tolist(),
            "step_lengths": self.step_lengths.tolist(),
            "step_speeds": self.step_speeds.tolist() if len(self.step_periods) else [],
            "steady_state_period": self.steady_state_period(),
            "optimized_period": float(self.gait.step_period) if self.gait is not None else None,
            "transient_steps": self.transient_steps(),
            "steady_steps": steady.tolist(),
        }
        if len(steady) and self.gait is not None:
            out["rms_reference"] = plain(self.rms_errors("reference", steady))
            out["rms_optimized"] = plain(self.rms_errors("optimized", steady))
            out["torques"] = plain(self.torque_summary(steady))
        out["contact"] = self.contact_margins()
        return out

    # -- playback -------------------------------------------------------------------------
    def world_trajectory(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (M,), q_pin (M, 7)): Pinocchio configurations in the world for playback.

        The stance foot sits at (x_k, 0), x_k accumulating the step lengths; the legs are
        mapped to their physical sides at each step; duplicate impact rows are dropped (the
        post-impact one kept). Columns follow the Pinocchio model's joint order
        ``model.model.names[1:]`` (root_x, root_z, root_pitch, left_hip, left_knee, right_hip,
        right_knee for pedexo's URDF).
        """
        keep = np.ones(len(self.t), dtype=bool)
        keep[:-1] = np.diff(self.t) > 0
        foot_x = np.concatenate([[0.0], np.cumsum(self.step_lengths)])
        return _world(
            self.model, self.t[keep], self.q[keep], self.stance_leg[keep], foot_x[self.step[keep]]
        )

    # -- files ----------------------------------------------------------------------------
    _ARRAYS = (
        "t",
        "q",
        "dq",
        "u",
        "stance_force",
        "stance_leg",
        "step",
        "impact_times",
        "step_periods",
        "step_lengths",
        "impact_impulses",
        "impact_flags",
        "trailing_foot_velocities",
        "pre_impact_states",
        "post_impact_states",
    )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an NPZ file (arrays + a JSON ``metadata`` entry + the gait and URDF texts),
        through a temporary file in the same folder and a rename."""
        from .gait import _jsonable

        target = Path(path)
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "pedexo_version": self.version,
            "units": "SI: s, rad, rad/s, N·m, N, N·s, m",
            "coordinates": ["torso_pitch", *JOINTS],
            "outcome": self.outcome,
            "failure_time": self.failure_time,
            "failure_detail": self.failure_detail,
            "inputs": self.inputs,
            "stats": self.stats,
            "push_records": self.push_records,
            "contact_episodes": self.contact_episodes,
        }
        arrays = {name: np.asarray(getattr(self, name)) for name in self._ARRAYS}
        arrays["metadata"] = np.array(json.dumps(_jsonable(meta), allow_nan=False))
        if self.gait is not None:
            arrays["gait_json"] = np.array(json.dumps(_jsonable(self.gait.to_dict())))
        if self.model is not None and self.model.urdf is not None:
            arrays["model_urdf"] = np.array(self.model.urdf)
            arrays["model_stance_leg"] = np.array(self.model.stance_leg)
        write_atomic(target, lambda stream: np.savez_compressed(stream, **arrays), binary=True)
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Simulation:
        """Read a file written by :meth:`save` (gait and model rebuilt from their texts)."""
        from .gait import Gait

        try:
            with np.load(path, allow_pickle=False) as data:
                contents = {k: data[k] for k in data.files}
        except (OSError, ValueError) as error:
            raise PedexoError(f"cannot read {path} as a pedexo simulation: {error}") from None
        if "metadata" not in contents:
            raise PedexoError(f"{path} is not a pedexo simulation file")
        meta = json.loads(str(contents["metadata"]))
        if meta.get("format") != FORMAT:
            raise InvalidInputError("simulation file", meta.get("format"), f"format {FORMAT!r}")
        gait = None
        if "gait_json" in contents:
            gait = Gait.from_dict(json.loads(str(contents["gait_json"])))
        model = None
        if "model_urdf" in contents:
            from .biped import BipedModel

            urdf = str(contents["model_urdf"])
            leg = str(contents.get("model_stance_leg", "left"))
            if gait is not None and urdf == gait.urdf and leg == gait.model.stance_leg:
                model = gait.model
            else:
                model = BipedModel.from_urdf(urdf, stance_leg=leg)
        arrays = {name: contents[name] for name in cls._ARRAYS}
        return cls(
            **arrays,
            push_records=meta.get("push_records", []),
            contact_episodes=meta.get("contact_episodes", []),
            outcome=meta["outcome"],
            failure_time=meta.get("failure_time"),
            failure_detail=meta.get("failure_detail", ""),
            inputs=meta.get("inputs", {}),
            stats=meta.get("stats", {}),
            version=meta.get("pedexo_version", ""),
            gait=gait,
            model=model,
        )


# ---------------------------------------------------------------------------------------
# World-frame trajectories
# ---------------------------------------------------------------------------------------
def _world(model, t, q, stance_leg, foot_x) -> tuple[np.ndarray, np.ndarray]:
    pm = model.model
    root = [pm.joints[pm.getJointId(n)].idx_q for n in ("root_x", "root_z", "root_pitch")]
    joint = {
        f"{leg}_{part}": pm.joints[pm.getJointId(f"{leg}_{part}")].idx_q
        for leg in ("left", "right")
        for part in ("hip", "knee")
    }
    out = np.zeros((len(t), pm.nq))
    for i in range(len(t)):
        qe = model.extended(q[i])
        stance = str(stance_leg[i])
        swing = "right" if stance == "left" else "left"
        out[i, root[0]] = foot_x[i] + qe[0]
        out[i, root[1]] = qe[1]
        out[i, root[2]] = qe[2]
        out[i, joint[f"{stance}_hip"]] = qe[3]
        out[i, joint[f"{stance}_knee"]] = qe[4]
        out[i, joint[f"{swing}_hip"]] = qe[5]
        out[i, joint[f"{swing}_knee"]] = qe[6]
    return np.asarray(t, dtype=float), out


def gait_world_trajectory(gait: Gait, steps: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """(times, q_pin (M, 7)) of ``steps`` repetitions of the gait's step in the world.

    The legs alternate (first stance leg: ``gait.model.stance_leg``), each step's stance foot
    sits where the previous swing foot landed, and the duplicated sample at each step boundary
    is dropped. Columns follow the Pinocchio model's joint order (see
    :meth:`Simulation.world_trajectory`).
    """
    if int(steps) < 1:
        raise InvalidInputError("steps", steps, "a positive number of steps")
    model = gait.model
    legs = ("left", "right")
    first = legs.index(model.stance_leg)
    n = len(gait.t)
    T, L = gait.step_period, gait.step_length
    ts, qs, ls, fx = [], [], [], []
    for k in range(int(steps)):
        rows = slice(0, n if k == steps - 1 else n - 1)
        ts.append(gait.t[rows] - gait.t[0] + k * T)
        qs.append(gait.q[rows])
        ls.extend([legs[(first + k) % 2]] * len(gait.t[rows]))
        fx.append(np.full(len(gait.t[rows]), k * L))
    return _world(model, np.concatenate(ts), np.concatenate(qs), np.array(ls), np.concatenate(fx))
