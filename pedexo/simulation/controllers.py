"""Controllers: the public controller protocol and the feedback laws that drive the biped onto
the gait's zero-dynamics manifold (Section 5).

**The protocol.** A controller is any callable ``u = controller(q, dq)``: the four actuated
torques u (4,) [N·m] (stance hip, stance knee, swing hip, swing knee) at the pinned state of
the current stance leg, q (5,) [rad] = (torso pitch, stance hip, stance knee, swing hip, swing
knee) and dq (5,) [rad/s] (:data:`pedexo.conventions.COORDINATES`; hip extension, knee flexion
and forward pitch positive). The roles swap at every impact: after heel strike the leg that
landed is the stance leg. That is all a controller needs to run in another simulator or on
hardware, given the joint angles and the torso pitch.

Optional parts of the protocol, which :func:`pedexo.simulate` uses when present:

* :class:`PhaseController`: ``model`` (the :class:`~pedexo.BipedModel` whose kinematics measure
  the phase θ, the hip's horizontal position over the stance foot) and
  ``torque_at_phase(x, θ, θ̇)``, the same torques with θ [m] and θ̇ [m/s] given. The simulator
  already has θ from its dynamics, so when the controller's model has the same kinematics
  (:meth:`~pedexo.BipedModel.same_kinematics`) it calls this instead of ``controller(q, dq)``.
  ``torques_at_phases(X, θ, θ̇)``, for (n, 10) states at once, is optional too.
* ``reset()``: called once before a simulation starts; ``on_impact(x_minus, x_plus)``: called
  after every impact with the pre- and post-impact (relabelled) states (10,). For controllers
  with memory; the laws here have none.
* ``on_contact(double_support)``: called before each torque request by the two-domain
  simulators (:func:`~pedexo.simulation.double_support.simulate_double_support`, and MuJoCo from
  the trailing foot's contact): whether both feet are on the ground, as a foot switch reports
  it (:class:`~pedexo.simulation.two_domain_control.TwoDomainController` uses it).
* ``describe()``: a JSON-ready summary (name, gains) stored in result files.
* Derivatives, for the Poincaré analysis's exact sensitivities
  (:mod:`pedexo.simulation.sensitivity`): a :class:`PhaseController` may give
  ``torque_derivatives_at_phase(x, θ, θ̇)`` → (∂u/∂x at fixed θ, θ̇ (4 × 10), ∂u/∂θ (4,),
  ∂u/∂θ̇ (4,)), any controller ``jacobian(q, dq)`` → du/dx (4 × 10); without either the
  analysis differentiates the controller by finite differences (and says so).
  ``phase_breakpoints()`` → the phases θ [m] where the law is not smooth (its knots), where
  the variational integrator ends a step.

**The laws.** Both act on the same virtual constraints: the actuated joints q_a should follow
``h(s(q))``, the gait's manifold (:class:`~pedexo.gait.Manifold`) over the normalized phase
``s = (θ − θ_min) / (θ_max − θ_min)`` (16).

* :class:`PhasePD` is the paper's phase-based PD law (18): ``u = P e + D ė`` with
  ``e = h(s) − q_a`` and ``ė = dh/ds · ṡ − q̇_a``.
* :class:`FeedforwardPD` adds the optimized torques, fed forward by phase: ``u = u*(s) + P e +
  D ė``. It keeps the optimized contact forces (the ground never has to pull) and the
  optimized period; it is :func:`default_controller`, the law :func:`pedexo.simulate` uses
  when none is given (device mode). :class:`PhasePD` alone is paper mode.
* :class:`~pedexo.simulation.iofl.IOFL` (:mod:`pedexo.simulation.iofl`) is input–output
  feedback linearization of ``y = q_a − h(s)``: the torques that make ``ÿ = −k_p y − k_d ẏ``
  exactly on the model (the closed loop the optimization's zero dynamics assume).
"""

from __future__ import annotations

import bisect
from abc import ABC, abstractmethod
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..dynamics import BipedModel, PinnedDynamics
from ..errors import InvalidInputError
from ..gait import Gait, Manifold
from ..paper import PAPER_D, PAPER_P

__all__ = [
    "DEFAULT_IMPACT_WINDOW",
    "PAPER_D",
    "PAPER_P",
    "Controller",
    "FeedforwardPD",
    "ManifoldController",
    "PhaseController",
    "PhasePD",
    "default_controller",
    "diagonal_gain",
]


@runtime_checkable
class Controller(Protocol):
    """``u = controller(q, dq)``: torques (4,) [N·m] at the pinned state (5,), (5,)."""

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class PhaseController(Controller, Protocol):
    """A :class:`Controller` that also takes the phase it would measure (see the module)."""

    model: BipedModel

    def torque_at_phase(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """u (4,) at the state x = (q, dq) (10,), θ [m] and θ̇ [m/s] measured on ``model``."""
        ...


class _PhaseTorque(Protocol):
    """``u(x, θ, θ̇)`` with the parameter names of ``torque_at_phase`` (its fast closures)."""

    def __call__(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray: ...


def diagonal_gain(name: str, value: Any, default: Any) -> np.ndarray:
    """A diagonal gain as a (4,) vector (from a scalar, 4 numbers or a diagonal 4 × 4)."""
    g = np.asarray(default if value is None else value, dtype=float)
    if g.ndim == 0:
        g = np.full(4, float(g))
    elif g.shape == (4, 4):
        if np.any(g - np.diag(np.diag(g))):
            raise InvalidInputError(name, value, "a diagonal gain matrix")
        g = np.diag(g).copy()
    if g.shape != (4,) or not np.all(np.isfinite(g)):
        raise InvalidInputError(name, value, "a number, 4 numbers or a diagonal 4 x 4 matrix")
    return g


class ManifoldController(ABC):
    """Base of the manifold-tracking laws: the gait's manifold and the phase of a model.

    A subclass implements :meth:`torque_at_phase` and :meth:`describe`; calling the instance
    measures the phase on :attr:`model` first (the protocol's ``u = controller(q, dq)``).

    Attributes:
        gait: the tracked gait; model: the model that measures θ(q) (default the gait's);
        manifold: h(s) (:class:`~pedexo.gait.Manifold`); theta_min, theta_max: θ at s = 0, 1.
    """

    name = "controller"

    def __init__(self, gait: Gait, model: BipedModel | None, smooth: bool = False):
        self._init_kwargs: dict[str, Any] = {}
        self.gait = gait
        self.model = gait.model if model is None else model
        self.manifold = Manifold(gait, smooth=smooth)
        low, high = gait.phase_range
        self.theta_min, self.theta_max = float(low), float(high)
        self._span = float(high - low)
        if not self._span > 0:
            raise InvalidInputError("gait", f"θ range {low}..{high}", "θ_max > θ_min")
        self.dynamics = PinnedDynamics(self.model)

    @property
    def theta_span(self) -> float:
        """θ_max − θ_min: the phase variable's range over the step [rad]; s = (θ − θ_min) /
        θ_span."""
        return self._span

    def phase(self, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
        """(s, ṡ) of the state [-, 1/s]."""
        theta, theta_dot = self.dynamics.set_state(np.asarray(q, float), np.asarray(dq, float))
        return (theta - self.theta_min) / self._span, theta_dot / self._span

    def error(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(e, ė) = (h(s) − q_a, dh/ds·ṡ − q̇_a) (4,) each [rad, rad/s]: desired minus actual."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        s, s_dot = self.phase(q, dq)
        h, dh, _ = self.manifold.evaluate(s)
        return h - q[1:], dh * s_dot - dq[1:]

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Torques u (4,) [N·m] at the pinned state (q, dq)."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        theta, theta_dot = self.dynamics.set_state(q, dq)
        return self.torque_at_phase(np.concatenate((q, dq)), theta, theta_dot)

    @abstractmethod
    def torque_at_phase(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """u (4,) [N·m] at x = (q, dq) (10,) with the phase θ [m] and its rate θ̇ [m/s]."""

    def phase_breakpoints(self) -> np.ndarray:
        """Phases θ [m] (sorted) where the torques are not smooth: the manifold's knots."""
        return self.theta_min + self._span * self.manifold.knots

    def __getstate__(self) -> dict[str, Any]:
        """A pickle keeps the constructor's arguments; tables and closures are rebuilt."""
        return dict(self._init_kwargs)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state)  # type: ignore[misc]

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """Name and gains, JSON-ready."""


class PhasePD(ManifoldController):
    """The phase-based PD law of equation (18): ``u = P e + D ė``.

    With the PD law alone, the tracking error has to carry the torque the gait needs:
    ``e ≈ u*/P``. At the paper's gains (9000 … 3000 N·m/rad) and the 8-year-old's optimized
    torques that predicts 0.12–0.14 deg RMS, and the simulation gives 0.13–0.16 deg: ten times
    less than the paper's 0.77–1.42 deg. At P/10 the prediction is 1.2–1.4 deg and the
    simulation gives 0.7–2.5 deg with a 0.533 s steady period, close to the paper's 0.538 s:
    the paper's Section 6 results are consistent with gains ten times smaller than stated
    (``scripts/gain_tracking.py``). The law gives u = 0 on the manifold, in particular just
    after an impact, where the gait needs torques to keep the stance foot on the ground:
    the walk is then not contact-valid (:class:`FeedforwardPD` is).

    Args:
        gait: the gait whose manifold h(s) is tracked.
        P: proportional gains [N·m/rad] (a number, 4 numbers or a diagonal matrix), default the
            paper's (9000, 6000, 4500, 3000) for stance hip, stance knee, swing hip, swing knee.
        D: derivative gains [N·m·s/rad], default 15 on every joint.
        model: the model that measures the phase θ(q) (default ``gait.model``).
        smooth: track the C² quintic manifold instead of the gait's cubic one (see
            :class:`Manifold`).
    """

    name = "pd"

    def __init__(
        self,
        gait: Gait,
        P: Any = None,
        D: Any = None,
        *,
        model: BipedModel | None = None,
        smooth: bool = False,
    ):
        super().__init__(gait, model, smooth)
        self._init_kwargs = {"gait": gait, "P": P, "D": D, "model": model, "smooth": smooth}
        self.P = diagonal_gain("P", P, PAPER_P)
        self.D = diagonal_gain("D", D, PAPER_D)
        # u = w @ W[i] with w = (d^k .. 1, k d^(k-1) ṡ .. ṡ, 0, q, dq): one product per call
        c = self.manifold.coefficients
        m = c.shape[1]
        W = np.zeros((len(c), 2 * m + 10, 4))
        W[:, 0:m] = c * self.P
        W[:, m : 2 * m] = c * self.D
        W[:, 2 * m + 1 : 2 * m + 5] = -np.diag(self.P)
        W[:, 2 * m + 6 : 2 * m + 10] = -np.diag(self.D)
        self._W = W
        self._m = m
        self._w = np.zeros(2 * m + 10)
        self._knots = self.manifold.knot_list
        du_dx = np.zeros((4, 10))  # ∂u/∂x at fixed phase: −P on q_a, −D on dq_a
        du_dx[:, 1:5] = -np.diag(self.P)
        du_dx[:, 6:10] = -np.diag(self.D)
        du_dx.flags.writeable = False
        self._du_dx = du_dx
        self._fast = self._make_fast()
        self.torque_at_phase = self._fast  # type: ignore[method-assign]  # the inner loop

    def _make_fast(self) -> _PhaseTorque:
        """u(x, θ, θ̇) as a closure over the tables (:meth:`torque_at_phase` of an instance:
        the simulation's inner loop)."""
        knots, w, W = self._knots, self._w, self._W
        theta_min, span = self.theta_min, self._span
        bisect_right = bisect.bisect_right
        w_x = w[2 * self._m + 0 :]

        if self._m == 4:

            def fast(x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
                s = (theta - theta_min) / span
                sd = theta_dot / span
                i = bisect_right(knots, s)
                d = s - knots[i - 1 if i > 0 else 0]
                dd = d * d
                w[0], w[1], w[2], w[3] = dd * d, dd, d, 1.0
                w[4], w[5], w[6] = 3.0 * dd * sd, 2.0 * d * sd, sd
                w_x[:] = x
                return w @ W[i]

        else:

            def fast(x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
                s = (theta - theta_min) / span
                sd = theta_dot / span
                i = bisect_right(knots, s)
                d = s - knots[i - 1 if i > 0 else 0]
                dd = d * d
                d3 = dd * d
                w[0], w[1], w[2], w[3], w[4], w[5] = d3 * dd, dd * dd, d3, dd, d, 1.0
                w[6], w[7], w[8] = 5.0 * dd * dd * sd, 4.0 * d3 * sd, 3.0 * dd * sd
                w[9], w[10] = 2.0 * d * sd, sd
                w_x[:] = x
                return w @ W[i]

        return fast

    def torque_at_phase(self, x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
        """u (4,) [N·m] at x = (q, dq) (10,) with the phase θ [m] and its rate θ̇ [m/s]."""
        return self._fast(x, theta, theta_dot)

    def torque_derivatives_at_phase(
        self, x: np.ndarray, theta: float, theta_dot: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(∂u/∂x at fixed θ, θ̇ (4 × 10, read-only) [N·m per unit of x], ∂u/∂θ (4,) [N],
        ∂u/∂θ̇ (4,) [N·s]) of (18): ∂u/∂θ = (P h′ + D h″ ṡ)/Δθ, ∂u/∂θ̇ = D h′/Δθ."""
        span = self._span
        s = (theta - self.theta_min) / span
        i = bisect.bisect_right(self._knots, s)
        d = s - self._knots[i - 1 if i > 0 else 0]
        dd = d * d
        basis: tuple[tuple[float, ...], ...]
        if self._m == 4:  # coefficients of (d³, d², d, 1)
            basis = ((3.0 * dd, 2.0 * d, 1.0, 0.0), (6.0 * d, 2.0, 0.0, 0.0))
        else:  # (d⁵, ..., 1)
            d3 = dd * d
            basis = (
                (5.0 * dd * dd, 4.0 * d3, 3.0 * dd, 2.0 * d, 1.0, 0.0),
                (20.0 * d3, 12.0 * dd, 6.0 * d, 2.0, 0.0, 0.0),
            )
        dh, d2h = np.array(basis) @ self.manifold.coefficients[i]
        return (
            self._du_dx,
            (self.P * dh + self.D * d2h * (theta_dot / span)) / span,
            (self.D * dh / span),
        )

    def torques_at_phases(
        self,
        X: np.ndarray,
        theta: np.ndarray,
        theta_dot: np.ndarray,
    ) -> np.ndarray:
        """u (n, 4) at the states X (n, 10) with their phases θ and rates θ̇ (n,)."""
        s = (theta - self.theta_min) / self._span
        sd = theta_dot / self._span
        i = np.searchsorted(self.manifold.knots, s, side="right")
        d = s - self.manifold.knots[np.maximum(i - 1, 0)]
        m = self._m
        powers = np.arange(m - 1, -1, -1)
        value = d[:, None] ** powers
        rate = np.zeros_like(value)
        rate[:, :-1] = powers[:-1] * d[:, None] ** (powers[:-1] - 1) * sd[:, None]
        w = np.hstack([value, rate, X])
        return np.einsum("nk,nkj->nj", w, self._W[i])

    def describe(self) -> dict[str, Any]:
        """Name and gains, JSON-ready."""
        return {
            "name": self.name,
            "P": self.P.tolist(),
            "D": self.D.tolist(),
            "smooth_manifold": self.manifold.smooth,
        }

    def __repr__(self) -> str:
        return f"PhasePD(P={self.P.tolist()}, D={self.D.tolist()})"


DEFAULT_IMPACT_WINDOW = 0.02
"""Phase width over which :class:`FeedforwardPD` fades its PD part in after an impact."""


class FeedforwardPD(PhasePD):
    """The optimized torques fed forward by phase plus the phase-based PD law (18):
    ``u = u*(s) + P e + D ė`` (the default controller).

    ``u*(s)`` interpolates the gait's torques linearly over its phase samples s_k (held at
    the end values outside [0, 1]), evaluated at the *measured* phase s(q), not at time. On
    the gait's manifold (e = ė = 0) the controller gives exactly the optimized torques, hence
    the optimized contact forces: at the post-impact state the stance foot is pressed into
    the ground with the optimizer's margins (normal force, friction, no lift-off), where the
    PD law alone gives u = 0 and the ground would have to pull. The PD part corrects the
    departures only: the tracking error no longer has to be ``u*/P``, and the RMS errors drop
    to about 0.001–0.003 deg (continuous control) or 0.01–0.04 deg (1 kHz sampling).

    ``impact_window`` w (phase units): the PD part is faded in linearly over s ∈ [0, w] after
    the impact, ``u = u*(s) + min(s/w, 1) (P e + D ė)`` (0: off). A real landing is not
    instantaneous (a shod foot takes milliseconds to stop): while it lasts, the joint rates
    are half-way through their jump and the velocity errors ė are large and meaningless; a PD
    law that reacts to them during the landing changes the landing itself (the idea of
    impact-invariant control, Yang & Posa, IROS 2021). The fade-in is a function of the
    state (the phase), so the controller stays a callable of (q, dq); on the rigid model,
    whose post-impact state lies on the manifold (e = ė = 0), it changes nothing.

    Gains: the paper's by default. P × 0.3 works as well in both engines; at P × 0.1 the walk
    drifts in MuJoCo (period +8.6 %, step length −3.3 %).

    Args: as :class:`PhasePD`; ``feedforward_scale`` multiplies u*(s) (1: full feedforward;
        0: the law (18)); ``impact_window``: w above (default :data:`DEFAULT_IMPACT_WINDOW`).
    """

    name = "ff-pd"

    def __init__(
        self,
        gait: Gait,
        P: Any = None,
        D: Any = None,
        *,
        model: BipedModel | None = None,
        smooth: bool = False,
        feedforward_scale: float = 1.0,
        impact_window: float = DEFAULT_IMPACT_WINDOW,
    ):
        super().__init__(gait, P, D, model=model, smooth=smooth)
        self._init_kwargs.update(feedforward_scale=feedforward_scale, impact_window=impact_window)
        self.feedforward_scale = float(feedforward_scale)
        self.impact_window = float(impact_window)
        if not self.impact_window >= 0:
            raise InvalidInputError("impact_window", impact_window, "a phase width >= 0")
        s = np.asarray(gait.s, dtype=float)
        keep = np.concatenate([[True], np.diff(s) > 0])  # strictly increasing knots
        self._ff_s = s[keep]
        self._ff_u = np.ascontiguousarray(
            np.asarray(gait.u, dtype=float)[keep] * self.feedforward_scale
        )
        self._ff_slope = np.diff(self._ff_u, axis=0) / np.diff(self._ff_s)[:, None]
        self._ff_list = [float(v) for v in self._ff_s]
        self._pd_fast = self._fast
        self._fast = self._make_fast_ff(self._pd_fast)
        self.torque_at_phase = self._fast  # type: ignore[method-assign]

    @property
    def feedforward_phases(self) -> np.ndarray:
        """The phases s_k of the fed-forward torque samples (k,) [-], strictly increasing."""
        return self._ff_s

    @property
    def feedforward_torques(self) -> np.ndarray:
        """The fed-forward torques at :attr:`feedforward_phases` (k, 4) [N·m] (the gait's,
        times ``feedforward_scale``), linearly interpolated in s between them."""
        return self._ff_u

    def feedforward(self, s: float) -> np.ndarray:
        """u*(s) (4,) [N·m]."""
        knots, u = self._ff_list, self._ff_u
        if s <= knots[0]:
            return u[0].copy()
        if s >= knots[-1]:
            return u[-1].copy()
        i = bisect.bisect_right(knots, s) - 1
        return u[i] + self._ff_slope[i] * (s - knots[i])

    def _make_fast_ff(self, pd: _PhaseTorque) -> _PhaseTorque:
        knots, u, slope = self._ff_list, self._ff_u, self._ff_slope
        lo, hi = knots[0], knots[-1]
        u_lo, u_hi = u[0], u[-1]
        theta_min, span = self.theta_min, self._span
        bisect_right = bisect.bisect_right
        window = self.impact_window

        def fast(x: np.ndarray, theta: float, theta_dot: float) -> np.ndarray:
            s = (theta - theta_min) / span
            if s <= lo:
                ff = u_lo
            elif s >= hi:
                ff = u_hi
            else:
                i = bisect_right(knots, s) - 1
                ff = u[i] + slope[i] * (s - knots[i])
            if window > 0 and s < window:
                return max(s, 0.0) / window * pd(x, theta, theta_dot) + ff
            return pd(x, theta, theta_dot) + ff

        return fast

    def phase_breakpoints(self) -> np.ndarray:
        """Phases θ [m] (sorted) where the torques are not smooth: the manifold's knots, the
        feedforward's samples, and the impact window's ends s = 0 and s = w."""
        s = np.concatenate([self.manifold.knots, self._ff_s, [0.0, self.impact_window]])
        return self.theta_min + self._span * np.unique(s)

    def torque_derivatives_at_phase(
        self, x: np.ndarray, theta: float, theta_dot: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(∂u/∂x at fixed θ, θ̇ (4 × 10), ∂u/∂θ (4,) [N], ∂u/∂θ̇ (4,) [N·s]) of
        u = u*(s) + φ(s) (P e + D ė), φ = min(max(s, 0)/w, 1) the impact window's fade-in."""
        du_dx, du_dth, du_dthd = super().torque_derivatives_at_phase(x, theta, theta_dot)
        span, knots, w = self._span, self._ff_list, self.impact_window
        s = (theta - self.theta_min) / span
        ff_slope = 0.0
        if knots[0] < s < knots[-1]:
            ff_slope = self._ff_slope[bisect.bisect_right(knots, s) - 1] / span
        if w > 0 and s < w:
            phi = max(s, 0.0) / w
            fade = self._pd_fast(x, theta, theta_dot) / (w * span) if s > 0 else 0.0
            return phi * du_dx, phi * du_dth + fade + ff_slope, phi * du_dthd
        return du_dx, du_dth + ff_slope, du_dthd

    def torques_at_phases(
        self, X: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray
    ) -> np.ndarray:
        """u (n, 4) at the states X (n, 10) with their phases θ and rates θ̇ (n,)."""
        s = (np.asarray(theta) - self.theta_min) / self._span
        ff = np.column_stack([np.interp(s, self._ff_s, self._ff_u[:, j]) for j in range(4)])
        pd = super().torques_at_phases(X, theta, theta_dot)
        if self.impact_window > 0:
            pd = pd * np.clip(s / self.impact_window, 0.0, 1.0)[:, None]
        return pd + ff

    def describe(self) -> dict[str, Any]:
        """Name, gains, the feedforward scale and the impact window, JSON-ready."""
        return {
            **super().describe(),
            "feedforward_scale": self.feedforward_scale,
            "impact_window": self.impact_window,
        }

    def __repr__(self) -> str:
        return (
            f"FeedforwardPD(P={self.P.tolist()}, D={self.D.tolist()}, "
            f"feedforward_scale={self.feedforward_scale:g}, impact_window={self.impact_window:g})"
        )


def default_controller(gait: Gait) -> ManifoldController:
    """The controller :func:`pedexo.simulate` uses when none is given: :class:`FeedforwardPD`
    (the gait's torques fed forward by phase, plus the paper's PD law and gains)."""
    return FeedforwardPD(gait)
