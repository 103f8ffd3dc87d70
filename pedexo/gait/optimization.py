"""HZD gait optimization by direct collocation (Section 5, equations (15)-(17)).

One step of the pinned model is transcribed with Legendre–Gauss–Radau (default, degree 5),
Hermite–Simpson or trapezoidal collocation (:mod:`pedexo.gait.collocation`) in CasADi and solved
by IPOPT with the exact Hessian; the options are :class:`~pedexo.gait.options.GaitOptions`.
Decision variables: the states, accelerations and torques at the collocation points and the
step duration T. The dynamics enter in implicit form (inverse dynamics = B u), which keeps
the problem sparse.

Constraints: swing-phase dynamics; the periodic hybrid condition x(0) = Δ(x(T)) with the swing
foot on the switching surface S at T, in front of the stance foot; swing-foot clearance during
the step; the phase variable θ (hip x relative to the stance foot) strictly increasing; step
length, speed and step period within mean ± 2 SD of the child's Table 5 values; joint ranges of
motion; optionally the actuator torque limit. And a contact that is unambiguous, with margins
(the fields of :class:`~pedexo.gait.options.GaitOptions`), at every collocation point including
the post-impact state τ = 0: the stance normal force between a minimum and a maximum fraction of
body weight, the force inside a design friction cone below the ground's, the stance foot pressed
into the ground also without its contact (no lift-off, imposed lazily), and at the impact a
pushing impulse inside the design cone, a gentle touchdown and the trailing foot lifting off.

Objective (17): ``T Σ_i e_iᵀ √W e_i`` over the collocation points, with e_i the difference of
the actuated joints (stance hip, stance knee, swing hip, swing knee) to the reference gait, plus
a torque penalty ``ρ T Σ_i w_i |u_i|²`` (ρ = ``torque_regularization`` [rad²/(N·m)²], the w_i
``torque_weights``). (17) alone is ill-posed (its optimum has torques of thousands of N·m); ρ
trades tracking for torque and moves the step period and the active bounds (see
``GaitOptions.torque_regularization``).

:func:`optimize_gait` solves this NLP through :class:`~pedexo.gait.problem.GaitProblem`, which
builds it once per problem structure with the child as CasADi parameters
(:mod:`pedexo.gait.parametric`) and reuses it. :class:`Transcription` here is the direct build
for one child, numbers baked in and CasADi's own derivatives: the reference that the parametric
NLP is tested against (:func:`direct_solution`).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, cast

import casadi as ca
import numpy as np

from ..dynamics import BipedCasadi, BipedModel
from ..fitting import Child, FrameFit
from .budget import motor_mean_squares
from .collocation import collocation
from .gait import Gait
from .options import GaitOptions
from .parametric import design_pivots, sole_bounds
from .problem import GaitProblem
from .reference import ReferenceGait, reference_gait
from .solver import Progress, Report, active_constraints, ipopt_options, run, violations
from .spatiotemporal import spatiotemporal

__all__ = ["Transcription", "direct_solution", "optimize_gait"]


def _path_function(
    sym: BipedCasadi, mu: float, weight: float, liftoff: bool, power: bool = False
) -> ca.Function:
    """SX function of one point's variables (19, + 7 with ``liftoff``): dynamics residual (5),
    normal force [body weights], friction-cone margins (2), phase rate dθ/dt, swing-foot height,
    and with ``liftoff`` the stance foot's free vertical acceleration a_z,free and the 7
    residuals of ``M_e d + J_fᵀ F = 0``; with ``power`` the 4 joints' powers u_i q̇_i
    (``motor_power``); with rocker feet last the stance shank's pitch (``sole_contact``: the
    contact point on the sole).

    a_free is written with an auxiliary variable d = q̈_e,free − q̈_e,pinned (7) per point:
    subtracting the pinned dynamics (M_e q̈_e + h_e = B_e u + J_fᵀ F, whose foot acceleration is
    zero) from the free ones gives M_e d + J_fᵀ F = 0 and a_free = J_f d, with no symbolic
    inverse of M_e (the NLP stays sparse). The normal force is in body weights so that its
    bounds are O(1) (IPOPT relaxes a bound by 1e-8 of its size).
    """
    z = ca.SX.sym("z", 19 + (7 if liftoff else 0))
    q, dq, ddq, u = z[0:5], z[5:10], z[10:15], z[15:19]
    F = sym.stance_force(q, dq, ddq)
    rows = [
        sym.inverse_dynamics(q, dq, ddq) - ca.vertcat(0, u),
        F[1] / weight,
        mu * F[1] - F[0],
        mu * F[1] + F[0],
        sym.hip_velocity(q, dq)[0],
        sym.swing_foot(q)[1],
    ]
    if liftoff:
        d = z[19:26]
        J = sym.stance_foot_jacobian(q)
        rows.append(ca.mtimes(J[1, :], d))
        rows.append(ca.mtimes(sym.extended_mass_matrix(q), d) + ca.mtimes(J.T, F))
    if power:
        rows.append(u * dq[1:5])
    if sym.biped.foot_radius:  # rocker feet: the stance shank's pitch, for the sole's range
        rows.append(ca.mtimes(ca.DM(sym.biped.stance_pitch_gradient).T, q))
    return ca.Function("path", [z], [ca.vertcat(*rows)])


class Transcription:
    """The NLP of one step: variables, constraints with names and bounds, objective.

    Attributes:
        scheme: the :class:`~pedexo.gait.collocation.Collocation`; tau: its points (P,).
        x, g, objective: the CasADi decision vector (T, then 19 values per point: q, dq, ddq,
            u), constraint vector and objective; lbx, ubx, lbg, ubg: their bounds.
        names: one name per constraint row (for the violation report).
        reference: the reference angles at the points (P, 4) [rad].
    """

    def __init__(
        self,
        biped: BipedModel,
        sym: BipedCasadi,
        reference: ReferenceGait,
        bounds: dict[str, tuple[float, float]],
        options: GaitOptions,
        torque_bounds: np.ndarray | None = None,
        torque_scale: float = 1.0,
    ):
        """``torque_bounds``: |u_i| bounds (4,) [N·m] (:meth:`GaitOptions.joint_torque_bounds`
        of the child; default ``options.torque_limit`` alone); ``torque_scale``: the torque
        term's factor (:meth:`GaitOptions.torque_scale` of the child)."""
        if torque_bounds is None:
            torque_bounds = options.joint_torque_bounds(None)
        self.options = options
        self.scheme = scheme = collocation(options)
        self.tau = scheme.tau
        P = len(self.tau)
        self.P = P
        T = ca.MX.sym("T")
        Z = ca.MX.sym("z", 19, P)  # per point: q(5), dq(5), ddq(5), u(4)
        self.T, self.Z = T, Z
        liftoff = options.min_liftoff_margin is not None
        self.liftoff = liftoff
        # per point: d = q̈_e,free − q̈_e,pinned (7) of the no-lift-off constraint
        Y = ca.MX.sym("d", 7, P) if liftoff else None
        q, dq, ddq, u = Z[0:5, :], Z[5:10, :], Z[10:15, :], Z[15:19, :]
        self._g: list = []
        self._lbg: list[float] = []
        self._ubg: list[float] = []
        self.names: list[str] = []

        def add(expr, low, high, name):
            expr = ca.vec(expr)
            n = expr.numel()
            self._g.append(expr)
            self._lbg += [low] * n
            self._ubg += [high] * n
            self.names += [f"{name}[{i}]" if n > 1 else name for i in range(n)]

        inf = np.inf
        mu = options.friction if options.design_friction is None else options.design_friction
        self.mu = mu
        weight = biped.total_mass * biped.g
        min_normal = max(options.min_normal_force, options.min_normal_force_fraction * weight)
        max_normal = options.max_normal_force_fraction
        # Dynamics and path constraints at every collocated point, one mapped function.
        power = options.motor_power is not None
        path = _path_function(sym, mu, weight, liftoff, power)
        points = np.arange(P)
        floors = np.array(
            [
                4.0 * options.clearance * t * (1.0 - t) if 0 < j < P - 1 else -inf
                for j, t in zip(points, self.tau[points])
            ]
        )
        columns = Z if Y is None else ca.vertcat(Z, Y)
        values = path.map(len(points))(columns[:, points.tolist()])
        low = [0.0] * 5 + [min_normal / weight, 0.0, 0.0, options.min_phase_rate]
        high = [0.0] * 5 + [inf if max_normal is None else max_normal] + [inf] * 3
        labels = [f"dynamics[{i}]" for i in range(5)] + [
            "normal_force",
            "friction+",
            "friction-",
            "phase_rate",
            "clearance",
        ]
        extra_low: list[float] = []
        extra_high: list[float] = []
        if liftoff:
            labels += ["liftoff", *(f"free_dynamics[{i}]" for i in range(7))]
            extra_low = [-inf] + [0.0] * 7
            extra_high = [-float(cast(float, options.min_liftoff_margin))] + [0.0] * 7
        if power:
            watts = float(cast(float, options.motor_power))
            labels += [f"motor_power[{i}]" for i in range(4)]
            extra_low, extra_high = [*extra_low, *[-watts] * 4], [*extra_high, *[watts] * 4]
        if biped.foot_radius:
            labels.append("sole_contact")
            low_pitch, high_pitch = sole_bounds(biped, options)
            extra_low, extra_high = [*extra_low, low_pitch], [*extra_high, high_pitch]
        self._g.append(ca.vec(values))
        for j, floor in zip(points, floors):
            self._lbg += [*low, floor, *extra_low]
            self._ubg += [*high, inf, *extra_high]
            self.names += [f"{label}@{j}" for label in labels]

        for k in range(scheme.intervals):
            for expr, name in scheme.defects(k, T, q, dq, ddq, u):
                add(expr, 0, 0, name)
        if options.motor_continuous_torque is not None:
            squares = motor_mean_squares(u, self.tau)
            for i, motor in enumerate(("hip", "knee")):
                add(squares[i], -inf, options.motor_continuous_torque**2, f"motor_rms_{motor}")

        # Hybrid periodicity and the impact at T.
        qN, dqN = q[:, -1], dq[:, -1]
        q_plus, dq_plus, impulse, trailing = sym.impact(qN, dqN)
        add(q[:, 0] - q_plus, 0, 0, "periodic_q")
        add(dq[:, 0] - dq_plus, 0, 0, "periodic_dq")
        E_end = sym.swing_foot(qN)
        add(E_end[1], 0, 0, "swing_foot_on_ground")
        v_end = sym.swing_foot_velocity(qN, dqN)
        add(v_end[1], -inf, 0, "swing_foot_descending")
        if options.max_touchdown_velocity is not None:
            vx, vz = (float(v) for v in options.max_touchdown_velocity)
            add(v_end[0], -vx, vx, "touchdown_velocity_x")
            add(v_end[1], -vz, inf, "touchdown_velocity_z")
        length_low, length_high = bounds["step_length"]
        speed_low, speed_high = bounds["speed"]
        add(E_end[0], max(length_low, 1e-3), length_high, "step_length")
        add(E_end[0] - speed_low * T, 0, inf, "speed_min")
        add(speed_high * T - E_end[0], 0, inf, "speed_max")
        add(impulse[1], 0, inf, "impulse_normal")
        add(mu * impulse[1] - impulse[0], 0, inf, "impulse_friction+")
        add(mu * impulse[1] + impulse[0], 0, inf, "impulse_friction-")
        add(trailing[1], options.min_liftoff_velocity, inf, "trailing_foot_liftoff")

        # Objective (17) with the torque regularization.
        ref = reference.evaluate(self.tau)  # (P, 4)
        self.reference = np.asarray(ref)
        sqrt_w = np.sqrt(np.asarray(options.weights, dtype=float))
        err = q[1:5, :] - ca.DM(self.reference.T)
        quadrature = scheme.weights * (P / scheme.weights.sum())  # the plain sum of (17)
        weights = ca.DM(quadrature).T  # (1, P) on a uniform mesh
        tracking = ca.sum1(ca.sum2(ca.mtimes(ca.DM(sqrt_w), weights) * err**2))
        torque_w = ca.DM(np.asarray(options.torque_weights, dtype=float))
        effort = ca.sum1(ca.sum2(ca.mtimes(torque_w, weights) * u**2))
        self.objective = T * (tracking + options.torque_regularization * torque_scale * effort)

        # Variable bounds.
        lo = np.full((19, P), -np.inf)
        hi = np.full((19, P), np.inf)
        lo[0], hi[0] = options.torso_pitch
        lower, upper = biped.joint_limits()
        lo[1:5] = lower[:, None]
        hi[1:5] = upper[:, None]
        lo[5:10], hi[5:10] = -options.max_velocity, options.max_velocity
        lo[15:19], hi[15:19] = -torque_bounds[:, None], torque_bounds[:, None]
        if options.bound_step_period:
            T_low, T_high = bounds["step_period"]
        else:
            T_low, T_high = 0.15, 2.0
        self.lbx = np.concatenate([[T_low], lo.T.ravel()])
        self.ubx = np.concatenate([[T_high], hi.T.ravel()])
        self.x = ca.vertcat(T, ca.vec(Z))
        if Y is not None:
            self.lbx = np.concatenate([self.lbx, np.full(7 * P, -np.inf)])
            self.ubx = np.concatenate([self.ubx, np.full(7 * P, np.inf)])
            self.x = ca.vertcat(self.x, ca.vec(Y))
        self.g = ca.vertcat(*self._g)
        self.lbg = np.array(self._lbg)
        self.ubg = np.array(self._ubg)

    def unpack(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(T, Z (P, 19)) of a solution vector."""
        x = np.asarray(x, dtype=float).ravel()
        return float(x[0]), x[1 : 1 + 19 * self.P].reshape(self.P, 19)

    def initial_guess(
        self, reference: ReferenceGait, bounds: dict[str, tuple[float, float]]
    ) -> np.ndarray:
        """The reference gait at the mean step period, torso slightly forward, zero torques."""
        T = float(np.clip(np.mean(bounds["step_period"]), self.lbx[0], self.ubx[0]))
        Z = np.zeros((self.P, 19))
        Z[:, 0] = 0.05
        Z[:, 1:5] = reference.evaluate(self.tau)
        Z[:, 6:10] = reference.derivative(self.tau, 1) / T
        Z[:, 11:15] = reference.derivative(self.tau, 2) / T**2
        Z[:, 1:5] = np.clip(Z[:, 1:5], self.lbx[1 + 1 : 1 + 5], self.ubx[1 + 1 : 1 + 5])
        aux = [np.zeros(7 * self.P)] if self.liftoff else []
        return np.concatenate([[T], Z.ravel(), *aux])

    def variable_names(self) -> list[str]:
        """One name per decision variable: ``T``, then ``q[i]@j`` ... ``u[i]@j`` per point j."""
        groups = (("q", 5), ("dq", 5), ("ddq", 5), ("u", 4))
        per_point = [f"{name}[{i}]" for name, n in groups for i in range(n)]
        names = ["T", *(f"{v}@{j}" for j in range(self.P) for v in per_point)]
        if self.liftoff:
            names += [f"d[{i}]@{j}" for j in range(self.P) for i in range(7)]
        return names

    def active_constraints(
        self,
        x: np.ndarray,
        g: np.ndarray,
        lam_x: np.ndarray,
        lam_g: np.ndarray,
        tol: float = 1e-6,
    ) -> dict[str, int]:
        """The inequality constraints and variable bounds active at a solution, by family
        (:func:`~pedexo.gait.solver.active_constraints`): ``{"family (lower|upper)": number
        of active rows}``."""
        return active_constraints(
            [
                (g, self.lbg, self.ubg, lam_g, self.names),
                (x, self.lbx, self.ubx, lam_x, self.variable_names()),
            ],
            tol,
        )

    def violations(self, g: np.ndarray, top: int = 5) -> list[tuple[str, float]]:
        """The largest constraint violations [(name, amount)]."""
        return violations(g, self.lbg, self.ubg, self.names, top)


def direct_solution(
    model: BipedModel,
    child: Child,
    speed: str = "Free",
    options: GaitOptions | None = None,
    *,
    x0: np.ndarray | None = None,
    report: Report | None = None,
) -> tuple[Transcription, dict, dict]:
    """The direct build of one child's NLP (numbers baked in, CasADi's derivatives of the whole
    graph, no lazy constraint: the no-lift-off rows are in when ``options`` asks for them),
    solved from ``x0`` (default: the reference guess). Returns (transcription, IPOPT's
    solution, its statistics with ``build_time`` and ``solve_time`` [s] added, wall and
    ``*_cpu`` process time): the reference
    implementation of the NLP that :class:`~pedexo.gait.problem.GaitProblem` builds once and
    reuses."""
    started, started_cpu = time.perf_counter(), time.process_time()
    opts = options if options is not None else GaitOptions()
    reference = reference_gait(speed)
    bounds = spatiotemporal(child.leg_length, speed).bounds(opts.n_sd)
    torque_bounds = opts.joint_torque_bounds(child.mass, speed)
    scale = opts.torque_scale(child.mass)
    sym = BipedCasadi(model, pivots=design_pivots(opts))
    tr = Transcription(model, sym, reference, bounds, opts, torque_bounds, scale)
    progress = Progress(tr.x.numel(), tr.g.numel())
    progress.reset(report, tr.lbg, tr.ubg)
    nlp = {"x": tr.x, "f": tr.objective, "g": tr.g}
    solver = ca.nlpsol(
        "gait",
        "ipopt",
        nlp,
        {"ipopt": ipopt_options(opts), "print_time": False, "iteration_callback": progress},
    )
    start = tr.initial_guess(reference, bounds) if x0 is None else x0
    built, built_cpu = time.perf_counter(), time.process_time()
    sol, stats = run(solver, progress, x0=start, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    solved, solved_cpu = time.perf_counter(), time.process_time()
    return (
        tr,
        sol,
        {
            **stats,
            "build_time": built - started,
            "solve_time": solved - built,
            "build_time_cpu": built_cpu - started_cpu,
            "solve_time_cpu": solved_cpu - built_cpu,
        },
    )


def optimize_gait(
    model: BipedModel,
    child: Child,
    speed: str = "Free",
    *,
    fit: FrameFit | None = None,
    progress: Report | None = None,
    options: GaitOptions | None = None,
    **overrides: Any,
) -> Gait:
    """An HZD gait of ``model`` tracking healthy child gait within ``child``'s bounds.

    Args:
        model: the hybrid model (e.g. ``BipedModel.from_child(child, fit)``).
        child: the child whose spatiotemporal bounds (Table 5 ± 2 SD) apply.
        speed: reference speed group (``"Free"``, ``"Slow"``, ...).
        fit: the frame settings, stored in the result (informational).
        progress: called after every IPOPT iteration with (iteration, objective,
            largest constraint violation).
        options: a :class:`GaitOptions` (default ``GaitOptions()``; ``GaitOptions.paper()`` is
            the paper's setting).
        **overrides: fields of :class:`GaitOptions` that replace those of ``options``
            (``nodes``, ``method``, ``torque_limit``, ...). Every field is listed below.

    Returns:
        The :class:`~pedexo.Gait`, verified by open-loop integration of its torques.

    Raises:
        SolverError: IPOPT did not converge to a feasible point (status and the largest
            constraint violations in the message).
        InvalidInputError, OutOfRangeError: bad options.

    The NLP is built once per problem structure and process (the model's URDF template and
    the structural options) and reused for every later child, speed group and bound setting:
    see :class:`~pedexo.gait.problem.GaitProblem`, which also warm-starts from a neighbour.
    """
    base = dataclasses.asdict(options) if options is not None else {}
    opts = GaitOptions.from_overrides({**base, **overrides})
    return GaitProblem(opts).solve(model, child, speed, fit=fit, progress=progress)


optimize_gait.__doc__ = f"{optimize_gait.__doc__}\n    Options (:class:`GaitOptions`):\n" + (
    GaitOptions.__doc__.split("Attributes:\n", 1)[1] if GaitOptions.__doc__ else ""
)
