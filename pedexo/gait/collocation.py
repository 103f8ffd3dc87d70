"""Collocation schemes of the gait optimization: one class per scheme.

Each scheme places its points on the normalized step τ ∈ [0, 1] (:attr:`Collocation.tau`, with
quadrature :attr:`Collocation.weights`), writes the defect constraints of one interval
(:meth:`Collocation.defects`), and turns the torques at its points back into the continuous
torque profile u(t) that its polynomials define (:meth:`Collocation.torque_profile`), which is
what the open-loop check integrates.

* :class:`Radau`: Legendre–Gauss–Radau with ``degree`` points per interval (default);
* :class:`HermiteSimpson`: knots and midpoints, cubic states, quadratic torques;
* :class:`Trapezoidal`: knots only, linear torques.

The knots are uniform, or denser at both ends of the step (``mesh="cosine"``: half uniform,
half Chebyshev spacing), where impacts make the motion fastest.
"""

from __future__ import annotations

import bisect
import functools
from abc import ABC, abstractmethod
from collections.abc import Callable

import casadi as ca
import numpy as np

from .options import GaitOptions

__all__ = [
    "Collocation",
    "HermiteSimpson",
    "Radau",
    "TorqueProfile",
    "Trapezoidal",
    "collocation",
    "knots",
    "lagrange_weights",
]

Defect = tuple[object, str]
"""A CasADi expression that must vanish, and its name."""


def knots(options: GaitOptions) -> np.ndarray:
    """Normalized knot times τ_k (N + 1,): uniform or "cosine" (see the module)."""
    k = np.arange(options.nodes + 1) / options.nodes
    if options.mesh == "uniform":
        return k
    return 0.5 * k + 0.25 * (1.0 - np.cos(np.pi * k))


class Collocation(ABC):
    """A collocation scheme on fixed knots (see the module).

    Attributes:
        name: the scheme's name (a :data:`~pedexo.gait.options.METHODS` entry).
        knots: interval boundaries (N + 1,).
        tau: all points (P,), knots included.
        weights: quadrature weights of the points for ∫₀¹ (·) dτ (P,).
        degree: polynomial degree of the state per interval.
    """

    name = ""

    def __init__(self, knot_times: np.ndarray):
        self.knots = np.asarray(knot_times, dtype=float)
        self.h = np.diff(self.knots)
        self.tau, self.weights = self._points()

    @property
    def intervals(self) -> int:
        """Number of intervals N."""
        return len(self.h)

    @abstractmethod
    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        """(τ (P,), quadrature weights (P,)) of the scheme's points on the knots."""

    @abstractmethod
    def defects(self, k: int, T, q, dq, ddq, u) -> list[Defect]:
        """The constraints of interval k on the point matrices q, dq, ddq (5, P), u (4, P)."""

    def torque_profile(self, u: np.ndarray, T: float) -> TorqueProfile:
        """u(t) [N·m] of the step of period T [s] from the torques at the points (P, 4): a
        :class:`TorqueProfile` (one polynomial per interval, evaluated at a time or at an
        array of times)."""
        return TorqueProfile(self.knots * float(T), self.torque_coefficients(u))

    def torque_coefficients(self, u: np.ndarray) -> np.ndarray:
        """(N, n, 4) coefficients of each interval's torque polynomial in the interval's
        normalized time x ∈ [0, 1], highest power first, from the torques at the points
        (P, 4) [N·m]."""
        u = np.asarray(u, dtype=float)
        index, basis = self._torque_basis()
        return np.einsum("jc,kjm->kcm", basis, u[index])

    @abstractmethod
    def _torque_basis(self) -> tuple[np.ndarray, np.ndarray]:
        """(point indices (N, n) of each interval's torque polynomial, basis (n, n): row j
        the coefficients, highest power first, of the polynomial that is 1 at the interval's
        j-th of those points and 0 at the others)."""


class TorqueProfile:
    """u(t) (4,) [N·m] of a step: one polynomial per interval (:meth:`Collocation.torque_profile`).

    ``profile(t)`` takes a time [s] (→ (4,)) or an array of times (→ (n, 4)); a time at a knot
    belongs to the interval that starts there, times outside the step to the first or last
    interval. :meth:`interval` gives the polynomial of one interval on its closed span.

    Attributes:
        bounds: the knot times (N + 1,) [s]; coefficients: (N, n, 4), highest power first, in
            the normalized time of each interval.
    """

    def __init__(self, bounds: np.ndarray, coefficients: np.ndarray) -> None:
        self.bounds = np.asarray(bounds, dtype=float)
        self.coefficients = np.asarray(coefficients, dtype=float)
        self._bounds = [float(b) for b in self.bounds]
        self._last = len(self.coefficients) - 1
        self._intervals = [self._polynomial(k) for k in range(len(self.coefficients))]

    def _polynomial(self, k: int) -> Callable[[float], np.ndarray]:
        start, width = self._bounds[k], self._bounds[k + 1] - self._bounds[k]
        c = self.coefficients[k]
        powers = np.arange(len(c) - 1, -1, -1, dtype=float)

        def evaluate(time_: float) -> np.ndarray:
            return ((time_ - start) / width) ** powers @ c

        return evaluate

    def interval(self, k: int) -> Callable[[float], np.ndarray]:
        """u(t) (4,) [N·m] of interval k's polynomial alone, at any time [s] (also at its two
        knots, where the profile may jump)."""
        return self._intervals[k]

    def __call__(self, time_: float | np.ndarray) -> np.ndarray:
        if np.ndim(time_) == 0:
            k = min(max(bisect.bisect_right(self._bounds, float(time_)) - 1, 0), self._last)
            return self._intervals[k](float(time_))
        t = np.asarray(time_, dtype=float)
        rows = np.clip(np.searchsorted(self.bounds, t, side="right") - 1, 0, self._last)
        x = (t - self.bounds[rows]) / (self.bounds[rows + 1] - self.bounds[rows])
        c = self.coefficients[rows]  # (n, terms, 4)
        value = c[:, 0]
        for j in range(1, c.shape[1]):
            value = value * x[:, None] + c[:, j]
        return value


class Trapezoidal(Collocation):
    """Trapezoidal collocation: states quadratic, accelerations and torques linear per interval."""

    name = "trapezoidal"
    degree = 1

    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        w = np.zeros(len(self.knots))
        w[:-1] += self.h / 2
        w[1:] += self.h / 2
        return self.knots, w

    def defects(self, k: int, T, q, dq, ddq, u) -> list[Defect]:
        h = T * float(self.h[k])
        a, b = k, k + 1
        return [
            (q[:, b] - q[:, a] - h / 2 * (dq[:, a] + dq[:, b]), f"trap_q@{k}"),
            (dq[:, b] - dq[:, a] - h / 2 * (ddq[:, a] + ddq[:, b]), f"trap_dq@{k}"),
        ]

    def _torque_basis(self) -> tuple[np.ndarray, np.ndarray]:
        k = np.arange(self.intervals)
        return np.column_stack([k, k + 1]), np.array([[-1.0, 1.0], [1.0, 0.0]])


class HermiteSimpson(Collocation):
    """Hermite–Simpson collocation (separated form: knots and midpoints).

    ``linear_controls``: the midpoint torque is the mean of its knots, which removes the
    odd–even torque oscillation of free midpoint controls.
    """

    name = "hermite-simpson"
    degree = 2

    def __init__(self, knot_times: np.ndarray, *, linear_controls: bool = True):
        super().__init__(knot_times)
        self.linear_controls = bool(linear_controls)

    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        n, h = len(self.h), self.h
        tau = np.empty(2 * n + 1)
        tau[0::2] = self.knots
        tau[1::2] = 0.5 * (self.knots[:-1] + self.knots[1:])
        w = np.zeros(2 * n + 1)
        w[0:-1:2] += h / 6
        w[2::2] += h / 6
        w[1::2] += 4 * h / 6
        return tau, w

    def defects(self, k: int, T, q, dq, ddq, u) -> list[Defect]:
        h = T * float(self.h[k])
        a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
        out = [
            (q[:, m] - 0.5 * (q[:, a] + q[:, b]) - h / 8 * (dq[:, a] - dq[:, b]), f"hs_mid_q@{k}"),
            (
                dq[:, m] - 0.5 * (dq[:, a] + dq[:, b]) - h / 8 * (ddq[:, a] - ddq[:, b]),
                f"hs_mid_dq@{k}",
            ),
            (q[:, b] - q[:, a] - h / 6 * (dq[:, a] + 4 * dq[:, m] + dq[:, b]), f"hs_q@{k}"),
            (dq[:, b] - dq[:, a] - h / 6 * (ddq[:, a] + 4 * ddq[:, m] + ddq[:, b]), f"hs_dq@{k}"),
        ]
        if self.linear_controls:
            out.append((u[:, m] - 0.5 * (u[:, a] + u[:, b]), f"hs_mid_u@{k}"))
        return out

    def _torque_basis(self) -> tuple[np.ndarray, np.ndarray]:
        # knot, midpoint, knot: (1 − x)(1 − 2x), 4x(1 − x), x(2x − 1)
        k = 2 * np.arange(self.intervals)
        basis = np.array([[2.0, -3.0, 1.0], [-4.0, 4.0, 0.0], [2.0, -1.0, 0.0]])
        return np.column_stack([k, k + 1, k + 2]), basis


def lagrange_weights(nodes: np.ndarray, x: float) -> np.ndarray:
    """Weights w (len(nodes),) of the Lagrange polynomial through ``nodes`` at ``x``: its value
    there is Σ_c w_c y_c of the values y_c at the nodes."""
    n = len(nodes)
    return np.array(
        [
            np.prod([(x - nodes[m]) / (nodes[c] - nodes[m]) for m in range(n) if m != c])
            for c in range(n)
        ]
    )


class Radau(Collocation):
    """Legendre–Gauss–Radau collocation with ``degree`` points per interval.

    Per interval the state is the degree-d Lagrange polynomial through the interval's start and
    its d Radau points; the dynamics hold at the Radau points. The torque at the step's first
    point is tied to the value that the first interval's torque polynomial (degree d − 1
    through its Radau points) has at τ = 0.
    """

    name = "radau"

    def __init__(self, knot_times: np.ndarray, *, degree: int = 5):
        d = int(degree)
        self.degree = d
        nodes, D, quad, basis = _radau_tables(d)
        self.nodes = nodes.copy()
        self.derivative = D.copy()  # D[r, c] = dL_r/dτ at node c
        self.quadrature = quad.copy()
        self.torque_basis = basis.copy()
        super().__init__(knot_times)

    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        d, h, knot_times = self.degree, self.h, self.knots
        tau = np.concatenate(
            [[0.0], (knot_times[:-1, None] + h[:, None] * self.nodes[None, 1:]).ravel()]
        )
        w = np.zeros(len(tau))
        for k in range(len(h)):
            w[k * d + 1 : k * d + d + 1] += h[k] * self.quadrature[1:]
        return tau, w

    def start_weights(self) -> np.ndarray:
        """Lagrange weights that extrapolate the first interval's collocated values to τ = 0."""
        return lagrange_weights(self.nodes[1:], 0.0)

    def defects(self, k: int, T, q, dq, ddq, u) -> list[Defect]:
        h = T * float(self.h[k])
        d, D = self.degree, self.derivative
        out: list[Defect] = []
        if k == 0:  # the step's first point: the torque the Radau profile has at τ = 0
            start = self.start_weights()
            u0 = sum(float(start[c]) * u[:, c + 1] for c in range(d))
            out.append((u[:, 0] - u0, "radau_u_start"))
        # the state polynomials' derivatives at the Radau points, one product per interval
        span = slice(k * d, k * d + d + 1)
        dq_poly = ca.mtimes(q[:, span], ca.DM(D[:, 1:]))
        ddq_poly = ca.mtimes(dq[:, span], ca.DM(D[:, 1:]))
        for c in range(1, d + 1):
            j = k * d + c
            out.append((dq_poly[:, c - 1] - h * dq[:, j], f"radau_q@{k}.{c}"))
            out.append((ddq_poly[:, c - 1] - h * ddq[:, j], f"radau_dq@{k}.{c}"))
        return out

    def _torque_basis(self) -> tuple[np.ndarray, np.ndarray]:
        # the degree d − 1 Lagrange polynomial through the interval's d Radau points
        d = self.degree
        start = d * np.arange(self.intervals)[:, None] + 1
        return start + np.arange(d)[None, :], self.torque_basis


@functools.cache
def _radau_tables(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(nodes 0 and the d Radau points (d + 1,), derivative matrix D[r, c] = dL_r/dτ at node c,
    quadrature weights of the d + 1 Lagrange polynomials on [0, 1], torque basis) of degree d
    (computed once per degree)."""
    nodes = np.array([0.0, *ca.collocation_points(d, "radau")])
    D = np.zeros((d + 1, d + 1))
    quad = np.zeros(d + 1)
    for r in range(d + 1):
        poly = np.poly1d([1.0])
        for m in range(d + 1):
            if m != r:
                poly *= np.poly1d([1.0, -nodes[m]]) / (nodes[r] - nodes[m])
        D[r] = np.polyder(poly)(nodes)
        quad[r] = np.polyint(poly)(1.0)
    return nodes, D, quad, _lagrange_coefficients(nodes[1:])


def _lagrange_coefficients(nodes: np.ndarray) -> np.ndarray:
    """Polynomial coefficients (highest power first) of the Lagrange basis on ``nodes``
    (d, d): row c is L_c(x) = Π_{m≠c} (x − x_m)/(x_c − x_m)."""
    d = len(nodes)
    out = np.zeros((d, d))
    for c in range(d):
        poly = np.poly1d([1.0])
        for m in range(d):
            if m != c:
                poly *= np.poly1d([1.0, -nodes[m]]) / (nodes[c] - nodes[m])
        out[c, d - len(poly.coeffs) :] = poly.coeffs
    return out


def collocation(options: GaitOptions) -> Collocation:
    """The scheme that ``options.method`` names, on the knots of ``options``."""
    knot_times = knots(options)
    if options.method == "trapezoidal":
        return Trapezoidal(knot_times)
    if options.method == "hermite-simpson":
        return HermiteSimpson(knot_times, linear_controls=options.linear_controls)
    return Radau(knot_times, degree=options.degree)
