"""Running IPOPT on a step NLP: progress reports, clean interrupts, and reading the result.

Shared by the direct transcription (:mod:`pedexo.gait.optimization`) and the parametric one
(:mod:`pedexo.gait.parametric`): an iteration callback that reports progress and turns Ctrl-C
or SIGTERM into a clean stop (:class:`Progress`, :func:`interrupts_noted`), the IPOPT options
of the gait optimizer (:func:`ipopt_options`), and the named reading of a solution (largest
violations, active constraints by family).
"""

from __future__ import annotations

import contextlib
import functools
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import casadi as ca
import numpy as np
import threadpoolctl

from ..errors import Terminated
from ..interrupts import deferred_interrupts
from .options import GaitOptions

__all__ = [
    "MUMPS_BLAS_THREADS",
    "Progress",
    "active_constraints",
    "bounds_reached",
    "interrupts_noted",
    "ipopt_options",
    "pin_blas_threads",
    "run",
    "violations",
]

Report = Callable[[int, float, float], None]
"""``report(iteration, objective, largest constraint violation)``."""


class Progress(ca.Callback):
    """A CasADi iteration callback that calls ``report(iteration, objective, infeasibility)``.

    It also turns a Ctrl-C into a clean stop: a KeyboardInterrupt during the solve (raised at
    the callback, where Python runs again) sets ``interrupted`` and asks IPOPT to stop; the
    caller re-raises it after the solve. ``report``, ``lbg`` and ``ubg`` may change between
    solves (one callback serves every solve of a built problem); :meth:`reset` before each.
    """

    def __init__(self, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng = int(nx), int(ng)
        self.report: Report | None = None
        self.lbg = np.full(self.ng, -np.inf)
        self.ubg = np.full(self.ng, np.inf)
        self.iteration = 0
        self.interrupted: int = 0  # the signal noted during the solve
        self.construct("progress", {})

    def reset(self, report: Report | None, lbg: np.ndarray, ubg: np.ndarray) -> None:
        """Prepare a solve: the reporter and the constraint bounds it measures against."""
        self.report, self.lbg, self.ubg = report, lbg, ubg
        self.iteration = 0
        self.interrupted = 0

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        try:
            if self.report is not None:
                g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
                f = float(arg[ca.nlpsol_out().index("f")])
                amount = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
                self.report(self.iteration, f, float(np.max(amount)) if amount.size else 0.0)
            self.iteration += 1
        except KeyboardInterrupt:
            self.interrupted = self.interrupted or signal.SIGINT
        except Terminated:
            self.interrupted = self.interrupted or signal.SIGTERM
        return [1 if self.interrupted else 0]


@contextlib.contextmanager
def interrupts_noted(callback: Any) -> Iterator[None]:
    """Note SIGINT and SIGTERM on ``callback`` during the solve, and raise them after it.

    Raising inside the solve would reach CasADi, which turns it into a solver failure (and a
    warning); instead the handlers only note the signal, the iteration callback asks IPOPT to
    stop at its next iteration (milliseconds later), and the signal's own handler runs after
    the solve (KeyboardInterrupt, or the command line's SIGTERM exception): see
    :func:`pedexo.interrupts.deferred_interrupts`.
    """

    def note(signum: int) -> None:
        callback.interrupted = callback.interrupted or signum

    with deferred_interrupts(note):
        yield


MUMPS_BLAS_THREADS = 1
"""Threads of the BLAS under IPOPT's linear solver (MUMPS on CasADi's bundled OpenBLAS). Left
alone it follows the process: every core in a plain process, one in a loky or Dask worker
(which set ``OPENBLAS_NUM_THREADS``). Its sums then round differently, and a solve that does not
converge stops at another iterate: a library's failed rows differed between the serial engine
and the others. With one thread every engine computes the same numbers, and a solve takes as
long (0.39 s against 0.37 s for the 8-year-old's device-mode gait)."""

_CASADI_BLAS = "libcasadi-tp-openblas"


class _CasadiOpenBLAS(threadpoolctl.OpenBLASController):
    """threadpoolctl's OpenBLAS controller for CasADi's bundled copy, which it does not know by
    its file name."""

    filename_prefixes = (_CASADI_BLAS,)


_PINNED: list[bool] = []


def pin_blas_threads() -> None:
    """Hold CasADi's OpenBLAS at :data:`MUMPS_BLAS_THREADS` threads in this process once its
    IPOPT plugin has loaded it (call after an ``nlpsol`` exists; until the library is found,
    each call looks again). numpy's and SciPy's BLAS are left alone."""
    if _PINNED:
        return
    _register_controller()
    threadpoolctl.threadpool_limits(limits={_CASADI_BLAS: MUMPS_BLAS_THREADS})
    if any(info["prefix"] == _CASADI_BLAS for info in threadpoolctl.threadpool_info()):
        _PINNED.append(True)


@functools.cache
def _register_controller() -> None:
    threadpoolctl.register(_CasadiOpenBLAS)


def run(function: ca.Function, callback: Any, **inputs: Any) -> tuple[dict, dict]:
    """(solution, statistics) of one IPOPT run of ``function`` (an ``nlpsol``) on ``inputs``
    (x0, lbx, ubx, lbg, ubg, p, ...), its BLAS on :data:`MUMPS_BLAS_THREADS` threads;
    SIGINT/SIGTERM stop it cleanly and are re-raised (as KeyboardInterrupt, or by their own
    handler)."""
    pin_blas_threads()
    with interrupts_noted(callback):
        try:
            sol = function(**inputs)
        except KeyboardInterrupt:
            callback.interrupted = callback.interrupted or signal.SIGINT
    if callback.interrupted:
        raise KeyboardInterrupt("gait optimization interrupted")
    return sol, function.stats()


def ipopt_options(options: GaitOptions) -> dict[str, Any]:
    """IPOPT's options for the gait NLP: exact Hessian, adaptive barrier, ``options``'
    iteration limit, tolerance and verbosity."""
    return {
        "max_iter": int(options.max_iter),
        "tol": float(options.tol),
        "hessian_approximation": "exact",
        "mu_strategy": "adaptive",
        "print_level": 5 if options.verbose else 0,
        "sb": "yes",
        "print_timing_statistics": "no",
    }


def violations(
    g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, names: Sequence[str], top: int = 5
) -> list[tuple[str, float]]:
    """The largest constraint violations [(name, amount)] of the constraint values ``g``."""
    g = np.asarray(g, dtype=float).ravel()
    amount = np.maximum(lbg - g, 0) + np.maximum(g - ubg, 0)
    order = np.argsort(-amount)[:top]
    return [(names[i], float(amount[i])) for i in order if amount[i] > 0]


def bounds_reached(
    g: np.ndarray,
    lbg: np.ndarray,
    ubg: np.ndarray,
    names: Sequence[str],
    tol: float = 1e-6,
    top: int = 6,
) -> list[tuple[str, int]]:
    """The inequality families on or past a bound at the constraint values ``g`` (a failed
    solve's last iterate), most rows first: [("family (lower|upper)", rows)]. Equalities are
    left out, a family being a name without its point index; ``tol`` is relative."""
    g = np.asarray(g, dtype=float).ravel()
    low, high = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
    inequality = low != high
    with np.errstate(invalid="ignore"):
        at_low = inequality & np.isfinite(low) & (g <= low + _slack(low, tol))
        at_high = inequality & np.isfinite(high) & (g >= high - _slack(high, tol))
    counts = _count_families(names, (("lower", at_low), ("upper", at_high)), {})
    return sorted(counts.items(), key=lambda item: (-item[1], item[0]))[:top]


def _slack(bound: np.ndarray, tol: float) -> np.ndarray:
    """How near a bound counts as on it: ``tol`` relative, absolute below 1."""
    return tol * np.maximum(1.0, np.abs(bound))


def _count_families(
    names: Sequence[str], sides: Sequence[tuple[str, np.ndarray]], counts: dict[str, int]
) -> dict[str, int]:
    """``counts`` with the rows selected per side added by family, ``"name (side)"``: a row's
    name without its point index (``normal_force@3`` → ``normal_force (upper)``)."""
    for side, rows in sides:
        for i in np.flatnonzero(rows).tolist():
            family = f"{names[i].split('@')[0]} ({side})"
            counts[family] = counts.get(family, 0) + 1
    return counts


def active_constraints(
    rows: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Sequence[str]]],
    tol: float = 1e-6,
) -> dict[str, int]:
    """The inequality constraints and variable bounds active at a solution, by family.

    ``rows``: (values, lower, upper, multipliers, names) of the constraints and of the
    variables. A row is active when it sits on a bound (within ``tol``, relative) and its
    multiplier is non-zero (above 1e-8 of the largest one). Returns ``{"family (lower|upper)":
    number of active rows}``, a family being a name without its point index (``normal_force``,
    ``speed_min``, ``u[1]``, ``T``, ...).
    """
    out: dict[str, int] = {}
    for values, low, high, lam, names in rows:
        values, lam = np.asarray(values).ravel(), np.asarray(lam).ravel()
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        floor = 1e-8 * max(1.0, float(np.max(np.abs(lam))) if lam.size else 1.0)
        fixed = low == high
        with np.errstate(invalid="ignore"):
            at_low = np.isfinite(low) & (np.abs(values - low) <= _slack(low, tol))
            at_high = np.isfinite(high) & (np.abs(values - high) <= _slack(high, tol))
        live = ~fixed & (np.abs(lam) > floor)
        _count_families(names, (("lower", live & at_low), ("upper", live & at_high & ~at_low)), out)
    return dict(sorted(out.items()))
