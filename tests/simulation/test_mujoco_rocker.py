"""Rocker feet in MuJoCo: the step length a touchdown records is the rigid model's E_h (the
feet's origins, not the contact points), so the steps add up to the distance walked."""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.simulation import simulate

pytest.importorskip("mujoco")


def test_rocker_step_length_is_the_walked_distance():
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
    gait = pedexo.optimize_gait(model, child, fit=fit, min_liftoff_margin=6.0)
    mj = simulate(model, gait, duration=1.5, engine="mujoco")
    assert len(mj.step_lengths) >= 2
    # the rigid walk's E_h at the touchdown; MuJoCo's comes from its own body poses
    assert np.allclose(mj.step_lengths, gait.step_length, rtol=0.02)


@pytest.mark.parametrize("foot", ["point", "rocker"])
def test_the_fall_check_measures_the_hip_above_the_ground_contact(foot):
    """MuJoCo's hip height (its fall check) is the rigid model's at the same pinned state:
    above the point foot, or above the rocker arc's lowest point, not above its centre (with
    an arc of radius 0.2 H the centre sits 0.26 m up, and measuring from it made every walk
    of the 8-year-old a fall at its first step)."""
    from pedexo.dynamics import PinnedDynamics
    from pedexo.simulation.mujoco_engine import ContactParameters, MujocoWalker

    child = pedexo.Child.from_age(8)
    model = pedexo.BipedModel.from_child(child, foot=foot)
    walker = MujocoWalker(model, ContactParameters())
    rigid = PinnedDynamics(model)
    for q in ([0.05, -0.3, 0.2, 0.25, 0.4], [-0.1, 0.2, 0.05, -0.3, 0.6]):
        q, dq = np.array(q), np.zeros(5)
        walker.set_pinned_state(q, dq, model.stance_leg)
        rigid.set_state(q, dq)
        assert walker.hip_height(model.stance_leg) == pytest.approx(rigid.hip_height, abs=1e-9)
