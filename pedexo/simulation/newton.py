"""Newton's method for the fixed point of a return map, with finite-difference or exact
Jacobians (used by :func:`pedexo.poincare_analysis`).

:func:`fixed_point`: chord iterations with central finite-difference Jacobians
(:func:`jacobian_fd`), refreshed when an iteration fails to halve the residual.
:func:`fixed_point_exact`: Newton iterations with the exact Jacobians of an
:class:`ExactMap` (:mod:`pedexo.simulation.sensitivity`), updated by Broyden's formula in
between, and the map evaluated at a looser tolerance while the residual is large.
Both search along the Newton step (halving it while the map fails or the residual grows).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np

from ..errors import SolverError

__all__ = ["ExactMap", "FixedPoint", "fixed_point", "fixed_point_exact", "jacobian_fd"]


class ExactMap(Protocol):
    """A return map with exact Jacobians: ``value(z, rtol)`` → (P(z), data) at the
    integration tolerance ``rtol`` (None: the map's own), ``jacobian(data, step)`` → ∂P/∂z
    of that evaluation (the variational equations on steps ≤ ``step`` [s]), and the count
    ``evaluations`` of ``value``."""

    evaluations: int

    def value(self, z: np.ndarray, rtol: float | None = None) -> tuple[np.ndarray, Any]: ...

    def jacobian(self, data: Any, step: float) -> np.ndarray: ...


def jacobian_fd(
    fun: Callable[[np.ndarray], np.ndarray], z: np.ndarray, delta: float | np.ndarray = 1e-5
) -> np.ndarray:
    """Central finite-difference Jacobian of ``fun`` at z; step ``delta`` × max(1, |z_i|)."""
    z = np.asarray(z, dtype=float)
    steps = np.broadcast_to(np.asarray(delta, dtype=float), z.shape) * np.maximum(1.0, np.abs(z))
    columns = []
    for i in range(len(z)):
        e = np.zeros_like(z)
        e[i] = steps[i]
        columns.append((np.asarray(fun(z + e)) - np.asarray(fun(z - e))) / (2 * steps[i]))
    return np.column_stack(columns)


@dataclass(frozen=True)
class FixedPoint:
    """Result of :func:`fixed_point`: z* (n,), ∂P/∂z at z* (n × n), iterations, |P(z*) − z*|."""

    z: np.ndarray
    jacobian: np.ndarray
    iterations: int
    residual: float
    map_evaluations: int

    @functools.cached_property
    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of ∂P/∂z at z*, largest modulus first (a stable sort: equal moduli
        keep NumPy's order)."""
        eig = np.linalg.eigvals(self.jacobian)
        return eig[np.argsort(-np.abs(eig), kind="stable")]

    @property
    def spectral_radius(self) -> float:
        """The largest eigenvalue modulus: the fixed point is stable when it is below 1."""
        return float(np.abs(self.eigenvalues[0]))


def fixed_point(
    step_map: Callable[[np.ndarray], np.ndarray],
    z0: np.ndarray,
    *,
    tol: float = 1e-9,
    max_iterations: int = 20,
    delta: float | np.ndarray = 1e-5,
    reuse: float = 1e-5,
    progress: Callable[[str], None] | None = None,
) -> FixedPoint:
    """Fixed point of a map by Newton's method with finite-difference Jacobians.

    Chord iterations ``z ← z − α (J − I)⁻¹ (P(z) − z)`` with J from :func:`jacobian_fd` at the
    guess; J is refreshed when an iteration fails to halve the residual. The step α starts at
    1 and is halved (down to 1/64) while the map fails there (the closed loop falls or stalls
    before the next impact: a full step from a far guess can leave the map's domain) or the
    residual does not decrease. The returned Jacobian
    is computed at the solution, unless the last one was computed within ``reuse`` × max(1,
    |z|) of it (then it is used as is: the difference is below the finite-difference error).

    Raises:
        SolverError: no convergence within ``max_iterations``, or J − I singular; the message
            gives the largest |eigenvalue| of the last Jacobian (≈ 1 means a fold: the fixed
            point is degenerate or does not exist nearby).

    ``progress(line)`` hears of every Jacobian and Newton iteration.
    """
    say = progress if progress is not None else (lambda line: None)
    z = np.array(z0, dtype=float)
    n = len(z)
    evaluations = 0

    def P(v):
        nonlocal evaluations
        evaluations += 1
        return np.asarray(step_map(v), dtype=float)

    def jac(v):
        nonlocal evaluations
        evaluations += 2 * n
        return jacobian_fd(step_map, v, delta)

    def failure(message: str, status: str) -> SolverError:
        radius = (
            float(np.max(np.abs(np.linalg.eigvals(J_last)))) if J_last is not None else math.nan
        )
        return SolverError(
            f"Poincaré fixed point: {message} (residual {residual:.3g}; largest "
            f"|eigenvalue| of the last Jacobian {radius:.4f})",
            status=status,
        )

    F = P(z) - z
    residual = float(np.max(np.abs(F)))
    J = J_last = None
    z_J = z
    iterations = 0
    while residual > tol:
        if iterations >= max_iterations:
            raise failure(f"no convergence in {max_iterations} iterations", "max_iterations")
        if J is None:
            say(f"      Jacobian of the return map ({2 * n} steps)")
            J = J_last = jac(z)
            z_J = z.copy()
        try:
            dz = np.linalg.solve(J - np.eye(n), -F)
        except np.linalg.LinAlgError:
            raise failure("J − I is singular (an eigenvalue at 1)", "singular") from None
        z_new, F_new, r_new, _ = _damped_step(lambda v: (P(v), None), z, dz, residual)
        if not math.isfinite(r_new):
            raise failure("the map fails along the Newton direction", "map_failed")
        iterations += 1
        say(f"      Newton iteration {iterations}: residual {r_new:.3g}")
        if r_new > 0.5 * residual:
            J = None  # refresh the Jacobian next time
        z, F, residual = z_new, F_new, r_new
    near = J_last is not None and np.all(np.abs(z - z_J) <= reuse * np.maximum(1.0, np.abs(z)))
    return FixedPoint(
        z=z,
        jacobian=cast(np.ndarray, J_last) if near else jac(z),  # near: J_last is set
        iterations=iterations,
        residual=residual,
        map_evaluations=evaluations,
    )


def fixed_point_exact(
    emap: ExactMap,
    z0: np.ndarray,
    *,
    rtol: float,
    start: tuple[np.ndarray, np.ndarray, Any] | None = None,
    tol: float,
    max_iterations: int,
    steps: tuple[float, float],
    progress: Callable[[str], None] | None,
) -> tuple[FixedPoint, Any]:
    """Damped Newton iterations on P(z) − z with the exact Jacobians of ``emap`` (on the
    coarse grid ``steps[0]``; the fine grid ``steps[1]`` at the solution), updated by
    Broyden's formula while the residual at least halves, refreshed when it does not; the
    step search of :func:`fixed_point`; the map at a looser tolerance while the residual is
    large (inexact Newton), the solution at the map's own ``rtol``. Returns (the fixed
    point, the data of its evaluation). ``start``: begin at z = start[0] whose map start[1]
    and data start[2] are known (the warm-up's last step) instead of evaluating z0.

    Raises:
        SolverError: no convergence within ``max_iterations``, J − I singular, or the map
            fails along the Newton direction.
    """
    say = progress if progress is not None else (lambda line: None)
    if start is not None:  # (z, P(z), its data) of an evaluation already made
        z, P, data = np.array(start[0], dtype=float), start[1], start[2]
    else:
        z = np.array(z0, dtype=float)
        P, data = emap.value(z)
    accurate = start is None  # the solution needs an evaluation at the map's own tolerance
    n = len(z)
    F = P - z
    residual = float(np.max(np.abs(F)))
    J: np.ndarray | None = None
    iterations = 0
    while residual > tol or not accurate:
        if iterations >= max_iterations:
            raise _failure(f"no convergence in {max_iterations} iterations", J, residual)
        if J is None:
            say("      exact Jacobian of the return map")
            J = emap.jacobian(data, steps[0])
        try:
            dz = np.linalg.solve(J - np.eye(n), -F)
        except np.linalg.LinAlgError:
            raise _failure("J − I is singular (an eigenvalue at 1)", J, residual) from None
        # inexact Newton: far from the solution the map needs no more accuracy than 1e-6 of
        # the residual (its error on the rates is ≈ 1e2–1e3 × rtol), so that the next
        # residual is the Newton step's, not the map's noise
        rtol_k = max(rtol, min(1e-6, 1e-6 * residual))
        z_new, F_new, r_new, data_new = _damped_step(
            functools.partial(emap.value, rtol=rtol_k), z, dz, residual
        )
        if not math.isfinite(r_new):
            raise _failure("the map fails along the Newton direction", J, residual)
        iterations += 1
        say(f"      Newton iteration {iterations}: residual {r_new:.3g}")
        if r_new <= 0.5 * residual:
            # Broyden's update makes J exact along the step (the secant of P), which also
            # corrects the coarse grid's error where it matters
            step = z_new - z
            J = J + np.outer((F_new - F) - (J - np.eye(n)) @ step, step) / float(step @ step)
        else:
            J = None  # a fresh exact Jacobian at the new point
        z, F, residual, data = z_new, F_new, r_new, data_new
        accurate = rtol_k == rtol
    solution = FixedPoint(
        z=z,
        jacobian=emap.jacobian(data, steps[1]),
        iterations=iterations,
        residual=residual,
        map_evaluations=emap.evaluations,
    )
    return solution, data


def _damped_step(
    value: Callable[[np.ndarray], tuple[np.ndarray, Any]],
    z: np.ndarray,
    dz: np.ndarray,
    residual: float,
) -> tuple[np.ndarray, np.ndarray, float, Any]:
    """The damped Newton step of both solvers: z + s dz for s = 1, 1/2, …, 1/64, the first
    where the map ``value`` (z ↦ (P(z), its data); :class:`SolverError` when it fails) gives
    a residual below ``residual``, else the last one tried. Returns (z_new, F_new = P − z,
    its residual (inf: the map failed there), the map's data)."""
    scale = 1.0
    while True:
        z_new = z + scale * dz
        try:
            P_new, data = value(z_new)
            F_new = P_new - z_new
            r_new = float(np.max(np.abs(F_new)))
        except SolverError:
            F_new, data, r_new = np.full_like(z, math.inf), None, math.inf
        if r_new < residual or scale <= 1.0 / 64:
            return z_new, F_new, r_new, data
        scale *= 0.5


def _failure(message: str, J: np.ndarray | None, residual: float) -> SolverError:
    radius = float(np.max(np.abs(np.linalg.eigvals(J)))) if J is not None else math.nan
    return SolverError(
        f"Poincaré fixed point: {message} (residual {residual:.3g}; largest |eigenvalue| of "
        f"the last Jacobian {radius:.4f})",
        status="max_iterations" if message.startswith("no convergence") else "map_failed",
    )
