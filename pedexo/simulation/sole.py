"""The rocker's contact on the sole: a walk whose stance contact leaves the sole has failed.

A rocker foot (:mod:`pedexo.dynamics.rocker`) touches the ground R sin φ in front of its arc's
centre along the foot (φ the shank's pitch), and the foot has a sole only from the heel to the
toe (the URDF's visual box ``<side>_sole``, ``urdf/config/child.yaml``). Past the toe a real
foot pivots about its toe (the heel rises), behind the heel about the heel; the rigid model
and MuJoCo's cylinder would roll on as if the arc went on. So every engine's walk is checked
on its recorded states (:func:`check_sole`, from
:func:`~pedexo.simulation.result.build_simulation`; the two-domain loop adds its trailing
foot's contact in double support): the first sample whose contact is more than
:data:`SOLE_TOLERANCE` off the sole ends the walk with the outcome ``off_sole``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import BipedModel

if TYPE_CHECKING:  # result.py calls check_sole
    from .result import RunRecord

__all__ = ["SOLE_TOLERANCE", "check_sole", "contact_along_sole"]

SOLE_TOLERANCE = 0.005
"""How far the contact may pass the sole's heel or toe [m] (the size of the swing foot's
scuffing tolerance): the optimizer holds the contact on the sole at its collocation points, and
the closed loop's tracking error moves it by millimetres."""


def contact_along_sole(
    model: BipedModel, q: np.ndarray, pitch_gradient: np.ndarray | None = None
) -> np.ndarray:
    """Where a rocker touches the ground along its foot [m], from the arc's centre (forward
    positive), at the pinned configurations ``q`` (N, 5): R sin φ, φ the shank's pitch of
    ``pitch_gradient`` (default the stance leg's, ``model.stance_pitch_gradient``)."""
    k = model.stance_pitch_gradient if pitch_gradient is None else pitch_gradient
    return model.foot_radius * np.sin(np.asarray(q, dtype=float).reshape(-1, 5) @ k)


def check_sole(rec: RunRecord, model: BipedModel, trailing: np.ndarray | None = None) -> None:
    """End ``rec`` at its first sample whose stance contact lies more than
    :data:`SOLE_TOLERANCE` off the sole, or whose trailing (swing-leg) contact does where
    ``trailing`` (N,) marks it on the ground (double support): outcome ``off_sole``, later
    samples, impacts, pushes and contact episodes dropped. Nothing for point feet or a URDF
    without a sole (``model.sole``)."""
    if model.sole is None or not rec.t:
        return
    heel, toe = model.sole
    q = np.asarray(rec.x, dtype=float)[:, :5]
    feet = [("stance", contact_along_sole(model, q), np.ones(len(q), dtype=bool))]
    if trailing is not None:
        along = contact_along_sole(model, q, model.swing_pitch_gradient)
        feet.append(("trailing", along, np.asarray(trailing, dtype=bool)))
    first = len(q)
    for name, along, down in feet:
        off = down & ((along < heel - SOLE_TOLERANCE) | (along > toe + SOLE_TOLERANCE))
        if off.any() and int(np.argmax(off)) < first:
            first, foot, x = int(np.argmax(off)), name, float(along[np.argmax(off)])
    if first == len(q):
        return
    k = first
    t = float(rec.t[k])
    where = f"{100 * (x - toe):.1f} cm past the toe" if x > toe else None
    where = where or f"{100 * (heel - x):.1f} cm behind the heel"
    rec.outcome, rec.failure_time = "off_sole", t
    rec.detail = f"the {foot} foot's contact {where} (the foot would pivot about it)"
    for name in ("t", "x", "u", "force", "free_acceleration", "step"):
        setattr(rec, name, getattr(rec, name)[: k + 1])
    rec.impacts = rec.impacts[: int(rec.step[k])]  # a post-impact row keeps its impact
    rec.pushes = [p for p in rec.pushes if p["time"] <= t]
    rec.contact_episodes = [e for e in rec.contact_episodes if e.start <= t]
    for episode in rec.contact_episodes:
        episode.end = t if episode.end is None else min(episode.end, t)
