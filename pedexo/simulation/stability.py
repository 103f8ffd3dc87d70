"""Stability of the closed-loop walking cycle: the Poincaré return map on the switching surface.

The section is S (14) itself: a point is a pre-impact state x⁻ = (q⁻, dq⁻) with the swing foot
on the ground, E_v(q⁻) = 0. The return map P sends x⁻ to the state just before the next impact:
impact map and relabelling, then the closed-loop swing phase until the swing foot lands again.
S is 9-dimensional; it is charted by dropping the coordinate q_j with the largest |∂E_v/∂q_j|
at the first guess (the dropped angle is recovered from E_v(q) = 0 by Newton's method), so
the chart keeps the other four angles and the five rates.

A periodic gait of the closed loop is a fixed point z* = P(z*), found by damped Newton
iterations on P(z) − z; the gait is locally exponentially stable when every eigenvalue of
∂P/∂z at z* lies inside the unit circle (spectral radius < 1). ∂P/∂z comes from exact
sensitivities by default (``method="exact"``, :mod:`pedexo.simulation.sensitivity`: the
variational equations of the swing phase, the saltation at S and the impact map's Jacobian,
chained with the chart's), or from central finite differences of P (``method="fd"``: a chord
iteration, the Jacobian computed once at the guess and again at the solution; 2 × 9 maps per
Jacobian); both Newton solvers are in :mod:`pedexo.simulation.newton`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ..dynamics import BipedModel
from ..errors import InvalidInputError, OutOfRangeError, SolverError
from ..gait import Gait
from .closed_loop import ClosedLoop
from .controllers import Controller, default_controller
from .hybrid import run_hybrid
from .jacobians import ClosedLoopJacobian, ImpactJacobian
from .newton import FixedPoint, fixed_point, fixed_point_exact, jacobian_fd
from .options import SimOptions
from .result import RunRecord, build_simulation
from .sensitivity import SwingTrajectory, integrate_swing, swing_record, swing_sensitivity

__all__ = [
    "METHODS",
    "STABILITY_TOLERANCES",
    "FixedPoint",
    "PoincareResult",
    "fixed_point",
    "jacobian_fd",
    "poincare_analysis",
    "zero_dynamics_eigenvalue",
]


METHODS = ("exact", "fd")
"""How :func:`poincare_analysis` differentiates the return map."""

STABILITY_TOLERANCES: dict[str, Any] = {"rtol": 1e-8, "atol": 1e-10, "delta": 1e-4}
"""The tolerances of the reported analyses (``pedexo reproduce``, the gait library; Newton's
tolerance 1e-5; ``delta`` is the step of ``method="fd"``): with the exact sensitivities on the
compiled loop the spectral radius is within 3e-6 of tighter runs, within 5e-4 with finite
differences (see :func:`poincare_analysis`)."""

SENSITIVITY_STEPS = (1e-3, 5e-4)
"""Largest steps [s] of the variational equations' Runge–Kutta grid: Newton's Jacobians, and
the default of the Jacobian at the fixed point. On the 8-year-old's default and paper-mode
gaits the eigenvalues are within 3e-5 (1 ms) and 3e-6 (0.5 ms) of converged ones (fourth
order: 3e-7 at 0.25 ms), the entries of ∂P/∂z within 2e-4 and 1.5e-5 (relative)."""


@dataclass(frozen=True)
class PoincareResult:
    """The Poincaré analysis of a closed-loop gait.

    Attributes:
        fixed_point: pre-impact state x* = (q⁻, dq⁻) (10,) of the periodic gait, on S.
        jacobian: ∂P/∂z (9 × 9) in the chart coordinates z (x* without ``chart_index``).
        eigenvalues: eigenvalues of the Jacobian (9,), largest modulus first.
        spectral_radius: max |eigenvalue|; stable: spectral_radius < 1.
        step_period: period of the periodic step [s]; step_length [m].
        iterations: Newton iterations; residual: max |P(z*) − z*|; map_evaluations.
        chart_index: the pinned coordinate (0–4) dropped by the chart.
        post_impact_state: Δ(x*) (10,), the step's initial state.
        impact: impulse and validity of the impact at x*; contact: stance-contact margins
            over the periodic step.
        options: the simulation options of the map.
        method: how the Jacobian was computed (:data:`METHODS`); sensitivity: for
            ``"exact"``, how the controller was differentiated (``controller_derivative``:
            ``"analytic"``, ``"controller jacobian"`` or ``"finite differences"``), the
            Jacobian evaluations and the variational grid's steps [s]; for ``"fd"``, why the
            exact method was not used (``fallback``), if it was asked for.
    """

    fixed_point: np.ndarray
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    spectral_radius: float
    stable: bool
    step_period: float
    step_length: float
    iterations: int
    residual: float
    map_evaluations: int
    chart_index: int
    post_impact_state: np.ndarray
    impact: dict[str, Any] = field(default_factory=dict)
    contact: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    method: str = "fd"
    sensitivity: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (eigenvalues as [real, imag] pairs)."""
        return {
            "fixed_point": self.fixed_point.tolist(),
            "eigenvalues": [[float(v.real), float(v.imag)] for v in self.eigenvalues],
            "eigenvalue_moduli": np.abs(self.eigenvalues).tolist(),
            "spectral_radius": self.spectral_radius,
            "stable": self.stable,
            "step_period": self.step_period,
            "step_length": self.step_length,
            "iterations": self.iterations,
            "residual": self.residual,
            "map_evaluations": self.map_evaluations,
            "chart_index": self.chart_index,
            "post_impact_state": self.post_impact_state.tolist(),
            "impact": {
                k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.impact.items()
            },
            "contact": self.contact,
            "options": self.options,
            "method": self.method,
            "sensitivity": self.sensitivity,
        }


class _Chart:
    """Coordinates on S: the pre-impact state without the angle q_j, E_v(q) = 0 solved for q_j."""

    def __init__(self, model: BipedModel, x_guess: np.ndarray):
        self.model = model
        grad = model.swing_foot_jacobian(x_guess[:5])[1]
        self.j = int(np.argmax(np.abs(grad)))
        self.keep = np.array([i for i in range(10) if i != self.j])
        self.q_j = float(x_guess[self.j])

    def to_z(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float)[self.keep]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """dx/dz (10 × 9) at x on S: the kept coordinates, and ∂q_j/∂z = −∇E_v/(∂E_v/∂q_j)."""
        grad = self.model.swing_foot_jacobian(x[:5])[1]
        D = np.zeros((10, 9))
        D[self.keep, np.arange(9)] = 1.0
        for col, i in enumerate(self.keep):
            if i < 5:
                D[self.j, col] = -grad[i] / grad[self.j]
        return D

    def to_x(self, z: np.ndarray) -> np.ndarray:
        x = np.empty(10)
        x[self.keep] = z
        x[self.j] = self.q_j
        model = self.model
        for _ in range(30):
            ev = model.swing_foot(x[:5])[1]
            if abs(ev) < 1e-14:
                break
            x[self.j] -= ev / model.swing_foot_jacobian(x[:5])[1, self.j]
        else:
            raise SolverError(
                "Poincaré chart: E_v(q) = 0 has no solution near the guess", status="chart"
            )
        return x


def poincare_analysis(
    model: BipedModel,
    gait: Gait,
    controller: Controller | None = None,
    *,
    x0: np.ndarray | None = None,
    warmup_steps: int | str = "settle",
    settle_tol: float = 1e-4,
    max_warmup_steps: int = 300,
    tol: float | None = None,
    max_iterations: int = 20,
    delta: float = 1e-5,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    method: str = "exact",
    sensitivity_step: float = SENSITIVITY_STEPS[1],
    progress: Callable[[str], None] | None = None,
    **sim_options: Any,
) -> PoincareResult:
    """Fixed point, Jacobian and eigenvalues of the Poincaré map of the closed loop on S.

    Args:
        model, gait, controller: as :func:`pedexo.simulate` (default: its default controller).
        x0: first guess of the pre-impact state (10,); default: the pre-impact state of a
            simulation from the gait's start after ``warmup_steps`` steps: ``"settle"``
            (default) runs until two consecutive step periods differ by less than
            ``settle_tol`` [s] (at most ``max_warmup_steps``), a number that many steps, 0 the
            gait's own pre-impact state. The closed loop's transient can be long (the zero
            dynamics' eigenvalue δ² is ≈ 0.9, and the paper's PD law alone settles on a cycle
            far from the gait's: 0.45 → 0.66 s over 50 steps at age 6), so a start after a
            fixed 2 steps may be so far that Newton's first step leaves the map's domain.
        tol: Newton tolerance on max |P(z) − z| [rad, rad/s]; default 1000 × rtol, above the
            integration noise of the map (≈ 1e2–1e3 × rtol on the rates).
        delta: relative finite-difference step (``method="fd"``).
        rtol, atol: integrator tolerances of the map (for ``"fd"`` tight: the Jacobian is a
            difference quotient of it). For the 8-year-old's gait under the paper's PD law
            the finite-difference eigenvalues agree to 1e-4 between rtol 1e-9 and 1e-10, and
            to 5e-4 at rtol 1e-8 with ``delta=1e-4``. The exact ones (point-foot gait) agree
            to 1e-8 between rtol 1e-8 and 1e-10 when the steps end at the controller's
            knots (``compiled=False``); the compiled loop's steps cross the knots, where the
            torques kink, and its exact spectral radius is within 3e-6 (rtol 1e-8), 2e-7
            (1e-9) and 1e-8 (1e-10) of those.
        method: ``"exact"`` (default): damped Newton iterations with exact Jacobians from
            the sensitivities of :mod:`pedexo.simulation.sensitivity`; the steps are
            integrated by :func:`~pedexo.simulation.sensitivity.integrate_swing` (the hybrid
            loop's integrator, events and checks: the compiled loop when the loop has one),
            the warm-up at rtol 1e-6 (it only makes the guess; its last step is Newton's
            first). Rocker feet and saturated torques (kinks the variational equations do not
            follow) fall back to ``"fd"`` (``sensitivity["fallback"]`` says why). ``"fd"``:
            central differences of the hybrid loop's map (2 × 9 maps per Jacobian).
        sensitivity_step: largest step [s] of the variational equations' grid for the
            Jacobian at the fixed point (``"exact"``; Newton's own use
            ``SENSITIVITY_STEPS[0]``).
        progress: called with a line per Jacobian and Newton iteration.
        **sim_options: further options of :func:`pedexo.simulate` (saturation, friction,
            reflected inertia, a different ``ground_friction``...). The contact checks are on
            as in :func:`pedexo.simulate`: a cycle on which the ground pulls, the foot slips or
            lifts off is no walking cycle, and the map fails there (``check_stance_force=False``
            is the paper's setting, which does not look; the cycle's margins are reported in
            ``contact`` either way). A discrete controller or a push is not allowed (the map
            would depend on the controller clock or on time), nor ``engine="mujoco"`` (the map
            is the rigid hybrid model's).

    Raises:
        SolverError: the map fails (fall, no impact) or Newton does not converge.
    """
    for name in ("control_rate", "push", "q0", "dq0", "duration", "max_steps"):
        if sim_options.get(name) is not None:
            raise InvalidInputError(
                name, sim_options[name], "not set: the return map is autonomous and starts on S"
            )
        sim_options.pop(name, None)
    engine = sim_options.pop("engine", "pedexo")
    if engine != "pedexo":
        raise InvalidInputError(
            "engine", engine, "'pedexo': the Poincaré analysis runs on the rigid hybrid model"
        )
    max_time = 3.0 * gait.step_period
    options = SimOptions(duration=max_time, rtol=rtol, atol=atol).replace(**sim_options)
    options = options.validated()
    if controller is None:
        controller = default_controller(gait)
    loop = ClosedLoop(model, controller, options)
    x_start = np.concatenate([gait.q[0], gait.dq[0]])

    def run_step(x_plus: np.ndarray, record: bool = False) -> RunRecord:
        rec = run_hybrid(loop, x_plus, 0.0, max_time, max_impacts=1, record_samples=record)
        if not rec.impacts or rec.outcome != "completed":
            raise SolverError(
                f"Poincaré map: the step from the given state did not end in an impact "
                f"({rec.outcome}: {rec.detail or 'no impact within ' + f'{max_time:.2f} s'})",
                status=rec.outcome,
            )
        return rec

    if method not in METHODS:
        raise InvalidInputError("method", method, f"one of {METHODS}")
    sensitivity_step = OutOfRangeError.check("sensitivity_step", sensitivity_step, 1e-6, 0.05, "s")
    fallback = _exact_unavailable(loop) if method == "exact" else None
    exact = method == "exact" and fallback is None
    first = None  # a first Newton step's data, from the warm-up
    if x0 is None and warmup_steps == "settle":
        # the warm-up only makes Newton's guess: the exact method (whose Newton converges
        # fast) settles at everyday tolerances
        settle_loop = loop
        if exact and rtol < 1e-6:
            settle_loop = ClosedLoop(model, controller, options.replace(rtol=1e-6, atol=1e-8))
        x0, settled, first = _settle(
            settle_loop, x_start, max_time, settle_tol, max_warmup_steps, swing=exact
        )
        if progress is not None:
            progress(f"      settled after {settled} steps (periods within {settle_tol:g} s)")
    elif isinstance(warmup_steps, str) and warmup_steps != "settle":
        raise InvalidInputError("warmup_steps", warmup_steps, "'settle' or a number of steps")
    if x0 is None:
        warmup_steps = cast(int, warmup_steps)  # "settle" has set x0, another str raised
        if warmup_steps > 0:
            rec = run_hybrid(
                loop,
                x_start,
                0.0,
                max_time * warmup_steps,
                max_impacts=warmup_steps,
                record_samples=False,
            )
            if len(rec.impacts) < warmup_steps:
                raise SolverError(
                    f"Poincaré warm-up failed: {rec.outcome} {rec.detail}", status=rec.outcome
                )
            x0 = rec.impacts[-1]["x_minus"]
        else:
            x0 = np.concatenate([gait.q[-1], gait.dq[-1]])
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (10,):
        raise InvalidInputError("x0", x0.shape, "a pre-impact state of 10 numbers")
    chart = _Chart(model, x0)

    def step_map(z: np.ndarray) -> np.ndarray:
        x_minus = chart.to_x(z)
        x_plus, _ = loop.impact(x_minus)
        rec = run_step(x_plus)
        return chart.to_z(rec.impacts[0]["x_minus"])

    if tol is None:
        tol = 1e3 * rtol
    sensitivity: dict[str, Any] = {}
    if exact:
        exact_map = _ExactMap(loop, chart, max_time)
        steps = (max(SENSITIVITY_STEPS[0], sensitivity_step), sensitivity_step)  # Newton, end
        start = None
        if first is not None:  # Newton starts one warm-up step earlier, whose map is known
            start = (chart.to_z(first[0]), chart.to_z(first[1].x_minus), first)
        solution, (_, traj) = fixed_point_exact(
            exact_map,
            chart.to_z(x0),
            rtol=rtol,
            start=start,
            tol=tol,
            max_iterations=max_iterations,
            steps=steps,
            progress=progress,
        )
        x_plus, impact = loop.impact(chart.to_x(solution.z))
        rec = swing_record(loop, traj)
        sensitivity = {
            "controller_derivative": exact_map.jac.controller_derivative,
            "jacobian_evaluations": exact_map.jacobians,
            "rhs_jacobians": exact_map.jac.evaluations,
            "steps": list(steps),
        }
    else:
        if fallback is not None:
            sensitivity = {"fallback": fallback}
            if progress is not None:
                progress(f"      finite differences: {fallback}")
        solution = fixed_point(
            step_map,
            chart.to_z(x0),
            tol=tol,
            max_iterations=max_iterations,
            delta=delta,
            progress=progress,
        )
        x_star = chart.to_x(solution.z)
        x_plus, impact = loop.impact(x_star)
        rec = run_step(x_plus, record=True)
    x_star = chart.to_x(solution.z)
    sim = build_simulation(rec, model, gait, loop.controller, loop.options)
    eig, radius = solution.eigenvalues, solution.spectral_radius
    impact_info = {
        k: impact[k]
        for k in (
            "impulse",
            "normal_ok",
            "friction_ok",
            "liftoff_ok",
            "valid",
            "trailing_foot_velocity",
        )
    }
    return PoincareResult(
        fixed_point=x_star,
        jacobian=solution.jacobian,
        eigenvalues=eig,
        spectral_radius=radius,
        stable=bool(radius < 1.0),
        step_period=float(rec.impacts[0]["time"]),
        step_length=float(rec.impacts[0]["step_length"]),
        iterations=solution.iterations,
        residual=solution.residual,
        map_evaluations=solution.map_evaluations,
        chart_index=chart.j,
        post_impact_state=x_plus,
        impact=impact_info,
        contact=sim.contact_margins(),
        options=loop.options.to_dict(),
        method="exact" if exact else "fd",
        sensitivity=sensitivity,
    )


def _exact_unavailable(loop: ClosedLoop) -> str | None:
    """Why the exact sensitivities do not apply to the loop (None: they do)."""
    if loop.model.foot_radius:
        return "rocker feet (the exact sensitivities pin a point foot)"
    if loop.options.saturate:
        return "saturated torques (their kinks are not followed by the variational equations)"
    return None


class _ExactMap:
    """P(z) by :func:`integrate_swing` and ∂P/∂z = S_out Φ⁻ DΔ C_in by the sensitivities."""

    def __init__(self, loop: ClosedLoop, chart: _Chart, max_time: float):
        self.loop, self.chart, self.max_time = loop, chart, max_time
        self.jac = ClosedLoopJacobian(loop)
        self.impact_jacobian = ImpactJacobian(loop.model)
        self.evaluations = 0
        self.jacobians = 0

    def value(
        self, z: np.ndarray, rtol: float | None = None
    ) -> tuple[np.ndarray, tuple[np.ndarray, SwingTrajectory]]:
        """(P(z), what :meth:`jacobian` needs), at ``rtol`` (default the loop's; atol
        scaled with it)."""
        self.evaluations += 1
        x_minus = self.chart.to_x(z)
        x_plus, _ = self.loop.impact(x_minus)
        o = self.loop.options
        rtol = o.rtol if rtol is None else rtol
        traj = integrate_swing(
            self.loop, x_plus, self.max_time, rtol=rtol, atol=o.atol * rtol / o.rtol
        )
        return self.chart.to_z(traj.x_minus), (x_minus, traj)

    def jacobian(self, data: tuple[np.ndarray, SwingTrajectory], step: float) -> np.ndarray:
        """∂P/∂z (9 × 9) of the evaluation ``data``, Φ on a grid of steps ≤ ``step`` [s]."""
        self.jacobians += 1
        x_minus, traj = data
        Phi0 = self.impact_jacobian(x_minus) @ self.chart.jacobian(x_minus)
        return swing_sensitivity(self.jac, traj, Phi0, step)[self.chart.keep]


def _settle(
    loop: ClosedLoop,
    x_start: np.ndarray,
    max_time: float,
    tol: float,
    max_steps: int,
    swing: bool = False,
) -> tuple[np.ndarray, int, tuple[np.ndarray, SwingTrajectory] | None]:
    """(pre-impact state, steps, the last step) once two consecutive step periods differ by
    less than tol. ``swing``: the steps by :func:`integrate_swing` (the hybrid loop's run and
    checks, on the compiled loop when there is one), and the last step is (its initial
    pre-impact state, its trajectory), the data of a first exact Newton step (None when the
    first step settles); else by the hybrid loop, and the last step is None."""
    previous = None
    x = x_start
    x_minus = None
    last = None
    for k in range(1, max_steps + 1):
        if swing:
            try:
                traj = integrate_swing(loop, x, max_time)
            except SolverError as error:
                raise SolverError(
                    f"Poincaré warm-up failed after {k - 1} steps: {error}", status=error.status
                ) from None
            period = traj.time
            last = (x_minus, traj) if x_minus is not None else None
            x_minus = traj.x_minus
            x = np.array(traj.impact["x_plus"], dtype=float)
        else:
            rec = run_hybrid(loop, x, 0.0, max_time, max_impacts=1, record_samples=False)
            if not rec.impacts or rec.outcome != "completed":
                raise SolverError(
                    f"Poincaré warm-up failed after {k - 1} steps: {rec.outcome} {rec.detail}",
                    status=rec.outcome,
                )
            period = float(rec.impacts[0]["time"])
            x_minus, x = rec.impacts[0]["x_minus"], rec.impacts[0]["x_plus"]
        if previous is not None and abs(period - previous) < tol:
            break
        previous = period
    assert x_minus is not None  # max_steps >= 1
    return x_minus, k, last


def zero_dynamics_eigenvalue(model: BipedModel, x_minus: np.ndarray) -> float:
    """δ_zero² of the hybrid zero dynamics at the pre-impact state x⁻ (HZD theory).

    On the zero-dynamics manifold of a one-degree-of-underactuation biped, the angular momentum
    σ about the stance foot obeys σ̇ = −m g (x_CoM − x_foot), a function of θ alone, so that
    σ²/2 changes by a fixed amount over a step; the impact multiplies σ by
    δ_zero = σ⁺/σ⁻ (σ⁺ about the new stance foot just after the impact, which equals the
    pre-impact angular momentum about the landing foot). The restricted Poincaré map of
    σ⁻²/2 then has the derivative δ_zero²: the eigenvalue of the full return map along the
    manifold under input–output linearization (the other eigenvalues vanish as the outputs'
    gain grows).
    """
    x_minus = np.asarray(x_minus, dtype=float)
    q, dq = x_minus[:5], x_minus[5:]
    qe, dqe = model.extended_state(q, dq)
    stance = np.zeros(2)
    landing = np.asarray(model.swing_foot(q), dtype=float)
    sigma_minus = model.angular_momentum(qe, dqe, stance)
    sigma_plus = model.angular_momentum(qe, dqe, landing)
    if not math.isfinite(sigma_minus) or sigma_minus == 0:
        raise InvalidInputError("x_minus", x_minus.tolist(), "a state with σ⁻ ≠ 0")
    return float((sigma_plus / sigma_minus) ** 2)
