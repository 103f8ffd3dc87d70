"""The zero-dynamics manifold h(s) of a gait as fast piecewise polynomials (Section 5).

The four actuated joints q_a = (stance hip, stance knee, swing hip, swing knee) should follow
``h(s(q))`` over the normalized phase ``s = (θ − θ_min) / (θ_max − θ_min)`` (16), θ being the
hip's horizontal position relative to the stance foot. :class:`Manifold` evaluates h, dh/ds and
d²h/ds² in a few hundred nanoseconds and extends h beyond s ∈ [0, 1] (a step that runs longer
or starts earlier than the gait's), so that the reference and its rate stay continuous.
"""

from __future__ import annotations

import bisect

import numpy as np
from scipy.interpolate import BPoly, CubicHermiteSpline, PPoly

from .gait import Gait

__all__ = ["Manifold", "manifold_curvature"]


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
        knots: the knots s_k (n + 1,); knot_list: the same as a list of floats (for
            :func:`bisect.bisect_right` in inner loops).
        coefficients: (n + 2, k + 1, 4) with k = 3 or 5: for the table entry
            i = bisect_right(knots, s), the coefficients of (d^k, ..., d, 1) per joint with
            d = s − knots[max(i − 1, 0)]; entries 0 and n + 1 are the quadratic extensions.
        smooth: which interpolation.
    """

    def __init__(self, gait: Gait, *, smooth: bool = False):
        s = np.asarray(gait.s, dtype=float)
        self.smooth = bool(smooth)
        values, slopes = gait.h(s), gait.dh(s)
        spline = CubicHermiteSpline(s, values, slopes)
        if smooth:
            curvature = manifold_curvature(gait, slopes)
            spline = PPoly.from_bernstein_basis(
                BPoly.from_derivatives(s, np.stack([values, slopes, curvature], axis=1))
            )
        self.order = spline.c.shape[0] - 1
        self.knots = np.asarray(spline.x, dtype=float)
        self.knot_list = [float(v) for v in self.knots]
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
        self.s_low, self.s_high = self.knot_list[0], self.knot_list[-1]

    def locate(self, s: float) -> tuple[int, float]:
        """(table entry i, local coordinate d) of the phase s."""
        i = bisect.bisect_right(self.knot_list, s)
        return i, s - self.knot_list[i - 1 if i > 0 else 0]

    def evaluate(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, dh/ds, d²h/ds²) at the phase s, each (4,) [rad]."""
        i, d = self.locate(float(s))
        d2 = d * d
        d3 = d2 * d
        basis: tuple[tuple[float, ...], ...]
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
        flat = s.ravel()
        i = np.searchsorted(self.knots, flat, side="right")  # bisect_right, as in locate
        d = flat - self.knots[np.maximum(i - 1, 0)]
        powers = d[:, None] ** np.arange(self.order, -1, -1)  # (d^k, ..., d, 1)
        h = np.einsum("nk,nkj->nj", powers, self.coefficients[i])
        return h.reshape(*s.shape, 4)


def manifold_curvature(gait: Gait, slopes: np.ndarray) -> np.ndarray:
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
