"""HZD gait optimization by direct collocation (Section 5, equations (15)-(17)).

One step of the pinned model is transcribed with Legendre–Gauss–Radau (default, degree 5),
Hermite–Simpson or trapezoidal collocation in CasADi and solved by IPOPT with the exact
Hessian. Decision variables: the
states, accelerations and torques at the collocation points and the step duration T. The
dynamics enter in implicit form (inverse dynamics = B u), which keeps the problem sparse.

Constraints: swing-phase dynamics; the periodic hybrid condition x(0) = Δ(x(T)) with the swing
foot on the switching surface S at T, in front of the stance foot; swing-foot clearance during
the step; stance-foot contact force unilateral and inside the friction cone, and the same for
the impact impulse; the trailing foot lifting off after impact; the phase variable θ (hip x
relative to the stance foot) strictly increasing; step length, speed and step period within
mean ± 2 SD of the child's Table 5 values; joint ranges of motion; optionally the actuator
torque limit.

Objective (17): ``T Σ_i e_iᵀ √W e_i`` over the collocation points, with e_i the difference of
the actuated joints (stance hip, stance knee, swing hip, swing knee) to the reference gait, plus
a small torque regularization ``ρ T Σ_i |u_i|²`` (ρ = ``torque_regularization`` [rad²/(N·m)²])
that removes the torque null space of nearly singular configurations without changing the
tracking noticeably.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InvalidInputError, OutOfRangeError, SolverError

if TYPE_CHECKING:  # pragma: no cover
    from .biped import BipedModel
    from .child import Child
    from .exoskeleton import FrameFit
    from .gait import Gait

__all__ = ["GaitOptions", "optimize_gait"]

METHODS = ("hermite-simpson", "trapezoidal", "radau")


@dataclass(frozen=True)
class GaitOptions:
    """Options of :func:`optimize_gait` (SI units).

    Attributes:
        nodes: number of collocation intervals N.
        method: ``"radau"`` (Legendre–Gauss–Radau, ``degree`` points per interval; default),
            ``"hermite-simpson"`` or ``"trapezoidal"``. The default is Radau because the
            stance knee makes the open-loop swing phase strongly unstable (eigenvalues near
            +20 1/s): only a high-order scheme keeps the open-loop check of the torques within
            0.5 deg at a size IPOPT solves in under a second (Hermite–Simpson needs far more
            than 60 intervals for the same accuracy).
        weights: diagonal of W for stance hip, stance knee, swing hip, swing knee [-].
        torque_regularization: ρ of the torque term [rad²/(N·m)²].
        friction: friction coefficient μ of the contact constraints.
        clearance: peak swing-foot height of the parabolic lower bound E_v ≥ 4 c τ (1 − τ) [m].
        n_sd: spatiotemporal bounds are mean ± n_sd × SD (Table 5).
        bound_step_period: also bound the step period (else only length and speed).
        torque_limit: |u| bound [N·m]; ``None``: off (as in the paper).
        min_normal_force: lower bound of the stance-foot normal force [N].
        min_phase_rate: lower bound of dθ/dt [m/s] (θ strictly increasing).
        min_liftoff_velocity: trailing-foot vertical velocity after impact ≥ this [m/s].
        torso_pitch: bounds of the torso pitch [rad].
        max_velocity: bound of every joint rate [rad/s].
        linear_controls: Hermite–Simpson only: midpoint torque = mean of its knots (removes
            the odd-even torque oscillation of free midpoint controls).
        mesh: ``"cosine"`` (knots denser near the impacts) or ``"uniform"``.
        degree: Radau collocation points per interval (1-9).
        max_iter, tol: IPOPT iteration limit and tolerance.
        verbose: print IPOPT's iteration log (iteration, objective, infeasibility).
    """

    nodes: int = 16
    method: str = "radau"
    weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    torque_regularization: float = 1e-4
    friction: float = 0.6
    clearance: float = 0.02
    n_sd: float = 2.0
    bound_step_period: bool = True
    torque_limit: float | None = None
    min_normal_force: float = 0.0
    min_phase_rate: float = 0.05
    min_liftoff_velocity: float = 0.0
    torso_pitch: tuple[float, float] = (-0.35, 0.35)
    max_velocity: float = 15.0
    linear_controls: bool = True
    mesh: str = "cosine"
    degree: int = 5
    max_iter: int = 500
    tol: float = 1e-8
    verbose: bool = False

    def validated(self) -> GaitOptions:
        """Self, or an error naming the first bad option."""
        if self.method not in METHODS:
            raise InvalidInputError("method", self.method, f"one of {METHODS}")
        if self.mesh not in ("cosine", "uniform"):
            raise InvalidInputError("mesh", self.mesh, "'cosine' or 'uniform'")
        OutOfRangeError.check("degree", self.degree, 1, 9, "")
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, (int, np.integer)):
            raise InvalidInputError("nodes", self.nodes, "an integer")
        OutOfRangeError.check("nodes", self.nodes, 4, 400, "")
        if len(self.weights) != 4 or min(self.weights) <= 0:
            raise InvalidInputError("weights", self.weights, "4 positive numbers")
        OutOfRangeError.check("friction", self.friction, 0.0, 2.0, "")
        OutOfRangeError.check("clearance", self.clearance, 0.0, 0.2, "m")
        OutOfRangeError.check("n_sd", self.n_sd, 0.0, 6.0, "")
        if self.torque_limit is not None:
            OutOfRangeError.check("torque_limit", self.torque_limit, 0.0, None, "N m")
        return self


def _knots(options: GaitOptions) -> np.ndarray:
    """Normalized knot times τ_k: uniform, or denser at both ends of the step ("cosine":
    half uniform, half Chebyshev spacing), where impacts make the motion fastest."""
    k = np.arange(options.nodes + 1) / options.nodes
    if options.mesh == "uniform":
        return k
    return 0.5 * k + 0.25 * (1.0 - np.cos(np.pi * k))


@dataclass(frozen=True)
class _Scheme:
    """Collocation points of one method on the normalized step τ ∈ [0, 1].

    Attributes:
        knots: interval boundaries (N + 1,).
        tau: all points (P,), knots included.
        weights: quadrature weights of the points for ∫₀¹ (·) dτ (P,).
        dynamic: points where the dynamics (and path constraints) are imposed (P,) bool.
        degree: polynomial degree of the state per interval (Radau: d).
        radau_nodes, radau_derivative: for "radau", the nodes (0 and the d Radau points) and
            the Lagrange derivative matrix D[r, c] = dL_r/dτ at node c.
    """

    method: str
    knots: np.ndarray
    tau: np.ndarray
    weights: np.ndarray
    dynamic: np.ndarray
    degree: int
    radau_nodes: np.ndarray | None = None
    radau_derivative: np.ndarray | None = None

    @classmethod
    def of(cls, options: GaitOptions) -> _Scheme:
        knots = _knots(options)
        h = np.diff(knots)
        N = options.nodes
        if options.method == "trapezoidal":
            w = np.zeros(N + 1)
            w[:-1] += h / 2
            w[1:] += h / 2
            return cls("trapezoidal", knots, knots, w, np.ones(N + 1, bool), 1)
        if options.method == "hermite-simpson":
            tau = np.empty(2 * N + 1)
            tau[0::2] = knots
            tau[1::2] = 0.5 * (knots[:-1] + knots[1:])
            w = np.zeros(2 * N + 1)
            w[0:-1:2] += h / 6
            w[2::2] += h / 6
            w[1::2] += 4 * h / 6
            return cls("hermite-simpson", knots, tau, w, np.ones(2 * N + 1, bool), 2)
        import casadi as ca

        d = int(options.degree)
        nodes = np.array([0.0, *ca.collocation_points(d, "radau")])
        D = np.zeros((d + 1, d + 1))  # D[r, c] = dL_r/dτ at node c
        quad = np.zeros(d + 1)
        for r in range(d + 1):
            poly = np.poly1d([1.0])
            for m in range(d + 1):
                if m != r:
                    poly *= np.poly1d([1.0, -nodes[m]]) / (nodes[r] - nodes[m])
            D[r] = np.polyder(poly)(nodes)
            quad[r] = np.polyint(poly)(1.0)
        tau = np.concatenate([[0.0], (knots[:-1, None] + h[:, None] * nodes[None, 1:]).ravel()])
        w = np.zeros(len(tau))
        for k in range(N):
            w[k * d + 1 : k * d + d + 1] += h[k] * quad[1:]
        return cls("radau", knots, tau, w, np.ones(len(tau), bool), d, nodes, D)

    def radau_start_weights(self) -> np.ndarray:
        """Lagrange weights that extrapolate the first interval's collocated values to τ = 0."""
        nodes, d = self.radau_nodes[1:], self.degree
        return np.array(
            [
                np.prod([(0.0 - nodes[m]) / (nodes[c] - nodes[m]) for m in range(d) if m != c])
                for c in range(d)
            ]
        )


def _path_function(sym, mu: float):
    """SX function of one point's 19 variables: dynamics residual (5), normal force,
    friction-cone margins (2), phase rate dθ/dt, swing-foot height."""
    import casadi as ca

    z = ca.SX.sym("z", 19)
    q, dq, ddq, u = z[0:5], z[5:10], z[10:15], z[15:19]
    F = sym.stance_force(q, dq, ddq)
    out = ca.vertcat(
        sym.inverse_dynamics(q, dq, ddq) - ca.vertcat(0, u),
        F[1],
        mu * F[1] - F[0],
        mu * F[1] + F[0],
        sym.hip_velocity(q, dq)[0],
        sym.swing_foot(q)[1],
    )
    return ca.Function("path", [z], [out])


class _Transcription:
    """The NLP of one step: variables, constraints with names and bounds, objective."""

    def __init__(self, biped: BipedModel, sym, reference, bounds, options: GaitOptions):
        import casadi as ca

        self.options = options
        self.scheme = scheme = _Scheme.of(options)
        self.tau = scheme.tau
        P = len(self.tau)
        self.P = P
        T = ca.MX.sym("T")
        Z = ca.MX.sym("z", 19, P)  # per point: q(5), dq(5), ddq(5), u(4)
        self.T, self.Z = T, Z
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
        mu = options.friction
        # Dynamics and path constraints at every collocated point, one mapped function.
        path = _path_function(sym, mu)
        points = np.flatnonzero(scheme.dynamic)
        floors = np.array(
            [
                4.0 * options.clearance * t * (1.0 - t) if 0 < j < P - 1 else -inf
                for j, t in zip(points, self.tau[points])
            ]
        )
        values = path.map(len(points))(Z[:, points.tolist()])
        low = [0.0] * 5 + [options.min_normal_force, 0.0, 0.0, options.min_phase_rate]
        labels = [f"dynamics[{i}]" for i in range(5)] + [
            "normal_force",
            "friction+",
            "friction-",
            "phase_rate",
            "clearance",
        ]
        self._g.append(ca.vec(values))
        for j, floor in zip(points, floors):
            self._lbg += [*low, floor]
            self._ubg += [0.0] * 5 + [inf] * 5
            self.names += [f"{label}@{j}" for label in labels]

        N = options.nodes
        knots = scheme.knots
        for k in range(N):
            h = T * float(knots[k + 1] - knots[k])
            if scheme.method == "hermite-simpson":
                a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
                add(
                    q[:, m] - 0.5 * (q[:, a] + q[:, b]) - h / 8 * (dq[:, a] - dq[:, b]),
                    0,
                    0,
                    f"hs_mid_q@{k}",
                )
                add(
                    dq[:, m] - 0.5 * (dq[:, a] + dq[:, b]) - h / 8 * (ddq[:, a] - ddq[:, b]),
                    0,
                    0,
                    f"hs_mid_dq@{k}",
                )
                add(
                    q[:, b] - q[:, a] - h / 6 * (dq[:, a] + 4 * dq[:, m] + dq[:, b]),
                    0,
                    0,
                    f"hs_q@{k}",
                )
                add(
                    dq[:, b] - dq[:, a] - h / 6 * (ddq[:, a] + 4 * ddq[:, m] + ddq[:, b]),
                    0,
                    0,
                    f"hs_dq@{k}",
                )
                if options.linear_controls:
                    add(u[:, m] - 0.5 * (u[:, a] + u[:, b]), 0, 0, f"hs_mid_u@{k}")
            elif scheme.method == "trapezoidal":
                a, b = k, k + 1
                add(q[:, b] - q[:, a] - h / 2 * (dq[:, a] + dq[:, b]), 0, 0, f"trap_q@{k}")
                add(dq[:, b] - dq[:, a] - h / 2 * (ddq[:, a] + ddq[:, b]), 0, 0, f"trap_dq@{k}")
            else:
                d, D = scheme.degree, scheme.radau_derivative
                cols = list(range(k * d, k * d + d + 1))
                if k == 0:  # the step's first point: the torque the Radau profile has at τ = 0
                    start = scheme.radau_start_weights()
                    u0 = sum(float(start[c]) * u[:, c + 1] for c in range(d))
                    add(u[:, 0] - u0, 0, 0, "radau_u_start")
                for c in range(1, d + 1):
                    j = k * d + c
                    dq_poly = sum(float(D[r, c]) * q[:, cols[r]] for r in range(d + 1))
                    ddq_poly = sum(float(D[r, c]) * dq[:, cols[r]] for r in range(d + 1))
                    add(dq_poly - h * dq[:, j], 0, 0, f"radau_q@{k}.{c}")
                    add(ddq_poly - h * ddq[:, j], 0, 0, f"radau_dq@{k}.{c}")

        # Hybrid periodicity and the impact at T.
        qN, dqN = q[:, -1], dq[:, -1]
        q_plus, dq_plus, impulse, trailing = sym.impact(qN, dqN)
        add(q[:, 0] - q_plus, 0, 0, "periodic_q")
        add(dq[:, 0] - dq_plus, 0, 0, "periodic_dq")
        E_end = sym.swing_foot(qN)
        add(E_end[1], 0, 0, "swing_foot_on_ground")
        add(sym.swing_foot_velocity(qN, dqN)[1], -inf, 0, "swing_foot_descending")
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
        effort = ca.sum1(ca.sum2(ca.mtimes(ca.DM.ones(4, 1), weights) * u**2))
        self.objective = T * (tracking + options.torque_regularization * effort)

        # Variable bounds.
        lo = np.full((19, P), -np.inf)
        hi = np.full((19, P), np.inf)
        lo[0], hi[0] = options.torso_pitch
        lower = biped.model.lowerPositionLimit[biped._order[3:]]
        upper = biped.model.upperPositionLimit[biped._order[3:]]
        lo[1:5] = lower[:, None]
        hi[1:5] = upper[:, None]
        lo[5:10], hi[5:10] = -options.max_velocity, options.max_velocity
        if options.torque_limit is not None:
            lo[15:19], hi[15:19] = -options.torque_limit, options.torque_limit
        if options.bound_step_period:
            T_low, T_high = bounds["step_period"]
        else:
            T_low, T_high = 0.15, 2.0
        self.lbx = np.concatenate([[T_low], lo.T.ravel()])
        self.ubx = np.concatenate([[T_high], hi.T.ravel()])
        self.x = ca.vertcat(T, ca.vec(Z))
        self.g = ca.vertcat(*self._g)
        self.lbg = np.array(self._lbg)
        self.ubg = np.array(self._ubg)

    def unpack(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(T, Z (P, 19)) of a solution vector."""
        x = np.asarray(x, dtype=float).ravel()
        return float(x[0]), x[1:].reshape(self.P, 19)

    def initial_guess(self, reference, bounds, biped: BipedModel) -> np.ndarray:
        """The reference gait at the mean step period, torso slightly forward, zero torques."""
        T = float(np.clip(np.mean(bounds["step_period"]), self.lbx[0], self.ubx[0]))
        Z = np.zeros((self.P, 19))
        Z[:, 0] = 0.05
        Z[:, 1:5] = reference.evaluate(self.tau)
        Z[:, 6:10] = reference.derivative(self.tau, 1) / T
        Z[:, 11:15] = reference.derivative(self.tau, 2) / T**2
        Z[:, 1:5] = np.clip(Z[:, 1:5], self.lbx[1 + 1 : 1 + 5], self.ubx[1 + 1 : 1 + 5])
        return np.concatenate([[T], Z.ravel()])

    def violations(self, g: np.ndarray, top: int = 5) -> list[tuple[str, float]]:
        """The largest constraint violations [(name, amount)]."""
        g = np.asarray(g, dtype=float).ravel()
        amount = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        order = np.argsort(-amount)[:top]
        return [(self.names[i], float(amount[i])) for i in order if amount[i] > 0]


def _progress_callback(transcription: _Transcription, report):
    """A CasADi iteration callback that calls ``report(iteration, objective, infeasibility)``."""
    import casadi as ca

    nx, ng = transcription.x.numel(), transcription.g.numel()
    lbg, ubg = transcription.lbg, transcription.ubg

    class Progress(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.iteration = 0
            self.construct("progress", {})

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
                return ca.Sparsity.dense(nx)
            if name in ("g", "lam_g"):
                return ca.Sparsity.dense(ng)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
            f = float(arg[ca.nlpsol_out().index("f")])
            violation = float(np.max(np.maximum(lbg - g, 0) + np.maximum(g - ubg, 0)))
            report(self.iteration, f, violation)
            self.iteration += 1
            return [0]

    return Progress()


def _solver(transcription: _Transcription, options: GaitOptions, callback=None):
    import casadi as ca

    nlp = {"x": transcription.x, "f": transcription.objective, "g": transcription.g}
    ipopt = {
        "max_iter": int(options.max_iter),
        "tol": float(options.tol),
        "hessian_approximation": "exact",
        "mu_strategy": "adaptive",
        "print_level": 5 if options.verbose else 0,
        "sb": "yes",
        "print_timing_statistics": "no",
    }
    extra = {"iteration_callback": callback} if callback is not None else {}
    return ca.nlpsol("gait", "ipopt", nlp, {"ipopt": ipopt, "print_time": False, **extra})


def optimize_gait(
    model: BipedModel,
    child: Child,
    speed: str = "Free",
    *,
    fit: FrameFit | None = None,
    progress: Callable[[int, float, float], None] | None = None,
    **options: Any,
) -> Gait:
    """An HZD gait of ``model`` tracking healthy child gait within ``child``'s bounds.

    Args:
        model: the hybrid model (e.g. ``BipedModel.from_child(child, fit)``).
        child: the child whose spatiotemporal bounds (Table 5 ± 2 SD) apply.
        speed: reference speed group (``"Free"``, ``"Slow"``, ...).
        fit: the frame settings, stored in the result (informational).
        progress: called after every IPOPT iteration with (iteration, objective,
            largest constraint violation).
        **options: fields of :class:`GaitOptions` (``nodes``, ``method``, ``weights``, ...).

    Returns:
        The :class:`~pedexo.Gait`, verified by open-loop integration of its torques.

    Raises:
        SolverError: IPOPT did not converge to a feasible point (status and the largest
            constraint violations in the message).
        InvalidInputError, OutOfRangeError: bad options.
    """
    from . import __version__
    from .biped_casadi import BipedCasadi
    from .gait import Gait
    from .reference_gait import reference_gait
    from .spatiotemporal import spatiotemporal

    unknown = set(options) - {f.name for f in dataclasses.fields(GaitOptions)}
    if unknown:
        raise InvalidInputError("option", sorted(unknown)[0], "a field of GaitOptions")
    opts = GaitOptions(**options).validated()
    reference = reference_gait(speed)
    targets = spatiotemporal(child.leg_length, speed)
    bounds = targets.bounds(opts.n_sd)
    started = time.perf_counter()
    sym = BipedCasadi(model)
    tr = _Transcription(model, sym, reference, bounds, opts)
    callback = _progress_callback(tr, progress) if progress is not None else None
    solver = _solver(tr, opts, callback)
    built = time.perf_counter()
    x0 = tr.initial_guess(reference, bounds, model)
    sol = solver(x0=x0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    solved = time.perf_counter()
    stats = solver.stats()
    g = np.asarray(sol["g"]).ravel()
    worst = tr.violations(g)
    max_violation = worst[0][1] if worst else 0.0
    status = str(stats.get("return_status", "unknown"))
    if not stats.get("success", False) or max_violation > 1e-5:
        details = "; ".join(f"{name} by {amount:.3g}" for name, amount in worst)
        raise SolverError(
            f"gait optimization failed: IPOPT status {status!r} after "
            f"{stats.get('iter_count', '?')} iterations"
            + (f"; largest constraint violations: {details}" if details else ""),
            status=status,
            details=details,
            stats={"iterations": stats.get("iter_count")},
        )
    T, Z = tr.unpack(sol["x"])
    t = tr.tau * T
    q, dq, ddq, u = Z[:, 0:5], Z[:, 5:10], Z[:, 10:15], Z[:, 15:19]
    force = np.array([model.stance_force(q[j], dq[j], u[j]) for j in range(tr.P)])
    impact = model.impact(q[-1], dq[-1], friction=opts.friction)
    gait = Gait(
        t=t,
        q=q,
        dq=dq,
        ddq=ddq,
        u=u,
        stance_force=force,
        reference=tr.reference,
        impulse=impact.impulse,
        trailing_liftoff_velocity=float(impact.trailing_foot_velocity[1]),
        urdf=model.urdf or "",
        child=_child_dict(child),
        fit=dataclasses.asdict(fit) if fit is not None else {},
        options={**dataclasses.asdict(opts), "speed": reference.speed_group},
        bounds={**{k: list(v) for k, v in bounds.items()}, "table5": dataclasses.asdict(targets)},
        stats={
            "status": status,
            "success": True,
            "iterations": int(stats.get("iter_count", -1)),
            "objective": float(sol["f"]),
            "max_constraint_violation": float(max_violation),
            "build_time": built - started,
            "solve_time": solved - built,
            "variables": int(tr.x.numel()),
            "constraints": int(tr.g.numel()),
        },
        version=__version__,
    )
    gait.verification = verify_open_loop(gait, model, opts)
    return gait


def _child_dict(child: Child) -> dict[str, Any]:
    return {
        "height": child.height,
        "mass": child.mass,
        "age": child.age,
        "thigh_length": child.thigh_length,
        "shank_length": child.shank_length,
        "hip_width": child.hip_width,
        "from_census": child.from_census,
        "measured": list(child.measured),
    }


def torque_profile(gait: Gait, options: GaitOptions | dict):
    """u(t) as the collocation defines it: per interval, quadratic through knot, midpoint and
    knot (Hermite–Simpson), linear (trapezoidal), or the degree d − 1 Lagrange polynomial
    through the collocation points (Radau)."""
    opts = options if isinstance(options, GaitOptions) else _options_from(options)
    scheme = _Scheme.of(opts)
    T = gait.step_period
    knots = scheme.knots * T
    u = np.asarray(gait.u)

    def interval(time_: float) -> tuple[int, float]:
        k = int(np.clip(np.searchsorted(knots, time_, side="right") - 1, 0, len(knots) - 2))
        return k, (time_ - knots[k]) / (knots[k + 1] - knots[k])

    if scheme.method == "trapezoidal":

        def evaluate(time_: float) -> np.ndarray:
            k, x = interval(time_)
            return u[k] * (1 - x) + u[k + 1] * x
    elif scheme.method == "hermite-simpson":

        def evaluate(time_: float) -> np.ndarray:
            k, x = interval(time_)
            a, m, b = u[2 * k], u[2 * k + 1], u[2 * k + 2]
            return a * (1 - x) * (1 - 2 * x) + m * 4 * x * (1 - x) + b * x * (2 * x - 1)
    else:
        d, nodes = scheme.degree, scheme.radau_nodes[1:]

        def evaluate(time_: float) -> np.ndarray:
            k, x = interval(time_)
            out = np.zeros(u.shape[1])
            for c in range(d):
                basis = np.prod(
                    [(x - nodes[m]) / (nodes[c] - nodes[m]) for m in range(d) if m != c]
                )
                out += basis * u[k * d + c + 1]
            return out

    return evaluate


def _options_from(data: dict) -> GaitOptions:
    names = {f.name for f in dataclasses.fields(GaitOptions)}
    values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items() if k in names}
    return GaitOptions(**values)


def verify_open_loop(gait: Gait, model: BipedModel, options: GaitOptions) -> dict[str, Any]:
    """Integrate the optimized torques open loop from x(0) over one step (DOP853, tight).

    Returns the maximum joint-angle deviation from the collocation trajectory [deg]; a
    spurious collocation solution shows up as a large deviation.
    """
    from scipy.integrate import solve_ivp

    u_of_t = torque_profile(gait, options)

    def rhs(time_: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[5:], model.forward_dynamics(x[:5], x[5:], u_of_t(time_))])

    x0 = np.concatenate([gait.q[0], gait.dq[0]])
    result = solve_ivp(
        rhs, (gait.t[0], gait.t[-1]), x0, method="DOP853", t_eval=gait.t, rtol=1e-10, atol=1e-10
    )
    if not result.success or result.y.shape[1] != len(gait.t):
        return {"max_error_deg": float("inf"), "message": str(result.message)}
    error = np.degrees(np.max(np.abs(result.y[:5].T - gait.q)))
    return {
        "max_error_deg": float(error),
        "integrator": "DOP853 rtol=atol=1e-10",
        "tolerance_deg": 0.5,
        "passed": bool(error <= 0.5),
    }
