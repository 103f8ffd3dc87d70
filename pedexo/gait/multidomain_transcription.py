"""The NLP of a two-domain step (double support, then single support): its decision vector,
collocation of both domains, path rows and bounds; see :mod:`pedexo.gait.double_support` for the
model and the constraints.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..dynamics import BipedCasadi, BipedModel
from ..dynamics.double_support import DoubleSupportCasadi
from ..errors import OutOfRangeError
from .budget import MotorBudget
from .collocation import Radau, knots, lagrange_weights
from .options import GaitOptions
from .parametric import sole_bounds
from .reference import ReferenceGait

__all__ = [
    "MAX_TOUCHDOWN_SPEED",
    "NZ_DS",
    "NZ_SS",
    "DoubleSupportOptions",
    "MultiDomainTranscription",
    "domain_reference",
    "motor_limits",
]

MAX_TOUCHDOWN_SPEED = 10.0
"""[m/s] the bound of ``min_touchdown_speed`` when the touchdown velocity is not bounded (the
range of :attr:`GaitOptions.max_touchdown_velocity`)."""
NZ_DS = 21
"""Variables per double-support point: q, dq, ddq (5 each), u (4), F_t (2)."""
NZ_SS = 19
"""Variables per single-support point: q, dq, ddq, u."""


@dataclass(frozen=True)
class DoubleSupportOptions:
    """Options of :func:`optimize_multidomain_gait`.

    Attributes:
        gait: the shared options (weights, ρ, friction, margins, touchdown bounds, single
            support's nodes/degree/mesh, IPOPT settings) as a :class:`GaitOptions`; its
            ``min_liftoff_margin`` is checked on the result, not imposed.
        ds_nodes: Radau intervals of the double-support domain (cosine mesh, same degree).
        ds_sd: the double-support share of the step is 2 (f ± ds_sd × sd_f), f and sd_f the
            opposite-foot-off fraction of the cycle and its SD (Schwartz ``cycle_events``).
        clearance_power: p of the clearance floor c 4^p τ^p (1 − τ)^p (3: starts flat).
        continuous_torque: torques equal on both sides of the lift-off.
        budget: optional motor budget constraints (tightened by the gait options' motor_power
            and motor_continuous_torque, :func:`motor_limits`).
        ds_tracking_weight: the tracking term's weight in double support.
        liftoff_checks: fractions of the last double-support interval at which the trailing
            foot's force must push and stay inside the cone while it unloads (between the
            collocation points; empty: none).
        min_touchdown_speed: [m/s] the least downward speed of the landing foot at the heel
            strike. The periodic orbit must cross the switching surface transversally (HZD's
            condition for a well-defined, smooth Poincaré map): at 0, the optimum of ages 6
            and 11 grazed the ground (zero speed), and the closed loop's swing foot passed just
            above it and never landed.
    """

    gait: GaitOptions = field(default_factory=GaitOptions)
    ds_nodes: int = 4
    ds_sd: float = 1.0
    clearance_power: int = 3
    continuous_torque: bool = True
    budget: MotorBudget | None = None
    ds_tracking_weight: float = 1.0
    liftoff_checks: tuple[float, ...] = (0.75, 0.85, 0.92, 0.97)
    min_touchdown_speed: float = 0.1

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return out


def motor_limits(options: DoubleSupportOptions) -> MotorBudget | None:
    """The motor limits the two-domain NLP imposes: ``options.budget``'s, each tightened by the
    gait options' ``motor_power`` [W] and ``motor_continuous_torque`` [N·m], the fields from
    which the single-domain NLP takes the same limits (None: no limit at all)."""
    o, budget = options.gait, options.budget
    if o.motor_power is None and o.motor_continuous_torque is None:
        return budget
    base = MotorBudget() if budget is None else budget

    def tighter(a: float | None, b: float | None) -> float | None:
        return b if a is None else a if b is None else min(a, b)

    return dataclasses.replace(
        base,
        power=tighter(base.power, o.motor_power),
        continuous=tighter(base.continuous, o.motor_continuous_torque),
    )


def domain_reference(reference: ReferenceGait, f: float, ds_tau, ss_tau):
    """Reference angles (P, 4) [rad] at double-support σ and single-support τ points: the
    leading/stance leg at cycle σ f and f + τ (0.5 − f), the other leg half a cycle later.

    :meth:`ReferenceGait.evaluate` takes a step time τ' whose stance-leg cycle fraction is
    a + τ'/2 (a = its window start), so cycle c is τ' = 2 (c − a)."""
    a = reference.window_start
    ds = reference.evaluate(2.0 * (np.asarray(ds_tau) * f - a))
    ss = reference.evaluate(2.0 * (f + np.asarray(ss_tau) * (0.5 - f) - a))
    return ds, ss


def _ds_path(ds: DoubleSupportCasadi, mu: float, weight: float) -> ca.Function:
    """Rows of one double-support point: residual (5), F_l,N/W, friction± (leading), F_t,N/W,
    friction± (trailing), phase rate, E (2)."""
    sym = ds.sym
    z = ca.SX.sym("z", NZ_DS)
    q, dq, ddq, u, Ft = z[0:5], z[5:10], z[10:15], z[15:19], z[19:21]
    Fl, _ = ds.forces(q, dq, ddq, Ft)
    rows = [
        ds.residual(q, dq, ddq, u, Ft),
        Fl[1] / weight,
        (mu * Fl[1] - Fl[0]) / weight,
        (mu * Fl[1] + Fl[0]) / weight,
        Ft[1] / weight,
        (mu * Ft[1] - Ft[0]) / weight,
        (mu * Ft[1] + Ft[0]) / weight,
        sym.hip_velocity(q, dq)[0],
        ds.trailing_foot(q),
    ]
    return ca.Function("ds_path", [z], [ca.vertcat(*rows)])


def _ss_path(sym: BipedCasadi, mu: float, weight: float) -> ca.Function:
    """Rows of one single-support point: residual (5), F_N/W, friction± , phase rate, E_v."""
    z = ca.SX.sym("z", NZ_SS)
    q, dq, ddq, u = z[0:5], z[5:10], z[10:15], z[15:19]
    F = sym.stance_force(q, dq, ddq)
    rows = [
        sym.inverse_dynamics(q, dq, ddq) - ca.vertcat(0, u),
        F[1] / weight,
        (mu * F[1] - F[0]) / weight,
        (mu * F[1] + F[0]) / weight,
        sym.hip_velocity(q, dq)[0],
        sym.swing_foot(q)[1],
    ]
    return ca.Function("ss_path", [z], [ca.vertcat(*rows)])


class MultiDomainTranscription:
    """The NLP of one two-domain step (see the module).

    Decision vector: (T_d, T_s, vec(Z_d) (21 × P_d), vec(Z_s) (19 × P_s)).
    """

    def __init__(
        self,
        biped: BipedModel,
        sym: BipedCasadi,
        ds: DoubleSupportCasadi,
        reference: ReferenceGait,
        bounds: dict[str, tuple[float, float]],
        events: dict[str, tuple[float, float]],
        options: DoubleSupportOptions,
        torque_bounds: np.ndarray | None = None,
        torque_scale: float = 1.0,
    ):
        """``torque_bounds``: |u_i| bounds (4,) [N·m] (:meth:`GaitOptions.joint_torque_bounds`
        of the child; default the gait options' ``torque_limit`` alone); ``torque_scale``: the
        torque term's factor (:meth:`GaitOptions.torque_scale` of the child)."""
        o = options.gait
        fastest = (
            MAX_TOUCHDOWN_SPEED
            if o.max_touchdown_velocity is None
            else float(o.max_touchdown_velocity[1])
        )
        OutOfRangeError.check(
            "min_touchdown_speed", options.min_touchdown_speed, 0.0, fastest, "m/s"
        )
        if torque_bounds is None:
            torque_bounds = o.joint_torque_bounds(None)
        self.options = options
        self.ss = Radau(knots(o), degree=o.degree)
        ds_knots = knots(dataclasses.replace(o, nodes=options.ds_nodes))
        self.ds = Radau(ds_knots, degree=o.degree)
        Pd, Ps = len(self.ds.tau), len(self.ss.tau)
        self.Pd, self.Ps = Pd, Ps
        Td, Ts = ca.MX.sym("T_d"), ca.MX.sym("T_s")
        Zd, Zs = ca.MX.sym("zd", NZ_DS, Pd), ca.MX.sym("zs", NZ_SS, Ps)
        self._g: list = []
        self._lbg: list[float] = []
        self._ubg: list[float] = []
        self.names: list[str] = []
        inf = np.inf

        def add(expr, low, high, name):
            """Rows of expr (r × P, column-major); name: one label, or r labels per row
            (then named label@point)."""
            _rows, cols = expr.shape
            expr = ca.vec(expr)
            n = expr.numel()
            self._g.append(expr)
            self._lbg.extend(np.broadcast_to(np.asarray(low, float), (n,)).tolist())
            self._ubg.extend(np.broadcast_to(np.asarray(high, float), (n,)).tolist())
            if isinstance(name, str):
                self.names += [f"{name}[{i}]" if n > 1 else name for i in range(n)]
            else:
                self.names += [f"{label}@{j}" for j in range(cols) for label in name]

        mu = o.friction if o.design_friction is None else o.design_friction
        weight = biped.total_mass * biped.g
        self.weight = weight
        f_min = max(o.min_normal_force, o.min_normal_force_fraction * weight) / weight
        f_max = inf if o.max_normal_force_fraction is None else o.max_normal_force_fraction

        # -- double support ------------------------------------------------------------
        qd, dqd, ddqd, ud = Zd[0:5, :], Zd[5:10, :], Zd[10:15, :], Zd[15:19, :]
        values = _ds_path(ds, mu, weight).map(Pd)(Zd)
        E0 = values[12:14, 0]
        add(values[0:12, :], np.tile(_ds_low(f_min, o), Pd), np.tile(_ds_high(f_max), Pd), _DS_ROWS)
        add(values[12, 1:] - E0[0], 0, 0, "trailing_foot_x")
        add(values[13, 1:], 0, 0, "trailing_foot_z")
        # at σ = 0 the position rows above do not reach the acceleration: without this the
        # first point's q̈ and F_t would be free, not the contact's (J_E q̈ + J̇_E q̇ = 0)
        q0, dq0, ddq0 = qd[:, 0], dqd[:, 0], ddqd[:, 0]
        accel0 = ca.mtimes(ds.trailing_jacobian(q0), ddq0) + ds.trailing_drift(q0, dq0)
        add(accel0, 0, 0, "trailing_foot_acceleration_start")
        for k in range(self.ds.intervals):
            for expr, name in self.ds.defects(k, Td, qd, dqd, ddqd, ud):
                add(expr, 0, 0, "ds_" + name)
        add(Zd[20, -1] / weight, 0, 0, "liftoff_normal_force")
        self._unloading_rows(ds, qd, dqd, ud, mu, weight, add)
        if biped.foot_radius:  # rocker feet: both contacts on their soles, then the stance one
            low_pitch, high_pitch = sole_bounds(biped, o)
            k_lead, k_trail = (
                ca.DM(k).T for k in (biped.stance_pitch_gradient, biped.swing_pitch_gradient)
            )
            add(ca.mtimes(k_lead, qd), low_pitch, high_pitch, "ds_sole_contact_leading")
            add(ca.mtimes(k_trail, qd), low_pitch, high_pitch, "ds_sole_contact_trailing")
            add(ca.mtimes(k_lead, Zs[0:5, :]), low_pitch, high_pitch, "ss_sole_contact")

        # -- single support ------------------------------------------------------------
        qs, dqs, ddqs, us = Zs[0:5, :], Zs[5:10, :], Zs[10:15, :], Zs[15:19, :]
        values = _ss_path(sym, mu, weight).map(Ps)(Zs)
        p = options.clearance_power
        floors = [
            o.clearance * 4.0**p * (t * (1.0 - t)) ** p if 0 < j < Ps - 1 else -inf
            for j, t in enumerate(self.ss.tau)
        ]
        low = np.array([[0.0] * 5 + [f_min, 0.0, 0.0, o.min_phase_rate, fl] for fl in floors])
        high = np.array([[0.0] * 5 + [f_max, inf, inf, inf, inf]] * Ps)
        add(values, low.ravel(), high.ravel(), _SS_ROWS)
        for k in range(self.ss.intervals):
            for expr, name in self.ss.defects(k, Ts, qs, dqs, ddqs, us):
                add(expr, 0, 0, "ss_" + name)

        # -- lift-off: continuous state (and torques) ---------------------------------
        add(qs[:, 0] - qd[:, -1], 0, 0, "liftoff_q")
        add(dqs[:, 0] - dqd[:, -1], 0, 0, "liftoff_dq")
        if options.continuous_torque:
            add(us[:, 0] - ud[:, -1], 0, 0, "liftoff_u")

        # -- heel strike with both feet staying down, and the relabelling --------------
        qN, dqN = qs[:, -1], dqs[:, -1]
        q_plus, dq_plus, lam_l, lam_t = ds.impact(qN, dqN)
        add(qd[:, 0] - q_plus, 0, 0, "periodic_q")
        add(dqd[:, 0] - dq_plus, 0, 0, "periodic_dq")
        E_end = sym.swing_foot(qN)
        v_end = sym.swing_foot_velocity(qN, dqN)
        add(E_end[1], 0, 0, "swing_foot_on_ground")
        add(v_end[1], -inf, -options.min_touchdown_speed, "swing_foot_descending")
        if o.max_touchdown_velocity is not None:
            vx, vz = (float(v) for v in o.max_touchdown_velocity)
            add(v_end[0], -vx, vx, "touchdown_velocity_x")
            add(v_end[1], -vz, inf, "touchdown_velocity_z")
        for name, lam in (("leading", lam_l), ("trailing", lam_t)):
            add(lam[1], 0, inf, f"impulse_normal_{name}")
            add(mu * lam[1] - lam[0], 0, inf, f"impulse_friction+_{name}")
            add(mu * lam[1] + lam[0], 0, inf, f"impulse_friction-_{name}")
        T = Td + Ts
        (L_lo, L_hi), (v_lo, v_hi) = bounds["step_length"], bounds["speed"]
        add(E_end[0], max(L_lo, 1e-3), L_hi, "step_length")
        add(E_end[0] - v_lo * T, 0, inf, "speed_min")
        add(v_hi * T - E_end[0], 0, inf, "speed_max")
        T_lo, T_hi = bounds["step_period"] if o.bound_step_period else (0.15, 2.0)
        add(T, T_lo, T_hi, "step_period")
        f, sd = events["Opposite Foot Off"]
        self.ds_share = (2.0 * (f - options.ds_sd * sd), 2.0 * (f + options.ds_sd * sd))
        add(Td - self.ds_share[0] * T, 0, inf, "ds_share_min")
        add(self.ds_share[1] * T - Td, 0, inf, "ds_share_max")

        # -- motor budget ------------------------------------------------------------
        budget = motor_limits(options)
        wd = ca.DM(self.ds.weights).T  # quadrature of ∫₀¹ dσ
        ws = ca.DM(self.ss.weights).T
        if budget is not None:
            if budget.power is not None:
                for tag, U, DQ in (("ds", ud, dqd), ("ss", us, dqs)):
                    add(U * DQ[1:5, :], -budget.power, budget.power, f"{tag}_power")
            if budget.continuous is not None:
                # the cycle RMS of one motor: it is the stance joint one step, the swing the next
                sq = Td * ca.mtimes(ud**2, wd.T) + Ts * ca.mtimes(us**2, ws.T)  # (4,)
                for i, name in ((0, "hip"), (1, "knee")):
                    add(
                        (sq[i] + sq[i + 2]) / (2 * T) - budget.continuous**2,
                        -inf,
                        0,
                        f"rms_{name}",
                    )

        # -- objective ----------------------------------------------------------------
        ref_d, ref_s = domain_reference(reference, f, self.ds.tau, self.ss.tau)
        self.reference_ds, self.reference_ss = np.asarray(ref_d), np.asarray(ref_s)
        self.f = f
        sqrt_w = ca.DM(np.sqrt(np.asarray(o.weights, float)))
        rho = o.torque_regularization * torque_scale
        torque_w = ca.DM(np.asarray(o.torque_weights, float))

        def integrand(qa, ref, U, scale=1.0):
            err = qa - ca.DM(ref.T)
            return scale * ca.sum1(sqrt_w * err**2) + rho * ca.sum1(torque_w * U**2)  # (1, P)

        J = Td * ca.mtimes(
            integrand(qd[1:5, :], self.reference_ds, ud, options.ds_tracking_weight), wd.T
        ) + Ts * ca.mtimes(integrand(qs[1:5, :], self.reference_ss, us), ws.T)
        self.objective = Ps * J  # the scale of the single-domain objective

        # -- variable bounds --------------------------------------------------------------
        lower, upper = biped.joint_limits()
        vmax = o.max_velocity
        if budget is not None and budget.speed is not None:
            vmax = min(vmax, budget.speed)
        peak = np.minimum(
            torque_bounds, np.inf if budget is None or budget.peak is None else budget.peak
        )

        def box(n):
            lo, hi = np.full((n, 1), -inf), np.full((n, 1), inf)
            lo[0], hi[0] = o.torso_pitch
            lo[1:5, 0], hi[1:5, 0] = lower, upper
            lo[5, 0], hi[5, 0] = -o.max_velocity, o.max_velocity
            lo[6:10], hi[6:10] = -vmax, vmax
            lo[15:19, 0], hi[15:19, 0] = -peak, peak
            return lo, hi

        lo_d, hi_d = box(NZ_DS)
        lo_s, hi_s = box(NZ_SS)
        self.lbx = np.concatenate([[0.02, 0.15], np.tile(lo_d[:, 0], Pd), np.tile(lo_s[:, 0], Ps)])
        self.ubx = np.concatenate([[1.0, 2.0], np.tile(hi_d[:, 0], Pd), np.tile(hi_s[:, 0], Ps)])
        self.x = ca.vertcat(Td, Ts, ca.vec(Zd), ca.vec(Zs))
        self.g = ca.vertcat(*self._g)
        self.lbg, self.ubg = np.array(self._lbg), np.array(self._ubg)

    def _unloading_rows(self, ds, qd, dqd, ud, mu: float, weight: float, add) -> None:
        """The trailing foot's force at ``liftoff_checks`` fractions of the last
        double-support interval, between its collocation points: pushing and inside the cone
        while it unloads (else a foot that ends at F = 0 can reach the cone's edge, and slip,
        while still loaded). The state there is the interval's Radau polynomial, the torques
        its torque polynomial, the force the domain's KKT solve."""
        col = self.ds
        d, k = col.degree, col.intervals - 1
        for frac in self.options.liftoff_checks:
            w = lagrange_weights(col.nodes, frac)
            wu = lagrange_weights(col.nodes[1:], frac)
            span = slice(k * d, k * d + d + 1)
            q = ca.mtimes(qd[:, span], ca.DM(w))
            dq = ca.mtimes(dqd[:, span], ca.DM(w))
            u = ca.mtimes(ud[:, k * d + 1 : k * d + d + 1], ca.DM(wu))
            Ft = ds.forward(q, dq, u)[2]
            tag = f"@{frac:g}"
            add(Ft[1] / weight, 0, np.inf, "unloading_normal_force" + tag)
            add((mu * Ft[1] - Ft[0]) / weight, 0, np.inf, "unloading_friction+" + tag)
            add((mu * Ft[1] + Ft[0]) / weight, 0, np.inf, "unloading_friction-" + tag)

    def unpack(self, x) -> tuple[float, float, np.ndarray, np.ndarray]:
        """(T_d, T_s, Z_d (P_d, 21), Z_s (P_s, 19))."""
        x = np.asarray(x, float).ravel()
        n = NZ_DS * self.Pd
        return (
            float(x[0]),
            float(x[1]),
            x[2 : 2 + n].reshape(self.Pd, NZ_DS),
            x[2 + n :].reshape(self.Ps, NZ_SS),
        )

    def initial_guess(self, bounds, weight: float) -> np.ndarray:
        """The reference at the mean period (20 % of it in double support), torso 0.05 rad,
        zero torques, the trailing foot unloading linearly from one body weight."""
        T = float(np.mean(bounds["step_period"]))
        share = float(np.mean(self.ds_share))
        Td, Ts = share * T, (1 - share) * T
        Zd = np.zeros((self.Pd, NZ_DS))
        Zs = np.zeros((self.Ps, NZ_SS))
        Zd[:, 0] = Zs[:, 0] = 0.05
        Zd[:, 1:5] = self.reference_ds
        Zs[:, 1:5] = self.reference_ss
        for Z, P, Tdom in ((Zd, self.Pd, Td), (Zs, self.Ps, Ts)):
            Z[:, 6:10] = np.gradient(Z[:, 1:5], axis=0) / max(Tdom / P, 1e-3)
        Zd[:, 20] = weight * (1.0 - self.ds.tau)
        lo, hi = self.lbx, self.ubx
        x = np.concatenate([[Td, Ts], Zd.ravel(), Zs.ravel()])
        return np.clip(x, lo, hi)

    def violations(self, g, top: int = 5) -> list[tuple[str, float]]:
        g = np.asarray(g, float).ravel()
        amount = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        order = np.argsort(-amount)[:top]
        return [(self.names[i], float(amount[i])) for i in order if amount[i] > 0]

    def active(self, g, lam_g, tol: float = 1e-6) -> dict[str, int]:
        """Active inequality rows by family (name without indices), lower/upper."""
        g, lam = np.asarray(g).ravel(), np.asarray(lam_g).ravel()
        floor = 1e-8 * max(1.0, float(np.max(np.abs(lam))))
        out: dict[str, int] = {}
        for v, lo, hi, m, name in zip(g, self.lbg, self.ubg, lam, self.names):
            if lo == hi or abs(m) <= floor:
                continue
            side = None
            if np.isfinite(lo) and abs(v - lo) <= tol * max(1.0, abs(lo)):
                side = "lower"
            elif np.isfinite(hi) and abs(v - hi) <= tol * max(1.0, abs(hi)):
                side = "upper"
            if side:
                key = f"{name.split('@')[0]} ({side})"
                out[key] = out.get(key, 0) + 1
        return dict(sorted(out.items()))


_DS_ROWS = (
    *(f"ds_dynamics[{i}]" for i in range(5)),
    "ds_normal_force_leading",
    "ds_friction+_leading",
    "ds_friction-_leading",
    "ds_normal_force_trailing",
    "ds_friction+_trailing",
    "ds_friction-_trailing",
    "ds_phase_rate",
)
_SS_ROWS = (
    *(f"ss_dynamics[{i}]" for i in range(5)),
    "ss_normal_force",
    "ss_friction+",
    "ss_friction-",
    "ss_phase_rate",
    "ss_clearance",
)


def _ds_low(f_min: float, o: GaitOptions) -> np.ndarray:
    return np.array([0.0] * 5 + [f_min, 0.0, 0.0, 0.0, 0.0, 0.0, o.min_phase_rate])


def _ds_high(f_max: float) -> np.ndarray:
    inf = np.inf
    return np.array([0.0] * 5 + [f_max, inf, inf, f_max, inf, inf, inf])
