"""Integrators of the hybrid loop: one interface, ``run(t0, x0, t_end, observe, grid, emit)``.

``run`` integrates from (t0, x0) to t_end or to the first event: an entry of ``observe(t, x)``
going from ≥ 0 to < 0, located to 1e-13 s; it returns ``(t_stop, x_stop, event index or −1)``
and passes the samples at the grid times in [t0, t_stop) to ``emit(t, x)``.

* :class:`DormandPrince`: an embedded Dormand–Prince 5(4) pair (the coefficients of
  :class:`scipy.integrate.RK45`, the same step-size control and 4th-order dense output) in a
  lean loop of its own, events located by Brent's method on the dense output (the default);
* :class:`SolveIvp`: the same on :func:`scipy.integrate.solve_ivp` (any of its methods):
  slower, kept as a cross-check and for very tight tolerances.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import RK45, solve_ivp
from scipy.optimize import brentq

from .events import Event

__all__ = [
    "DormandPrince",
    "OutcomeError",
    "SolveIvp",
    "dense",
    "locate_event",
    "make_integrator",
]


class OutcomeError(Exception):
    """Raised inside a segment to end the simulation (controller error, non-finite state).

    Attributes: outcome (an ``OUTCOMES`` name) and detail (what exactly failed).
    """

    def __init__(self, outcome: str, detail: str):
        self.outcome = outcome
        self.detail = detail
        super().__init__(detail)


class DormandPrince:
    """Dormand–Prince 5(4) with FSAL, scipy's RK45 step control and dense output, events.

    ``run`` integrates from (t0, x0) to t_end or to the first event: an entry of
    ``observe(t, x)`` going from ≥ 0 to < 0 within a step, located by Brent's method on the
    dense output. Samples at the grid times in [t0, t_stop) are passed to ``emit(t, x)``.
    """

    SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

    def __init__(self, fun: Callable, rtol: float, atol: float, max_step: float):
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
                    raise OutcomeError("integration_error", f"non-finite state near t = {t:.6f} s")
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
                    raise OutcomeError("integration_error", f"step size underflow at t = {t:.6f} s")
            self.steps += 1
            g_new = observe(t_new, y_new)
            fired = [i for i in range(len(g_new)) if g_new[i] < 0.0 <= g[i]]
            Q = None
            t_stop, event = t_new, -1
            if fired:
                Q = K.T @ self.P
                t_stop, event = locate_event(observe, fired, y, Q, t, h_use, t_new)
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
                x_stop = y_new if t_stop == t_new else dense(y, Q, t, h_use, t_stop)
                self.h = h_next
                self.t = t_stop
                return t_stop, x_stop, event
            t, y, f, g, h = t_new, y_new, f_new, g_new, h_next
            self.h = h
            self.t = t


def dense(y: np.ndarray, Q: np.ndarray, t: float, h: float, tt: float) -> np.ndarray:
    """The 4th-order dense output of a Dormand–Prince step (t, h) from y at tt (Q = Kᵀ P)."""
    x = (tt - t) / h
    p = np.array((x, x * x, x * x * x, x * x * x * x))
    return y + h * (Q @ p)


def locate_event(
    observe: Callable[[float, np.ndarray], list[float]],
    fired: list[int],
    y: np.ndarray,
    Q: np.ndarray,
    t: float,
    h: float,
    t_new: float,
) -> tuple[float, int]:
    """(t_stop [s], event index) of the earliest of the event functions ``fired`` that cross
    zero downwards on the step (t, h) ending at t_new, located by Brent's method on the dense
    output to 1e-13 s; t_stop is on the negative side of the crossing."""
    t_stop, event = t_new, -1
    for i in fired:

        def gi(tt: float, i: int = i) -> float:
            return observe(tt, dense(y, Q, t, h, tt))[i]

        root = brentq(gi, t, t_new, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=200)
        # brentq returns a point within xtol; take the side past the crossing
        while root < t_new and gi(root) >= 0:
            root = min(t_new, root + 1e-13)
        if event < 0 or root < t_stop:
            t_stop, event = root, i
    return t_stop, event


class SolveIvp:
    """The same interface as :class:`DormandPrince` on :func:`scipy.integrate.solve_ivp`."""

    def __init__(self, fun, method: str, rtol: float, atol: float, max_step: float):
        self.fun, self.method = fun, method
        self.rtol, self.atol, self.max_step = rtol, atol, max_step
        self.t = 0.0
        self.steps = 0
        self.rejected = 0
        self.evaluations = 0

    def run(self, t0, x0, t_end, observe, grid, emit):
        cache: dict[str, Any] = {"t": None, "y": None, "g": None}

        def g_all(t, y):
            if cache["t"] == t and cache["y"] is not None and np.array_equal(cache["y"], y):
                return cache["g"]
            value = observe(t, y)
            cache.update(t=t, y=np.array(y), g=value)
            return value

        events = []
        for i in range(len(Event)):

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
            raise OutcomeError("integration_error", f"solve_ivp: {result.message}")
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


def make_integrator(
    fun: Callable, method: str, rtol: float, atol: float, max_step: float
) -> DormandPrince | SolveIvp:
    """The integrator that ``method`` names ("dopri5" or a solve_ivp method)."""
    if method == "dopri5":
        return DormandPrince(fun, rtol, atol, max_step)
    return SolveIvp(fun, method, rtol, atol, max_step)
