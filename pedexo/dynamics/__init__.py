"""Stage 2, dynamics: the hybrid model of the child + exoskeleton (Section 4.2).

* :mod:`~pedexo.dynamics.biped`: :class:`BipedModel` on Pinocchio (M, C, G, B, kinematics, the
  impact map (12) and the switching surface (14)) and its :class:`Impact` result;
* :mod:`~pedexo.dynamics.pinned`: :class:`PinnedDynamics`, the fast swing-phase evaluator of
  the simulator, the controllers and the stability analysis;
* :mod:`~pedexo.dynamics.rooted`: :class:`StanceRootedModel`, the pinned model as a Pinocchio
  chain rooted at the stance foot (M, C, G, forward dynamics in one call each; point feet);
* :mod:`~pedexo.dynamics.casadi_twin`: :class:`BipedCasadi`, the same dynamics as CasADi
  functions for the optimizer, built on :mod:`~pedexo.dynamics.casadi_rbd` (spatial-algebra
  RNEA/CRBA from the Pinocchio model's data);
* :mod:`~pedexo.dynamics.ankle`: :func:`ankle_moments`, the moment the child's ankle carries
  under the rigid foot.

Input: URDF text from :mod:`pedexo.fitting`. Output: a :class:`BipedModel`.
"""

from __future__ import annotations

from .ankle import ankle_in_foot, ankle_moments, knee_to_ankle
from .biped import BipedModel, Impact
from .casadi_rbd import CasadiDynamics
from .casadi_twin import BipedCasadi
from .contacts import point_contacts
from .pinned import PhaseTorque, PinnedDynamics
from .rooted import StanceRootedModel
from .sagittal import sagittal_model

__all__ = [
    "BipedCasadi",
    "BipedModel",
    "CasadiDynamics",
    "Impact",
    "PhaseTorque",
    "PinnedDynamics",
    "StanceRootedModel",
    "ankle_in_foot",
    "ankle_moments",
    "knee_to_ankle",
    "point_contacts",
    "sagittal_model",
]
