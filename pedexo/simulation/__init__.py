"""Stage 4, simulation: the closed loop, its hybrid events, the result, and its stability.

* :mod:`~pedexo.simulation.controllers`: the controller protocol (``u = controller(q, dq)``),
  the paper's :class:`PhasePD` (18), :class:`IOFL`, and :func:`default_controller`;
* :mod:`~pedexo.simulation.options` (:class:`SimOptions`) → :mod:`~pedexo.simulation.hybrid`
  (:func:`simulate`; the loop of named steps) on :mod:`~pedexo.simulation.closed_loop`,
  :mod:`~pedexo.simulation.events` and :mod:`~pedexo.simulation.integrators` →
  :mod:`~pedexo.simulation.result` (:class:`Simulation`, with
  :mod:`~pedexo.simulation.metrics` and :mod:`~pedexo.simulation.world`);
* :mod:`~pedexo.simulation.stability`: the Poincaré return map on S, its fixed point and
  eigenvalues (Newton's method in :mod:`~pedexo.simulation.newton`), from the exact
  sensitivities of :mod:`~pedexo.simulation.sensitivity` (on
  :mod:`~pedexo.simulation.jacobians`) or from finite differences.

Input: a :class:`~pedexo.BipedModel` and a :class:`~pedexo.Gait`. Output: a
:class:`Simulation`.
"""

from __future__ import annotations

from ..fitting import actuator_friction
from .closed_loop import ClosedLoop
from .controllers import (
    Controller,
    FeedforwardPD,
    ManifoldController,
    PhaseController,
    PhasePD,
    default_controller,
)
from .events import OUTCOMES, Event
from .hybrid import run_hybrid, simulate
from .iofl import IOFL
from .options import DEFAULT_CONTROL_RATE, SimOptions
from .result import Simulation
from .stability import PoincareResult, poincare_analysis
from .world import gait_world_trajectory

__all__ = [
    "DEFAULT_CONTROL_RATE",
    "IOFL",
    "OUTCOMES",
    "ClosedLoop",
    "Controller",
    "Event",
    "FeedforwardPD",
    "ManifoldController",
    "PhaseController",
    "PhasePD",
    "PoincareResult",
    "SimOptions",
    "Simulation",
    "actuator_friction",
    "default_controller",
    "gait_world_trajectory",
    "poincare_analysis",
    "run_hybrid",
    "simulate",
]
