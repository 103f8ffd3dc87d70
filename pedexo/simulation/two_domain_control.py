"""The controller of a two-domain gait: the phase law in single support, and a double-support
law that uses the domain's full actuation.

In double support both feet are on the ground: the biped has three degrees of freedom and four
actuators. :class:`~pedexo.simulation.controllers.FeedforwardPD` tracks four joint outputs
there, one more than the closed chain can follow, so its PD terms fight the chain and set the
internal force between the feet by accident. On the rigid model the two-domain gaits of ages 8
and 11 then slip at the end of their first double support (the trailing foot, as it unloads),
and age 6's after five steps (``docs/double_support_results.txt``). Setting the force split
alone is not enough: with it, the 8-year-old's walk diverged after six steps (its return map's
spectral radius was 3.1 when this law was developed), since the phase law leaves the speed to
the zero dynamics and the double support's closed chain damps nothing.

:class:`TwoDomainController` keeps :class:`FeedforwardPD` in single support. In double support
it gives

    u = u*(s) + A⁺ (c_x, c_z, c_p) + α n,

* u*(s): the gait's torques fed forward by phase;
* A (3 × 4): the map from the torques to the accelerations of the domain's three degrees of
  freedom, the hip's x, its height z and the torso pitch p (from the double-support KKT
  system, :meth:`~pedexo.dynamics.double_support.DoubleSupportModel.torque_response`); A⁺ its
  pseudo-inverse, the least torque for the corrections;
* the corrections, accelerations added to those of u*(s): c_x = k_v (ẋ*(x) − ẋ) drives the
  hip's forward rate to the gait's rate at the same hip position, which regulates the step's
  speed once per step (as the velocity-modulating output of human-inspired control: Ames, IEEE
  TAC 2014), and c = −ω² (y − y*(x)) − 2ω (ẏ − ẏ*(x)) drives the hip height and torso pitch to
  the gait's path (near the path, where u*(s) gives the path's own accelerations, the errors
  then decay critically damped); each joint's share at most ``max_correction``;
* α n: the direction of the torques that moves nothing (it only squeezes or spreads the feet),
  set so that both feet stay inside the gait's design friction cone with the least change
  (:meth:`~pedexo.dynamics.double_support.DoubleSupportModel.load_split`), and scaled down, if
  need be, to at most ``max_correction`` on each joint: the trailing foot's tangential force
  falls with its normal force as it unloads.

On the gait's own double support the corrections are zero (to the path splines' accuracy) and
α = 0, so u = u*(s). The law needs to know when both feet are down: a simulator calls
``on_contact(double_support)`` before each torque request (what a foot switch or a load cell
reports on hardware; :func:`~pedexo.simulation.double_support.simulate_double_support` and the
MuJoCo engine do). Until told otherwise it is in single support.

**Lift-off.** The double-support law does not track the trailing leg's joints (the closed
chain sets them), so at the lift-off they are off the single-support law's path: in MuJoCo by
about 1° at the swing knee, which the paper's stiff gains (3000 N·m/rad) answered with a
single tick of 75 N·m at age 6 (48 N·m at age 8, 38 N·m at age 11). So the single-support
law starts from where the leg is: its PD torque at the lift-off, u_PD(s₀) = P e₀ + D ė₀, is
faded out over the next ``liftoff_window`` w of phase, u = u*(s) + P e + D ė − b(σ) u_PD(s₀),
with σ = (s − s₀)/w and b = 1 − 3σ² + 2σ³ (1 at the lift-off, 0 from σ = 1 on, both with
zero slope): the torque goes on from the feed-forward, and the PD takes over as the initial
error fades (a bumpless transfer). On the rigid model, which lifts off on the path,
u_PD(s₀) ≈ 0.5 N·m.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from ..dynamics import BipedModel
from ..dynamics.double_support import DoubleSupportModel
from ..errors import InvalidInputError, OutOfRangeError
from ..gait import GaitOptions
from ..gait.double_support import MultiDomainGait
from ..gait.parametric import design_pivots
from .controllers import FeedforwardPD

__all__ = ["TwoDomainController"]

DEFAULT_LIFTOFF_WINDOW = 0.1
"""Phase width w over which :class:`TwoDomainController` fades out the single-support PD torque
of the lift-off (see the module)."""

DEFAULT_DESIGN_FRICTION = 0.4
"""μ of the load split when the gait's options carry no design friction (GaitOptions' default)."""


class TwoDomainController:
    """``u = controller(q, dq)`` of a two-domain gait (see the module).

    Args:
        gait: the :class:`~pedexo.gait.double_support.MultiDomainGait`.
        model: the model whose kinematics and dynamics the law uses (default: the gait's).
        frequency: ω [rad/s] of the hip height's and torso pitch's error dynamics in double
            support, in (0, 200].
        speed_gain: k_v [1/s] of the hip's forward rate in double support, in [0, 200].
        friction: μ of the feet's cones in the load split, in (0, 2]; default the gait's
            design friction.
        max_correction: [N·m] the most that each joint's correction A⁺(…), and separately
            the load split α n, may add to u*(s), in [0, 1000]. A compliant contact's landing
            takes a few milliseconds in which the velocities are still jumping (in MuJoCo,
            3 ms); unbounded, the law answered that with single ticks of up to 115 N·m at the
            8-year-old's landings when it was developed.
        single: the single-support controller; default :class:`FeedforwardPD` of the
            concatenated gait (the paper's gains).
        liftoff_window: w [-], the phase over which the lift-off's PD torque fades out (see
            the module), in [0, 1]; 0: none.

    Attributes:
        double_support: both feet are on the ground (set by :meth:`on_contact`).
    """

    def __init__(
        self,
        gait: MultiDomainGait,
        model: BipedModel | None = None,
        *,
        frequency: float = 30.0,
        speed_gain: float = 10.0,
        friction: float | None = None,
        max_correction: float = 20.0,
        single: FeedforwardPD | None = None,
        liftoff_window: float = DEFAULT_LIFTOFF_WINDOW,
    ) -> None:
        if not isinstance(gait, MultiDomainGait):
            raise InvalidInputError(
                "gait", type(gait).__name__, "a MultiDomainGait (optimize_multidomain_gait)"
            )
        OutOfRangeError.check("frequency", frequency, 0.0, 200.0, "rad/s", low_open=True)
        OutOfRangeError.check("speed_gain", speed_gain, 0.0, 200.0, "1/s")
        OutOfRangeError.check("max_correction", max_correction, 0.0, 1000.0, "N·m")
        OutOfRangeError.check("liftoff_window", liftoff_window, 0.0, 1.0, "")
        if friction is None:
            friction = gait.options.get("design_friction") or gait.options.get("friction")
            friction = DEFAULT_DESIGN_FRICTION if friction is None else friction
        OutOfRangeError.check("friction", friction, 0.0, 2.0, "", low_open=True)
        self._init_kwargs: dict[str, Any] = {
            "gait": gait,
            "model": model,
            "frequency": frequency,
            "speed_gain": speed_gain,
            "friction": friction,
            "max_correction": max_correction,
            "single": single,
            "liftoff_window": liftoff_window,
        }
        self.gait = gait
        self.model = gait.gait.model if model is None else model
        self.single = FeedforwardPD(gait.gait, model=self.model) if single is None else single
        self.frequency, self.speed_gain, self.friction = (
            float(frequency),
            float(speed_gain),
            float(friction),
        )
        self.max_correction = float(max_correction)
        self.liftoff_window = float(liftoff_window)
        # the domain as the gait was designed: arcs that go on past the soles when the optimizer
        # held the contacts on them (pedexo.gait.parametric.design_pivots)
        design = GaitOptions.from_dict(gait.gait.options)
        self.double = DoubleSupportModel(self.model, pivots=design_pivots(design))
        self.double_support = False
        self._path = _double_support_path(self.model, gait)
        self._lifted = False  # a lift-off reported, its PD torque not yet taken
        self._fade: tuple[float, np.ndarray] | None = None  # (s₀, u_PD(s₀)) of the last lift-off

    def on_contact(self, double_support: bool) -> None:
        """The simulator's (or the foot switches') report: both feet are on the ground."""
        double_support = bool(double_support)
        if self.double_support and not double_support and self.liftoff_window > 0:
            self._lifted = True
        elif double_support:
            self._lifted, self._fade = False, None
        self.double_support = double_support

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torques u (4,) [N·m] at the pinned state (q, dq), in the reported domain."""
        if self.double_support:
            return self.double_support_torques(q, dq)
        u = np.asarray(self.single(q, dq), dtype=float)
        if not self._lifted and self._fade is None:
            return u
        s = self.single.phase(q, dq)[0]
        fade = self._fade
        if fade is None:  # the first state after the lift-off
            self._lifted = False
            fade = self._fade = (s, u - self.single.feedforward(s))
        s0, u_pd = fade
        # kept to the next double support, so that the law stays a function of the state:
        # an integrator's trial state past the window must not change a later one's torque
        sigma = (s - s0) / self.liftoff_window
        if sigma >= 1.0:
            return u
        sigma = max(sigma, 0.0)
        return u - (1.0 - sigma * sigma * (3.0 - 2.0 * sigma)) * u_pd

    def double_support_torques(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The double-support law of the module at (q, dq) [N·m]."""
        single = self.single
        # the solution is affine in u: its kinematics give the phase θ = x before u*(θ) is known
        sol, S, qe, dqe = self.double.torque_response(q, dq, np.zeros(4))
        x, x_rate = qe[0], dqe[0]
        s = (x - single.theta_min) / single.theta_span
        u_ff = single.feedforward(float(np.clip(s, 0.0, 1.0)))
        sol = sol + S @ u_ff
        rate, height, pitch = self._path
        at = float(np.clip(x, rate.x[0], rate.x[-1]))
        w = self.frequency
        correction = [self.speed_gain * (float(rate(at)) - x_rate)]
        for path, k in ((height, 1), (pitch, 2)):
            error = qe[k] - float(path(at))
            error_rate = dqe[k] - float(path(at, 1)) * x_rate
            correction.append(-w * w * error - 2.0 * w * error_rate)
        du = np.linalg.lstsq(S[:3], np.asarray(correction), rcond=None)[0]
        limit = self.max_correction
        du = np.clip(du, -limit, limit)
        u = u_ff + du
        split = self.double.split(u, sol + S @ du, S, self.friction)[0] - u  # α n
        largest = float(np.max(np.abs(split)))
        if largest > limit:  # scaled along n: it still moves nothing
            split *= limit / largest
        return u + split

    def reset(self) -> None:
        """Single support until told otherwise (no lift-off to fade)."""
        self.double_support = False
        self._lifted, self._fade = False, None

    def describe(self) -> dict[str, Any]:
        """JSON-ready summary: the law, its gains and the single-support controller's own."""
        return {
            "name": "TwoDomainController",
            "frequency": self.frequency,
            "speed_gain": self.speed_gain,
            "friction": self.friction,
            "max_correction": self.max_correction,
            "liftoff_window": self.liftoff_window,
            "single_support": self.single.describe(),
        }

    def __getstate__(self) -> dict[str, Any]:
        """A pickle keeps the constructor's arguments, the reported domain and a lift-off's
        fade; the splines and Pinocchio's data are rebuilt."""
        fade = self._fade
        return {
            **self._init_kwargs,
            "double_support": self.double_support,
            "liftoff": (self._lifted, None if fade is None else (fade[0], fade[1].tolist())),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        gait, double_support = state.pop("gait"), state.pop("double_support", False)
        lifted, fade = state.pop("liftoff", (False, None))
        self.__init__(gait, **state)  # type: ignore[misc]
        self.double_support = double_support
        self._lifted = lifted
        self._fade = None if fade is None else (fade[0], np.array(fade[1], dtype=float))

    def __repr__(self) -> str:
        return (
            f"TwoDomainController(frequency={self.frequency:g}, speed_gain={self.speed_gain:g}, "
            f"friction={self.friction:g})"
        )


def _double_support_path(
    model: BipedModel, gait: MultiDomainGait
) -> tuple[CubicSpline, CubicSpline, CubicSpline]:
    """The gait's double support as functions of the hip's forward position x [m] over the
    leading foot: its forward rate ẋ*(x) [m/s], its height z*(x) [m] and the torso pitch
    p*(x) [rad] (cubic splines through the collocation samples)."""
    n = len(gait.t_ds)
    states = [model.extended_state(q, dq) for q, dq in zip(gait.gait.q[:n], gait.gait.dq[:n])]
    qe = np.array([s[0] for s in states]).reshape(n, 7)
    dqe = np.array([s[1] for s in states]).reshape(n, 7)
    x = qe[:, 0]
    if n < 2 or not np.all(np.diff(x) > 0):
        raise InvalidInputError(
            "gait", "a double support whose hip does not move forward", "x increasing"
        )
    return CubicSpline(x, dqe[:, 0]), CubicSpline(x, qe[:, 1]), CubicSpline(x, qe[:, 2])
