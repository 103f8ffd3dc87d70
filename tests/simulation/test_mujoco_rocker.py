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
    mj = simulate(model, gait, duration=1.0, engine="mujoco")
    assert len(mj.step_lengths) >= 2
    # the rigid walk's E_h at the touchdown; MuJoCo's comes from its own body poses
    assert np.allclose(mj.step_lengths, gait.step_length, rtol=0.02)
