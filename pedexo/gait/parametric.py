"""The step NLP built once per problem structure, with the child as CasADi parameters.

The NLP is the one of :class:`~pedexo.gait.optimization.Transcription` (Section 5, (15)–(17):
the same variables, constraints in the same order with the same names, and objective), in a
form that is built once and solved many times:

* **Parameters instead of numbers.** The dynamics come from a parametric
  :class:`~pedexo.dynamics.BipedCasadi` (segment masses, first moments, inertias, joint and
  foot placements, the rocker radius); the reference angles at the collocation points and the
  speed group's speed bounds (the only bounds inside an expression) are parameters too. Every
  other number is a bound, given to each solve (:meth:`ParametricTranscription.bounds`).
  A new child, speed group or bound setting reuses the built solver.
* **Derivatives assembled from small pieces.** CasADi's automatic derivatives of the whole
  NLP graph cost 3× more per IPOPT iteration than necessary (the mapped path constraints are
  differentiated by many forward sweeps), and expanding the graph to SX builds for seconds.
  Here the per-point path constraints (dynamics, contact, phase rate, clearance) have their
  exact Jacobian and Hessian written once as SX functions of one point's 19 (26) variables and
  mapped over the points; the defects and the objective (linear and quadratic in the
  variables, bilinear with T) are one SX function of the whole vector; the impact rows are an
  SX function of the 21 variables they involve (T, x(0), x(T)). The pieces are placed into the
  global sparse Jacobian and the upper triangle of the Lagrangian's Hessian by
  ``casadi.sparsity_cast`` and handed to IPOPT through ``nlpsol``'s ``jac_g``, ``grad_f`` and
  ``hess_lag`` options: the same exact Hessian, ≈ 15 ms instead of ≈ 40 ms per iteration at the
  default 16 × 5 points.

Variables: T, then per collocation point z = (q, dq, ddq, u) and, with the no-lift-off
constraint, its 7 auxiliary d (the point's variables are contiguous).
"""

from __future__ import annotations

import dataclasses
from typing import Any, cast

import casadi as ca
import numpy as np

from ..dynamics import BipedCasadi, BipedModel
from ..errors import InvalidInputError
from .budget import motor_mean_squares
from .collocation import collocation
from .options import GaitOptions
from .reference import ReferenceGait
from .solver import Progress, ipopt_options

__all__ = ["Bounds", "ParametricTranscription", "design_pivots", "sole_bounds"]

_PATH_LABELS = (
    *(f"dynamics[{i}]" for i in range(5)),
    "normal_force",
    "friction+",
    "friction-",
    "phase_rate",
    "clearance",
)
_LIFTOFF_LABELS = ("liftoff", *(f"free_dynamics[{i}]" for i in range(7)))


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The numbers of one solve that are not parameters: variable and constraint bounds."""

    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


def design_pivots(options: GaitOptions) -> bool:
    """Whether the optimizer's rocker pivots about its heel and toe beyond the sole
    (:func:`~pedexo.dynamics.rocker.sole_offset`): without ``sole_contact``. With it the
    contact is held on the sole, where the two geometries agree, and the optimizer's arc goes
    on past the sole (the smooth extension: the pivot's contact acceleration jumps at the
    edges, a discontinuity IPOPT's iterates would otherwise cross)."""
    return not options.sole_contact


def sole_bounds(biped: BipedModel, options: GaitOptions) -> tuple[float, float]:
    """Bounds [rad] of the ``sole_contact`` rows (the stance shank's pitch) of rocker feet:
    :attr:`~pedexo.BipedModel.sole_pitch_range` with ``options.sole_contact``, else none."""
    return biped.sole_pitch_range if options.sole_contact else (-np.inf, np.inf)


def _path_function(sym: BipedCasadi, mu: float, liftoff: bool, power: bool) -> ca.Function:
    """(z, p) → the rows of one point (see ``optimization._path_function``, the same rows):
    dynamics residual (5), normal force [body weights], friction-cone margins (2), phase rate,
    swing-foot height, with ``liftoff`` a_z,free and the 7 rows of M_e d + J_fᵀ F = 0, with
    ``power`` the 4 joints' powers (``motor_power``), and with rocker feet the stance shank's
    pitch (``sole_contact``)."""
    p = sym.parameters
    z = ca.SX.sym("z", 19 + (7 if liftoff else 0))
    q, dq, ddq, u = z[0:5], z[5:10], z[10:15], z[15:19]
    weight = sym.total_mass * sym.biped.g
    F = sym.stance_force(q, dq, ddq, p)
    rows = [
        sym.inverse_dynamics(q, dq, ddq, p) - ca.vertcat(0, u),
        F[1] / weight,
        mu * F[1] - F[0],
        mu * F[1] + F[0],
        sym.hip_velocity(q, dq, p)[0],
        sym.swing_foot(q, p)[1],
    ]
    if liftoff:
        d = z[19:26]
        J = sym.stance_foot_jacobian(q, p)
        rows.append(ca.mtimes(J[1, :], d))
        rows.append(ca.mtimes(sym.extended_mass_matrix(q, p), d) + ca.mtimes(J.T, F))
    if power:
        rows.append(u * dq[1:5])
    if sym.biped.foot_radius:  # rocker feet: the stance shank's pitch, for the sole's range
        rows.append(ca.mtimes(ca.DM(sym.biped.stance_pitch_gradient).T, q))
    return ca.Function("path", [z, p], [ca.vertcat(*rows)], ["z", "p"], ["rows"])


def _placed(local: ca.Sparsity, rows: list[int] | None, cols: list[int], shape) -> ca.Sparsity:
    """``local``'s pattern moved to rows/cols of a ``shape`` matrix (monotone index maps keep
    the nonzero order, so that ``sparsity_cast`` places the values)."""
    r, c = local.get_triplet()
    r = [rows[i] for i in r] if rows is not None else list(r)
    return ca.Sparsity.triplet(shape[0], shape[1], r, [cols[j] for j in c])


class ParametricTranscription:
    """The NLP of one step built once for a problem structure (see the module).

    Attributes:
        options: the options it was built with (only their structural fields matter).
        scheme, tau, P: the collocation scheme, its points (P,) and their number.
        liftoff: whether the no-lift-off constraint and its 7 auxiliaries per point are in.
        nz: variables per point (19 or 26); nx, ng: numbers of variables and constraints.
        names: one name per constraint row (as :class:`~pedexo.gait.optimization.Transcription`).
        parameter_count: length of the NLP's parameter vector (physics, 4 P reference angles,
            2 speed bounds, the torque term's scale).
        solver, progress: the ``nlpsol`` Function (cold starts) and its iteration callback.
        pieces: the SX functions the NLP is assembled from (per point: ``path``,
            ``path_jac``, ``path_hess``; the whole vector: ``lin*``; the impact: ``bnd*``).
    """

    def __init__(self, sym: BipedCasadi, options: GaitOptions) -> None:
        if not sym.parametric:
            raise InvalidInputError("sym", "non-parametric BipedCasadi", "parametric=True")
        self.options = options
        self.scheme = scheme = collocation(options)
        self.tau = scheme.tau
        P = self.P = len(self.tau)
        self.liftoff = liftoff = options.min_liftoff_margin is not None
        nz = self.nz = 19 + (7 if liftoff else 0)
        nx = self.nx = 1 + nz * P
        mu = options.friction if options.design_friction is None else options.design_friction
        self.mu = float(mu)
        n_phys = int(sym.parameters.numel())
        self.parameter_count = n_phys + 4 * P + 3

        # Path rows at every point: exact per-point Jacobian and Hessian, mapped.
        self.power = power = options.motor_power is not None
        path = _path_function(sym, self.mu, liftoff, power)
        npath = self.npath = int(path.size1_out(0))
        z, p_sym = ca.SX.sym("z", nz), sym.parameters
        lam = ca.SX.sym("lam", npath)
        rows = path(z, p_sym)
        path_jac = ca.Function("path_jac", [z, p_sym], [ca.jacobian(rows, z)])
        path_hess = ca.Function(
            "path_hess", [z, p_sym, lam], [ca.triu(ca.hessian(ca.dot(lam, rows), z)[0])]
        )

        # Defects and objective: one SX function of the whole vector.
        xs = ca.SX.sym("x", nx)
        ref = ca.SX.sym("ref", 4, P)
        scale = ca.SX.sym("torque_scale")  # GaitOptions.torque_scale of the child
        T = xs[0]
        Zs = ca.reshape(xs[1:], nz, P)
        q, dq, ddq, u = Zs[0:5, :], Zs[5:10, :], Zs[10:15, :], Zs[15:19, :]
        defect_rows, defect_names = [], []
        for k in range(scheme.intervals):
            for defect, name in scheme.defects(k, T, q, dq, ddq, u):
                expr = ca.vec(cast(ca.SX, defect))
                n = expr.numel()
                defect_rows.append(expr)
                defect_names += [f"{name}[{i}]" if n > 1 else name for i in range(n)]
        self.nmotor = 0
        if options.motor_continuous_torque is not None:  # last in the block: their own bounds
            defect_rows.append(motor_mean_squares(u, self.tau))
            defect_names += ["motor_rms_hip", "motor_rms_knee"]
            self.nmotor = 2
        g_def = ca.vertcat(*defect_rows)
        ndef = self.ndef = int(g_def.numel())
        sqrt_w = np.sqrt(np.asarray(options.weights, dtype=float))
        quadrature = scheme.weights * (P / scheme.weights.sum())  # the plain sum of (17)
        weights = ca.DM(quadrature).T
        err = q[1:5, :] - ref
        tracking = ca.sum1(ca.sum2(ca.mtimes(ca.DM(sqrt_w), weights) * err**2))
        torque_w = ca.DM(np.asarray(options.torque_weights, dtype=float))
        effort = ca.sum1(ca.sum2(ca.mtimes(torque_w, weights) * u**2))
        if options.torque_reference_mass is not None:
            effort = scale * effort
        # (without a reference mass the scale is unused: the expression, and its rounding, stay
        # the unscaled NLP's)
        f_sym = T * (tracking + options.torque_regularization * effort)
        lam_f, lam_def = ca.SX.sym("lam_f"), ca.SX.sym("lam_def", ndef)
        lin = ca.Function("defects_objective", [xs, ref, scale], [g_def, f_sym])
        lin_jac = ca.Function(
            "defects_objective_jac",
            [xs, ref, scale],
            [ca.jacobian(g_def, xs), ca.gradient(f_sym, xs)],
        )
        lin_hess = ca.Function(
            "defects_objective_hess",
            [xs, ref, scale, lam_f, lam_def],
            [ca.triu(ca.hessian(lam_f * f_sym + ca.dot(lam_def, g_def), xs)[0])],
        )

        # Hybrid periodicity and the impact at T: a function of (T, x(0), x(T)).
        w = ca.SX.sym("w", 21)
        speeds = ca.SX.sym("speed_bounds", 2)
        g_bnd, self._boundary_names = self._boundary_rows(sym, w, speeds, options)
        nb = int(g_bnd.numel())
        lam_b = ca.SX.sym("lam_b", nb)
        bnd = ca.Function("boundary", [w, p_sym, speeds], [g_bnd])
        bnd_jac = ca.Function("boundary_jac", [w, p_sym, speeds], [ca.jacobian(g_bnd, w)])
        bnd_hess = ca.Function(
            "boundary_hess",
            [w, p_sym, speeds, lam_b],
            [ca.triu(ca.hessian(ca.dot(lam_b, g_bnd), w)[0])],
        )
        self._w_index = [0, *range(1, 11), *range(1 + nz * (P - 1), 11 + nz * (P - 1))]
        self._n_phys, self.nb = n_phys, nb
        self.ng = npath * P + ndef + nb
        self.pieces: dict[str, ca.Function] = {
            "path": path,
            "path_jac": path_jac,
            "path_hess": path_hess,
            "lin": lin,
            "lin_jac": lin_jac,
            "lin_hess": lin_hess,
            "bnd": bnd,
            "bnd_jac": bnd_jac,
            "bnd_hess": bnd_hess,
        }
        self._path_sx = path
        self.progress = Progress(nx, self.ng)
        self.solver = self._assemble()
        self.sole = bool(sym.biped.foot_radius)
        labels = list(_PATH_LABELS) + (list(_LIFTOFF_LABELS) if liftoff else [])
        labels += [f"motor_power[{i}]" for i in range(4)] if power else []
        labels += ["sole_contact"] if self.sole else []
        self.names: list[str] = [f"{label}@{j}" for j in range(P) for label in labels]
        self.names += defect_names + self._boundary_names

    def use(self, replacements: dict[str, ca.Function]) -> None:
        """Evaluate some pieces with other functions of the same signature and arithmetic
        (their C builds, :mod:`pedexo.native`): re-assembles the derivative functions and
        :attr:`solver` (the NLP's own graph keeps the SX pieces, which CasADi can
        differentiate). On an error the pieces stay as they were."""
        before = self.pieces
        self.pieces = {**self.pieces, **replacements}
        try:
            self.solver = self._assemble()
        except RuntimeError:
            self.pieces = before
            self.solver = self._assemble()
            raise

    def make_solver(self, **ipopt: Any) -> ca.Function:
        """Another ``nlpsol`` of this NLP (the same derivative functions), with IPOPT options
        ``ipopt`` over the gait optimizer's (e.g. ``mu_init`` for warm starts)."""
        nlp, derivatives = self._nlp
        return ca.nlpsol(
            "gait",
            "ipopt",
            nlp,
            {
                "ipopt": {**ipopt_options(self.options), **ipopt},
                "print_time": False,
                "iteration_callback": self.progress,
                **derivatives,
                "calc_lam_p": False,
            },
        )

    def _assemble(self) -> ca.Function:
        """The NLP and its derivative functions in MX over the pieces, and its solver."""
        P, nz, nx, npath, ndef, nb = self.P, self.nz, self.nx, self.npath, self.ndef, self.nb
        f_ = self.pieces
        x = ca.MX.sym("x", nx)
        p = ca.MX.sym("p", self.parameter_count)
        lf = ca.MX.sym("lam_f")
        lg = ca.MX.sym("lam_g", self.ng)
        n_phys = self._n_phys
        p_phys = p[:n_phys]
        ref_mx = ca.reshape(p[n_phys : n_phys + 4 * P], 4, P)
        speed_mx = p[n_phys + 4 * P : n_phys + 4 * P + 2]
        scale_mx = p[-1]
        Z = ca.reshape(x[1:], nz, P)
        W = x[self._w_index]
        shared = [1]  # the physical parameters are the same at every point

        def mapped(name: str, function: ca.Function | None = None):
            return (function or f_[name]).map(f"{name}_map", "serial", P, shared, [])

        g_lin, f = f_["lin"](x, ref_mx, scale_mx)
        g_bnd = f_["bnd"](W, p_phys, speed_mx)
        # the NLP's graph: SX pieces (CasADi differentiates it for its own multipliers)
        g = ca.vertcat(ca.vec(mapped("path", self._path_sx)(Z, p_phys)), g_lin, g_bnd)
        # the values IPOPT reads with the Jacobian: the pieces in use (the same numbers)
        g_used = ca.vertcat(ca.vec(mapped("path")(Z, p_phys)), g_lin, g_bnd)

        blocks_J = ca.diagcat(*([f_["path_jac"].sparsity_out(0)] * P))
        sp_path_J = ca.horzcat(ca.Sparsity(npath * P, 1), blocks_J)
        J_path = ca.sparsity_cast(mapped("path_jac")(Z, p_phys), sp_path_J)
        J_lin, grad_f = f_["lin_jac"](x, ref_mx, scale_mx)
        sp_bnd_J = _placed(f_["bnd_jac"].sparsity_out(0), None, self._w_index, (nb, nx))
        J_bnd = ca.sparsity_cast(f_["bnd_jac"](W, p_phys, speed_mx), sp_bnd_J)
        J = ca.vertcat(J_path, J_lin, J_bnd)

        blocks_H = ca.diagcat(*([f_["path_hess"].sparsity_out(0)] * P))
        sp_path_H = ca.diagcat(ca.Sparsity(1, 1), blocks_H)
        lam_path = ca.reshape(lg[: npath * P], npath, P)
        H_path = ca.sparsity_cast(mapped("path_hess")(Z, p_phys, lam_path), sp_path_H)
        H_lin = f_["lin_hess"](x, ref_mx, scale_mx, lf, lg[npath * P : npath * P + ndef])
        w_index = self._w_index
        sp_bnd_H = _placed(f_["bnd_hess"].sparsity_out(0), w_index, w_index, (nx, nx))
        lam_b = lg[npath * P + ndef :]
        H_bnd = ca.sparsity_cast(f_["bnd_hess"](W, p_phys, speed_mx, lam_b), sp_bnd_H)
        H = H_path + H_lin + H_bnd

        io = (["x", "p"], ["g", "jac_g_x"])
        derivatives = {
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g_used, J], *io),
            "grad_f": ca.Function("nlp_grad_f", [x, p], [f, grad_f], ["x", "p"], ["f", "grad_f_x"]),
            "hess_lag": ca.Function(
                "nlp_hess_l",
                [x, p, lf, lg],
                [H],
                ["x", "p", "lam_f", "lam_g"],
                ["triu_hess_gamma_x_x"],
            ),
        }
        self._nlp = ({"x": x, "p": p, "f": f, "g": g}, derivatives)
        return self.make_solver()

    def _boundary_rows(
        self, sym: BipedCasadi, w: ca.SX, speeds: ca.SX, options: GaitOptions
    ) -> tuple[ca.SX, list[str]]:
        """The rows at the impact, in the order of the direct transcription."""
        p = sym.parameters
        T, q0, dq0, qN, dqN = w[0], w[1:6], w[6:11], w[11:16], w[16:21]
        q_plus, dq_plus, impulse, trailing = sym.impact(qN, dqN, p)
        E_end = sym.swing_foot(qN, p)
        v_end = sym.swing_foot_velocity(qN, dqN, p)
        mu = self.mu
        rows: list[tuple[Any, str]] = [
            (q0 - q_plus, "periodic_q"),
            (dq0 - dq_plus, "periodic_dq"),
            (E_end[1], "swing_foot_on_ground"),
            (v_end[1], "swing_foot_descending"),
        ]
        if options.max_touchdown_velocity is not None:
            rows += [(v_end[0], "touchdown_velocity_x"), (v_end[1], "touchdown_velocity_z")]
        rows += [
            (E_end[0], "step_length"),
            (E_end[0] - speeds[0] * T, "speed_min"),
            (speeds[1] * T - E_end[0], "speed_max"),
            (impulse[1], "impulse_normal"),
            (mu * impulse[1] - impulse[0], "impulse_friction+"),
            (mu * impulse[1] + impulse[0], "impulse_friction-"),
            (trailing[1], "trailing_foot_liftoff"),
        ]
        names: list[str] = []
        for expr, name in rows:
            n = int(expr.numel())
            names += [f"{name}[{i}]" if n > 1 else name for i in range(n)]
        return ca.vertcat(*[ca.vec(expr) for expr, _ in rows]), names

    # -- the numbers of one solve ----------------------------------------------------------------
    def parameters(
        self,
        sym: BipedCasadi,
        model: BipedModel,
        reference: ReferenceGait,
        table5: dict[str, tuple[float, float]],
        torque_scale: float = 1.0,
        *,
        pivots: bool,
    ) -> np.ndarray:
        """The NLP's parameter vector for ``model`` (its physics through ``sym``, the rocker
        pivoting at its sole's edges with ``pivots``, :func:`design_pivots`), the reference
        angles of ``reference`` at the points [rad], the speed bounds [m/s] and the torque
        term's scale (:meth:`GaitOptions.torque_scale` of the child)."""
        angles = np.asarray(reference.evaluate(self.tau), dtype=float)  # (P, 4)
        speeds = np.asarray(table5["speed"], float)
        physics = sym.parameter_values(model, pivots=pivots)
        return np.concatenate([physics, angles.ravel(), speeds, [torque_scale]])

    def bounds(
        self,
        model: BipedModel,
        table5: dict[str, tuple[float, float]],
        options: GaitOptions,
        torque_bounds: np.ndarray | None = None,
    ) -> Bounds:
        """Variable and constraint bounds of one solve: ``options``' bound fields, the
        model's joint limits and weight, the child's Table 5 step length and period, and the
        |u_i| bounds ``torque_bounds`` (4,) [N·m] (:meth:`GaitOptions.joint_torque_bounds` of
        the child; default ``options.torque_limit`` alone)."""
        if torque_bounds is None:
            torque_bounds = options.joint_torque_bounds(None)
        inf, P, nz = np.inf, self.P, self.nz
        weight = model.total_mass * model.g
        min_normal = max(options.min_normal_force, options.min_normal_force_fraction * weight)
        max_normal = options.max_normal_force_fraction
        low = [0.0] * 5 + [min_normal / weight, 0.0, 0.0, options.min_phase_rate]
        high = [0.0] * 5 + [inf if max_normal is None else max_normal] + [inf] * 3
        extra_low: list[float] = []
        extra_high: list[float] = []
        if self.liftoff:
            margin = float(cast(float, options.min_liftoff_margin))
            extra_low, extra_high = [-inf] + [0.0] * 7, [-margin] + [0.0] * 7
        if self.power:
            watts = float(cast(float, options.motor_power))
            extra_low, extra_high = [*extra_low, *[-watts] * 4], [*extra_high, *[watts] * 4]
        if self.sole:
            low_pitch, high_pitch = sole_bounds(model, options)
            extra_low, extra_high = [*extra_low, low_pitch], [*extra_high, high_pitch]
        lbg: list[float] = []
        ubg: list[float] = []
        for j, t in enumerate(self.tau):
            floor = 4.0 * options.clearance * t * (1.0 - t) if 0 < j < P - 1 else -inf
            lbg += [*low, floor, *extra_low]
            ubg += [*high, inf, *extra_high]
        defects = self.ndef - self.nmotor
        lbg += [0.0] * defects + [-inf] * self.nmotor
        ubg += [0.0] * defects
        if self.nmotor:
            ubg += [float(cast(float, options.motor_continuous_torque)) ** 2] * self.nmotor
        length_low, length_high = table5["step_length"]
        boundary = {
            "swing_foot_descending": (-inf, 0.0),
            "step_length": (max(length_low, 1e-3), length_high),
            "speed_min": (0.0, inf),
            "speed_max": (0.0, inf),
            "impulse_normal": (0.0, inf),
            "impulse_friction+": (0.0, inf),
            "impulse_friction-": (0.0, inf),
            "trailing_foot_liftoff": (options.min_liftoff_velocity, inf),
        }
        if options.max_touchdown_velocity is not None:
            vx, vz = (float(v) for v in options.max_touchdown_velocity)
            boundary["touchdown_velocity_x"] = (-vx, vx)
            boundary["touchdown_velocity_z"] = (-vz, inf)
        for name in self._boundary_names:
            lo, hi = boundary.get(name, (0.0, 0.0))
            lbg.append(lo)
            ubg.append(hi)
        lo_z = np.full((P, nz), -inf)
        hi_z = np.full((P, nz), inf)
        lo_z[:, 0], hi_z[:, 0] = options.torso_pitch
        lower, upper = model.joint_limits()
        lo_z[:, 1:5], hi_z[:, 1:5] = lower, upper
        lo_z[:, 5:10], hi_z[:, 5:10] = -options.max_velocity, options.max_velocity
        lo_z[:, 15:19], hi_z[:, 15:19] = -torque_bounds, torque_bounds
        T_low, T_high = table5["step_period"] if options.bound_step_period else (0.15, 2.0)
        return Bounds(
            np.concatenate([[T_low], lo_z.ravel()]),
            np.concatenate([[T_high], hi_z.ravel()]),
            np.array(lbg),
            np.array(ubg),
        )

    def initial_guess(
        self, reference: ReferenceGait, table5: dict[str, tuple[float, float]], bounds: Bounds
    ) -> np.ndarray:
        """The reference gait at the mean step period, torso slightly forward, zero torques
        (the direct transcription's guess)."""
        T = float(np.clip(np.mean(table5["step_period"]), bounds.lbx[0], bounds.ubx[0]))
        Z = np.zeros((self.P, self.nz))
        Z[:, 0] = 0.05
        Z[:, 1:5] = reference.evaluate(self.tau)
        Z[:, 6:10] = reference.derivative(self.tau, 1) / T
        Z[:, 11:15] = reference.derivative(self.tau, 2) / T**2
        Z[:, 1:5] = np.clip(Z[:, 1:5], bounds.lbx[2:6], bounds.ubx[2:6])
        return np.concatenate([[T], Z.ravel()])

    def guess_from(self, T: float, t: np.ndarray, Z: np.ndarray, bounds: Bounds) -> np.ndarray:
        """A start from a solved gait: its period T [s] and its points' values Z (n, 19) at
        times t (n,) [s], interpolated linearly in the normalized time onto this problem's
        points (exact when the gait has the same points), inside the variable bounds; zero
        auxiliaries."""
        s = np.asarray(t, dtype=float) / float(T)
        Z = np.asarray(Z, dtype=float)
        out = np.zeros((self.P, self.nz))
        same = len(s) == self.P and np.allclose(s, self.tau, rtol=0.0, atol=1e-12)
        out[:, :19] = Z if same else np.column_stack([np.interp(self.tau, s, c) for c in Z.T])
        x0 = np.concatenate([[T], out.ravel()])
        return np.clip(x0, bounds.lbx, bounds.ubx)

    def unpack(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(T, Z (P, 19)) of a solution vector."""
        x = np.asarray(x, dtype=float).ravel()
        return float(x[0]), x[1:].reshape(self.P, self.nz)[:, :19].copy()

    def variable_names(self) -> list[str]:
        """One name per decision variable: ``T``, then per point j ``q[i]@j`` ... ``u[i]@j``
        (and ``d[i]@j`` with the no-lift-off constraint)."""
        groups = [("q", 5), ("dq", 5), ("ddq", 5), ("u", 4)] + ([("d", 7)] if self.liftoff else [])
        per_point = [f"{name}[{i}]" for name, n in groups for i in range(n)]
        return ["T", *(f"{v}@{j}" for j in range(self.P) for v in per_point)]
