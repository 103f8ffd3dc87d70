"""Feedback laws that drive the biped onto the gait's zero-dynamics manifold (Section 5).

Both controllers act on the same virtual constraints: the four actuated joints q_a = (stance
hip, stance knee, swing hip, swing knee) should follow ``h(s(q))``, the gait's manifold over
the normalized phase ``s = (θ − θ_min) / (θ_max − θ_min)`` (16), θ being the hip's horizontal
position relative to the stance foot.

* :class:`PhasePD` is the paper's phase-based PD law (18): ``u = P e + D ė`` with
  ``e = h(s) − q_a`` and ``ė = dh/ds · ṡ − q̇_a``.
* :class:`IOFL` is input–output feedback linearization of ``y = q_a − h(s)``: the torques
  that make ``ÿ = −k_p y − k_d ẏ`` exactly on the model (the closed loop the optimization's
  zero dynamics assume).

A controller is any callable ``controller(q, dq) -> u`` (4,) [N·m] of the pinned state; these
two also expose :meth:`~PhasePD.error` and a :meth:`~PhasePD.describe` summary for files.

Outside s ∈ [0, 1] (a step that runs longer or starts earlier than the gait's) the manifold is
extended beyond its ends (see :class:`Manifold`), so the reference and its rate stay
continuous.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InvalidInputError, PedexoError

if TYPE_CHECKING:  # pragma: no cover
    from .biped import BipedModel
    from .gait import Gait

__all__ = ["IOFL", "PAPER_D", "PAPER_P", "Manifold", "PhasePD"]

PAPER_P = (9000.0, 6000.0, 4500.0, 3000.0)
"""The paper's proportional gains (Section 6) [N·m/rad]: stance hip, stance knee, swing hip,
swing knee."""
PAPER_D = 15.0
"""The paper's derivative gain on every joint (Section 6) [N·m·s/rad]."""


class Manifold:
    """Fast evaluation of the gait's manifold h(s) and its first two derivatives.

    ``smooth=False``: the same cubic Hermite pieces as :meth:`pedexo.Gait.h` (knots at the
    gait's samples, values ``gait.h(s_k)`` and slopes ``gait.dh(s_k)``), C¹: d²h/ds² jumps at
    the knots. ``smooth=True``: quintic Hermite pieces through the same values and slopes that
    also match the second derivatives of the optimized motion, d²h/ds² = (q̈_a − h′ s̈)/ṡ²
    (s̈ from θ̈ = ∇θ·q̈ + q̇ᵀ∇²θ q̇): C², so that a controller feeding d²h/ds² forward
    (input–output linearization) has continuous torques, and on the samples it reproduces the
    gait's accelerations (the cubic does not: near the step's start, where the samples are
    dense and the motion changes fast, its curvature is off); it departs from the cubic by
    about 1e-3 deg on the 8-year-old's gait. Outside [s_0, s_n] = [0, 1] the manifold is
    extended by the end pieces' second-order Taylor polynomials (value, slope and curvature
    continue; Gait.h extrapolates the cubic end pieces themselves, which differs by the cubic
    term only). The closed loop visits both sides every step when its steps are longer than
    the gait's (post-impact s < 0, pre-impact s > 1), and the paper's stiff PD law is
    sensitive to this choice: a linear extension changes its periodic orbit.

    Attributes:
        knots: the knots s_k (n + 1,).
        coefficients: (n + 2, k + 1, 4) with k = 3 or 5: for the table entry
            i = bisect_right(knots, s), the coefficients of (d^k, ..., d, 1) per joint with
            d = s − knots[max(i − 1, 0)]; entries 0 and n + 1 are the quadratic extensions.
        smooth: which interpolation.
    """

    def __init__(self, gait: Gait, *, smooth: bool = False):
        from scipy.interpolate import BPoly, CubicHermiteSpline, PPoly

        s = np.asarray(gait.s, dtype=float)
        self.smooth = bool(smooth)
        values, slopes = gait.h(s), gait.dh(s)
        spline = CubicHermiteSpline(s, values, slopes)
        if smooth:
            curvature = _manifold_curvature(gait, slopes)
            spline = PPoly.from_bernstein_basis(
                BPoly.from_derivatives(s, np.stack([values, slopes, curvature], axis=1))
            )
        self.order = spline.c.shape[0] - 1
        self.knots = np.asarray(spline.x, dtype=float)
        self._x = [float(v) for v in self.knots]
        inner = np.transpose(spline.c, (1, 0, 2))  # (n, k + 1, 4)
        k = self.order
        lo = np.zeros((1, k + 1, 4))
        lo[0, k - 1], lo[0, k] = slopes[0], values[0]
        hi = np.zeros((1, k + 1, 4))
        hi[0, k - 1], hi[0, k] = slopes[-1], values[-1]
        # quadratic extensions: the end pieces' second-order Taylor polynomials (C² there)
        lo[0, k - 2] = 0.5 * spline(s[0], 2)
        hi[0, k - 2] = 0.5 * spline(s[-1], 2)
        self.coefficients = np.ascontiguousarray(np.concatenate([lo, inner, hi]))
        self.s_low, self.s_high = self._x[0], self._x[-1]

    def locate(self, s: float) -> tuple[int, float]:
        """(table entry i, local coordinate d) of the phase s."""
        i = bisect.bisect_right(self._x, s)
        return i, s - self._x[i - 1 if i > 0 else 0]

    def evaluate(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, dh/ds, d²h/ds²) at the phase s, each (4,) [rad]."""
        i, d = self.locate(float(s))
        d2 = d * d
        d3 = d2 * d
        if self.order == 3:
            basis = ((d3, d2, d, 1.0), (3.0 * d2, 2.0 * d, 1.0, 0.0), (6.0 * d, 2.0, 0.0, 0.0))
        else:
            basis = (
                (d3 * d2, d2 * d2, d3, d2, d, 1.0),
                (5.0 * d2 * d2, 4.0 * d3, 3.0 * d2, 2.0 * d, 1.0, 0.0),
                (20.0 * d3, 12.0 * d2, 6.0 * d, 2.0, 0.0, 0.0),
            )
        out = np.array(basis) @ self.coefficients[i]
        return out[0], out[1], out[2]

    def __call__(self, s: float | np.ndarray) -> np.ndarray:
        """h(s) (..., 4) [rad] for a phase or an array of phases."""
        s = np.asarray(s, dtype=float)
        return np.array([self.evaluate(v)[0] for v in s.ravel()]).reshape(*s.shape, 4)


def _manifold_curvature(gait: Gait, slopes: np.ndarray) -> np.ndarray:
    """d²h/ds² at the gait's samples from its accelerations (n, 4).

    q̇_a = h′ ṡ and q̈_a = h″ ṡ² + h′ s̈ give h″ = (q̈_a − h′ s̈)/ṡ², with ṡ = ∇θ·q̇/Δθ and
    s̈ = (∇θ·q̈ + q̇ᵀ∇²θ q̇)/Δθ (the last term by central differences of ∇θ along q̇).
    """
    model = gait.model
    low, high = gait.phase_range
    span = high - low
    out = np.empty_like(slopes)
    eps = 1e-6
    for k, (q, dq, ddq) in enumerate(zip(gait.q, gait.dq, gait.ddq)):
        grad = model.phase_gradient(q)
        curvature = (model.phase_gradient(q + eps * dq) - model.phase_gradient(q - eps * dq)) / (
            2 * eps
        )
        s_dot = float(grad @ dq) / span
        s_ddot = float(grad @ ddq + curvature @ dq) / span
        out[k] = (ddq[1:] - slopes[k] * s_ddot) / s_dot**2
    return out


def _gain(name: str, value: Any, default: Any) -> np.ndarray:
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


class _ManifoldController:
    """Shared state of the controllers: the gait's manifold and the phase of a model."""

    name = "controller"

    def __init__(self, gait: Gait, model: BipedModel | None, smooth: bool = False):
        from .simulation import _PinnedDynamics

        self.gait = gait
        self.model = gait.model if model is None else model
        self.manifold = Manifold(gait, smooth=smooth)
        low, high = gait.phase_range
        self.theta_min, self.theta_max = float(low), float(high)
        self._span = float(high - low)
        if not self._span > 0:
            raise InvalidInputError("gait", f"θ range {low}..{high}", "θ_max > θ_min")
        self._dynamics = _PinnedDynamics(self.model)

    def phase(self, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
        """(s, ṡ) of the state [-, 1/s]."""
        theta, theta_dot = self._dynamics.set_state(np.asarray(q, float), np.asarray(dq, float))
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
        theta, theta_dot = self._dynamics.set_state(q, dq)
        return self._torque(q, dq, theta, theta_dot)

    def _torque(self, q, dq, theta: float, theta_dot: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:  # pragma: no cover - overridden
        return {"name": self.name}


class PhasePD(_ManifoldController):
    """The phase-based PD law of equation (18): ``u = P e + D ė``.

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
        self.P = _gain("P", P, PAPER_P)
        self.D = _gain("D", D, PAPER_D)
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
        self._knots = self.manifold._x
        self._torque_state = self._make_fast()

    def _make_fast(self) -> Callable[[np.ndarray, float, float], np.ndarray]:
        """``_torque_state(x, θ, θ̇)``: u at the state x = (q, dq) (10,) with the phase θ and
        its rate θ̇ given (a closure over the tables: the simulation's inner loop)."""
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

    def _torque(self, q, dq, theta: float, theta_dot: float) -> np.ndarray:
        return self._torque_state(np.concatenate((q, dq)), theta, theta_dot)

    def _torque_batch(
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


class IOFL(_ManifoldController):
    """Input–output feedback linearization of the virtual constraints ``y = q_a − h(s(q))``.

    The outputs have relative degree two: ``ÿ = L_f² y + L_g L_f y · u``. The controller
    solves ``L_g L_f y · u = −k_p y − k_d ẏ − L_f² y`` with the decoupling matrix
    ``L_g L_f y = (H₀ − dh/ds · ∂s/∂q) M⁻¹ B`` (4 × 4) from the model's pinned dynamics
    (M, and C q̇ + G through Pinocchio's constrained dynamics with the stance foot a point
    contact). The defaults ``k_p = 1/ε²``, ``k_d = 2/ε`` with ε = 0.05 s make each output a
    critically damped second-order system with a double pole at −1/ε = −20 1/s (settling in
    ~4ε = 0.2 s, less than half a step).

    The manifold is the C² one (``smooth=True``, see :class:`Manifold`) by default, because the
    law feeds d²h/ds² forward: on the gait's C¹ cubic pieces the torques would jump at every
    knot.

    Args:
        gait: the gait whose manifold is tracked.
        model: the model used for the decoupling (default ``gait.model``).
        kp: proportional gain [1/s²] (number or 4 numbers); kd: derivative gain [1/s].
        epsilon: time constant ε [s] of the defaults, used when kp/kd are not given.
        smooth: which interpolation of the manifold.

    Raises:
        PedexoError: when called at a state where the decoupling matrix is singular.
    """

    name = "iofl"
    min_hadamard = 1e-10
    """Decoupling matrices with |det L| / Π‖L_j‖ below this count as singular."""

    def __init__(
        self,
        gait: Gait,
        model: BipedModel | None = None,
        kp: Any = None,
        kd: Any = None,
        *,
        epsilon: float = 0.05,
        smooth: bool = True,
    ):
        super().__init__(gait, model, smooth)
        if not epsilon > 0:
            raise InvalidInputError("epsilon", epsilon, "a positive time constant [s]")
        self.epsilon = float(epsilon)
        self.kp = _gain("kp", kp, 1.0 / self.epsilon**2)
        self.kd = _gain("kd", kd, 2.0 / self.epsilon)
        self._zero4 = np.zeros(4)
        self._B = np.vstack([np.zeros((1, 4)), np.eye(4)])

    def decoupling(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(L_g L_f y (4 × 4), L_f² y (4,)) at the state."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        return self._decoupling(q, dq)[:2]

    def _decoupling(self, q, dq):
        dyn = self._dynamics
        theta, theta_dot = dyn.set_state(q, dq)
        s = (theta - self.theta_min) / self._span
        s_dot = theta_dot / self._span
        h, dh, d2h = self.manifold.evaluate(s)
        a0 = dyn.acceleration(self._zero4)  # extended accelerations at u = 0
        M, Jphi, _ = dyn.mass_matrix()
        A = np.linalg.solve(M, self._B)  # ∂q̈/∂u (5 × 4)
        hip_x = Jphi[0] @ A  # ∂ẍ_hip/∂u; θ̈ = ẍ_hip because the stance foot is pinned
        # ÿ = q̈_a − dh/ds s̈ − d²h/ds² ṡ², s̈ = θ̈/Δθ
        LgLf = A[1:] - np.outer(dh / self._span, hip_x)
        Lf2 = a0[3:] - dh * (a0[0] / self._span) - d2h * s_dot**2
        return LgLf, Lf2, h, dh, s_dot

    def _torque(self, q, dq, theta: float, theta_dot: float) -> np.ndarray:
        LgLf, Lf2, h, dh, s_dot = self._decoupling(q, dq)
        y = q[1:] - h
        dy = dq[1:] - dh * s_dot
        v = -self.kp * y - self.kd * dy - Lf2
        norms = np.prod(np.linalg.norm(LgLf, axis=0))
        ratio = abs(np.linalg.det(LgLf)) / norms if norms > 0 else 0.0
        if not ratio > self.min_hadamard:
            raise PedexoError(
                f"IOFL: decoupling matrix singular (|det|/Π‖col‖ = {ratio:.3g}) at q = "
                f"{np.round(q, 4).tolist()}"
            )
        return np.linalg.solve(LgLf, v)

    def describe(self) -> dict[str, Any]:
        """Name and gains, JSON-ready."""
        return {
            "name": self.name,
            "kp": self.kp.tolist(),
            "kd": self.kd.tolist(),
            "epsilon": self.epsilon,
            "smooth_manifold": self.manifold.smooth,
        }

    def __repr__(self) -> str:
        return f"IOFL(kp={self.kp.tolist()}, kd={self.kd.tolist()})"
