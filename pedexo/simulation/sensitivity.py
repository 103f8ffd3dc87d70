"""Exact sensitivities of one closed-loop step, for the Poincaré analysis.

A step is the swing phase ẋ = f(x) (10) from the post-impact state x⁺ until the swing foot
lands, g(x) = E_v(q) = 0 (14). Its sensitivity to x⁺ has three parts:

* the variational equations Φ̇ = A(x(t)) Φ, Φ(0) = Φ₀, with A = ∂f/∂x of the closed loop
  (:class:`~pedexo.simulation.jacobians.ClosedLoopJacobian`: Pinocchio's derivatives of the
  constrained dynamics and the controller's derivative);
* the event-time correction (saltation) at the impact surface: the landing time T moves with
  the initial state, ``∂x⁻/∂x⁺ = (I − f⁻ ∇gᵀ / (∇gᵀ f⁻)) Φ(T)``;
* the impact map (12) with the relabelling, whose Jacobian DΔ comes from Pinocchio's
  impulse-dynamics derivatives (:class:`~pedexo.simulation.jacobians.ImpactJacobian`).

The step is integrated in two passes. :func:`integrate_swing` integrates the state with a
Dormand–Prince 5(4) pair (the coefficients and step-size control of
:class:`scipy.integrate.RK45`, as the simulator's own loop) at the loop's tolerances, watches
every event function of :meth:`~pedexo.simulation.closed_loop.ClosedLoop.observe` as the
hybrid loop does (contact checks, falls, scuffing, the phase rate; a failure is a
:class:`~pedexo.errors.SolverError`), checks the landing impact, and keeps each step's dense
output: with the compiled inner loop, by running the hybrid loop itself for one step.
:func:`swing_sensitivity` then integrates Φ with the classical Runge–Kutta method on that
trajectory. The controllers' torques are piecewise polynomials of the phase: f is
continuous at their knots (``phase_breakpoints``) but A jumps there, and a Runge–Kutta step
across a jump of A is only first-order accurate. So Φ's steps end at the knot crossings
(located on the dense output to 1e-13 s), and A is evaluated one-sided: with the phase given
to the controller held inside the current piece.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import RK45
from scipy.optimize import brentq

from ..errors import SolverError
from .closed_loop import ClosedLoop
from .compiled_loop import CompiledDormandPrince, Layout
from .events import CONTACT_OUTCOMES, ContactEpisodes, Event
from .hybrid import HybridRun
from .jacobians import ClosedLoopJacobian, StanceKinematics
from .result import RunRecord

__all__ = [
    "SwingTrajectory",
    "integrate_swing",
    "step_sensitivity",
    "swing_record",
    "swing_sensitivity",
]


@dataclass(frozen=True)
class SwingTrajectory:
    """A swing phase from :func:`integrate_swing`: its steps' dense output and the landing.

    Attributes:
        x0: the initial state (10,); t_start, h, t_end: the steps (n,) [s] (a step cut by a
            tolerated contact event ends before t_start + h); y: their initial states
            (n, 10); Q: their dense-output coefficients (n, 10, 4); theta_end: θ at each
            step's end [m].
        x_minus: the state (10,) where the swing foot lands, at ``time`` [s]; step_length:
            E_h there [m]; impact: the landing's impact record (:meth:`ClosedLoop.impact`).
        breakpoints: the controller's phase knots θ [m] (sorted).
        rejected: rejected steps; evaluations: right-hand side calls.
    """

    x0: np.ndarray
    t_start: np.ndarray
    h: np.ndarray
    t_end: np.ndarray
    y: np.ndarray
    Q: np.ndarray
    theta_end: np.ndarray
    x_minus: np.ndarray
    time: float
    step_length: float
    impact: dict
    breakpoints: np.ndarray
    rejected: int
    evaluations: int

    @property
    def steps(self) -> int:
        """Accepted integrator steps."""
        return len(self.h)

    def state(self, t: float) -> np.ndarray:
        """x(t) (10,) from the dense output of the step that holds t [s]."""
        k = int(np.searchsorted(self.t_start, t, side="right")) - 1
        return self.dense(min(max(k, 0), len(self.h) - 1), t)

    def dense(self, k: int, t: float) -> np.ndarray:
        """x(t) (10,) from the dense output of step k (t [s] within it)."""
        h = float(self.h[k])
        r = (t - float(self.t_start[k])) / h
        r2 = r * r
        return self.y[k] + h * (self.Q[k] @ (r, r2, r2 * r, r2 * r2))


_A = [np.asarray(RK45.A[s, :s], dtype=float) for s in range(6)]
_B = np.asarray(RK45.B, dtype=float)
_E = np.asarray(RK45.E, dtype=float)
_P = np.asarray(RK45.P, dtype=float)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0


def _fail(outcome: str, detail: str) -> SolverError:
    """The error of a failed step, worded as the hybrid-loop map's."""
    return SolverError(
        f"Poincaré map: the step from the given state did not end in an impact ({outcome}: "
        f"{detail})",
        status=outcome,
    )


def _breakpoints(loop: ClosedLoop) -> np.ndarray:
    """The controller's phase knots θ [m], sorted, those within a nanometre merged."""
    get = getattr(loop.controller, "phase_breakpoints", None)
    knots = np.sort(np.asarray(get() if callable(get) else [], dtype=float))
    if len(knots) > 1:
        knots = knots[np.concatenate([[True], np.diff(knots) > 1e-9])]
    return knots


def integrate_swing(
    loop: ClosedLoop,
    x0: np.ndarray,
    t_max: float,
    *,
    rtol: float | None = None,
    atol: float | None = None,
) -> SwingTrajectory:
    """Integrate the closed loop's swing phase from x0 until the swing foot lands.

    Dormand–Prince 5(4) at ``rtol``, ``atol`` (default the loop's) and the loop's
    ``max_step`` (the step-size control of :class:`scipy.integrate.RK45`, whatever the loop's
    ``integrator``). A loop with a compiled inner loop (``loop.compiled``) runs its hybrid
    loop for one step and keeps the compiled steps' dense output; otherwise the steps run on
    ``loop.rhs`` here and end at the controller's phase knots, predicted from θ, θ̇, θ̈ (fewer
    rejected steps). The landing state is within about 2 × rtol of a converged one on the
    8-year-old's gaits (rtol 1e-5 to 1e-9); the two ways agree to about rtol.

    Raises:
        SolverError: the step fails as the hybrid loop would fail it (``status`` its
            outcome): an event function already violated at x0 or crossed on the way (fall,
            scuffing, phase rate, the contact checks with their grace), the swing foot below
            the ground as it lands, an invalid landing impact, or no landing by ``t_max`` [s].
    """
    o = loop.options
    rtol = o.rtol if rtol is None else float(rtol)
    atol = o.atol if atol is None else float(atol)
    if loop.compiled is not None:
        return _compiled_swing(loop, x0, t_max, rtol, atol)
    max_step = o.max_step
    fun, observe = loop.rhs, loop.observe
    knots = _breakpoints(loop)
    knot_list = knots.tolist()
    kin = StanceKinematics(loop.model)
    episodes = ContactEpisodes(float(o.contact_grace or 0.0))
    loop.contact_sign = episodes.sign
    reset = getattr(loop.controller, "reset", None)
    if callable(reset):
        reset()
    t, y = 0.0, np.array(x0, dtype=float)
    f = np.array(fun(t, y))
    g = observe(t, y)
    for i, value in enumerate(g):
        if value < 0:
            event = Event(i)
            if event in CONTACT_OUTCOMES and episodes.tolerated:
                episodes.toggle(event, t, 0)
                continue
            outcome, detail = loop.failure_detail(event, y)
            raise _fail(outcome, f"at the start: {detail}")
    evaluations = 1
    phase = _phase(kin, y, f)
    i_knot = bisect.bisect_right(knot_list, phase[0] + 1e-12)
    h = 1e-3
    K = np.empty((7, 10))
    C = RK45.C.tolist()
    steps: list[tuple[float, float, float, np.ndarray, np.ndarray, float]] = []
    rejected = 0
    while True:
        if t >= t_max:
            raise _fail("completed", f"no impact within {t_max:.2f} s")
        h = min(h, max_step, t_max - t)
        h_knot = _time_to(knot_list, i_knot, phase)
        retried = False
        while True:
            forced = h_knot is not None and h_knot < h
            h_use = h_knot if (forced and h_knot is not None) else h
            K[0] = f
            for s in range(1, 6):
                K[s] = fun(t + C[s] * h_use, y + h_use * (_A[s] @ K[:s]))
            y_new = y + h_use * (_B @ K[:6])
            f_new = np.array(fun(t + h_use, y_new))
            K[6] = f_new
            evaluations += 6
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            err = (_E @ K) * h_use / scale
            err_norm = math.sqrt(float(err @ err) / 10.0)
            if not math.isfinite(err_norm):
                raise _fail("integration_error", f"non-finite state near t = {t:.6f} s")
            if err_norm < 1.0:
                factor = _MAX_FACTOR if err_norm == 0 else _SAFETY * err_norm**-0.2
                factor = min(1.0 if retried else _MAX_FACTOR, factor)
                # a step cut short at a knot says nothing about the next step's size
                h_next = max(h, h_use * factor) if forced else h_use * factor
                break
            h = h_use * max(_MIN_FACTOR, _SAFETY * err_norm**-0.2)
            rejected += 1
            retried = True
            if h < 1e-14 * max(1.0, t):
                raise _fail("integration_error", f"step size underflow at t = {t:.6f} s")
        t_new = t + h_use
        Q = K.T @ _P
        g_new = observe(t_new, y_new)
        fired = [i for i in range(len(g_new)) if g_new[i] < 0.0 <= g[i]]
        if fired:
            t_stop, event, y_stop = _first_event(observe, fired, y, Q, t, h_use, t_new, y_new)
            theta_stop = kin.update(y_stop[:5], y_stop[5:])[0]
            steps.append((t, h_use, t_stop, y, Q, theta_stop))
            if event == Event.IMPACT:
                return _landed(loop, x0, steps, y_stop, t_stop, knots, rejected, evaluations)
            if event in CONTACT_OUTCOMES and episodes.tolerated:
                opened = episodes.open.get(event)
                if opened is not None and t_stop - opened.start > episodes.grace:
                    raise _lasting(loop, episodes, event, y_stop)
                episodes.toggle(event, t_stop, 0)
                t, y = t_stop, y_stop
                f = np.array(fun(t, y))
                evaluations += 1
                g = observe(t, y)
                phase = _phase(kin, y, f)
                i_knot = bisect.bisect_right(knot_list, phase[0] + 1e-12)
                h = h_next
                continue
            outcome, detail = loop.failure_detail(event, y_stop)
            raise _fail(outcome, detail)
        if episodes.open:
            lasting = episodes.lasting(t_new)
            if lasting is not None:
                raise _lasting(loop, episodes, lasting, y_new)
        phase = _phase(kin, y_new, f_new)
        steps.append((t, h_use, t_new, y, Q, phase[0]))  # y, Q: fresh arrays, never written
        i_knot = max(i_knot + 1 if forced else i_knot, bisect.bisect_right(knot_list, phase[0]))
        t, y, f, g, h = t_new, y_new, f_new, g_new, h_next


def _compiled_swing(
    loop: ClosedLoop, x0: np.ndarray, t_max: float, rtol: float, atol: float
) -> SwingTrajectory:
    """:func:`integrate_swing` by the hybrid loop on the compiled inner loop: one step, its
    checks and its landing impact are the hybrid loop's own."""
    run = HybridRun(loop, 0.0, t_max, 1, False, rtol=rtol, atol=atol)
    integrator = run.integrator
    assert isinstance(integrator, CompiledDormandPrince)  # loop.compiled is set
    record: list[np.ndarray] = []
    integrator.record = record
    rec = run.run(np.array(x0, dtype=float))
    if not rec.impacts or rec.outcome != "completed":
        raise _fail(rec.outcome, rec.detail or f"no impact within {t_max:.2f} s")
    impact = rec.impacts[0]
    L = Layout
    rows = np.concatenate(record)
    n = len(rows)
    theta_end = rows[:, L.O_THETA].copy()
    x_minus = np.array(impact["x_minus"], dtype=float)
    theta_end[-1] = StanceKinematics(loop.model).update(x_minus[:5], x_minus[5:])[0]
    return SwingTrajectory(
        x0=np.array(x0, dtype=float),
        t_start=rows[:, L.O_T].copy(),
        h=rows[:, L.O_H].copy(),
        t_end=rows[:, L.O_TN].copy(),
        y=rows[:, L.O_Y : L.O_Y + 10].copy(),
        Q=rows[:, L.O_Q : L.O_Q + 40].reshape(n, 4, 10).transpose(0, 2, 1).copy(),
        theta_end=theta_end,
        x_minus=x_minus,
        time=float(impact["time"]),
        step_length=float(impact["step_length"]),
        impact=impact,
        breakpoints=_breakpoints(loop),
        rejected=integrator.rejected,
        evaluations=integrator.evaluations,
    )


def _phase(kin: StanceKinematics, x: np.ndarray, f: np.ndarray) -> tuple[float, float, float]:
    """(θ, θ̇, θ̈) at x with ẋ = f: θ̈ = −(J̇ q̇ + J q̈)_x."""
    theta, theta_dot, J, dJ = kin.update(x[:5], x[5:])
    return theta, theta_dot, -float(dJ[0] @ x[5:] + J[0] @ f[5:])


def _time_to(knots: list[float], i: int, phase: tuple[float, float, float]) -> float | None:
    """Time [s] until θ reaches knots[i] from (θ, θ̇, θ̈) (second order), or None."""
    if i >= len(knots):
        return None
    theta, rate, acc = phase
    gap = knots[i] - theta
    disc = rate * rate + 2.0 * acc * gap
    if gap <= 0 or rate <= 0 or disc < 0:
        return None
    return 2.0 * gap / (rate + math.sqrt(disc))


def _first_event(
    observe: Callable[[float, np.ndarray], list[float]],
    fired: list[int],
    y: np.ndarray,
    Q: np.ndarray,
    t: float,
    h: float,
    t_new: float,
    y_new: np.ndarray,
) -> tuple[float, Event, np.ndarray]:
    """(time, event, state) of the earliest crossing in the step [t, t_new], located by
    Brent's method on the step's dense output, on the far side of the crossing."""

    def dense(tt: float) -> np.ndarray:
        r = (tt - t) / h
        return y + h * (Q @ np.array((r, r * r, r**3, r**4)))

    t_stop, event = t_new, -1
    for i in fired:

        def gi(tt: float, i: int = i) -> float:
            return observe(tt, dense(tt))[i]

        root = brentq(gi, t, t_new, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=200)
        while root < t_new and gi(root) >= 0:
            root = min(t_new, root + 1e-13)
        if event < 0 or root < t_stop:
            t_stop, event = root, i
    return t_stop, Event(event), (y_new if t_stop == t_new else dense(t_stop))


def _lasting(
    loop: ClosedLoop, episodes: ContactEpisodes, event: Event, x: np.ndarray
) -> SolverError:
    episodes.sign[event] = 1.0  # the detail reads the real force
    _, detail = loop.failure_detail(event, x)
    return _fail(
        CONTACT_OUTCOMES[event], f"{detail}, longer than the {episodes.grace:g} s contact grace"
    )


def _landed(
    loop: ClosedLoop,
    x0: np.ndarray,
    steps: list[tuple[float, float, float, np.ndarray, np.ndarray, float]],
    x: np.ndarray,
    t: float,
    knots: np.ndarray,
    rejected: int,
    evaluations: int,
) -> SwingTrajectory:
    """The landing checks of the hybrid loop (:meth:`HybridRun.on_impact`), then the record."""
    eh, ev = loop.swing_foot(x)
    if ev < -1e-7:
        raise _fail(
            "scuffing",
            f"swing foot {ev * 1e3:.2f} mm below the ground as it passes the stance foot",
        )
    _, info = loop.impact(x)
    if not info["valid"]:
        failed = [k for k in ("normal_ok", "friction_ok", "liftoff_ok") if not info[k]]
        raise _fail("invalid_impact", f"impact at t = {t:.4f} s violates {', '.join(failed)}")
    t0, h, t1, y, Q, th = zip(*steps)
    return SwingTrajectory(
        x0=np.array(x0, dtype=float),
        t_start=np.array(t0),
        h=np.array(h),
        t_end=np.array(t1),
        y=np.array(y),
        Q=np.array(Q),
        theta_end=np.array(th),
        x_minus=np.array(x, dtype=float),
        time=float(t),
        step_length=float(eh),
        impact=info,
        breakpoints=knots,
        rejected=rejected,
        evaluations=evaluations,
    )


def swing_sensitivity(
    jac: ClosedLoopJacobian,
    traj: SwingTrajectory,
    Phi0: np.ndarray,
    max_step: float = 1e-3,
    *,
    saltation: bool = True,
) -> np.ndarray:
    """∂x⁻/∂p (10 × m) at the landing for ∂x0/∂p = Phi0 (10 × m), saltation included
    (``saltation=False``: Φ(T) at the nominal landing time, the flow's sensitivity alone).

    The variational equations Φ̇ = A(x(t)) Φ by the classical Runge–Kutta method along
    ``traj``'s dense output, on a grid that ends at every knot crossing θ(x(t)) = θ_k and
    divides the spans between them into steps of at most ``max_step`` [s]; A is evaluated
    with the phase held in the span's piece. At the landing T:
    ``Φ⁻ = Φ(T) − f⁻ (∇E_v · Φ_q(T)) / (∇E_v · q̇⁻)``.
    """
    Phi = np.array(Phi0, dtype=float)
    knots = traj.breakpoints.tolist()
    cuts = _knot_times(jac, traj)
    bounds = [0.0, *[c for c, _ in cuts], traj.time]
    first = bisect.bisect_right(knots, jac.kin.update(traj.x0[:5], traj.x0[5:])[0])
    pieces = [_piece(knots, first)] + [_piece(knots, index + 1) for _, index in cuts]
    for (a, b), span in zip(itertools.pairwise(bounds), pieces):
        if b <= a:
            continue
        n = max(1, math.ceil((b - a) / max_step - 1e-9))
        hs = (b - a) / n
        _, A0 = jac(traj.state(a), span)
        for i in range(n):
            t = a + i * hs
            _, Am = jac(traj.state(t + 0.5 * hs), span)
            _, A1 = jac(traj.state(b if i == n - 1 else t + hs), span)
            k1 = A0 @ Phi
            k2 = Am @ (Phi + 0.5 * hs * k1)
            k3 = Am @ (Phi + 0.5 * hs * k2)
            k4 = A1 @ (Phi + hs * k3)
            Phi = Phi + hs / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            A0 = A1
    if not saltation:
        return Phi
    x = traj.x_minus
    f = np.array(jac.loop.rhs(traj.time, x))
    grad = jac.loop.model.swing_foot_jacobian(x[:5])[1]
    rate = float(grad @ f[:5])  # dE_v/dt < 0 at the landing
    return Phi - np.outer(f, (grad @ Phi[:5]) / rate)


def _piece(knots: list[float], k: int) -> tuple[float, float]:
    """The phase interval [m] between knots k − 1 and k, held a picometre inside."""
    lo = knots[k - 1] + 1e-12 if k > 0 else -math.inf
    hi = knots[k] - 1e-12 if k < len(knots) else math.inf
    return lo, hi


def swing_record(loop: ClosedLoop, traj: SwingTrajectory) -> RunRecord:
    """The hybrid loop's record of the step (:func:`~pedexo.simulation.hybrid.run_hybrid`
    with ``max_impacts=1``): samples every ``sample_time`` before the landing from the dense
    output, the pre- and post-impact states at the landing, the impact record, and the
    torques, stance forces and free accelerations of :meth:`ClosedLoop.sample_outputs`."""
    T = traj.time
    dt = loop.options.sample_time
    times = (dt * np.arange(math.floor(T / dt + 1e-9) + 1)).tolist()
    times = [t for t in times if t < T]
    rec = RunRecord()
    rec.t = [*times, T, T]
    rec.x = [traj.x0.copy() if t == 0.0 else traj.state(t) for t in times]
    info = traj.impact  # the landing's impact, applied once where the step was integrated
    rec.x += [traj.x_minus.copy(), np.array(info["x_plus"], dtype=float)]
    rec.step = [0] * (len(times) + 1) + [1]
    info = dict(info, time=T, step_length=traj.step_length)
    rec.impacts = [info]
    rec.stats = {"steps": traj.steps, "rejected": traj.rejected, "evaluations": traj.evaluations}
    rec.u, rec.force, rec.free_acceleration = loop.sample_outputs(rec.x, [None] * len(rec.x))
    return rec


def _knot_times(jac: ClosedLoopJacobian, traj: SwingTrajectory) -> list[tuple[float, int]]:
    """(time [s], knot index) of every knot crossing θ(x(t)) = θ_k before the landing."""
    knots = traj.breakpoints
    if not len(knots):
        return []
    kin = jac.kin
    out = []
    theta_start = kin.update(traj.x0[:5], traj.x0[5:])[0]
    for k in range(len(traj.h)):
        theta_end = traj.theta_end[k]
        index = int(np.searchsorted(knots, theta_start, side="right"))
        while index < len(knots) and knots[index] <= theta_end:
            target = float(knots[index])

            def gap(tt: float, k: int = k, target: float = target) -> float:
                x = traj.dense(k, tt)
                return kin.update(x[:5], x[5:])[0] - target

            t0, t1 = float(traj.t_start[k]), float(traj.t_end[k])
            if gap(t0) >= 0:
                root = t0
            elif gap(t1) <= 0:
                root = t1
            else:
                root = brentq(gap, t0, t1, xtol=1e-14, rtol=4 * np.finfo(float).eps)
            out.append((float(root), index))
            index += 1
        theta_start = theta_end
    return out


def step_sensitivity(
    loop: ClosedLoop,
    jac: ClosedLoopJacobian,
    x_plus: np.ndarray,
    Phi0: np.ndarray,
    t_max: float,
    max_step: float = 1e-3,
) -> tuple[SwingTrajectory, np.ndarray]:
    """Both passes: (the swing trajectory from x⁺, ∂x⁻/∂p (10 × m) for ∂x⁺/∂p = Phi0)."""
    traj = integrate_swing(loop, x_plus, t_max)
    return traj, swing_sensitivity(jac, traj, Phi0, max_step)
