"""The stability of a two-domain closed loop: the Poincaré return map on the impact surface S
(14), heel strike → double support → lift-off → single support → the next heel strike
(:meth:`~pedexo.simulation.double_support.TwoDomainLoop.return_map`), its fixed point by Newton's
method and its eigenvalues, from central finite differences of the full state (the
single-domain analysis' :func:`~pedexo.simulation.newton.fixed_point`).

A landing at zero velocity (which the two-domain optimizer can choose) makes the map non-smooth:
any descent makes the trailing foot lift off at the strike, any ascent keeps it down, so the
differences cross a change of contact mode; :func:`double_support_stability` says so instead of
returning eigenvalues (the optimizer's ``min_touchdown_speed``, 0.1 m/s by default, keeps its
landings off zero).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics import BipedModel
from ..errors import PedexoError, SolverError
from ..gait import Gait
from ..gait.double_support import MultiDomainGait
from .controllers import Controller
from .double_support import TwoDomainLoop, two_domain_inputs
from .newton import fixed_point
from .options import SimOptions, as_sim_options

__all__ = ["TwoDomainStability", "double_support_stability"]


@dataclass(frozen=True)
class TwoDomainStability:
    """The Poincaré return map of a two-domain closed loop on the impact surface S (14).

    Attributes:
        fixed_point: the pre-impact state x* (10,) [rad, rad/s] of the periodic step.
        jacobian: ∂P/∂x at x* (10 × 10), central differences of the full state (P maps onto
            S, so one eigenvalue is 0: the direction off S).
        eigenvalues: its eigenvalues, largest modulus first; spectral_radius: the largest
            modulus; stable: spectral_radius < 1.
        residual: max |P(x*) − x*|; iterations: Newton iterations; map_evaluations.
        double_support_time: the double support of the step from x* [s]; step_period [s].
    """

    fixed_point: np.ndarray
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    spectral_radius: float
    stable: bool
    residual: float
    iterations: int
    map_evaluations: int
    double_support_time: float
    step_period: float
    options: dict[str, Any] = field(default_factory=dict)


def double_support_stability(
    model: BipedModel,
    gait: MultiDomainGait | Gait,
    controller: Controller | None = None,
    options: SimOptions | Mapping[str, Any] | None = None,
    *,
    delta: float = 1e-6,
    tol: float = 1e-6,
    max_iterations: int = 8,
    **overrides: Any,
) -> TwoDomainStability:
    """The return map's fixed point and eigenvalues of a two-domain gait's closed loop.

    From the gait's pre-impact state (its last sample), :func:`~pedexo.simulation.newton.
    fixed_point` (Newton's method with central finite-difference Jacobians, step ``delta`` ×
    max(1, |x_i|), to the residual ``tol`` [rad, rad/s]), then the eigenvalues of the
    Jacobian at the fixed point. Default tolerances rtol 1e-10, atol 1e-12 (the differences
    need them); 20 map evaluations per Jacobian.

    Raises:
        SolverError: a step of the map fails (no periodic walk to analyse) or Newton's method
            does not converge.
        PedexoError: the heel strike's contact mode differs from the first state's at a state
            the method visits (the map is not smooth there).
    """
    opts = as_sim_options(options).replace(**{"rtol": 1e-10, "atol": 1e-12, **overrides})
    opts = opts.validated()
    gait, controller = two_domain_inputs(gait, controller)
    loop = TwoDomainLoop(model, controller, opts)
    nominal: list[bool] = []  # the heel strike's mode at the first state
    steps: dict[bytes, tuple[float, float]] = {}  # (double support, period) by state

    def step_map(x: np.ndarray) -> np.ndarray:
        mode: list[bool] = []
        x_next, t_ds, period = loop.return_map(x, mode)
        if nominal and mode != nominal:
            raise PedexoError(
                "the return map is not smooth at x*: near it the heel strike keeps the "
                "trailing foot down for some states and lifts it for others (a landing at "
                "zero velocity, where any descent makes the trailing foot lift)"
            )
        nominal[:] = mode
        steps[np.asarray(x, dtype=float).tobytes()] = (t_ds, period)
        return x_next

    x0 = np.concatenate([gait.q[-1], gait.dq[-1]])
    try:
        fp = fixed_point(step_map, x0, tol=tol, max_iterations=max_iterations, delta=delta)
    except SolverError as error:
        raise SolverError(f"two-domain return map: {error}", status=error.status) from None
    eig, radius = fp.eigenvalues, fp.spectral_radius  # as poincare_analysis orders them
    t_ds, period = steps[fp.z.tobytes()]  # fixed_point evaluated the map at its result
    return TwoDomainStability(
        fixed_point=fp.z,
        jacobian=fp.jacobian,
        eigenvalues=eig,
        spectral_radius=radius,
        stable=radius < 1.0,
        residual=fp.residual,
        iterations=fp.iterations,
        map_evaluations=fp.map_evaluations,
        double_support_time=t_ds,
        step_period=period,
        options=opts.to_dict(),
    )
