"""The closed loop of model + controller: the swing phase's right-hand side, its event
functions, the sampled outputs, and the discrete maps at impacts and pushes.

:class:`ClosedLoop` is what the hybrid loop (:mod:`pedexo.simulation.hybrid`) integrates and
the Poincaré analysis (:mod:`pedexo.simulation.stability`) maps. The actuator realism of
:class:`~pedexo.simulation.options.SimOptions` enters here: the zero-order hold of a sampled
controller, saturation at the peak torque, the actuator friction, and the reflected inertia
(as the model's armature).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..conventions import relabel_torques
from ..dynamics import BipedModel, PinnedDynamics
from ..errors import InvalidInputError, PedexoError
from ..fitting import actuator, actuator_friction
from .compiled_loop import CompiledLoop, compiled_loop_for
from .compiled_model import supports
from .controllers import Controller, PhaseController
from .events import Event
from .integrators import OutcomeError
from .options import SimOptions
from .sole import EDGE_TOLERANCE, ROLLING, TOE, sole_contact_mode

__all__ = ["ClosedLoop"]


class ClosedLoop:
    """Model + controller + options, ready to integrate (see the module).

    Attributes:
        model: the simulated model (with the drives' armature when ``reflected_inertia``).
        controller: the controller, called as ``u = controller(q, dq)`` or, when it is a
            :class:`~pedexo.simulation.controllers.PhaseController` measuring the phase on a
            model of the same kinematics, as ``controller.torque_at_phase(x, θ, θ̇)``.
        options: the validated :class:`SimOptions`.
        dynamics: the :class:`~pedexo.dynamics.PinnedDynamics` of :attr:`model`.
        u_hold: the held torques of a sampled controller (4,) [N·m].
        contact_sign: signs of the event functions (−1 while a contact episode is open;
            :class:`~pedexo.simulation.events.ContactEpisodes` owns the list).
        rhs: ``rhs(t, x) -> dx/dt`` (10,) of the swing phase.
    """

    def __init__(self, model: BipedModel, controller: Controller, options: SimOptions):
        self.options = options
        act = actuator()
        self.peak = act.peak_torque
        self.model = model.with_armature(
            act.reflected_inertia if options.reflected_inertia else 0.0
        )
        self.controller = controller
        self.dynamics = PinnedDynamics(self.model)
        self.h_min = options.fall_height * self.dynamics.leg_length
        self.discrete = options.discrete
        self.u_hold = np.zeros(4)
        self.contact_sign = [1.0] * len(Event)
        self._g = [1.0] * len(Event)
        self._phase_torque = None
        if isinstance(controller, PhaseController) and controller.model.same_kinematics(model):
            self._phase_torque = controller.torque_at_phase
        ideal = not (self.discrete or options.friction or options.saturate)
        torque = self._phase_torque if (ideal and self._phase_torque is not None) else self.torque
        self.rhs = self.dynamics.make_rhs(torque, remember=options.integrator == "dopri5")
        self.compiled: CompiledLoop | None = None
        if options.compiled and supports(self.model, controller, options):
            self.compiled = compiled_loop_for(self.model, controller, options, self.h_min)

    # -- torques ------------------------------------------------------------------------
    def command(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """Controller torque (saturated if asked) at x; θ and θ̇ of this model."""
        try:
            if self._phase_torque is not None:
                u = self._phase_torque(x, theta, theta_dot)
            else:
                u = np.asarray(self.controller(x[:5], x[5:]), dtype=float)
                if u.shape != (4,):
                    raise InvalidInputError("controller output", u.shape, "4 torques")
        except PedexoError as error:
            if isinstance(error, InvalidInputError):
                raise
            raise OutcomeError("controller_error", str(error)) from None
        if self.options.saturate:
            p = self.peak
            u = np.minimum(np.maximum(u, -p), p)
        return u

    def motor_torque(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """The motors' torque: the held one for a sampled controller, else the command."""
        return self.u_hold if self.discrete else self.command(x, theta, theta_dot)

    def joint_torque(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The torque at the joints: the motor torque less the actuator friction, if on."""
        if self.options.friction:
            return u - actuator_friction(x[6:])
        return u

    def torque(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """Joint torque at x (the right-hand side's torque in the general case)."""
        return self.joint_torque(x, self.motor_torque(x, theta, theta_dot))

    def control_update(self, x: np.ndarray) -> None:
        """A tick of the sampled controller: measure x and hold the new command."""
        theta, theta_dot = self.dynamics.set_state(x[:5], x[5:])
        self.u_hold = self.command(x, theta, theta_dot)

    # -- events -------------------------------------------------------------------------
    def observe(self, t: float, x: np.ndarray) -> list[float]:
        """The event functions in :class:`~pedexo.simulation.events.Event` order; each must
        stay ≥ 0.

        At the state of the last right-hand side call (the integrator's step end, FSAL) the
        dynamics are not evaluated again.
        """
        o = self.options
        dyn = self.dynamics
        if x is dyn.state:
            theta_dot = dyn.phase_rate
        else:
            theta, theta_dot = dyn.set_state(x[:5], x[5:])
            if o.check_stance_force:
                dyn.acceleration(self.torque(x, theta, theta_dot))
        g, sign = self._g, self.contact_sign
        if o.check_stance_force:
            fx, fz = dyn.contact_force()
            g[Event.NORMAL] = sign[Event.NORMAL] * fz
            g[Event.FRICTION] = sign[Event.FRICTION] * (o.ground_friction * fz - abs(fx))
            g[Event.LIFTOFF] = -sign[Event.LIFTOFF] * dyn.free_foot_acceleration()[1]
        eh, ev = dyn.swing_foot()
        g[Event.IMPACT] = ev if eh > 0 else 1.0
        g[Event.SCUFF] = ev + o.scuff_tolerance if eh <= 0 else 1.0
        g[Event.PITCH] = o.fall_pitch - abs(x[0])
        g[Event.HEIGHT] = dyn.hip_height - self.h_min
        g[Event.PHASE] = theta_dot - o.min_phase_rate
        dyn.state = None
        return list(g)

    def failure_detail(self, event: Event, x: np.ndarray) -> tuple[str, str]:
        """(outcome, what exactly failed) of a failure event at x."""
        o = self.options
        dyn = self.dynamics
        theta, theta_dot = dyn.set_state(x[:5], x[5:])
        if event == Event.PITCH:
            return "fall", f"torso pitch {x[0]:.3f} rad beyond ±{o.fall_pitch:g} rad"
        if event == Event.HEIGHT:
            return "fall", (
                f"hip height {dyn.hip_height:.3f} m below {o.fall_height:g} × leg "
                f"length ({self.h_min:.3f} m)"
            )
        if event == Event.PHASE:
            return "phase_not_increasing", (
                f"dθ/dt = {theta_dot:.3g} m/s: the hip stopped moving forward over the stance foot"
            )
        dyn.acceleration(self.torque(x, theta, theta_dot))
        fx, fz = dyn.contact_force()
        if event == Event.NORMAL:
            detail = f"the ground pulls: stance normal force {fz:.2f} N"
            return "ground_pulls", detail + self._on_an_edge(x)
        if event == Event.FRICTION:
            return "stance_slip", (
                f"stance foot slips, |F_T|/F_N = {abs(fx) / max(fz, 1e-12):.2f} > "
                f"μ = {o.ground_friction:.2f}"
            )
        if event == Event.LIFTOFF:
            return "stance_liftoff", (
                f"stance foot lifts off: its free normal acceleration is "
                f"{dyn.free_foot_acceleration()[1]:+.2f} m/s² (upward)"
            )
        eh, ev = dyn.swing_foot()
        return "scuffing", f"swing foot at height {ev * 1e3:.2f} mm, {eh * 1e3:.1f} mm ahead"

    def _on_an_edge(self, x: np.ndarray) -> str:
        """What a rocker's stance foot does where the ground would pull it: standing on its
        toe's or heel's edge (:mod:`pedexo.simulation.sole`), it pivots there in the rigid
        model, and a pivot that needs a pull is the foot lifting off from that edge."""
        mode = sole_contact_mode(self.model, x[:5], tolerance=EDGE_TOLERANCE)[0]
        if mode == ROLLING:
            return ""
        edge = "toe" if mode == TOE else "heel"
        return f", on its {edge}'s edge: the stance foot lifts off from its {edge}"

    def swing_foot(self, x: np.ndarray) -> tuple[float, float]:
        """(E_h, E_v) [m] of the state x."""
        self.dynamics.set_state(x[:5], x[5:])
        return self.dynamics.swing_foot()

    # -- samples ------------------------------------------------------------------------
    def sample_outputs(
        self, xs: list[np.ndarray], holds: list[np.ndarray | None]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Motor torques (n, 4), stance forces (n, 2) [N] and the stance foot's free
        accelerations (n, 2) [m/s²] of the samples (held torques or ``None`` per sample); a
        phase controller's batch method computes the torques all at once."""
        n = len(xs)
        X = np.array(xs, dtype=float).reshape(n, 10)
        dyn = self.dynamics
        if self.compiled is not None:
            return self.compiled.sample_outputs(X, holds)
        theta, theta_dot = dyn.phases(X)
        batch = getattr(self.controller, "torques_at_phases", None)
        if self.discrete:
            U = np.array(holds, dtype=float).reshape(n, 4)
        elif self._phase_torque is not None and batch is not None and not self.options.saturate:
            U = np.asarray(batch(X, theta, theta_dot), dtype=float)
        else:
            U = np.array([self.command(X[k], theta[k], theta_dot[k]) for k in range(n)])
            U = U.reshape(n, 4)
        tau = U - actuator_friction(X[:, 6:]) if self.options.friction else U
        F, A = dyn.contact_states(X, tau)
        dyn.state = None
        return U, F, A

    # -- discrete maps ------------------------------------------------------------------
    def impact(self, x: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """Impact map (12) + relabelling at the pre-impact state x; returns (x⁺, record)."""
        imp = self.model.impact(x[:5], x[5:], friction=self.options.ground_friction)
        if self.discrete:  # the held torques stay on their motors
            self.u_hold = relabel_torques(self.u_hold)
        x_plus = np.concatenate([imp.q, imp.dq])
        info = {
            "impulse": np.asarray(imp.impulse, dtype=float),
            "trailing_foot_velocity": np.asarray(imp.trailing_foot_velocity, dtype=float),
            "normal_ok": bool(imp.normal_ok),
            "friction_ok": bool(imp.friction_ok),
            "liftoff_ok": bool(imp.liftoff_ok),
            "valid": bool(imp.valid),
            "x_minus": np.array(x, dtype=float),
            "x_plus": x_plus,
        }
        return x_plus.copy(), info

    def push(self, x: np.ndarray, impulse: float) -> tuple[np.ndarray, dict[str, Any]]:
        """Horizontal impulse P [N·s] at the hip joint centre with the stance foot pinned.

        ``dq⁺ = dq⁻ + M⁻¹ J_hipᵀ (P, 0)``, J_hip = ∂(hip x, hip z)/∂q (the first two rows of
        J_φ). The hip joint centre is a point of the HAT (pelvis), so the push acts on the
        trunk; the whole-body inertia (trunk included) is in M. The ground's reaction impulse
        at the stance foot follows from the extended momentum balance,
        ``Λ = (M_e Δq̇_e)[x, z] − (P, 0)``; the push is invalid when Λ pulls (Λ_z < 0) or
        leaves the friction cone (a failure, ``push_contact``, when the contact checks are on).
        """
        mu = self.options.ground_friction
        dyn = self.dynamics
        q, dq = x[:5], x[5:]
        dyn.set_state(q, dq)
        M, Jphi, Me = dyn.mass_matrix()
        P = np.array([impulse, 0.0])
        ddq = np.linalg.solve(M, Jphi[:2].T @ P)
        dq_plus = dq + ddq
        ground = (Me @ (Jphi @ ddq))[:2] - P
        valid = bool(ground[1] >= 0 and abs(ground[0]) <= mu * ground[1]) or bool(
            np.allclose(ground, 0.0, atol=1e-12)
        )
        info = {
            "impulse": float(impulse),
            "ground_impulse": ground,
            "valid": valid,
            "x_minus": np.array(x, dtype=float),
            "x_plus": np.concatenate([q, dq_plus]),
        }
        return info["x_plus"].copy(), info
