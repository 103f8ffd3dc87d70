"""The stability of a two-domain closed loop: the Poincaré return map on the impact surface S
(14), heel strike → double support → lift-off → single support → the next heel strike
(:meth:`~pedexo.simulation.double_support.TwoDomainLoop.return_map`), its fixed point by Newton's
method and its eigenvalues, from central finite differences of the full state.

A landing at zero velocity (which the two-domain optimizer can choose) makes the map non-smooth:
any descent makes the trailing foot lift off at the strike, any ascent keeps it down, so the
differences cross a change of contact mode; :func:`double_support_stability` says so instead of
returning eigenvalues.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics import BipedModel
from ..errors import PedexoError
from ..gait import Gait
from .controllers import Controller, default_controller
from .double_support import TwoDomainLoop
from .options import SimOptions, as_sim_options

__all__ = ["TwoDomainStability", "double_support_stability"]


@dataclass(frozen=True)
class TwoDomainStability:
    """The Poincaré return map of a two-domain closed loop on the impact surface S (14).

    Attributes:
        fixed_point: the pre-impact state x* (10,) [rad, rad/s] after the Newton iterations.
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
    gait: Gait,
    controller: Controller | None = None,
    options: SimOptions | Mapping[str, Any] | None = None,
    *,
    step: float = 1e-6,
    newton_iterations: int = 2,
    **overrides: Any,
) -> TwoDomainStability:
    """The return map's fixed point and eigenvalues of a two-domain gait's closed loop.

    Starts from the gait's pre-impact state (its last sample), takes ``newton_iterations``
    Newton steps on P(x) − x with the finite-difference Jacobian (central, ``step`` [rad,
    rad/s]), and reports the Jacobian's eigenvalues at the result. Default tolerances rtol
    1e-10, atol 1e-12 (the differences need them). 20 map evaluations per Jacobian.

    Raises:
        PedexoError: a step of the map fails (no periodic walk to analyse), or the heel
            strike's contact mode changes within the differences (the map is not smooth).
    """
    base = as_sim_options(options)
    opts = base.replace(**{"rtol": 1e-10, "atol": 1e-12, **overrides}).validated()
    controller = default_controller(gait) if controller is None else controller
    loop = TwoDomainLoop(model, controller, opts)
    x = np.concatenate([gait.q[-1], gait.dq[-1]])
    evaluations = 0

    def jacobian(x0: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        J = np.empty((10, 10))
        modes: list[bool] = []
        for i in range(10):
            e = np.zeros(10)
            e[i] = step
            try:
                plus = loop.return_map(x0 + e, modes)[0]
                minus = loop.return_map(x0 - e, modes)[0]
            except PedexoError as error:
                raise PedexoError(
                    f"the return map is not smooth at x*: a state within ±{step:g} of it "
                    f"fails ({error})"
                ) from None
            J[:, i] = (plus - minus) / (2 * step)
            evaluations += 2
            if len(set(modes)) > 1:
                raise PedexoError(
                    f"the return map is not smooth at x*: within ±{step:g} the heel strike "
                    "keeps the trailing foot down for some states and lifts it for others (a "
                    "landing at zero velocity, where any descent makes the trailing foot lift)"
                )
        return J

    loop.return_map(x)  # x* itself must walk a step
    J = jacobian(x)
    iterations = 0
    for _ in range(newton_iterations):
        Px = loop.return_map(x)[0]
        evaluations += 1
        x = x - np.linalg.solve(J - np.eye(10), Px - x)
        iterations += 1
    if iterations:
        J = jacobian(x)
    Px, t_ds, period = loop.return_map(x)
    evaluations += 1
    eig = np.linalg.eigvals(J)
    eig = eig[np.argsort(-np.abs(eig))]
    radius = float(np.abs(eig[0]))
    return TwoDomainStability(
        fixed_point=x,
        jacobian=J,
        eigenvalues=eig,
        spectral_radius=radius,
        stable=radius < 1.0,
        residual=float(np.max(np.abs(Px - x))),
        iterations=iterations,
        map_evaluations=evaluations,
        double_support_time=t_ds,
        step_period=period,
        options=opts.to_dict(),
    )
