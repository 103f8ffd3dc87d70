"""Build once, solve many: the gait optimization of one problem structure, for any child.

:class:`GaitProblem` is :func:`~pedexo.gait.optimization.optimize_gait` as an object that a
population run keeps: the NLP (:class:`~pedexo.gait.parametric.ParametricTranscription`) is
built once per *structure* and reused for every child, speed group and bound setting.

* **Structure** (what a build depends on): the model's kinematic structure (the URDF
  template: joints, axes, frames, point or rocker feet, which numbers are zero;
  :func:`~pedexo.dynamics.casadi_twin.structure_key`) and the structural options (``nodes``,
  ``method``, ``degree``, ``mesh``, ``linear_controls``, the design friction, ``weights``,
  ``torque_regularization``, whether the touchdown and no-lift-off constraints are on, and
  IPOPT's ``max_iter``, ``tol``, ``verbose``).
* **Parameters** (change per solve, no rebuild): the child's segment masses, lengths, CoMs and
  inertias and the exoskeleton's (everything the Pinocchio model holds), the speed group's
  reference angles and speed bounds.
* **Bounds** (change per solve, no rebuild): Table 5 step length and period, joint limits,
  the body weight in the normal-force bounds, and every other option (``n_sd``, force
  fractions, clearance, torque limit, touchdown and lift-off values, ...).

Built problems live in a process-level cache (:func:`built_problem`, least recently used,
:data:`CACHE_SIZE` entries), so every :class:`GaitProblem` — and every ``optimize_gait`` call —
in a process shares them. A :class:`GaitProblem` pickles as its options only: a worker process
builds on its first case and reuses the build for the next ones.

C build: after :data:`COMPILE_AFTER` solves of one built problem, its per-point functions (the
path constraints, their Jacobian and Hessian: 90 % of the function evaluations) are compiled to
C in a background thread (:mod:`pedexo.native`; when a compiler is found) and used from the
next solve on, and from the first solve in any later process (the build is cached on disk,
keyed by the pieces' serialized graphs; parallel workers compile it once, the others
load it when it appears). The C build computes the same numbers bit for bit; an IPOPT
iteration then takes ≈ 7 instead of ≈ 15 ms (``scripts/bench.py optimize``). ``PEDEXO_CC=``
(empty) keeps the virtual machine, cached build or not.

Warm start: ``solve(..., initial=gait)`` starts IPOPT from a solved neighbour (another child or
speed group, interpolated onto this problem's points if its mesh differs) with a small initial
barrier parameter. It converges to the same gait as the cold start, to the solver's tolerance
(``tests/gait/test_problem.py``); if the warm start fails, the case is solved cold.
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading
import time
from collections import OrderedDict
from typing import Any, cast

import casadi as ca
import numpy as np

from .. import native
from .._version import __version__
from ..dynamics import BipedCasadi, BipedModel
from ..dynamics.casadi_twin import structure_key
from ..errors import SolverError
from ..fitting import Child, FrameFit
from .gait import Gait
from .options import GaitOptions
from .parametric import Bounds, ParametricTranscription, design_pivots
from .reference import reference_gait
from .solver import Report, active_constraints, bounds_reached, run, violations
from .spatiotemporal import spatiotemporal
from .verification import verify_open_loop

__all__ = [
    "CACHE_SIZE",
    "COMPILED_PIECES",
    "COMPILE_AFTER",
    "ON_BOUND",
    "WARM_MU_INIT",
    "BuiltProblem",
    "GaitProblem",
    "built_problem",
    "clear_problem_cache",
    "content_key",
    "structural_options",
]

CACHE_SIZE = 8
"""Built problems kept per process (each holds its CasADi functions, a few MB)."""

WARM_MU_INIT = 1e-6
"""IPOPT's initial barrier parameter for a warm start (cold: IPOPT's default 0.1)."""

COMPILE_AFTER = 3
"""Solves of one built problem in a process after which its per-point functions are compiled
to C in the background (a build already cached on disk is used from the first solve)."""

COMPILED_PIECES = ("path", "path_jac", "path_hess")
"""The pieces of :class:`ParametricTranscription` that the C build replaces."""


# Options that only set bounds: their values do not change the NLP's expressions.
_BOUND_ONLY: dict[str, Any] = {
    "n_sd": 2.0,
    "bound_step_period": True,
    "torque_limit": None,
    "max_moment_ratio": None,
    "min_normal_force": 0.0,
    "min_normal_force_fraction": 0.0,
    "max_normal_force_fraction": None,
    "clearance": 0.0,
    "min_phase_rate": 0.0,
    "min_liftoff_velocity": 0.0,
    "torso_pitch": (0.0, 0.0),
    "max_velocity": 0.0,
}


def structural_options(options: GaitOptions) -> GaitOptions:
    """``options`` with every field that only sets a bound replaced by a placeholder: two
    option sets with the same structural options share one built NLP (not for solving)."""
    mu = options.friction if options.design_friction is None else options.design_friction
    touchdown = None if options.max_touchdown_velocity is None else (1.0, 1.0)
    liftoff = None if options.min_liftoff_margin is None else 1.0
    power = None if options.motor_power is None else 1.0
    continuous = None if options.motor_continuous_torque is None else 1.0
    # the torque term's scale is a parameter of the NLP; only whether it is on shapes it
    mass = None if options.torque_reference_mass is None else 1.0
    return dataclasses.replace(
        options,
        **_BOUND_ONLY,
        friction=mu,
        design_friction=None,
        max_touchdown_velocity=touchdown,
        min_liftoff_margin=liftoff,
        torque_reference_mass=mass,
        motor_power=power,
        motor_continuous_torque=continuous,
    )


@dataclasses.dataclass
class BuiltProblem:
    """One built NLP, shared by every solve of its structure in the process.

    Attributes:
        sym: the parametric CasADi twin it was built on.
        transcription: the NLP and its cold-start solver.
        build_time: seconds it took to build [s].
        key: :func:`content_key` of its pieces (the name of its C build).
        backend: ``"vm"`` (CasADi's virtual machine) or ``"c"`` (the C build).
        solves: solves so far in this process (the C build is started at the
            :data:`COMPILE_AFTER`-th).
        lock: held during a solve (a CasADi solver is not re-entrant).
    """

    sym: BipedCasadi
    transcription: ParametricTranscription
    build_time: float
    key: str
    backend: str = "vm"
    solves: int = 0
    lock: threading.RLock = dataclasses.field(default_factory=threading.RLock)
    _warm: ca.Function | None = None
    _compiling: threading.Thread | None = None
    _waiting: bool = False

    def warm_solver(self) -> ca.Function:
        """The solver for warm starts: the same NLP and derivative functions, IPOPT started
        with the barrier parameter :data:`WARM_MU_INIT` (built on first use, in ms)."""
        with self.lock:
            if self._warm is None:
                self._warm = self.transcription.make_solver(mu_init=WARM_MU_INIT)
            return self._warm

    def pieces(self) -> list[ca.Function]:
        """The functions the C build replaces (:data:`COMPILED_PIECES`), in the VM."""
        return [self.transcription.pieces[name] for name in COMPILED_PIECES]

    def use_cached_build(self) -> bool:
        """Switch to the C build if one is cached on disk (and a compiler is set); True when
        the C build is in use."""
        if self.backend == "vm":
            built = native.load_cached(self.pieces(), "gait", self.key)
            if built is not None:
                self._switch(built)
        return self.backend == "c"

    def before_solve(self) -> None:
        """Take a finished C build into use (holding the lock): this process's background
        build, or another process's that this one waits for."""
        if self._compiling is not None and not self._compiling.is_alive():
            self._compiling = None
            self.use_cached_build()  # (a failed compiler: the VM stays; not tried again)
        elif self._waiting:
            self._waiting = not self.use_cached_build()

    def after_solve(self) -> None:
        """Count the solve; after :data:`COMPILE_AFTER` generate the C source (≈ 50 ms) and
        start the compiler in a background thread (the thread runs only the compiler; the
        library is loaded by :meth:`before_solve`, under the lock). When another process
        compiles the same library, wait for it instead (:meth:`before_solve` looks)."""
        self.solves += 1
        if self.backend == "vm" and self._compiling is None and self.solves == COMPILE_AFTER:
            if native.compiler() is None:
                return
            pending = native.generate_source(self.pieces(), "gait", self.key, exclusive=True)
            if pending is None:
                self._waiting = True
                return
            self._compiling = threading.Thread(target=pending.run, name=f"pedexo-cc-{self.key[:8]}")
            self._compiling.start()

    def wait_for_compiler(self, timeout: float | None = None) -> None:
        """Wait up to ``timeout`` [s] (``None``: as long as it takes) for this process's
        background C build, if one runs (the next solve takes it into use)."""
        thread = self._compiling
        if thread is not None:
            thread.join(timeout)

    def _switch(self, functions: list[ca.Function]) -> None:
        """Use the C build (on an error: stay in the virtual machine)."""
        try:
            self.transcription.use(dict(zip(COMPILED_PIECES, functions, strict=True)))
        except RuntimeError:
            return
        self._warm = None
        self.backend = "c"


_INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility")
"""IPOPT's statuses of a problem with no feasible point (a bound too tight, e.g. the torques')."""

_CACHE: OrderedDict[tuple, BuiltProblem] = OrderedDict()
_CACHE_LOCK = threading.Lock()


def built_problem(options: GaitOptions, model: BipedModel) -> tuple[BuiltProblem, bool]:
    """(the built NLP for ``options``' structure and ``model``'s, whether it was built now):
    from the process cache, or built and cached."""
    structural = structural_options(options)
    key = (tuple(dataclasses.astuple(structural)), structure_key(model))
    with _CACHE_LOCK:
        found = _CACHE.get(key)
        if found is not None:
            _CACHE.move_to_end(key)
            return found, False
        started = time.perf_counter()
        sym = BipedCasadi(model, parametric=True)
        transcription = ParametricTranscription(sym, structural)
        built = BuiltProblem(
            sym, transcription, time.perf_counter() - started, content_key(transcription)
        )
        built.use_cached_build()
        _CACHE[key] = built
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
        return built, True


def content_key(transcription: ParametricTranscription) -> str:
    """SHA-256 of the serialized graphs of the pieces the C build replaces (≈ 20 ms): exactly
    what the C code is generated from, so a cached build of other graphs is never loaded
    (:mod:`pedexo.native` adds CasADi's version, the compiler and its flags)."""
    digest = hashlib.sha256()
    for name in COMPILED_PIECES:
        digest.update(transcription.pieces[name].serialize().encode())
    return digest.hexdigest()


def clear_problem_cache() -> None:
    """Forget every built problem of this process (the next solve builds again)."""
    with _CACHE_LOCK:
        _CACHE.clear()


class GaitProblem:
    """The HZD gait optimization of one option set, built once and solved for many children.

    ``GaitProblem(options).solve(model, child, speed)`` returns the same :class:`Gait` as
    ``optimize_gait(model, child, speed, options=options)`` (which calls it). See the module
    for what is built once and what changes per solve.

    Attributes:
        options: the validated :class:`GaitOptions`.
    """

    def __init__(self, options: GaitOptions | None = None, **overrides: Any) -> None:
        base = dataclasses.asdict(options) if options is not None else {}
        self.options = GaitOptions.from_overrides({**base, **overrides})

    def __repr__(self) -> str:
        return f"GaitProblem({self.options!r})"

    def __getstate__(self) -> dict[str, Any]:
        """A pickle keeps the options only: the built NLP stays in each process's cache."""
        return {"options": dataclasses.asdict(self.options)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.options = GaitOptions.from_dict(state["options"])

    def build(self, model: BipedModel) -> float:
        """Build (or find) the NLP of ``model``'s structure now; returns the seconds spent
        building [s] (0 when it was already built in this process)."""
        seconds = 0.0
        for opts in self._passes():
            built, new = built_problem(opts, model)
            seconds += built.build_time if new else 0.0
        return seconds

    def _passes(self) -> list[GaitOptions]:
        """The option sets of the solves: without the lazy no-lift-off constraint, and with it
        when it is on."""
        opts = self.options
        if opts.min_liftoff_margin is None:
            return [opts]
        return [dataclasses.replace(opts, min_liftoff_margin=None), opts]

    def solve(
        self,
        model: BipedModel,
        child: Child,
        speed: str = "Free",
        initial: Gait | None = None,
        *,
        fit: FrameFit | None = None,
        progress: Report | None = None,
    ) -> Gait:
        """An HZD gait of ``model`` tracking healthy child gait within ``child``'s bounds.

        Args:
            model: the hybrid model (e.g. ``BipedModel.from_child(child, fit)``); any model of
                a structure already built in this process reuses that build.
            child: the child whose spatiotemporal bounds (Table 5 ± ``n_sd`` SD) apply.
            speed: reference speed group (``"Free"``, ``"Slow"``, ...).
            initial: a solved neighbour to start from (warm start): the same speed group for
                a child of similar size (the 9-year-old from the 8-year-old: 13 iterations
                instead of 25), or the same case on a coarser mesh. From another speed group
                a cold start is faster (the reference differs: 31-37 iterations instead of
                23-29). ``None``: the reference gait (cold start).
            fit: the frame settings, stored in the result (informational).
            progress: called after every IPOPT iteration with (iteration, objective, largest
                constraint violation).

        Returns:
            The :class:`~pedexo.Gait`, verified by open-loop integration of its torques.
            ``stats`` adds ``problem_reused`` (no build in this call) and ``warm_start``, and
            with pivoting rockers (:func:`~pedexo.gait.parametric.design_pivots`)
            ``arc_iterations``, the iterations of the endless arc's gait it started from
            (``iterations`` counts them too; ``None`` without pivots).

        Raises:
            SolverError: IPOPT did not converge to a feasible point (status and the largest
                constraint violations in the message).
        """
        opts = self.options
        reference = reference_gait(speed)
        targets = spatiotemporal(child.leg_length, speed)
        table5 = targets.bounds(opts.n_sd)
        passes = self._passes()
        built, new = built_problem(passes[0], model)
        build_time = built.build_time if new else 0.0
        tr = built.transcription
        torque_bounds = opts.joint_torque_bounds(child.mass, speed)
        bounds = tr.bounds(model, table5, opts, torque_bounds)
        pivots = design_pivots(opts) and bool(model.foot_radius)

        def parameters(pivot: bool) -> np.ndarray:
            scale = opts.torque_scale(child.mass)
            return tr.parameters(built.sym, model, reference, table5, scale, pivots=pivot)

        # with pivots: the endless arc's gait first (_pivoting_gait)
        p = parameters(False)
        solve_started = time.perf_counter()
        warm = initial is not None
        if initial is not None:
            Z0 = np.hstack([initial.q, initial.dq, initial.ddq, initial.u])
            x0 = tr.guess_from(initial.step_period, initial.t, Z0, bounds)
            sol, stats = _solve(built, True, x0, p, bounds, progress)
            if not _converged(stats, sol, bounds, tr.names):
                iterations = int(stats.get("iter_count", 0))
                warm = False
                x0 = tr.initial_guess(reference, table5, bounds)
                sol, stats = _solve(built, False, x0, p, bounds, progress)
                stats["iter_count"] = int(stats.get("iter_count", 0)) + iterations
        else:
            x0 = tr.initial_guess(reference, table5, bounds)
            sol, stats = _solve(built, False, x0, p, bounds, progress)
        arc_iterations = None
        if pivots:
            arc_iterations = int(stats.get("iter_count", 0))
            p = parameters(True)
            sol, stats = _pivoting_gait(built, model, sol, stats, x0, p, bounds, progress)
        iterations = int(stats.get("iter_count", 0))
        resolves = 0
        if len(passes) > 1 and stats.get("success", False):
            _, Z = tr.unpack(sol["x"])
            a_z = [model.free_foot_acceleration(z[0:5], z[5:10], z[15:19])[1] for z in Z]
            if max(a_z) > -float(cast(float, opts.min_liftoff_margin)) + 1e-6:
                again = time.perf_counter()
                built, new = built_problem(passes[1], model)
                build_time += built.build_time if new else 0.0
                solve_started += time.perf_counter() - again if new else 0.0
                first = np.asarray(sol["x"]).ravel()
                tr = built.transcription
                bounds = tr.bounds(model, table5, opts, torque_bounds)
                x0 = np.concatenate(
                    [first[:1], np.hstack([Z, np.zeros((tr.P, tr.nz - 19))]).ravel()]
                )
                sol, stats = _solve(built, False, x0, p, bounds, progress)
                iterations += int(stats.get("iter_count", 0))
                resolves = 1
        solved = time.perf_counter()
        g = np.asarray(sol["g"]).ravel()
        worst = violations(g, bounds.lbg, bounds.ubg, tr.names)
        max_violation = worst[0][1] if worst else 0.0
        status = str(stats.get("return_status", "unknown"))
        if not stats.get("success", False) or max_violation > 1e-5:
            details = "; ".join(f"{name} by {amount:.3g}" for name, amount in worst)
            hint = _torque_hint(torque_bounds, tr.unpack(sol["x"])[1][:, 15:19], status)
            reached = bounds_reached(g, bounds.lbg, bounds.ubg, tr.names)
            at_bounds = ", ".join(f"{family} x{rows}" for family, rows in reached)
            raise SolverError(
                f"gait optimization failed: IPOPT status {status!r} after "
                f"{stats.get('iter_count', '?')} iterations"
                + (f"; largest constraint violations: {details}" if details else "")
                + (
                    f"; inequalities on or past their bounds there: {at_bounds}"
                    if at_bounds
                    else ""
                )
                + hint,
                status=status,
                details=details,
                stats={"iterations": stats.get("iter_count")},
            )
        x = np.asarray(sol["x"]).ravel()
        T, Z = tr.unpack(x)
        active = active_constraints(
            [
                (g, bounds.lbg, bounds.ubg, np.asarray(sol["lam_g"]), tr.names),
                (x, bounds.lbx, bounds.ubx, np.asarray(sol["lam_x"]), tr.variable_names()),
            ]
        )
        stats_out = {
            "status": status,
            "success": True,
            "iterations": iterations,
            "liftoff_resolves": resolves,
            "arc_iterations": arc_iterations,
            "objective": float(sol["f"]),
            "max_constraint_violation": float(max_violation),
            "build_time": build_time,
            "solve_time": solved - solve_started,
            "variables": int(tr.nx),
            "constraints": int(tr.ng),
            "active_constraints": active,
            "problem_reused": build_time == 0.0,
            "warm_start": warm,
            "nlp_backend": built.backend,
        }
        angles = np.asarray(reference.evaluate(tr.tau))
        gait = _gait(
            model, child, fit, opts, reference.speed_group, angles, table5, targets, T, Z, tr
        )
        gait.stats = stats_out
        gait.verification = verify_open_loop(gait, model, opts)
        return gait


ON_BOUND = 1e-3
"""A torque within this fraction of its bound is on it, in a failed solve's message."""


def _torque_hint(torque_bounds: np.ndarray, u: np.ndarray, status: str) -> str:
    """The failure message's word on the |u_i| bounds [N·m] (4,), from the torques u (P, 4) of
    the last iterate: the likely cause when IPOPT found the problem infeasible with torques on
    them, a possible one when it stopped otherwise with torques on them; without torques on
    them, only that (an infeasible iterate may violate the dynamics instead of the bounds; ""
    without bounds)."""
    if not np.isfinite(torque_bounds).any():
        return ""
    if np.all(torque_bounds == torque_bounds[0]):
        limits = f"torque limit of {torque_bounds[0]:g} N m"
    else:  # per joint: max_moment_ratio
        limits = f"torque bounds of {'/'.join(f'{b:.3g}' for b in torque_bounds)} N m (per joint)"
    # IPOPT's iterates stay inside their bounds (an interior-point method): "on" is within 0.1 %
    on_bound = int(np.sum(np.abs(u) >= torque_bounds * (1.0 - ON_BOUND)))
    if not on_bound:
        return f"; no torque of the last iterate is on the {limits}"
    samples = "sample" if on_bound == 1 else "samples"
    where = f"{on_bound} torque {samples} on the {limits} at the last iterate"
    if status in _INFEASIBLE:
        return (
            f"; {where}, the likely cause: no gait meets the other constraints within them "
            "(raise torque_limit or max_moment_ratio, or relax the contact margins)"
        )
    return f"; {where}, possibly the cause"


def _solve(
    built: BuiltProblem,
    warm: bool,
    x0: np.ndarray,
    p: np.ndarray,
    bounds: Bounds,
    progress: Report | None,
) -> tuple[dict, dict]:
    """One IPOPT run of a built problem (holding its lock), warm- or cold-start solver."""
    with built.lock:
        built.before_solve()
        tr = built.transcription
        solver = built.warm_solver() if warm else tr.solver
        tr.progress.reset(progress, bounds.lbg, bounds.ubg)
        result = run(
            solver,
            tr.progress,
            x0=x0,
            p=p,
            lbx=bounds.lbx,
            ubx=bounds.ubx,
            lbg=bounds.lbg,
            ubg=bounds.ubg,
        )
        built.after_solve()
        return result


def _pivoting_gait(
    built: BuiltProblem,
    model: BipedModel,
    sol: dict,
    stats: dict,
    x0: np.ndarray,
    p: np.ndarray,
    bounds: Bounds,
    progress: Report | None,
) -> tuple[dict, dict]:
    """The pivoting rocker's solution (parameters ``p``) from the endless arc's (``sol``,
    ``stats``; its start ``x0``). The pivot's dynamics jump at the sole's edges and the arc's
    are smooth, so the arc's gait comes first: where it stays on the soles it is the pivots'
    gait too (the two models agree there); else the pivots' gait is solved from it, then from
    ``x0``. ``iter_count`` counts every stage."""
    tr = built.transcription
    arc = _converged(stats, sol, bounds, tr.names)
    if arc and on_the_soles(model, tr.unpack(sol["x"])[1]):
        return sol, stats
    spent = int(stats.get("iter_count", 0))
    starts = ([np.asarray(sol["x"]).ravel()] if arc else []) + [x0]
    for start in starts:
        sol, stats = _solve(built, False, start, p, bounds, progress)
        spent += int(stats.get("iter_count", 0))
        if _converged(stats, sol, bounds, tr.names):
            break
    stats["iter_count"] = spent
    return sol, stats


def on_the_soles(model: BipedModel, Z: np.ndarray) -> bool:
    """Whether a rocker gait's points (P, ≥ 5; q first) roll on the soles' arcs: every stance
    pitch and the landing foot's last pitch within :attr:`~pedexo.BipedModel.sole_pitch_range`,
    where the endless arc and the pivoting foot are the same model."""
    heel, toe = model.sole_pitch_range
    stance = np.asarray(Z, dtype=float)[:, :5] @ model.stance_pitch_gradient
    landing = float(np.asarray(Z, dtype=float)[-1, :5] @ model.swing_pitch_gradient)
    return bool(np.all((stance >= heel) & (stance <= toe)) and heel <= landing <= toe)


def _converged(stats: dict, sol: dict, bounds: Bounds, names: list[str]) -> bool:
    worst = violations(np.asarray(sol["g"]).ravel(), bounds.lbg, bounds.ubg, names, top=1)
    return bool(stats.get("success", False)) and (not worst or worst[0][1] <= 1e-5)


def _gait(
    model: BipedModel,
    child: Child,
    fit: FrameFit | None,
    opts: GaitOptions,
    speed_group: str,
    reference: np.ndarray,
    table5: dict[str, tuple[float, float]],
    targets: Any,
    T: float,
    Z: np.ndarray,
    tr: ParametricTranscription,
) -> Gait:
    """The :class:`Gait` of a solution (forces and the impact from Pinocchio)."""
    q, dq, ddq, u = Z[:, 0:5], Z[:, 5:10], Z[:, 10:15], Z[:, 15:19]
    force = np.array([model.stance_force(q[j], dq[j], u[j]) for j in range(tr.P)])
    impact = model.impact(q[-1], dq[-1], friction=opts.friction)
    return Gait(
        t=tr.tau * T,
        q=q,
        dq=dq,
        ddq=ddq,
        u=u,
        stance_force=force,
        reference=reference,
        impulse=impact.impulse,
        trailing_liftoff_velocity=float(impact.trailing_foot_velocity[1]),
        urdf=model.urdf or "",
        child=child.to_dict(),
        fit=dataclasses.asdict(fit) if fit is not None else {},
        options={**dataclasses.asdict(opts), "speed": speed_group},
        bounds={**{k: list(v) for k, v in table5.items()}, "table5": dataclasses.asdict(targets)},
        version=__version__,
    )
