"""The Dormand–Prince loop of :class:`~pedexo.simulation.integrators.DormandPrince` as one
CasADi function over a batch of steps: the compiled inner loop of the simulator.

:class:`CompiledDormandPrince` has the integrators' interface (``run(t0, x0, t_end, observe,
grid, emit)``) and runs the same algorithm — scipy's RK45 tableau, step-size control and 4th-
order dense output, every event function of
:meth:`~pedexo.simulation.closed_loop.ClosedLoop.observe` checked at every step end — but one
call of a CasADi ``mapaccum`` takes up to :data:`BATCH` step attempts (accepted or rejected) on
the graphs of :class:`~pedexo.simulation.compiled_model.CompiledModel`. The batch stops at the
first step across which an event function changes sign; Python then locates that event on the
step's dense output with Brent's method and the Pinocchio event functions, exactly as the
Python loop does, and samples the dense output at the grid times with NumPy.

With a sampled controller (zero-order hold) the batch also runs the control ticks: at each
tick the controller measures the state, its torques are held, and the event functions are
checked at the tick under the new torques (the control-tick contact check). A tick is a known
time: the step that reaches it ends there, and the step size carries over (the right-hand side
is smooth within a tick). A tick whose check finds an event function already negative ends
the batch before the tick, and the hybrid loop's own ``on_control_tick`` handles it.

The tolerances are parameters of the batch (:class:`CompiledDormandPrince` ``rtol``,
``atol``), and each attempt also returns its dense output and the phase θ at its end, which
:attr:`CompiledDormandPrince.record` keeps for the exact Poincaré sensitivities
(:func:`~pedexo.simulation.sensitivity.integrate_swing`).

The CasADi function first runs in CasADi's virtual machine (no compiler needed). Once a loop
has run :data:`COMPILE_AFTER` seconds of simulated time, or at once when its library is
already cached, it is generated as C, compiled and cached by :mod:`pedexo.native` (the
compiler ``$PEDEXO_CC``, ``$CC`` or ``cc``; none: the virtual machine stays) under a hash of its
content: the same operations in the same order, the same numbers, 4–6 times faster.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import RK45

from .. import native
from .._version import __version__
from . import compiled_model
from .compiled_model import N_EVENTS, CompiledModel
from .controllers import FeedforwardPD
from .integrators import DormandPrince, OutcomeError, dense, locate_event

__all__ = [
    "BATCH",
    "CHUNK",
    "COMPILE_AFTER",
    "OPTIMIZATION",
    "CompiledDormandPrince",
    "CompiledLoop",
    "Layout",
    "compiled_loop_for",
]

BATCH = 128
"""Step attempts per call of the compiled loop (after a stop the rest are skipped)."""

CHUNK = 512
"""Samples per call of the compiled sample outputs."""

COMPILE_AFTER = 30.0
"""Simulated time [s] a loop runs in CasADi's virtual machine before it is compiled to C (a
C build takes about a second; the virtual machine runs 5 s of walking in about 0.1 s)."""

OPTIMIZATION = "-O2"
"""The compiler's optimization level for the loop (:mod:`pedexo.native` builds and caches it)."""

# status of one attempt (the first output row)
_SKIPPED, _ACCEPTED, _REJECTED, _FIRED, _TICK_CHECK, _NONFINITE, _UNDERFLOW = range(7)


class Layout:
    """Offsets of the carried state: t, y (10), f (10), g (8), h, rejected, done, tick, u (4)."""

    T, Y, F, G = 0, 1, 11, 21
    H = G + N_EVENTS
    REJ, DONE, TICK, U = H + 1, H + 2, H + 3, H + 4
    SIZE = U + 4
    # one attempt's output: status, t, h_use, t_new, y (10), dense output Q (10 × 4), u (4),
    # the phase θ at the attempt's end
    O_STATUS, O_T, O_H, O_TN, O_Y, O_Q = 0, 1, 2, 3, 4, 14
    O_U = O_Q + 40
    O_THETA = O_U + 4
    O_SIZE = O_THETA + 1
    # the parameters of a batch: t_end, the events' signs, the first tick time and the tick
    # period (ticks at t0 + k period), rtol and atol
    P_TEND, P_SIGN = 0, 1
    P_TICK0 = P_SIGN + N_EVENTS
    P_PERIOD, P_RTOL, P_ATOL = P_TICK0 + 1, P_TICK0 + 2, P_TICK0 + 3
    P_SIZE = P_ATOL + 1


class CompiledLoop:
    """The batch function of one closed loop (``machine``) and its helpers (see the module)."""

    def __init__(self, cm: CompiledModel, discrete: bool, max_step: float, key: str = ""):
        self.model = cm
        self.discrete = discrete
        self.key = key
        self.machine = self._machine(cm, discrete, max_step)
        self.outputs = self._outputs(cm, discrete)
        self.backend = "casadi-vm"
        self.simulated = 0.0
        if key:
            self._use(native.load_cached(self._functions(), "loop", key, OPTIMIZATION))

    def compile(self) -> bool:
        """Switch to the C build of the functions (compiled now unless cached); False when
        there is no working C compiler (the virtual machine stays)."""
        if self.backend == "c":
            return True
        return self._use(
            native.compile_functions(self._functions(), "loop", self.key, OPTIMIZATION)
        )

    def _functions(self) -> list[ca.Function]:
        return [self.machine, self.outputs]

    def _use(self, built: list[ca.Function] | None) -> bool:
        """Switch to C builds of :meth:`_functions` (``None``: stay, return False)."""
        if built is None:
            return False
        self.machine, self.outputs = built
        self.backend = "c"
        return True

    def will_run(self, seconds: float) -> None:
        """Account for ``seconds`` of simulated time; past :data:`COMPILE_AFTER` in all, the
        loop is compiled (when a compiler is found): a first short simulation does not wait
        for the compiler, a long or repeated one gets the C speed."""
        self.simulated += seconds
        if (
            self.backend != "c"
            and self.simulated >= COMPILE_AFTER
            and native.compiler() is not None
        ):
            self.compile()

    # -- the graphs --------------------------------------------------------------------------
    @staticmethod
    def _stage(cm: CompiledModel, discrete: bool) -> Callable[[Any, Any], Any]:
        def torque(x: Any, u_hold: Any) -> Any:
            if discrete:
                return cm.joint_torque(x, u_hold)
            theta, theta_dot = cm.kinematics(x)
            return cm.joint_torque(x, cm.torque(x, theta, theta_dot))

        return torque

    def _machine(self, cm: CompiledModel, discrete: bool, max_step: float) -> ca.Function:
        L = Layout
        torque = self._stage(cm, discrete)
        A = [np.asarray(RK45.A[s, :s], dtype=float) for s in range(6)]
        # the stages do not depend on time (the loop is autonomous): no nodes C
        B, E, P = (np.asarray(M, dtype=float) for M in (RK45.B, RK45.E, RK45.P))
        safety, min_factor = DormandPrince.SAFETY, DormandPrince.MIN_FACTOR
        max_factor = DormandPrince.MAX_FACTOR
        state = ca.MX.sym("state", L.SIZE)
        par = ca.MX.sym("par", L.P_SIZE)
        t_end, sign = par[L.P_TEND], par[L.P_SIGN : L.P_SIGN + N_EVENTS]
        tick0, period = par[L.P_TICK0], par[L.P_PERIOD]
        rtol, atol = par[L.P_RTOL], par[L.P_ATOL]
        t, y, f = state[L.T], state[L.Y : L.Y + 10], state[L.F : L.F + 10]
        g, h, rej = state[L.G : L.G + N_EVENTS], state[L.H], state[L.REJ]
        tick, u = state[L.TICK], state[L.U : L.U + 4]

        def rhs(x: Any) -> Any:
            return cm.rhs(x, torque(x, u))

        t_tick = tick0 + tick * period
        ticking = t_tick < t_end if discrete else ca.MX(0)
        seg_end = ca.if_else(ticking, t_tick, t_end) if discrete else t_end
        h = ca.fmin(h, max_step)
        h_use = ca.fmin(h, seg_end - t)
        last = h_use >= seg_end - t
        K = [f]
        for s in range(1, 6):
            dy = A[s][0] * K[0]
            for j in range(1, s):
                dy = dy + A[s][j] * K[j]
            K.append(rhs(y + h_use * dy))
        dy = B[0] * K[0]
        for j in range(1, 6):
            dy = dy + B[j] * K[j]
        y_new = y + h_use * dy
        t_new = ca.if_else(last, seg_end, t + h_use)
        tau_new = torque(y_new, u)
        f_new, g_new = cm.events(y_new, tau_new, sign)
        K.append(f_new)
        Kmat = ca.horzcat(*K)  # (10, 7)
        scale = atol + ca.fmax(ca.fabs(y), ca.fabs(y_new)) * rtol
        err = ca.mtimes(Kmat, ca.DM(E)) * h_use / scale
        err_norm = ca.sqrt(ca.sumsqr(err)) / math.sqrt(10)
        finite = ca.logic_and(err_norm == err_norm, err_norm < np.inf)
        accept = ca.logic_and(finite, err_norm < 1.0)
        grow = ca.if_else(err_norm == 0.0, max_factor, ca.fmin(max_factor, safety * err_norm**-0.2))
        grow = ca.if_else(rej, ca.fmin(1.0, grow), grow)
        h_next = ca.if_else(last, ca.fmax(h, h_use * grow), h_use * grow)
        h_reject = h_use * ca.fmax(min_factor, safety * err_norm**-0.2)
        underflow = h_reject < 1e-14 * ca.fmax(1.0, ca.fabs(t))
        crossed = ca.logic_and(g_new < 0.0, g >= 0.0)
        fired = ca.logic_and(accept, ca.mmax(crossed) > 0)
        Q = ca.mtimes(Kmat, ca.DM(P))  # (10, 4)

        # after an accepted step: the next state, at a tick under the new torques
        if discrete:
            theta, theta_dot = cm.kinematics(y_new)
            u_tick = cm.torque(y_new, theta, theta_dot)
            tau_tick = cm.joint_torque(y_new, u_tick)
            f_tick, g_tick = cm.events(y_new, tau_tick, sign)
            at_tick = ca.logic_and(last, ticking)
            tick_fails = ca.logic_and(at_tick, ca.mmin(g_tick) < 0.0)
            tick_ok = ca.logic_and(at_tick, ca.logic_not(tick_fails))
            f_next = ca.if_else(tick_ok, f_tick, f_new)
            g_next = ca.if_else(tick_ok, g_tick, g_new)
            u_next = ca.if_else(tick_ok, u_tick, u)
            tick_next = tick + tick_ok
            stop_after = ca.logic_or(ca.logic_and(last, ca.logic_not(ticking)), tick_fails)
        else:
            f_next, g_next, u_next, tick_next = f_new, g_new, u, tick
            tick_fails = ca.MX(0)
            stop_after = last

        moved = ca.vertcat(t_new, y_new, f_next, g_next, h_next, 0, stop_after, tick_next, u_next)
        stopped = ca.vertcat(t, y, f, g, h_next, 0, 1, tick, u)
        retried = ca.vertcat(t, y, f, g, h_reject, 1, ca.logic_or(underflow, 0), tick, u)
        failed = ca.vertcat(t, y, f, g, h, rej, 1, tick, u)
        new_state = ca.if_else(
            ca.logic_not(finite),
            failed,
            ca.if_else(accept, ca.if_else(fired, stopped, moved), retried),
        )
        status = ca.if_else(
            ca.logic_not(finite),
            _NONFINITE,
            ca.if_else(
                accept,
                ca.if_else(fired, _FIRED, ca.if_else(tick_fails, _TICK_CHECK, _ACCEPTED)),
                ca.if_else(underflow, _UNDERFLOW, _REJECTED),
            ),
        )
        theta_new = cm.kinematics(y_new)[0]
        out = ca.vertcat(status, t, h_use, t_new, y, ca.vec(Q), u, theta_new)
        attempt = ca.Function("attempt", [state, par], [new_state, out])
        skipped = ca.vertcat(_SKIPPED, ca.DM.zeros(L.O_SIZE - 1))
        done = state[L.DONE] > 0
        res = ca.if_else(done, ca.vertcat(state, skipped), ca.vertcat(*attempt(state, par)), True)
        step = ca.Function(
            "dopri_attempt",
            [state, par],
            [res[: L.SIZE], res[L.SIZE :]],
            ["state", "par"],
            ["next", "out"],
        )
        return step.mapaccum("dopri_batch", BATCH)

    @staticmethod
    def _outputs(cm: CompiledModel, discrete: bool) -> ca.Function:
        """(x (10), held u (4)) → (motor torque u (4), F (2), a_free (2)) of one sample,
        mapped over :data:`CHUNK` samples."""
        x, u_hold = ca.MX.sym("x", 10), ca.MX.sym("u", 4)
        if discrete:
            u = u_hold
        else:
            theta, theta_dot = cm.kinematics(x)
            u = cm.torque(x, theta, theta_dot)
        _, F, a_free, _, _, _ = cm.dynamics(x, cm.joint_torque(x, u))
        one = ca.Function("sample", [x, u_hold], [ca.vertcat(u, F, a_free)])
        return one.map("sample_outputs", "serial", CHUNK, [], [])

    def sample_outputs(
        self, X: np.ndarray, holds: list[np.ndarray | None]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Motor torques (n, 4), stance forces (n, 2) [N] and free stance-foot accelerations
        (n, 2) [m/s²] of the samples X (n, 10) (``holds``: the held torques of a sampled
        controller), as :meth:`~pedexo.simulation.closed_loop.ClosedLoop.sample_outputs`."""
        n = len(X)
        m = -(-n // CHUNK) * CHUNK  # whole chunks; the padding repeats the last sample
        # CasADi stores matrices by columns: row k of these arrays is sample k
        xs = np.zeros((m, 10))
        xs[:n] = X
        xs[n:] = X[-1] if n else 0.0
        us = np.zeros((m, 4))
        if self.discrete and n:
            us[:n] = np.array(holds, dtype=float).reshape(n, 4)
        out = np.zeros((m, 8))
        buffer: Any
        buffer, evaluate = self.outputs.buffer()
        for k in range(0, m, CHUNK):
            buffer.set_arg(0, xs[k : k + CHUNK].data)
            buffer.set_arg(1, us[k : k + CHUNK].data)
            buffer.set_res(0, out[k : k + CHUNK].data)
            evaluate()
        out = out[:n].T
        return out[:4].T.copy(), out[4:6].T.copy(), out[6:8].T.copy()


def compiled_loop_for(model: Any, controller: Any, options: Any, h_min: float) -> CompiledLoop:
    """The :class:`CompiledLoop` of a (supported) model, controller and options, built once
    per content (the model's inertias and placements, the controller's tables and the
    options that enter the graphs) and kept for later simulations of the same loop."""
    key = _key(model, controller, options, h_min)
    hit = _CACHE.pop(key, None)
    if hit is None:
        cm = CompiledModel(model, controller, options, h_min)
        hit = CompiledLoop(cm, options.discrete, options.max_step, key=key)
    _CACHE[key] = hit
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    return hit


_SOURCE = hashlib.sha256(
    Path(__file__).read_bytes() + Path(compiled_model.__file__).read_bytes()
).hexdigest()
"""The graphs' source: a compiled loop of another version of this code is never reused."""

_CACHE: dict[str, CompiledLoop] = {}
_CACHE_SIZE = 16


def _key(model: Any, controller: Any, options: Any, h_min: float) -> str:
    """A hash of everything the graphs of :class:`CompiledLoop` are built from."""
    pm = model.model
    digest = hashlib.sha256()

    def add(*values: Any) -> None:
        for v in values:
            digest.update(np.ascontiguousarray(np.asarray(v, dtype=float)).tobytes())

    for inertia in pm.inertias:
        add(inertia.mass, inertia.lever, inertia.inertia)
    for placement in pm.jointPlacements:
        add(placement.rotation, placement.translation)
    for frame in pm.frames:
        digest.update(frame.name.encode())
        add(frame.parentJoint, frame.placement.rotation, frame.placement.translation)
    add(pm.armature, pm.gravity.linear, model.pin_index, model.B)
    add(model.foot_radius, model.sole_pitch_range)
    add(model.stance_pitch_gradient, model.swing_pitch_gradient)
    digest.update(f"{model.stance_leg}|{type(controller).__name__}".encode())
    add(controller.P, controller.D, controller.manifold.knots, controller.manifold.coefficients)
    add(controller.theta_min, controller.theta_span)
    if isinstance(controller, FeedforwardPD):
        add(controller.feedforward_phases, controller.feedforward_torques, controller.impact_window)
    o = options
    add(o.discrete, o.friction, o.saturate, o.check_stance_force, o.ground_friction)
    add(o.fall_pitch, o.scuff_tolerance, o.min_phase_rate, o.max_step, h_min)
    digest.update(f"{__version__}|{_SOURCE}".encode())  # (native adds CasADi and the compiler)
    return digest.hexdigest()


class CompiledDormandPrince:
    """:class:`~pedexo.simulation.integrators.DormandPrince` on a :class:`CompiledLoop`.

    ``rtol``, ``atol``: the step-size control's tolerances (default the loop's options').
    Attributes as the Python loop's (``t``, ``steps``, ``rejected``, ``evaluations``); with a
    sampled controller also ``tick`` (the index of the next control tick, kept by the hybrid
    loop), ``tick0`` and ``period`` [s] (tick k is at ``tick0 + k period``). The held torques
    are the loop's ``u_hold``, which :meth:`run` reads at its start and leaves at its end.
    """

    def __init__(
        self,
        compiled: CompiledLoop,
        loop: Any,
        tick0: float,
        period: float,
        *,
        rtol: float | None = None,
        atol: float | None = None,
    ):
        self.compiled = compiled
        self.loop = loop
        self.rtol = float(loop.options.rtol if rtol is None else rtol)
        self.atol = float(loop.options.atol if atol is None else atol)
        self.record: list[np.ndarray] | None = None
        """When a list: each batch appends its accepted steps' output rows (``Layout.O_*``
        columns; a step cut by an event ends at the event's time, ``O_TN``)."""
        self.h: float | None = None
        self.t = 0.0
        self.steps = 0
        self.rejected = 0
        self.evaluations = 0
        self.tick = 0
        self.tick0 = float(tick0)
        self.period = float(period) if compiled.discrete else 1.0
        self._grid: tuple[Any, np.ndarray] = (None, np.zeros(0))
        self.emit_many: Callable[[list[float], np.ndarray, np.ndarray | None], None] | None
        self.emit_many = None  # the hybrid loop's way to record many samples at once
        # the batch evaluates into these arrays (CasADi's buffers: no conversion per call);
        # CasADi stores matrices by columns: row k of an array is attempt k
        L = Layout
        self._state = np.zeros(L.SIZE)
        self._par = np.zeros((BATCH, L.P_SIZE))  # the same parameters for every attempt
        self._next = np.zeros((BATCH, L.SIZE))
        self._out = np.zeros((BATCH, L.O_SIZE))
        self._buffer: Any
        self._buffer, self._evaluate = compiled.machine.buffer()
        for i, array in enumerate((self._state, self._par)):
            self._buffer.set_arg(i, array.data)
        for i, array in enumerate((self._next, self._out)):
            self._buffer.set_res(i, array.data)

    def run(self, t0, x0, t_end, observe, grid, emit):
        """Integrate; returns (t_stop, x_stop, index of the event that fired or −1)."""
        L = Layout
        loop = self.loop
        t, y = float(t0), np.array(x0, dtype=float)
        if t >= t_end:
            self.t = t
            return t, y, -1
        discrete = self.compiled.discrete
        state, par, nxt_all, out = self._state, self._par, self._next, self._out
        state[L.T], state[L.Y : L.Y + 10] = t, y
        state[L.F : L.F + 10] = loop.rhs(t, y)
        state[L.G : L.G + N_EVENTS] = observe(t, y)
        self.evaluations += 1
        state[L.H] = self.h if self.h is not None else 1e-3
        state[L.REJ] = state[L.DONE] = 0.0
        state[L.TICK] = self.tick
        state[L.U : L.U + 4] = loop.u_hold if discrete else 0.0
        par[:, L.P_TEND], par[:, L.P_SIGN : L.P_SIGN + N_EVENTS] = t_end, loop.contact_sign
        par[:, L.P_TICK0], par[:, L.P_PERIOD] = self.tick0, self.period
        par[:, L.P_RTOL], par[:, L.P_ATOL] = self.rtol, self.atol
        if self._grid[0] is not grid:
            self._grid = (grid, np.asarray(grid, dtype=float))
        grid = self._grid[1]
        i_grid = int(np.searchsorted(grid, t, side="left")) if len(grid) else 0
        while True:
            self._evaluate()
            nxt = nxt_all[-1]
            status = out[:, L.O_STATUS].astype(int)
            counts = np.bincount(status, minlength=7)
            n_steps = int(counts[_ACCEPTED] + counts[_FIRED] + counts[_TICK_CHECK])
            n_rejected = int(counts[_REJECTED] + counts[_UNDERFLOW])
            self.steps += n_steps
            self.rejected += n_rejected
            self.evaluations += 6 * (n_steps + n_rejected)
            if discrete:  # one more evaluation per tick taken inside the batch
                self.evaluations += int(nxt[L.TICK] - state[L.TICK])
            good = (status == _ACCEPTED) | (status == _FIRED) | (status == _TICK_CHECK)
            steps = out[good]
            bad = np.flatnonzero((status == _NONFINITE) | (status == _UNDERFLOW))
            if bad.size:
                k = bad[0]
                self.t = float(out[k, L.O_T])
                self._emit(out[:k][good[:k]], grid, i_grid, self.t, emit)
                if status[k] == _NONFINITE:
                    detail = f"non-finite state near t = {self.t:.6f} s"
                else:
                    detail = f"step size underflow at t = {self.t:.6f} s"
                raise OutcomeError("integration_error", detail)
            self.h = float(nxt[L.H])
            self.tick = int(nxt[L.TICK])
            if counts[_FIRED]:
                return self._stop_at_event(steps, grid, i_grid, observe, emit)
            if self.record is not None:
                self.record.append(steps)  # a fresh array (boolean indexing copies)
            last_t = float(nxt[L.T])
            i_grid = self._emit(steps, grid, i_grid, last_t, emit)
            if nxt[L.DONE] > 0:
                self.t = last_t
                if discrete:
                    loop.u_hold = nxt[L.U : L.U + 4].copy()
                return last_t, nxt[L.Y : L.Y + 10].copy(), -1
            state[:] = nxt

    def _stop_at_event(self, steps, grid, i_grid, observe, emit):
        """Locate the event of the batch's last step (an event function crossed zero on it)
        with the Pinocchio event functions; returns as :meth:`run`."""
        L = Layout
        row = steps[-1]
        t_s, h_use, t_new = (float(v) for v in row[L.O_T : L.O_TN + 1])
        y_s = row[L.O_Y : L.O_Y + 10].copy()
        Q = row[L.O_Q : L.O_Q + 40].reshape(4, 10).T.copy()
        if self.compiled.discrete:
            self.loop.u_hold = row[L.O_U : L.O_U + 4].copy()
        y_new = dense(y_s, Q, t_s, h_use, t_new)
        g_s, g_new = observe(t_s, y_s), observe(t_new, y_new)
        crossing = [i for i in range(N_EVENTS) if g_new[i] < 0.0 <= g_s[i]]
        if not crossing:  # a sign within rounding of zero: end the segment at the step's end
            if self.record is not None:
                self.record.append(steps)
            self._emit(steps, grid, i_grid, t_new, emit)
            self.t = t_new
            return t_new, y_new, -1
        t_stop, event = locate_event(observe, crossing, y_s, Q, t_s, h_use, t_new)
        x_stop = y_new if t_stop == t_new else dense(y_s, Q, t_s, h_use, t_stop)
        if self.record is not None:
            steps[-1, L.O_TN] = t_stop
            self.record.append(steps)
        self._emit(steps, grid, i_grid, t_stop, emit)
        self.t = t_stop
        return t_stop, x_stop, event

    def _emit(self, steps: np.ndarray, grid: np.ndarray, i_grid: int, t_stop: float, emit) -> int:
        """Samples at the grid times in [first step's start, t_stop) from the dense outputs
        of the accepted steps (rows of ``steps``); returns the next grid index."""
        L = Layout
        if not len(steps) or i_grid >= len(grid):
            return i_grid
        j_end = int(np.searchsorted(grid, t_stop, side="left"))
        if j_end <= i_grid:
            return i_grid
        times = grid[i_grid:j_end]
        starts = steps[:, L.O_T]
        k = np.searchsorted(starts, times, side="right") - 1
        keep = k >= 0  # grid times before the segment's start are skipped
        times, k = times[keep], k[keep]
        rows = steps[k]
        h = rows[:, L.O_H]
        sig = (times - rows[:, L.O_T]) / h
        S = np.stack([sig, sig * sig, sig * sig * sig, sig * sig * sig * sig], axis=1)
        Q = rows[:, L.O_Q : L.O_Q + 40].reshape(-1, 4, 10)  # Q[n, c, r]
        Y = rows[:, L.O_Y : L.O_Y + 10]
        X = Y + h[:, None] * np.einsum("ncr,nc->nr", Q, S)
        exact = times == rows[:, L.O_T]
        X[exact] = Y[exact]
        U = rows[:, L.O_U : L.O_U + 4].copy() if self.compiled.discrete else None
        if self.emit_many is not None:
            self.emit_many(times.tolist(), X, U)
        elif U is not None:
            loop = self.loop
            for n, tg in enumerate(times.tolist()):
                loop.u_hold = U[n]
                emit(tg, X[n])
        else:
            for n, tg in enumerate(times.tolist()):
                emit(tg, X[n])
        return j_end
