"""Closed-loop hybrid simulation of the walking child + exoskeleton (Section 6).

:func:`simulate` integrates the swing phase (10) under a controller, detects impacts on the
switching surface S (14) — swing-foot height E_v crossing zero downwards with the foot in front,
E_h > 0 — applies the impact map (12) with the leg relabelling, and continues until the
requested duration or a failure. Failures are outcomes, not exceptions
(:data:`~pedexo.simulation.events.OUTCOMES`).

The loop (:func:`run_hybrid`) integrates segments that end at the next control tick, push,
contact deadline or the end, and hands each event to a named step: :meth:`HybridRun.on_impact`,
:meth:`~HybridRun.on_contact_change`, :meth:`~HybridRun.on_failure`,
:meth:`~HybridRun.on_lasting_contact`, :meth:`~HybridRun.on_push`,
:meth:`~HybridRun.on_control_tick`, :meth:`~HybridRun.on_end`.

The segments are integrated by the compiled loop (:mod:`pedexo.simulation.compiled_loop`,
which also takes a sampled controller's ticks inside a segment) when the controller is a
phase PD law, else by the Python loop (:mod:`pedexo.simulation.integrators`); both run the
same algorithm, events and contact checks (``SimOptions.compiled``).

Samples (rows of :class:`~pedexo.simulation.Simulation`) are taken every ``sample_time`` (1 ms;
the control period when a discrete controller runs) and at both sides of every impact and push,
so that a step's rows run exactly from its post-impact state to its pre-impact state (equal
times then appear twice, at the impact). Coordinates are the pinned ones, relabelled at each
impact.

Events, all located to 1e-13 s (:class:`~pedexo.simulation.events.Event`): the impact (the
swing foot starts each step on the ground behind the stance foot, so there is no spurious
impact at the step's start); scuffing; a fall; the phase rate reaching ``min_phase_rate``; the
stance foot's normal force reaching 0 or its force leaving the friction cone (episodes shorter
than ``contact_grace`` are tolerated and recorded). A controller is called at the integrator's
stages, at event-location points and at the samples: it must be a function of the state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, cast

import numpy as np

from .._lazy import mujoco_engine
from ..dynamics import BipedModel
from ..errors import InvalidInputError, PedexoError
from ..gait import Gait
from .closed_loop import ClosedLoop
from .compiled_loop import CompiledDormandPrince
from .controllers import Controller, default_controller
from .events import CONTACT_OUTCOMES, ContactEpisodes, Event
from .integrators import DormandPrince, OutcomeError, SolveIvp, make_integrator
from .options import SimOptions, as_sim_options
from .result import RunRecord, Simulation, build_simulation

__all__ = ["HybridRun", "initial_state", "run_hybrid", "simulate"]

_Push = tuple[float, float]  # SimOptions.push: (time [s], impulse [N·s])


def simulate(
    model: BipedModel,
    gait: Gait,
    controller: Controller | None = None,
    options: SimOptions | Mapping[str, Any] | None = None,
    *,
    q0: np.ndarray | None = None,
    dq0: np.ndarray | None = None,
    **overrides: Any,
) -> Simulation:
    """Simulate the closed-loop hybrid system (13) from an initial state.

    Args:
        model: the simulated child + exoskeleton (may differ from ``gait.model``: mismatch;
            the default controller still measures the phase with the gait's model).
        gait: the gait whose manifold the controller tracks; its first sample is the default
            initial state (on the manifold, just after an impact).
        controller: ``u = controller(q, dq)`` (4,) [N·m] (the protocol of
            :mod:`pedexo.simulation.controllers`); default :func:`default_controller` (gait).
        options: a :class:`SimOptions` (or a dict of its fields); default ``SimOptions()``.
        q0, dq0: initial pinned state [rad, rad/s] (default ``gait.q[0]``, ``gait.dq[0]``).
        **overrides: fields of :class:`SimOptions` that replace those of ``options``, e.g.
            ``duration=10.0, control_rate=1000``. Every field is listed below.

    Returns:
        The :class:`~pedexo.simulation.Simulation`; ``outcome`` says whether it completed or
        what failed.

    Raises:
        InvalidInputError, OutOfRangeError: a bad option or initial state, or a gait that is
            not a :class:`~pedexo.Gait` (a two-domain gait walks its ``.gait`` with its
            :class:`~pedexo.simulation.two_domain_control.TwoDomainController`).
    """
    if not isinstance(gait, Gait):
        raise InvalidInputError(
            "gait",
            type(gait).__name__,
            "a Gait (a MultiDomainGait: simulate(model, g.gait, TwoDomainController(g), ...) "
            "or simulate_double_support)",
        )
    opts = as_sim_options(options).replace(**overrides).validated()
    if controller is None:
        controller = default_controller(gait)
    x0 = initial_state(gait, q0, dq0)
    if opts.engine == "mujoco":
        return mujoco_engine().simulate_mujoco(model, gait, controller, opts, x0)
    loop = ClosedLoop(model, controller, opts)
    record = run_hybrid(loop, x0, 0.0, opts.duration, opts.max_steps)
    return build_simulation(record, model, gait, controller, opts)


simulate.__doc__ = f"{simulate.__doc__}\n    Options (:class:`SimOptions`):\n" + (
    SimOptions.__doc__.split("Attributes:\n", 1)[1] if SimOptions.__doc__ else ""
)


def initial_state(gait: Gait, q0: np.ndarray | None, dq0: np.ndarray | None) -> np.ndarray:
    """x0 (10,): the given (q0, dq0), each defaulting to the gait's first sample."""
    x0 = np.concatenate(
        [
            np.asarray(gait.q[0] if q0 is None else q0, dtype=float).ravel(),
            np.asarray(gait.dq[0] if dq0 is None else dq0, dtype=float).ravel(),
        ]
    )
    if x0.shape != (10,) or not np.all(np.isfinite(x0)):
        raise InvalidInputError("q0, dq0", x0.tolist(), "5 finite angles and 5 rates")
    return x0


def run_hybrid(
    loop: ClosedLoop,
    x0: np.ndarray,
    t0: float,
    t_end: float,
    max_impacts: int | None = None,
    record_samples: bool = True,
) -> RunRecord:
    """Run the hybrid loop of ``loop`` from (t0, x0) to t_end, a failure, or ``max_impacts``
    impacts; ``record_samples=False`` keeps only the impacts (the Poincaré map)."""
    return HybridRun(loop, t0, t_end, max_impacts, record_samples).run(x0)


class HybridRun:
    """One run of the hybrid loop: segment by segment, each event to its named step.

    Every ``on_*`` step returns True when the run goes on.
    """

    def __init__(
        self,
        loop: ClosedLoop,
        t0: float,
        t_end: float,
        max_impacts: int | None,
        record_samples: bool,
        *,
        rtol: float | None = None,
        atol: float | None = None,
    ):
        """``rtol``, ``atol``: the integrator's tolerances (default the loop's options')."""
        o = loop.options
        rtol = o.rtol if rtol is None else rtol
        atol = o.atol if atol is None else atol
        self.loop = loop
        self.options = o
        self.t0, self.t_end = float(t0), float(t_end)
        self.max_impacts = max_impacts
        self.record_samples = record_samples
        self.rec = RunRecord()
        self.integrator: DormandPrince | SolveIvp | CompiledDormandPrince
        if loop.compiled is not None:
            loop.compiled.will_run(self.t_end - self.t0)
            period = 1.0 / cast(float, o.control_rate) if loop.discrete else 1.0
            self.integrator = CompiledDormandPrince(
                loop.compiled, loop, t0, period, rtol=rtol, atol=atol
            )
        else:
            self.integrator = make_integrator(loop.rhs, o.integrator, rtol, atol, o.max_step)
        if isinstance(self.integrator, CompiledDormandPrince):
            self.integrator.emit_many = self.emit_many
        self.ticks_inside = isinstance(self.integrator, CompiledDormandPrince) and loop.discrete
        n_grid = math.floor((t_end - t0) / o.sample_time + 1e-9) + 1
        self.grid = (t0 + o.sample_time * np.arange(n_grid)).tolist() if record_samples else []
        # loop.options are validated: contact_grace is a float, control_rate a float when
        # loop.discrete, push a (time, impulse) pair when pending_push
        self.episodes = ContactEpisodes(cast(float, o.contact_grace))
        loop.contact_sign = self.episodes.sign
        self.step = 0
        self.tick = 0
        self.period = 1.0 / cast(float, o.control_rate) if loop.discrete else math.inf
        self.pending_push = o.push is not None and o.push[0] >= t0
        self.t = self.t0
        self.x = np.zeros(10)

    # -- the loop ---------------------------------------------------------------------------
    def run(self, x0: np.ndarray) -> RunRecord:
        """The whole run from x0; returns the record (torques and forces filled in)."""
        self.x = np.array(x0, dtype=float)
        try:
            going = self.on_start()
            while going:
                if self.ticks_inside:  # the compiled loop takes the ticks up to the segment end
                    cast(CompiledDormandPrince, self.integrator).tick = self.tick
                self.t, self.x, event = self.integrator.run(
                    self.t, self.x, self.segment_end(), self.loop.observe, self.grid, self.emit
                )
                if self.ticks_inside:
                    self.tick = cast(CompiledDormandPrince, self.integrator).tick
                going = self.dispatch(event)
        except OutcomeError as stop:
            self.fail(self.integrator.t, stop.outcome, stop.detail)
        except PedexoError as error:  # a phase controller's own failure inside the integrator
            if isinstance(error, InvalidInputError):
                raise
            self.fail(self.integrator.t, "controller_error", str(error))
        return self.finish()

    def segment_end(self) -> float:
        """The next control tick, push, contact deadline or the end, whichever comes first
        (the compiled loop runs the control ticks inside a segment itself)."""
        end = self.t_end
        if self.loop.discrete and not self.ticks_inside:
            end = min(end, self.t0 + self.tick * self.period)
        if self.pending_push:
            end = min(end, cast(_Push, self.options.push)[0])
        return self.episodes.next_deadline(end)

    def dispatch(self, event: int) -> bool:
        """Hand the segment's end to its step."""
        if event == Event.IMPACT:
            return self.on_impact()
        if event in CONTACT_OUTCOMES and self.episodes.tolerated:
            self.episodes.toggle(Event(event), self.t, self.step)
            return True
        if event > 0:
            return self.on_failure(Event(event))
        lasting = self.episodes.lasting(self.t)
        if lasting is not None:
            return self.on_lasting_contact(lasting)
        if self.pending_push and self.t >= cast(_Push, self.options.push)[0]:
            return self.on_push()
        if self.t >= self.t_end:
            return self.on_end()
        if self.loop.discrete and self.t >= self.t0 + self.tick * self.period - 1e-12:
            return self.on_control_tick()
        return True

    # -- the steps --------------------------------------------------------------------------
    def on_start(self) -> bool:
        """Reset the controller, take the first control sample, check the initial state."""
        reset = getattr(self.loop.controller, "reset", None)
        if callable(reset):
            reset()
        if self.loop.discrete:
            self.loop.control_update(self.x)
            self.tick = 1
        return self.check("at the start")

    def on_impact(self) -> bool:
        """The swing foot lands: impact map, relabelling, validity, and the next step."""
        t, x = self.t, self.x
        eh, ev = self.loop.swing_foot(x)
        if ev < -1e-7:
            self.fail(
                t,
                "scuffing",
                f"swing foot {ev * 1e3:.2f} mm below the ground as it passes the stance foot",
            )
            return False
        self.emit(t, x)
        self.episodes.close_all(t)  # the stance foot lifts off: its episodes end
        self.x, info = self.loop.impact(x)
        info["time"] = t
        info["step_length"] = eh
        self.rec.impacts.append(info)
        self.step += 1
        on_impact = getattr(self.loop.controller, "on_impact", None)
        if callable(on_impact):
            on_impact(info["x_minus"].copy(), info["x_plus"].copy())
        if not info["valid"]:
            failed = [k for k in ("normal_ok", "friction_ok", "liftoff_ok") if not info[k]]
            self.fail(
                t,
                "invalid_impact",
                f"impact at t = {t:.4f} s violates {', '.join(failed)}: impulse "
                f"{np.round(info['impulse'], 3).tolist()} N·s, trailing foot "
                f"velocity {np.round(info['trailing_foot_velocity'], 3).tolist()} m/s",
            )
            return False
        self.emit(t, self.x)
        if self.max_impacts is not None and len(self.rec.impacts) >= self.max_impacts:
            return False
        return self.check("just after the impact")

    def on_failure(self, event: Event) -> bool:
        """A fall, scuffing, a stopped phase, or a contact violation with no grace."""
        outcome, detail = self.loop.failure_detail(event, self.x)
        self.fail(self.t, outcome, detail)
        return False

    def on_lasting_contact(self, event: Event) -> bool:
        """A contact episode reached its deadline: the violation lasted too long."""
        start = self.episodes.open[event].start
        sign = self.episodes.sign
        sign[event] = 1.0  # the detail reads the real force
        _, detail = self.loop.failure_detail(event, self.x)
        sign[event] = -1.0
        self.fail(
            self.t,
            CONTACT_OUTCOMES[event],
            f"{detail}, lasting since t = {start:.4f} s (longer than the "
            f"{cast(float, self.options.contact_grace) * 1e3:g} ms grace)",
        )
        return False

    def on_push(self) -> bool:
        """The push's impulse at the hip, and whether the ground could react to it."""
        o = self.options
        self.pending_push = False
        self.emit(self.t, self.x)
        push = cast(_Push, o.push)
        self.x, info = self.loop.push(self.x, push[1])
        info["time"] = self.t
        self.rec.pushes.append(info)
        self.emit(self.t, self.x)
        if o.check_stance_force and not info["valid"]:
            self.fail(
                self.t,
                "push_contact",
                f"push {push[1]:g} N·s needs a ground impulse "
                f"{np.round(info['ground_impulse'], 3).tolist()} N·s",
            )
            return False
        return self.check("just after the push")

    def on_control_tick(self) -> bool:
        """A sampled controller's tick: hold the new command, then look at the contact again.

        The torques jump at a tick, and with them the stance force: a contact violation that
        starts (or ends) exactly at the tick is no zero crossing inside a segment, so it is
        found here, at the new segment's start.
        """
        self.loop.control_update(self.x)
        self.tick += 1
        return self.check("at a control tick")

    def on_end(self) -> bool:
        """The requested duration is reached."""
        self.episodes.close_all(self.t)
        self.emit(self.t, self.x)
        return False

    # -- helpers ----------------------------------------------------------------------------
    def emit(self, t: float, x: np.ndarray) -> None:
        """Record a sample (its torque and force are computed in :meth:`finish`)."""
        if not self.record_samples:
            return
        rec = self.rec
        rec.t.append(t)
        rec.x.append(x)  # fresh arrays from the integrator, never written again
        rec.u.append(self.loop.u_hold if self.loop.discrete else None)
        rec.step.append(self.step)

    def emit_many(self, times: list[float], X: np.ndarray, U: np.ndarray | None) -> None:
        """Record samples at ``times`` (rows of a fresh X (n, 10); U (n, 4): the held torques
        of a sampled controller)."""
        if not self.record_samples:
            return
        rec, n = self.rec, len(times)
        rec.t.extend(times)
        rec.x.extend(X)
        rec.u.extend(U if U is not None else [None] * n)
        rec.step.extend([self.step] * n)

    def check(self, when: str) -> bool:
        """Handle event functions already violated at a segment start; False: the run failed."""
        g = self.loop.observe(self.t, self.x)
        for i, value in enumerate(g):
            if value >= 0:
                continue
            event = Event(i)
            if event in CONTACT_OUTCOMES and self.episodes.tolerated:
                self.episodes.toggle(event, self.t, self.step)
                continue
            outcome, detail = self.loop.failure_detail(event, self.x)
            self.fail(self.t, outcome, f"{when}: {detail}")
            return False
        return True

    def fail(self, t: float, outcome: str, detail: str) -> None:
        rec = self.rec
        rec.outcome, rec.failure_time, rec.detail = outcome, float(t), detail
        self.episodes.close_all(t)
        self.emit(t, self.x)

    def finish(self) -> RunRecord:
        rec, integ = self.rec, self.integrator
        rec.stats = {
            "steps": integ.steps,
            "rejected": integ.rejected,
            "evaluations": integ.evaluations,
            "loop": self.loop.compiled.backend if self.loop.compiled is not None else "python",
        }
        rec.contact_episodes = list(self.episodes.closed)
        rec.u, rec.force, rec.free_acceleration = self.loop.sample_outputs(rec.x, rec.u)
        return rec
