"""The open-loop check of an optimized gait: integrate its torques and compare the motion.

A collocation solution is only as good as its polynomials. :func:`verify_open_loop` feeds the
torque profile u(t) that the scheme defines (:func:`torque_profile`) to the model's forward
dynamics (Pinocchio's constrained dynamics with the stance foot pinned, a second implementation
beside the CasADi twin the NLP used) and
integrates with a tight DOP853 in two ways:

* **per interval** (multiple shooting): from each knot's collocated state to the next knot. The
  largest deviation is the collocation's own error; a spurious solution (too coarse a mesh, the
  trapezoidal or Hermite–Simpson scheme at a few tens of intervals) shows 1e-2–1e-1 deg, Radau's
  default mesh 1e-5 deg. The check passes below :data:`INTERVAL_TOLERANCE_DEG`.
* **over the whole step** (single shooting) from x(0). The open-loop swing phase is strongly
  unstable (the stance knee and hip: growth rates of about 25 1/s), so this error is the local
  one amplified 1e4–1e5 times over a step: 0.05–1 deg for Radau, tens of degrees for the
  coarser schemes. It says how far the optimized torques alone would carry the walk, which
  is why a feedback controller is needed, and is reported, not judged.

The profile is one polynomial per interval and jumps at the knots, so both integrations run
interval by interval, each with its own interval's polynomial on the closed interval (the
single shooting carries the state across the knots): the integrator never steps across a
jump, which would cost it thousands of rejected steps and blur which polynomial holds at a knot.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ..dynamics import BipedModel, PinnedDynamics
from .collocation import TorqueProfile, collocation
from .gait import Gait
from .options import GaitOptions

__all__ = ["INTERVAL_TOLERANCE_DEG", "torque_profile", "verify_open_loop"]

INTERVAL_TOLERANCE_DEG = 1e-3
"""Largest joint-angle deviation over one collocation interval [deg] that passes."""

_TOLERANCES = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-10}


def torque_profile(gait: Gait, options: GaitOptions | dict) -> TorqueProfile:
    """u(t) (4,) [N·m] as the gait's collocation scheme defines it: per interval, quadratic
    through knot, midpoint and knot (Hermite–Simpson), linear (trapezoidal), or the degree d − 1
    Lagrange polynomial through the collocation points (Radau). The profile also takes an
    array of times (→ (n, 4)); :meth:`TorqueProfile.interval` gives one interval's polynomial."""
    opts = options if isinstance(options, GaitOptions) else GaitOptions.from_dict(options)
    return collocation(opts).torque_profile(gait.u, gait.step_period)


def verify_open_loop(gait: Gait, model: BipedModel, options: GaitOptions) -> dict[str, Any]:
    """The open-loop check (see the module): the largest joint-angle deviation per interval and
    over the whole step [deg], and whether the per-interval one is within
    :data:`INTERVAL_TOLERANCE_DEG`."""
    profile = torque_profile(gait, options)
    active = [profile.interval(0)]
    now = [0.0]
    rhs = PinnedDynamics(model).make_rhs(lambda x, theta, theta_dot: active[0](now[0]))

    def timed_rhs(time_: float, x: np.ndarray) -> np.ndarray:
        now[0] = time_
        return rhs(time_, x)

    knots = collocation(options).knots * gait.step_period
    rows = [int(np.argmin(np.abs(gait.t - k))) for k in knots]
    local = 0.0
    for k, (a, b) in enumerate(itertools.pairwise(rows)):
        active[0] = profile.interval(k)
        x0 = np.concatenate([gait.q[a], gait.dq[a]])
        piece = solve_ivp(timed_rhs, (gait.t[a], gait.t[b]), x0, **_TOLERANCES)
        if not piece.success:
            return {"max_interval_error_deg": float("inf"), "message": str(piece.message)}
        local = max(local, float(np.degrees(np.max(np.abs(piece.y[:5, -1] - gait.q[b])))))
    error = _single_shooting_error(gait, rows, profile, active, timed_rhs)
    return {
        "max_interval_error_deg": local,
        "max_error_deg": error,
        "integrator": "DOP853 rtol=atol=1e-10",
        "tolerance_deg": INTERVAL_TOLERANCE_DEG,
        "passed": bool(local <= INTERVAL_TOLERANCE_DEG),
    }


def _single_shooting_error(
    gait: Gait,
    rows: list[int],
    profile: TorqueProfile,
    active: list[Callable[[float], np.ndarray]],
    rhs: Callable[[float, np.ndarray], np.ndarray],
) -> float:
    """Largest joint-angle deviation [deg] at the samples of the whole step integrated from
    x(0), interval by interval (inf if the integration fails)."""
    x = np.concatenate([gait.q[0], gait.dq[0]])
    worst = 0.0
    for k, (a, b) in enumerate(itertools.pairwise(rows)):
        active[0] = profile.interval(k)
        piece = solve_ivp(
            rhs, (gait.t[a], gait.t[b]), x, t_eval=gait.t[a + 1 : b + 1], **_TOLERANCES
        )
        if not piece.success or piece.y.shape[1] != b - a:
            return float("inf")
        worst = max(worst, float(np.degrees(np.max(np.abs(piece.y[:5].T - gait.q[a + 1 : b + 1])))))
        x = piece.y[:, -1]
    return worst
