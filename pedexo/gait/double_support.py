"""A two-domain HZD gait: double support after the heel strike, then single support.

The single-domain gait (:mod:`pedexo.gait.optimization`) has an instantaneous double support:
the rigid impact must redirect the centre of mass, and the stance leg's hip and knee must brake
and relaunch the body alone, which is where their torque peaks are (the stance hip right after
the impact, the stance knee at the step's end, with the normal-force bound active at both). A
child spends about 10 % of each gait cycle (20 % of a step) in double support after each heel
strike (Schwartz et al. 2008, ``cycle_events.csv``: opposite foot off at 0.10 ± 0.02 of the
cycle at free speed); that is where weight is accepted by one leg and the other pushes off.

One step here, in the pinned coordinates of the *leading* foot
(:mod:`pedexo.dynamics.double_support`): double support (σ ∈ [0, 1], duration T_d, 3 DoF, the
trailing foot held at E = (−L, 0) and pushing with F_t) → the trailing foot's lift-off, when
its normal force reaches 0 (no jump) → single support (τ ∈ [0, 1], duration T_s) → heel strike
with both feet staying down (the double-contact impact) and the relabelling. Each domain is
collocated with Radau (its own knots); the trailing foot's constraint enters at position level
at every double-support collocation point (the index-3 form, convergent for Radau IIA; its
velocity level holds at σ = 0 by the impact map).

Constraints (both domains, the margins of single support): dynamics; the leading foot's normal
force in [f_min, f_max] body weights and inside the design friction cone; the trailing foot's
normal force in [0, f_max] body weights, inside the cone, and 0 at the lift-off; the phase rate;
swing-foot clearance (a floor 64 c τ³(1 − τ)³, which starts flat because the lifted foot starts
at rest); heel strike: the landing foot on the ground, descending, within the touchdown-velocity
bounds, both impulses pushing and inside the cone; torques continuous at the lift-off; step
length, speed and period T_d + T_s in Table 5 ± n_sd SD; the double-support share
T_d/(T_d + T_s) = 2 × opposite-foot-off ± ``ds_sd`` × 2 SD. Optional motor budget
(:class:`~pedexo.gait.budget.MotorBudget`): peak torque, cycle RMS per motor, output power,
speed.

Objective: the time integral of (17) over both domains plus ρ |u|², the reference angles being
the child's curves at the matching gait-cycle fractions: double support covers the leading leg's
cycle [0, f] and the trailing leg's [0.5, 0.5 + f], single support the stance leg's [f, 0.5]
and the swing leg's [0.5 + f, 1] (f = opposite foot off).

The result is a :class:`MultiDomainGait`: the per-domain arrays, the forces of both feet, and
one concatenated :class:`~pedexo.Gait` (double support, then single support, in the leading
foot's coordinates) that the phase-based controllers and both simulators can use as it is.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .._version import __version__
from ..dynamics import BipedCasadi, BipedModel
from ..dynamics.double_support import DoubleSupportCasadi
from ..errors import SolverError
from ..fitting import Child, FrameFit
from .gait import Gait
from .multidomain_transcription import (
    DoubleSupportOptions,
    MultiDomainTranscription,
)
from .parametric import design_pivots
from .reference import reference_gait
from .schwartz import read_schwartz_csv
from .solver import pin_blas_threads
from .spatiotemporal import spatiotemporal

__all__ = [
    "DoubleSupportOptions",
    "MultiDomainGait",
    "MultiDomainTranscription",
    "optimize_multidomain_gait",
]


def _events(speed: str) -> dict[str, tuple[float, float]]:
    return {
        row["event"]: (float(row["mean_fraction_of_cycle"]), float(row["sd"]))
        for row in read_schwartz_csv("cycle_events.csv")
        if row["speed"] == speed
    }


@dataclass(eq=False)
class MultiDomainGait:
    """A two-domain gait (see the module).

    Attributes:
        t_ds, t_ss: sample times of each domain (P_d,), (P_s,) [s]; the step starts at the
            heel strike, single support starts at T_d.
        Z_ds, Z_ss: the points' variables (q, dq, ddq, u[, F_t]).
        leading_force (P_d, 2), trailing_force (P_d, 2), stance_force (P_s, 2): ground forces
            (x, z) [N].
        impulse_leading, impulse_trailing: the heel strike's impulses (2,) [N·s].
        gait: the concatenated :class:`~pedexo.Gait` (double support, then single support;
            the lift-off sample once), whose ``stance_force`` is the leading foot's.
        options, stats, reference: as for :class:`~pedexo.Gait`.
    """

    t_ds: np.ndarray
    t_ss: np.ndarray
    Z_ds: np.ndarray
    Z_ss: np.ndarray
    leading_force: np.ndarray
    trailing_force: np.ndarray
    stance_force: np.ndarray
    impulse_leading: np.ndarray
    impulse_trailing: np.ndarray
    reference_ds: np.ndarray
    reference_ss: np.ndarray
    gait: Gait
    options: dict[str, Any]
    stats: dict[str, Any]

    @property
    def T_ds(self) -> float:
        return float(self.t_ds[-1])

    @property
    def step_period(self) -> float:
        return float(self.t_ss[-1])

    @property
    def ds_share(self) -> float:
        """Double support / step period [-]."""
        return self.T_ds / self.step_period

    @property
    def u(self) -> np.ndarray:
        """Torques over the step (concatenated rows of :attr:`gait`)."""
        return self.gait.u

    def vertical_forces(self) -> np.ndarray:
        """(n, 2) vertical force on (the leading/stance foot, the trailing foot) [N] at the
        concatenated samples (the trailing foot's is 0 in single support)."""
        n_ds = len(self.t_ds)
        trailing = np.concatenate([self.trailing_force[:, 1], np.zeros(len(self.t_ss) - 1)])
        return np.column_stack([self.gait.stance_force[:, 1], trailing[: len(self.gait.t)]])[
            : max(n_ds, len(self.gait.t))
        ]


def optimize_multidomain_gait(
    model: BipedModel,
    child: Child,
    speed: str = "Free",
    *,
    fit: FrameFit | None = None,
    options: DoubleSupportOptions | None = None,
    initial: MultiDomainGait | None = None,
) -> MultiDomainGait:
    """The two-domain HZD gait of ``model`` for ``child`` (see the module).

    Raises:
        OutOfRangeError: ``min_touchdown_speed`` outside [0, the touchdown-velocity bound]
            (:class:`~pedexo.gait.multidomain_transcription.MultiDomainTranscription`).
        SolverError: IPOPT did not converge to a feasible point.
    """
    opts = options or DoubleSupportOptions()
    o = opts.gait.validated()
    reference = reference_gait(speed)
    targets = spatiotemporal(child.leg_length, speed)
    bounds = targets.bounds(o.n_sd)
    events = _events(reference.speed_group)
    started = time.perf_counter()
    sym = BipedCasadi(model, pivots=design_pivots(o))
    ds = DoubleSupportCasadi(sym)
    torque_bounds = o.joint_torque_bounds(child.mass, speed)
    scale = o.torque_scale(child.mass)
    tr = MultiDomainTranscription(
        model, sym, ds, reference, bounds, events, opts, torque_bounds, scale
    )
    nlp = {"x": tr.x, "f": tr.objective, "g": tr.g}
    ipopt: dict[str, Any] = {
        "max_iter": int(o.max_iter),
        "tol": float(o.tol),
        "hessian_approximation": "exact",
        "mu_strategy": "adaptive",
        "print_level": 5 if o.verbose else 0,
        "sb": "yes",
    }
    solver_options: dict[str, Any] = {"ipopt": ipopt, "print_time": False}
    solver = ca.nlpsol("gait2", "ipopt", nlp, solver_options)
    built = time.perf_counter()
    if initial is not None and len(initial.t_ds) == tr.Pd and len(initial.t_ss) == tr.Ps:
        x0 = np.concatenate(
            [
                [initial.T_ds, initial.step_period - initial.T_ds],
                initial.Z_ds.ravel(),
                initial.Z_ss.ravel(),
            ]
        )
    else:
        x0 = tr.initial_guess(bounds, tr.weight)
    pin_blas_threads()
    sol = solver(x0=x0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    solved = time.perf_counter()
    stats = solver.stats()
    g = np.asarray(sol["g"]).ravel()
    worst = tr.violations(g)
    status = str(stats.get("return_status"))
    if not stats.get("success", False) or (worst and worst[0][1] > 1e-5):
        details = "; ".join(f"{n} by {a:.3g}" for n, a in worst)
        raise SolverError(
            f"multi-domain gait optimization failed: IPOPT status {status!r} after "
            f"{stats.get('iter_count')} iterations; largest violations: {details}",
            status=status,
            details=details,
            stats={"iterations": stats.get("iter_count")},
        )
    Td, Ts, Zd, Zs = tr.unpack(sol["x"])
    return _result(
        model,
        child,
        fit,
        tr,
        ds,
        sym,
        opts,
        bounds,
        targets,
        reference,
        Td,
        Ts,
        Zd,
        Zs,
        g,
        sol,
        stats,
        built - started,
        solved - built,
    )


def _result(
    model,
    child,
    fit,
    tr,
    ds,
    sym,
    opts,
    bounds,
    targets,
    reference,
    Td,
    Ts,
    Zd,
    Zs,
    g,
    sol,
    stats,
    build_time,
    solve_time,
) -> MultiDomainGait:
    o = opts.gait
    t_ds = tr.ds.tau * Td
    t_ss = Td + tr.ss.tau * Ts
    Fl = np.zeros((tr.Pd, 2))
    for j, z in enumerate(Zd):
        Fl[j] = np.asarray(ds.forces(z[0:5], z[5:10], z[10:15], z[19:21])[0]).ravel()
    Ft = Zd[:, 19:21].copy()
    Fs = np.array([model.stance_force(z[0:5], z[5:10], z[15:19]) for z in Zs])
    qN, dqN = Zs[-1, 0:5], Zs[-1, 5:10]
    _, _, lam_l, lam_t = (np.asarray(v).ravel() for v in ds.impact(qN, dqN))
    # the concatenated step, the lift-off sample once (the double-support one)
    cat = lambda a, b: np.concatenate([a, b[1:]])  # noqa: E731
    gait = Gait(
        t=cat(t_ds, t_ss),
        q=cat(Zd[:, 0:5], Zs[:, 0:5]),
        dq=cat(Zd[:, 5:10], Zs[:, 5:10]),
        ddq=cat(Zd[:, 10:15], Zs[:, 10:15]),
        u=cat(Zd[:, 15:19], Zs[:, 15:19]),
        stance_force=cat(Fl, Fs),
        reference=cat(tr.reference_ds, tr.reference_ss),
        impulse=lam_l,
        trailing_liftoff_velocity=0.0,
        urdf=model.urdf or "",
        child=child.to_dict(),
        fit=dataclasses.asdict(fit) if fit is not None else {},
        options={
            **dataclasses.asdict(o),
            "speed": reference.speed_group,
            "double_support": {k: v for k, v in opts.to_dict().items() if k != "gait"},
        },
        bounds={
            **{k: list(v) for k, v in bounds.items()},
            "table5": dataclasses.asdict(targets),
            "ds_share": list(tr.ds_share),
        },
        stats={
            "status": str(stats.get("return_status")),
            "iterations": stats.get("iter_count"),
            "build_time": build_time,
            "solve_time": solve_time,
            "objective": float(sol["f"]),
            "n_ds": tr.Pd,
            "active_constraints": tr.active(g, sol["lam_g"]),
        },
        version=__version__,
    )
    return MultiDomainGait(
        t_ds=t_ds,
        t_ss=t_ss,
        Z_ds=Zd,
        Z_ss=Zs,
        leading_force=Fl,
        trailing_force=Ft,
        stance_force=Fs,
        impulse_leading=lam_l,
        impulse_trailing=lam_t,
        reference_ds=tr.reference_ds,
        reference_ss=tr.reference_ss,
        gait=gait,
        options=gait.options,
        stats=gait.stats,
    )
