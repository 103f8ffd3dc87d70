"""The closed loop of a two-domain gait: single support, heel strike, double support, lift-off.

A two-domain gait (:func:`pedexo.gait.double_support.optimize_multidomain_gait`) keeps both
feet on the ground for a finite time after each heel strike. :func:`simulate_double_support`
runs it closed loop on the rigid model, in the leading foot's pinned coordinates in both
domains (as the optimizer; :mod:`pedexo.dynamics.double_support`):

- **Single support**: the pinned dynamics (10) under ``u = controller(q, dq)``; events: the
  swing foot lands in front (14), scuffing, a fall, the phase stopping, and the stance foot's
  contact (normal force 0, the friction cone's edge, its free normal acceleration upward).
- **Heel strike**: the contact mode is the one the impulses allow (the complementarity of a
  perfectly inelastic double impact). The trailing foot *stays down* when the double-contact
  impact (:meth:`DoubleSupportModel.impact`) has both impulses pushing and inside the cone;
  it *lifts off* when the single-contact impact (12) leaves it moving up, and the step goes
  straight on in single support. Otherwise the impact is invalid (a failure).
- **Double support** (3 DoF): the KKT solve of both rolling or point contacts
  (:meth:`DoubleSupportModel.forward`); events: the trailing foot's normal force reaching 0
  (its lift-off: single support begins with the same state, nothing relabelled), the leading
  foot's normal force reaching 0, either force leaving the friction cone, a fall, the phase
  stopping. A contact violation is a failure at once (no ``contact_grace``), except that the
  trailing foot reaching the cone's edge while its normal force is below
  :data:`LIFTOFF_FORCE` (1 % of body weight) is its lift-off: an unloading foot's force
  always ends at the edge, and it is recorded.

The controller is the same callable in both domains. Given a
:class:`~pedexo.gait.double_support.MultiDomainGait`, the default is its
:class:`~pedexo.simulation.two_domain_control.TwoDomainController` (the phase law in single
support, a law of the domain's three degrees of freedom in double support); given the
concatenated :class:`~pedexo.Gait` alone, :func:`~pedexo.simulation.default_controller`
(:class:`~pedexo.simulation.controllers.FeedforwardPD`, which tracks four outputs on double
support's three degrees of freedom: its PD part shifts load between the feet, and the events
above say when that breaks a contact). A controller with ``on_contact(double_support)`` is told
the domain before each torque request.

The integrator is SciPy's ``solve_ivp`` (``SimOptions.integrator``; ``"dopri5"`` means RK45),
the reference Python path: no compiled loop, sampled control, pushes or reflected inertia
(an :class:`~pedexo.errors.InvalidInputError` names the option). The result is a
:class:`~pedexo.simulation.Simulation` (playback, metrics and its file as for single support)
whose ``trailing_force`` holds the trailing foot's force in double support (0 in single
support) and whose ``stats["double_support"]`` lists each step's double-support time, the
lift-offs at the friction cone's edge (``liftoff_slips``) and those from a rocker's heel or toe
edge (``edge_liftoffs``: where pivoting about it would need the ground to pull,
:meth:`TwoDomainLoop.leaves_from_its_edge`), each with its time and normal force.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ..dynamics import BipedModel, PinnedDynamics
from ..dynamics.double_support import DoubleSupportModel
from ..errors import InvalidInputError, PedexoError, SolverError
from ..fitting import actuator, actuator_friction
from ..gait import Gait
from ..gait.double_support import MultiDomainGait
from .controllers import Controller, default_controller
from .options import SimOptions, as_sim_options
from .result import RunRecord, Simulation, build_simulation
from .two_domain_control import TwoDomainController

__all__ = ["TwoDomainLoop", "simulate_double_support", "two_domain_inputs"]

_SS, _DS = "single", "double"
LIFTOFF_FORCE = 0.01
"""The trailing foot's normal force [body weights] below which reaching the friction cone's
edge is its lift-off, not a slip (``stats["double_support"]["liftoff_slips"]`` lists them)."""
ZERO_IMPULSE = 1e-6
"""[N·s]: an impulse this small is none (a landing at zero velocity, to the optimizer's
tolerance), whatever its sign; heel strikes carry 1-5 N·s."""
_UNSUPPORTED = {
    "control_rate": "discrete",
    "push": "push",
    "reflected_inertia": "reflected_inertia",
}


_CONTACT_EVENTS = ("trailing_friction", "trailing_liftoff", "normal", "friction", "liftoff")
"""Double support's contact events that a trailing rocker's lift-off from its sole's edge
explains (:meth:`TwoDomainLoop.leaves_from_its_edge`: the forces jump there)."""


class TwoDomainLoop:
    """Model + controller of both domains: right-hand sides, contact forces, event functions
    and the heel strike's contact mode (see the module).

    Attributes:
        model: the :class:`~pedexo.BipedModel` (its stance foot is the leading foot).
        double: its :class:`~pedexo.dynamics.double_support.DoubleSupportModel`.
        controller: ``u = controller(q, dq)`` (4,) [N·m].
        options: the validated :class:`SimOptions`.
        weight: m g [N].
    """

    def __init__(self, model: BipedModel, controller: Controller, options: SimOptions):
        self.model = model
        self.double = DoubleSupportModel(model)
        self.controller = controller
        self._on_contact = getattr(controller, "on_contact", None)  # optional protocol part
        self.options = options
        self.weight = model.total_mass * model.g
        self.peak = actuator().peak_torque
        self.pinned = PinnedDynamics(model)
        self.h_min = options.fall_height * self.pinned.leg_length
        self._last: tuple[Any, dict[str, Any]] = (None, {})

    # -- torques and dynamics -----------------------------------------------------------
    def command(self, x: np.ndarray, domain: str) -> np.ndarray:
        """The motors' torque at x in ``domain`` (saturated if asked) [N·m]. A controller
        with ``on_contact`` is told first whether both feet are down (as a foot switch would)."""
        if callable(self._on_contact):
            self._on_contact(domain == _DS)
        u = np.asarray(self.controller(x[:5], x[5:]), dtype=float)
        if u.shape != (4,):
            raise InvalidInputError("controller output", u.shape, "4 torques")
        if self.options.saturate:
            u = np.clip(u, -self.peak, self.peak)
        return u

    def joint_torque(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return u - actuator_friction(x[6:]) if self.options.friction else u

    def solve(self, domain: str, x: np.ndarray) -> dict[str, Any]:
        """q̈ (5), the motors' u (4), the leading/stance force F (2) and the trailing force
        F_t (2, zero in single support) [N], the hip's height and forward rate over the leading
        foot [m, m/s] (``hip_height``, ``hip_rate``: the phase rate), and in single support the
        stance foot's free acceleration a (2) [m/s²] (:meth:`free_acceleration` in both) at x
        (the last answer is kept: the event functions ask at the same states)."""
        key = (domain, np.asarray(x, dtype=float).tobytes())
        if self._last[0] == key:
            return self._last[1]
        self._last = (key, self._solve(domain, np.asarray(x, dtype=float)))
        return self._last[1]

    def _solve(self, domain: str, x: np.ndarray) -> dict[str, Any]:
        q, dq = x[:5], x[5:]
        u = self.command(x, domain)
        tau = self.joint_torque(x, u)
        dyn = self.pinned
        _, hip_rate = dyn.set_state(q, dq)  # the hip over the leading (stance) foot
        hip = {"hip_height": dyn.hip_height, "hip_rate": hip_rate}
        if domain == _DS:
            ddq, Fl, Ft = self.double.forward(q, dq, tau)
            return {"ddq": ddq, "u": u, "tau": tau, "F": Fl, "F_t": Ft, **hip}
        ddq = np.array(dyn.acceleration(tau)[2:], dtype=float)
        F = np.array(dyn.contact_force(), dtype=float)
        a = np.array(dyn.free_foot_acceleration(), dtype=float)
        dyn.state = None
        return {"ddq": ddq, "u": u, "tau": tau, "F": F, "F_t": np.zeros(2), "a": a, **hip}

    def free_acceleration(self, domain: str, x: np.ndarray) -> np.ndarray:
        """The leading (stance) foot's acceleration with its contact removed, the other foot's
        kept (2,) [m/s²]: a_z > 0, it would lift off on its own."""
        s = self.solve(domain, x)
        if "a" not in s:
            s["a"] = self.double.free_accelerations(x[:5], x[5:], s["tau"])["leading"]
        return s["a"]

    def rhs(self, domain: str):
        def f(_t: float, x: np.ndarray) -> np.ndarray:
            return np.concatenate([x[5:], self.solve(domain, x)["ddq"]])

        return f

    # -- events -------------------------------------------------------------------------
    def event_functions(self, domain: str) -> dict[str, Any]:
        """Terminal events of the domain by name, each a function of (t, x) that crosses
        zero downwards."""
        o = self.options
        mu = o.ground_friction
        m = self.model

        def swing(x):
            return m.swing_foot(x[:5])

        events = {
            "fall_pitch": lambda t, x: o.fall_pitch - abs(x[0]),
            "fall_height": lambda t, x: self.solve(domain, x)["hip_height"] - self.h_min,
            "phase": lambda t, x: self.solve(domain, x)["hip_rate"] - o.min_phase_rate,
        }
        if o.check_stance_force:
            events["normal"] = lambda t, x: self.solve(domain, x)["F"][1]
            events["friction"] = lambda t, x: _cone(self.solve(domain, x)["F"], mu)
            events["liftoff"] = lambda t, x: -self.free_acceleration(domain, x)[1]
        if domain == _DS:
            events["trailing_liftoff"] = lambda t, x: self.solve(domain, x)["F_t"][1]
            if o.check_stance_force:
                events["trailing_friction"] = lambda t, x: _cone(self.solve(domain, x)["F_t"], mu)
        else:
            events["impact"] = lambda t, x: (lambda e: e[1] if e[0] > 0 else 1.0)(swing(x))
            events["scuff"] = lambda t, x: (
                lambda e: e[1] + o.scuff_tolerance if e[0] <= 0 else 1.0
            )(swing(x))
        return events

    def failure(self, name: str, domain: str, x: np.ndarray) -> tuple[str, str]:
        """(outcome, detail) of a failure event."""
        s = self.solve(domain, x)
        foot = "leading" if domain == _DS else "stance"
        F, Ft = s["F"], s["F_t"]
        if name == "fall_pitch":
            return "fall", f"torso pitch {x[0]:.3f} rad beyond ±{self.options.fall_pitch:g} rad"
        if name == "fall_height":
            return "fall", f"hip height {s['hip_height']:.3f} m too low"
        if name == "phase":
            return "phase_not_increasing", "the hip stopped moving forward"
        if name == "normal":
            return "ground_pulls", f"the ground pulls: {foot} normal force {F[1]:.2f} N"
        if name in ("friction", "trailing_friction"):
            force = F if name == "friction" else Ft
            which = foot if name == "friction" else "trailing"
            ratio = abs(force[0]) / max(force[1], 1e-12)
            return "stance_slip", (
                f"{which} foot slips in {domain} support, |F_T|/F_N = {ratio:.2f} > "
                f"μ = {self.options.ground_friction:.2f}"
            )
        if name == "liftoff":
            return "stance_liftoff", (
                f"{foot} foot lifts off: its free normal acceleration is "
                f"{self.free_acceleration(domain, x)[1]:+.2f} m/s²"
            )
        e = self.model.swing_foot(x[:5])
        return "scuffing", f"swing foot at height {e[1] * 1e3:.2f} mm, {e[0] * 1e3:.1f} mm ahead"

    def leaves_from_its_edge(self, x: np.ndarray) -> bool:
        """The trailing rocker has just reached its toe's (or heel's) edge, where it would
        pivot, and pivoting would need the ground to pull it (F_t,z ≤ 0 just past the edge):
        the foot leaves the ground from that edge instead, a lift-off. (The contact force
        jumps at the edge, :func:`~pedexo.dynamics.rocker.sole_offset`: a rolling foot that
        reaches its toe quickly cannot stay on it.)"""
        model = self.model
        k = model.swing_pitch_gradient
        phi = float(k @ x[:5])
        edges = [e for e in model.sole_pitch_range if np.isfinite(e) and abs(phi - e) < 1e-7]
        if not edges or not model.foot_radius:
            return False
        beyond = np.array(x, dtype=float)
        j = int(np.argmax(np.abs(k)))
        past = 1e-9 if edges[0] == model.sole_pitch_range[1] else -1e-9
        beyond[j] += (edges[0] + past - phi) / k[j]
        return bool(self._solve(_DS, beyond)["F_t"][1] <= 0.0)

    def unloaded(self, x: np.ndarray) -> bool:
        """The trailing foot's normal force is below :data:`LIFTOFF_FORCE` × m g: where it
        reaches the cone's edge, it is lifting off (the slip it starts lasts until the force
        is 0, microseconds at the end of an unloading; recorded, not a failure)."""
        return bool(self.solve(_DS, x)["F_t"][1] < LIFTOFF_FORCE * self.weight)

    # -- heel strike --------------------------------------------------------------------
    def heel_strike(self, x: np.ndarray) -> tuple[str, np.ndarray, dict[str, Any]]:
        """(the next domain, x⁺ relabelled, the impact record) at the pre-impact state x."""
        mu = self.options.ground_friction
        q, dq = x[:5], x[5:]
        q_plus, dq_plus, lam_l, lam_t = self.double.impact(q, dq)
        stays = _pushes(lam_l, mu) and _pushes(lam_t, mu)
        info: dict[str, Any] = {"x_minus": np.array(x, dtype=float)}
        if stays:
            x_plus = np.concatenate([q_plus, dq_plus])
            info.update(
                impulse=np.asarray(lam_l, dtype=float),
                trailing_impulse=np.asarray(lam_t, dtype=float),
                trailing_foot_velocity=np.zeros(2),
                normal_ok=True,
                friction_ok=True,
                liftoff_ok=True,
                valid=True,
                double_support=True,
            )
            # a trailing foot that the torques pull up leaves at once (its force would be < 0)
            domain = _DS if self.solve(_DS, x_plus)["F_t"][1] > 0 else _SS
        else:
            imp = self.model.impact(q, dq, friction=mu)
            x_plus = np.concatenate([imp.q, imp.dq])
            info.update(
                impulse=np.asarray(imp.impulse, dtype=float),
                trailing_impulse=np.zeros(2),
                trailing_foot_velocity=np.asarray(imp.trailing_foot_velocity, dtype=float),
                normal_ok=bool(imp.normal_ok),
                friction_ok=bool(imp.friction_ok),
                liftoff_ok=bool(imp.liftoff_ok),
                valid=bool(imp.valid),
                double_support=False,
            )
            domain = _SS
        info["x_plus"] = x_plus.copy()
        return domain, x_plus, info

    def return_map(
        self, x_minus: np.ndarray, mode: list[bool] | None = None
    ) -> tuple[np.ndarray, float, float]:
        """(the next pre-impact state, the step's double-support time, its period) from the
        pre-impact state x_minus: heel strike, double support, single support, the next strike
        (the Poincaré return map on S; ``mode`` collects whether each strike kept the trailing
        foot down).

        Raises:
            SolverError: the step fails (``status`` its outcome; the detail in the message).
        """
        walk = _Walk(self, 5.0, 2, sample=False)
        domain, x = walk.heel_strike(0.0, np.asarray(x_minus, dtype=float))
        if mode is not None:
            mode.append(domain == _DS)
        if domain is not None:
            walk.run(x, domain)
        if walk.rec.outcome != "completed" or len(walk.rec.impacts) < 2:
            raise SolverError(
                f"the step from the pre-impact state fails: {walk.rec.outcome} ({walk.rec.detail})",
                status=walk.rec.outcome,
            )
        impact = walk.rec.impacts[1]
        return impact["x_minus"], walk.durations[0], float(impact["time"])


def _cone(force: np.ndarray, mu: float) -> float:
    return float(mu * force[1] - abs(force[0]))


def _pushes(impulse: np.ndarray, mu: float) -> bool:
    """The impulse pushes and lies inside the cone (or is none at all)."""
    if np.max(np.abs(impulse)) <= ZERO_IMPULSE:
        return True
    return bool(impulse[1] >= 0 and abs(impulse[0]) <= mu * impulse[1])


def two_domain_inputs(
    gait: MultiDomainGait | Gait, controller: Controller | None
) -> tuple[Gait, Controller]:
    """(the concatenated gait, the controller) of a two-domain walk: a
    :class:`~pedexo.gait.double_support.MultiDomainGait` walks by default with its
    :class:`~pedexo.simulation.two_domain_control.TwoDomainController`, its concatenated
    :class:`~pedexo.Gait` alone with :func:`default_controller` (both on the gait's own model,
    as :func:`~pedexo.simulate`'s default, whatever the simulated plant)."""
    if isinstance(gait, MultiDomainGait):
        return gait.gait, TwoDomainController(gait) if controller is None else controller
    return gait, default_controller(gait) if controller is None else controller


def simulate_double_support(
    model: BipedModel,
    gait: MultiDomainGait | Gait,
    controller: Controller | None = None,
    options: SimOptions | Mapping[str, Any] | None = None,
    *,
    double_support: bool = True,
    **overrides: Any,
) -> Simulation:
    """Simulate a two-domain gait closed loop on the rigid model (see the module).

    Args:
        model: the simulated child + exoskeleton.
        gait: the :class:`~pedexo.gait.double_support.MultiDomainGait`, or its concatenated
            gait (``MultiDomainGait.gait``); the first sample, just after a heel strike, is
            the initial state.
        controller: ``u = controller(q, dq)``; default the two-domain gait's
            :class:`~pedexo.simulation.two_domain_control.TwoDomainController`, or
            :func:`default_controller` of a concatenated gait given alone.
        options: a :class:`SimOptions` (or a dict of its fields) with ``overrides`` applied;
            used: duration, saturate, friction, ground_friction, fall_pitch, fall_height,
            scuff_tolerance, min_phase_rate, check_stance_force, sample_time, rtol, atol,
            max_step, max_steps.
        double_support: the initial state is in double support (the gait's first sample);
            False starts in single support.

    Returns:
        The :class:`~pedexo.simulation.Simulation` (``outcome`` as for :func:`simulate`).

    Raises:
        InvalidInputError: an option this path does not model (sampled control, a push,
            reflected inertia, the MuJoCo engine).
    """
    opts = as_sim_options(options).replace(**overrides).validated()
    for name, flag in _UNSUPPORTED.items():
        if getattr(opts, flag):
            raise InvalidInputError(name, getattr(opts, name), "off for a two-domain simulation")
    if opts.engine != "pedexo":
        raise InvalidInputError("engine", opts.engine, "'pedexo' for a two-domain simulation")
    gait, controller = two_domain_inputs(gait, controller)
    loop = TwoDomainLoop(model, controller, opts)
    x0 = np.concatenate([gait.q[0], gait.dq[0]])
    record, extra = _run(loop, x0, _DS if double_support else _SS)
    sim = build_simulation(record, model, gait, controller, opts)
    sim.trailing_force = extra.pop("trailing_force")
    sim.stats = {**sim.stats, "double_support": extra}
    return sim


def _run(loop: TwoDomainLoop, x0: np.ndarray, domain: str) -> tuple[RunRecord, dict[str, Any]]:
    walk = _Walk(loop, loop.options.duration, loop.options.max_steps, sample=True)
    walk.run(x0, domain)
    return _outputs(loop, walk)


class _Walk:
    """The two domains' event loop from one state: samples on the grid and at every event
    (``sample``), impacts, lift-offs, the outcome."""

    def __init__(self, loop: TwoDomainLoop, t_end: float, max_impacts: int | None, sample: bool):
        o = loop.options
        self.loop, self.t_end, self.max_impacts, self.sample = loop, t_end, max_impacts, sample
        self.rec = RunRecord()
        self.domains: list[str] = []
        self.durations: list[float] = []
        self.duration_ends: list[float] = []  # when each double support ended [s]
        self.slips: list[dict[str, float]] = []
        self.edge_liftoffs: list[dict[str, float]] = []
        self.n_eval = 0
        self.step = 0
        n = math.floor(t_end / o.sample_time + 1e-9) + 1 if sample else 0
        self.grid = o.sample_time * np.arange(n)

    def emit(self, times, states, domain: str) -> None:
        if not self.sample:
            return
        for ti, xi in zip(times, states):
            self.rec.t.append(float(ti))
            self.rec.x.append(np.array(xi, dtype=float))
            self.rec.step.append(self.step)
            self.domains.append(domain)

    def fail(self, t: float, outcome: str, detail: str) -> None:
        self.rec.outcome, self.rec.failure_time, self.rec.detail = outcome, t, detail

    def segment(self, t: float, x: np.ndarray, domain: str):
        """Integrate the domain from (t, x) to its first event or the end: (t, x, event)."""
        o, loop = self.loop.options, self.loop
        events = loop.event_functions(domain)
        funcs = list(events.values())
        for f in funcs:
            f.terminal, f.direction = True, -1
        sol = solve_ivp(
            loop.rhs(domain),
            (t, self.t_end),
            x,
            method="RK45" if o.integrator == "dopri5" else o.integrator,
            rtol=o.rtol,
            atol=o.atol,
            max_step=o.max_step,
            events=funcs,
            dense_output=self.sample,
        )
        self.n_eval += int(sol.nfev)
        if sol.status == -1:
            return t, x, "integration_error"
        fired = [
            (te[0], xe[0], name)
            for te, xe, name in zip(sol.t_events, sol.y_events, events)
            if len(te)
        ]
        if not fired:
            t_stop, x_stop, name = float(sol.t[-1]), sol.y[:, -1], None
        else:
            t_stop, x_stop, name = min(fired, key=lambda f: f[0])
        inside = self.grid[(self.grid > t + 1e-12) & (self.grid < t_stop - 1e-12)]
        if len(inside):
            self.emit(inside, sol.sol(inside).T, domain)
        self.emit([t_stop], [x_stop], domain)
        return float(t_stop), np.array(x_stop, dtype=float), name

    def run(self, x0: np.ndarray, domain: str, t0: float = 0.0) -> np.ndarray:
        """Walk from (t0, x0) in ``domain``; returns the last state."""
        loop = self.loop
        t, x = t0, np.array(x0, dtype=float)
        ds_start = t0 if domain == _DS else None
        self.emit([t], [x], domain)
        while t < self.t_end - 1e-12:
            try:
                t, x, name = self.segment(t, x, domain)
            except InvalidInputError:
                raise
            except PedexoError as error:  # a controller that fails on the way (as simulate)
                self.fail(t, "controller_error", str(error))
                break
            if name is None:
                break
            if name == "integration_error":
                self.fail(t, name, "the integrator failed (step size or non-finite state)")
                break
            if name == "trailing_friction" and loop.unloaded(x):
                name = "trailing_liftoff"
                force = float(loop.solve(domain, x)["F_t"][1])
                self.slips.append({"time": t, "normal_force": force})
            if name in _CONTACT_EVENTS and loop.leaves_from_its_edge(x):
                name = "trailing_liftoff"
                self.edge_liftoffs.append(
                    {"time": t, "normal_force": float(loop.solve(domain, x)["F_t"][1])}
                )
            if name == "trailing_liftoff":
                self.durations.append(t - (ds_start or 0.0))
                self.duration_ends.append(t)
                ds_start, domain = None, _SS
                # the lift-off state once more, in single support: the torques at the samples
                # are replayed in order, and a controller with on_contact (a lift-off's fade,
                # TwoDomainController) then sees the domain change at the same state
                self.emit([t], [x], domain)
                continue
            if name != "impact":
                self.fail(t, *loop.failure(name, domain, x))
                break
            if ds_start is not None:  # a heel strike without lift-off is not a step
                self.fail(
                    t, "scuffing", "the trailing foot never lifted off before the heel strike"
                )
                break
            after, x = self.heel_strike(t, x)
            if after is None:
                break
            domain = after
            ds_start = t if domain == _DS else None
            if self.max_impacts is not None and len(self.rec.impacts) >= self.max_impacts:
                break
        return x

    def heel_strike(self, t: float, x: np.ndarray) -> tuple[str | None, np.ndarray]:
        e = self.loop.model.swing_foot(x[:5])
        domain, x_plus, info = self.loop.heel_strike(x)
        info.update(time=t, step_length=float(e[0]))
        self.rec.impacts.append(info)
        self.step += 1
        if not info["valid"]:
            self.fail(
                t,
                "invalid_impact",
                f"impact at t = {t:.4f} s: impulse {np.round(info['impulse'], 3).tolist()} "
                f"N·s, trailing foot velocity "
                f"{np.round(info['trailing_foot_velocity'], 3).tolist()} m/s",
            )
            return None, x_plus
        if domain == _SS:
            self.durations.append(0.0)
            self.duration_ends.append(t)
        self.emit([t], [x_plus], domain)
        return domain, x_plus


def _outputs(loop: TwoDomainLoop, walk: _Walk) -> tuple[RunRecord, dict[str, Any]]:
    """Torques and forces at the samples; the double-support summary."""
    rec = walk.rec
    n = len(rec.t)
    U, F, Ft, A = np.zeros((n, 4)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    for k, (x, domain) in enumerate(zip(rec.x, walk.domains)):
        s = loop.solve(domain, x)
        U[k], F[k], Ft[k] = s["u"], s["F"], s["F_t"]
        A[k] = loop.free_acceleration(domain, x)
    rec.u, rec.force, rec.free_acceleration = U, F, A
    rec.stats = {"rhs_evaluations": walk.n_eval}
    in_ds = np.array([d == _DS for d in walk.domains], dtype=bool)
    total = F[:, 1] + Ft[:, 1]
    extra = {
        "trailing_force": Ft,
        "durations": walk.durations,
        "liftoff_slips": walk.slips,
        "edge_liftoffs": walk.edge_liftoffs,
        "samples_in_double_support": int(in_ds.sum()),
        "min_trailing_normal_force": float(Ft[in_ds, 1].min()) if in_ds.any() else None,
        "max_vertical_force_bw": float(total.max() / loop.weight) if n else None,
    }
    return rec, extra
