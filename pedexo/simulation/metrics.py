"""What a :class:`~pedexo.simulation.Simulation` reports about itself: the steady state,
tracking errors (Section 6), torques against the actuator ratings, and contact margins."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.integrate import trapezoid
from scipy.interpolate import CubicHermiteSpline

from ..conventions import DEFAULT_GROUND_FRICTION, MOTORS, leg_joints
from ..errors import InvalidInputError, OutOfRangeError, PedexoError
from ..fitting import actuator
from ..gait import Manifold

__all__ = ["SimulationMetrics"]


class SimulationMetrics:
    """The metrics methods of :class:`~pedexo.simulation.Simulation` (a mixin: it reads the
    simulation's arrays ``t``, ``q``, ``u``, ``stance_force``, ``step``, ``step_periods``, ...
    and its ``gait``)."""

    if TYPE_CHECKING:  # the attributes of the Simulation dataclass that inherits this mixin
        t: np.ndarray
        q: np.ndarray
        u: np.ndarray
        stance_force: np.ndarray
        stance_free_acceleration: np.ndarray
        stance_leg: np.ndarray
        step_periods: np.ndarray
        step_lengths: np.ndarray
        impact_impulses: np.ndarray
        trailing_foot_velocities: np.ndarray
        outcome: str
        failure_time: float | None
        failure_detail: str
        inputs: dict
        gait: Any
        model: Any

        @property
        def step_speeds(self) -> np.ndarray: ...

        def step_rows(self, k: int) -> np.ndarray: ...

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
        gait = self.gait
        man = Manifold(gait)
        low, high = gait.phase_range
        theta = np.array([gait.model.phase_variable(q) for q in self.q])
        s = (theta - low) / (high - low)
        return man(s)

    def joint_ranges(self) -> np.ndarray:
        """Range of each actuated joint over the gait's step (4,) [deg] (percent base)."""
        qa = self.gait.q[:, 1:]
        return np.degrees(qa.max(axis=0) - qa.min(axis=0))

    def rms_errors(
        self,
        against: str = "reference",
        steps: Sequence[int] | np.ndarray | None = None,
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
    def torque_summary(self, steps: Sequence[int] | np.ndarray | None = None) -> dict[str, Any]:
        """Peak and RMS torques against the actuator ratings.

        Per pinned joint (stance hip, stance knee, swing hip, swing knee) over the whole run
        (peak) and over the steady steps (RMS, time-weighted); per physical motor (left/right
        hip/knee) over the steady steps, each motor alternating between stance and swing.
        """
        act = actuator()
        if steps is None:
            steps = self.steady_steps()
        steps = list(steps)
        peak = np.max(np.abs(self.u), axis=0) if len(self.u) else np.full(4, np.nan)
        num, den = np.zeros(4), 0.0
        motors = {name: [0.0, 0.0] for name in MOTORS}
        for k in steps:
            rows = self.step_rows(k)
            tk = self.t[rows]
            sq = trapezoid(self.u[rows] ** 2, tk, axis=0)
            num += sq
            den += tk[-1] - tk[0]
            for j, name in enumerate(leg_joints(str(self.stance_leg[rows[0]]))):
                m = motors[name]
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

        Over the samples: the smallest stance normal force [N] and as a fraction of body
        weight, the smallest friction margin μF_z − |F_x| [N], the largest |F_x|/F_z of the
        samples that push (F_z > 0), the largest free normal acceleration of the stance foot
        (``max_free_normal_acceleration`` [m/s²]; the lift-off margin is its negative), and
        the time with F_z ≤ 0, outside the cone or with the foot wanting to lift [s]. Over the
        impacts: the smallest normal impulse [N·s], impulse friction margin [N·s] and
        trailing-foot lift-off velocity [m/s].
        """
        mu = float(
            self.inputs.get("options", {}).get("ground_friction", DEFAULT_GROUND_FRICTION)
            if friction is None
            else friction
        )
        out: dict[str, float] = {}
        if len(self.t):
            fx, fz = self.stance_force[:, 0], self.stance_force[:, 1]
            pushing = fz > 0
            az = self.stance_free_acceleration[:, 1]
            bad = ~pushing | (np.abs(fx) > mu * fz) | (az > 0)
            dt = np.diff(self.t)
            out["min_normal_force"] = float(fz.min())
            if self.model is not None:
                out["min_normal_force_bw"] = float(
                    fz.min() / (self.model.total_mass * self.model.g)
                )
            out["min_friction_margin"] = float(np.min(mu * fz - np.abs(fx)))
            out["max_friction_ratio"] = (
                float(np.max(np.abs(fx[pushing]) / fz[pushing])) if pushing.any() else math.inf
            )
            out["max_free_normal_acceleration"] = float(np.max(az))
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
