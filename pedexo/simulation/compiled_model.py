"""The closed loop of model + phase controller as CasADi expressions, for the compiled loop.

:class:`CompiledModel` writes the swing phase (10) of a :class:`~pedexo.BipedModel` (point or
rocker feet) and the torques of a :class:`~pedexo.simulation.controllers.PhasePD` or
:class:`~pedexo.simulation.controllers.FeedforwardPD` (with the options' saturation and
actuator friction) as CasADi graphs, from the same Pinocchio model data as
:class:`~pedexo.dynamics.BipedCasadi` (:class:`~pedexo.dynamics.casadi_rbd.CasadiDynamics`).
:mod:`pedexo.simulation.compiled_loop` builds the Dormand–Prince loop on them.

The pinned dynamics come from one extended inverse-dynamics expression,
``τ_e(q, q̇, q̈) = M_e q̈_e + h_e`` with q_e = (hip x, hip z, q) and the stance foot at the
origin: ``M q̈ + b = B u`` with ``M q̈ + b = J_φᵀ τ_e`` (10), and the stance-foot force is
``F = τ_e[:2] = M_fq q̈ + b_f``. The stance foot's free acceleration (its contact removed)
follows without a second solve: in the coordinates (foot, q) the contact Jacobian is [I, 0],
so ``a_free = −Λ⁻¹ F`` with the operational-space inertia ``Λ = m I₂ − M_fq M⁻¹ M_fqᵀ`` (the
Schur complement; m the total mass) — the same quantity
:meth:`~pedexo.dynamics.PinnedDynamics.free_foot_acceleration` computes with Pinocchio's ABA.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..dynamics import BipedModel
from ..dynamics.casadi_rbd import CasadiDynamics
from ..dynamics.rocker import sole_offset_symbolic
from ..fitting import actuator
from .controllers import FeedforwardPD, PhasePD
from .events import Event
from .options import SimOptions

__all__ = ["CompiledModel", "supports"]

N_EVENTS = len(Event)


def supports(model: BipedModel, controller: object, options: SimOptions) -> bool:
    """True when the compiled loop can run this model, controller and options exactly.

    Point or rocker feet; a :class:`PhasePD` or :class:`FeedforwardPD` (exactly these
    classes, whose torques the graph reproduces) measuring the phase on a model of the same
    kinematics, or any controller when it is sampled (its torques are then held between
    ticks); the Dormand–Prince integrator.
    """
    if options.integrator != "dopri5":
        return False
    if not isinstance(controller, PhasePD) or type(controller) not in (PhasePD, FeedforwardPD):
        return False
    return controller.model.same_kinematics(model)


def _cholesky_solve(M: ca.SX, B: ca.SX) -> ca.SX:
    """M⁻¹ B for a symmetric positive definite M (n × n), by Cholesky (fewer operations than
    CasADi's general symbolic solve)."""
    n = M.shape[0]
    L: list[list[Any]] = [[None] * n for _ in range(n)]
    for j in range(n):
        s = M[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), ca.SX(0))
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = s / L[j][j]
    cols = []
    for c in range(B.shape[1]):
        y: list[Any] = []
        for i in range(n):
            y.append((B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i])
        x: list[Any] = [None] * n
        for i in reversed(range(n)):
            x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
        cols.append(ca.vertcat(*x))
    return ca.horzcat(*cols)


class CompiledModel:
    """CasADi functions of the closed loop (see the module).

    Attributes (``casadi.Function``):
        kinematics: x (10) → (θ [m], θ̇ [m/s]).
        dynamics: (x (10), τ (4) [N·m]) → (ẋ (10), F (2) [N], a_free (2) [m/s²], E (2) [m],
            hip height [m], θ̇ [m/s]): the swing phase (10) under joint torques τ, the
            stance-foot force, its free acceleration and the swing foot (E_h, E_v).
        torque: (x, θ, θ̇) → motor torque u (4) [N·m] (MX: the controller's tables are
            looked up by interval).
        joint_torque: (x, u) → τ = u − actuator friction (when ``options.friction``).
        rhs: (x, τ) → ẋ (10) alone.
        events: (x, τ, signs (8)) → (ẋ, the event functions of
            :meth:`~pedexo.simulation.closed_loop.ClosedLoop.observe` (8)).
    """

    def __init__(
        self, model: BipedModel, controller: object, options: SimOptions, h_min: float
    ) -> None:
        self.options = options
        self.dynamics, self.kinematics = _dynamics(model)
        x, u = ca.SX.sym("x", 10), ca.SX.sym("u", 4)
        tau = u - _friction(x[6:]) if options.friction else u
        self.joint_torque = ca.Function("joint_torque", [x, u], [tau], ["x", "u"], ["tau"])
        self.torque = _controller(controller, options)
        self.events = self._events(h_min)
        tau = ca.SX.sym("tau", 4)
        dx = self.dynamics(x, tau)[0]
        self.rhs = ca.Function("rhs", [x, tau], [dx], ["x", "tau"], ["dx"], {"cse": True})

    def _events(self, h_min: float) -> ca.Function:
        o = self.options
        x, tau, sign = ca.SX.sym("x", 10), ca.SX.sym("tau", 4), ca.SX.sym("sign", N_EVENTS)
        dx, F, a_free, E, height, theta_dot = self.dynamics(x, tau)
        g = [ca.SX(1.0)] * N_EVENTS
        g[Event.IMPACT] = ca.if_else(E[0] > 0, E[1], 1.0)
        g[Event.SCUFF] = ca.if_else(E[0] <= 0, E[1] + o.scuff_tolerance, 1.0)
        g[Event.PITCH] = o.fall_pitch - ca.fabs(x[0])
        g[Event.HEIGHT] = height - h_min
        g[Event.PHASE] = theta_dot - o.min_phase_rate
        if o.check_stance_force:
            g[Event.NORMAL] = sign[Event.NORMAL] * F[1]
            g[Event.FRICTION] = sign[Event.FRICTION] * (o.ground_friction * F[1] - ca.fabs(F[0]))
            g[Event.LIFTOFF] = -sign[Event.LIFTOFF] * a_free[1]
        return ca.Function(
            "events",
            [x, tau, sign],
            [dx, ca.vertcat(*g)],
            ["x", "tau", "sign"],
            ["dx", "g"],
            {"cse": True},
        )


def _dynamics(biped: BipedModel) -> tuple[ca.Function, ca.Function]:
    """(dynamics, kinematics) functions of :class:`CompiledModel`.

    A rocker foot (radius R, its frame the arc's centre) rolls without slipping on its sole
    and pivots about its heel or toe beyond it, a holonomic constraint: with the stance
    shank's absolute pitch φ = k·q the centre is at o(φ) over the foot's ground origin
    ((R φ, R) while rolling, :func:`~pedexo.dynamics.rocker.sole_offset`), so the hip is at
    o(φ) − p for the foot's frame p relative to the hip, and E gains o(φ_st) − o(φ_sw)
    (:meth:`~pedexo.BipedModel.swing_foot`). In the coordinates (c, q) with c that
    constraint (slip, height), c = 0, the contact Jacobian is still [I, 0]: F and a_free (the
    contact's acceleration c̈) follow as for a point foot (R = 0)."""
    pm = biped.model
    rbd = CasadiDynamics(pm)
    order = np.asarray(biped.pin_index)  # our extended index -> Pinocchio velocity index
    inverse = np.argsort(order)

    def to_pin(v: Any) -> Any:
        return ca.vertcat(*[v[int(i)] for i in inverse])

    def from_pin(v: Any) -> Any:
        return ca.vertcat(*[v[int(i)] for i in order])

    x, tau = ca.SX.sym("x", 10), ca.SX.sym("tau", 4)
    ddq = ca.SX.sym("ddq", 5)
    q, dq = x[:5], x[5:]
    qz = to_pin(ca.vertcat(0, 0, q))
    p_stance = rbd.frame_position(qz, f"{biped.stance_leg}_foot")
    p_swing = rbd.frame_position(qz, f"{biped.swing_leg}_foot")
    R = float(biped.foot_radius)
    phi_stance = ca.dot(ca.DM(np.asarray(biped.stance_pitch_gradient, float)), q)
    phi_swing = ca.dot(ca.DM(np.asarray(biped.swing_pitch_gradient, float)), q)
    heel, toe = biped.sole_pitch_range
    o_st = sole_offset_symbolic(phi_stance, R, heel, toe)
    o_sw = sole_offset_symbolic(phi_swing, R, heel, toe)
    qe = ca.vertcat(o_st[0] - p_stance[0], o_st[1] - p_stance[2], q)
    Jphi = ca.jacobian(qe, q)
    dqe = ca.mtimes(Jphi, dq)
    ddqe = ca.mtimes(ca.jacobian(dqe, q), dq) + ca.mtimes(Jphi, ddq)
    a_pin = to_pin(ddqe)
    tau_pin = rbd.rnea(to_pin(qe), to_pin(dqe), a_pin)
    armature = np.asarray(pm.armature, dtype=float)
    if np.any(armature):  # Pinocchio's dynamics add the armature to M's diagonal
        tau_pin = tau_pin + ca.DM(armature) * a_pin
    tau_e = from_pin(tau_pin)
    gen = ca.mtimes(Jphi.T, tau_e)  # M q̈ + b
    M = ca.jacobian(gen, ddq)
    M = 0.5 * (M + M.T)
    zero = ca.DM.zeros(5)
    b = ca.substitute(gen, ddq, zero)
    Mf = ca.jacobian(tau_e[:2], ddq)
    bf = ca.substitute(tau_e[:2], ddq, zero)
    rhs = ca.horzcat(ca.mtimes(ca.DM(biped.B), tau) - b, Mf.T)
    sol = _cholesky_solve(M, rhs)
    acc = sol[:, 0]
    mass = float(sum(inertia.mass for inertia in pm.inertias))
    Lam = mass * ca.DM.eye(2) - ca.mtimes(Mf, sol[:, 1:])
    F = ca.mtimes(Mf, acc) + bf
    det = Lam[0, 0] * Lam[1, 1] - Lam[0, 1] * Lam[1, 0]
    a_free = -ca.vertcat(Lam[1, 1] * F[0] - Lam[0, 1] * F[1], Lam[0, 0] * F[1] - Lam[1, 0] * F[0])
    a_free = a_free / det
    E = ca.vertcat(
        p_swing[0] - p_stance[0] + o_st[0] - o_sw[0], p_swing[2] - p_stance[2] + o_st[1] - o_sw[1]
    )
    dynamics = ca.Function(
        "pinned_dynamics",
        [x, tau],
        [ca.vertcat(dq, acc), F, a_free, E, qe[1], dqe[0]],
        ["x", "tau"],
        ["dx", "F", "a_free", "E", "hip_height", "theta_dot"],
        {"cse": True},
    )
    kinematics = ca.Function(
        "phase", [x], [qe[0], dqe[0]], ["x"], ["theta", "theta_dot"], {"cse": True}
    )
    return dynamics, kinematics


def _friction(w: ca.SX) -> ca.SX:
    """:func:`pedexo.fitting.actuator_friction` (its default parameters) on CasADi symbols."""
    a = actuator()
    tc, ts = a.coulomb_friction, a.static_friction
    level = tc + (ts - tc) * ca.exp(-((w / 0.1) ** 2))
    return a.viscous_friction * w + level * ca.tanh(w / 0.05)


def _lookup(name: str, rows: np.ndarray) -> ca.Function:
    """Row i of a table (n × k) at an integer index i (a linear interpolant evaluated at its
    grid points returns the rows exactly; one padding row keeps the last one inside)."""
    padded = np.vstack([rows, rows[-1:]])
    grid = np.arange(len(padded), dtype=float)
    return ca.interpolant(
        name, "linear", [grid], padded.ravel(order="C"), {"lookup_mode": ["exact"]}
    )


def _controller(controller: Any, options: SimOptions) -> ca.Function:
    """The motor torque u(x, θ, θ̇) of a PhasePD / FeedforwardPD as an MX function."""
    x = ca.MX.sym("x", 10)
    theta, theta_dot = ca.MX.sym("theta"), ca.MX.sym("theta_dot")
    span = controller.theta_span
    s = (theta - controller.theta_min) / span
    sd = theta_dot / span
    knots = np.asarray(controller.manifold.knots, dtype=float)
    coef = np.asarray(controller.manifold.coefficients, dtype=float)  # (pieces, m, 4)
    m = coef.shape[1]
    origin = np.concatenate([[knots[0]], knots])  # d = s − knots[i − 1] (i > 0), s − knots[0]
    table = np.hstack([coef.reshape(len(coef), -1), origin[: len(coef), None]])
    grid = np.concatenate([[knots[0] - 1.0], knots, [knots[-1] + 1.0]])
    i = ca.low(ca.DM(grid), s, {"lookup_mode": "binary"})
    row = _lookup("manifold_table", table)(i)
    c = ca.reshape(row[: m * 4], 4, m).T  # (m, 4)
    d = s - row[m * 4]
    h, dh = c[0, :].T, ca.MX.zeros(4)
    for k in range(1, m):  # Horner's scheme for h(d) and dh/dd together
        dh = dh * d + h
        h = h * d + c[k, :].T
    P, D = ca.DM(controller.P), ca.DM(controller.D)
    pd = P * (h - x[1:5]) + D * (dh * sd - x[6:10])
    if isinstance(controller, FeedforwardPD):
        ks = np.asarray(controller.feedforward_phases, dtype=float)
        ff_table = ca.interpolant(
            "feedforward",
            "linear",
            [ks],
            np.asarray(controller.feedforward_torques).ravel(order="C"),
            {"lookup_mode": ["binary"]},
        )
        ff = ff_table(ca.fmin(ca.fmax(s, ks[0]), ks[-1]))
        w = controller.impact_window
        if w > 0:
            pd = ca.if_else(s < w, ca.fmax(s, 0.0) / w, 1.0) * pd
        u = pd + ff
    else:
        u = pd
    if options.saturate:
        p = actuator().peak_torque
        u = ca.fmin(ca.fmax(u, -p), p)
    return ca.Function("torque", [x, theta, theta_dot], [u], ["x", "theta", "theta_dot"], ["u"])
