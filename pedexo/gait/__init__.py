"""Stage 3, gait: the normative reference, the HZD gait optimization and its result.

* :mod:`~pedexo.gait.schwartz`, :mod:`~pedexo.gait.spatiotemporal`,
  :mod:`~pedexo.gait.reference`: Schwartz et al. 2008 — Table 5 bounds (equations (1)–(4)) and
  the normative joint angles as one step of the pinned model;
* :mod:`~pedexo.gait.options` (:class:`GaitOptions`) → :mod:`~pedexo.gait.optimization`
  (:func:`optimize_gait`, on the schemes of :mod:`~pedexo.gait.collocation`) →
  :mod:`~pedexo.gait.gait` (:class:`Gait`), checked by :mod:`~pedexo.gait.verification`;
* :mod:`~pedexo.gait.problem` (:class:`GaitProblem`): the same optimization built once per
  problem structure (:mod:`~pedexo.gait.parametric`, the child as CasADi parameters) and solved
  for many children, warm-started from a neighbour;
* :mod:`~pedexo.gait.manifold`: the zero-dynamics manifold h(s) of a gait (16), fast;
* :mod:`~pedexo.gait.normative`: :class:`NormativeOptions` → :func:`compare_to_normative` →
  :class:`NormativeComparison`, a gait's joint moments, powers and ground force against the
  normative ones, scaled to the child's mass.

Input: a :class:`~pedexo.BipedModel` and a :class:`~pedexo.Child`. Output: a :class:`Gait`.
"""

from __future__ import annotations

from .budget import (
    Assistance,
    MotorBudget,
    assistance,
    assistance_if_known,
    normative_torque_weights,
)
from .gait import Gait
from .manifold import Manifold
from .normative import NormativeComparison, NormativeOptions, compare_to_normative
from .optimization import optimize_gait
from .options import DEFAULT_MODE, MODE_FEET, MODES, GaitOptions
from .problem import GaitProblem
from .reference import ReferenceGait, reference_gait
from .schwartz import SPEEDS
from .spatiotemporal import Spatiotemporal, spatiotemporal
from .verification import torque_profile, verify_open_loop

__all__ = [
    "DEFAULT_MODE",
    "MODES",
    "MODE_FEET",
    "SPEEDS",
    "Assistance",
    "Gait",
    "GaitOptions",
    "GaitProblem",
    "Manifold",
    "MotorBudget",
    "NormativeComparison",
    "NormativeOptions",
    "ReferenceGait",
    "Spatiotemporal",
    "assistance",
    "assistance_if_known",
    "compare_to_normative",
    "normative_torque_weights",
    "optimize_gait",
    "reference_gait",
    "spatiotemporal",
    "torque_profile",
    "verify_open_loop",
]
