"""The device-mode candidate (``GaitOptions.device()`` on rocker feet, the feet issue): the
8-year-old's gait against the issue's targets for moments and ground force (Schwartz 2008 scaled
to the child's mass), contact-valid, and the same gait walked in MuJoCo on the same URDF."""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.gait import GaitOptions, normative_torque_weights
from pedexo.simulation import simulate

from ..conftest import device_gait

JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee")


def test_device_options():
    options = GaitOptions.device(n_sd=1.5)
    assert options.torque_weights == normative_torque_weights()
    assert options.max_normal_force_fraction == 1.2 and options.n_sd == 1.5
    with pytest.raises(pedexo.OutOfRangeError, match="max_normal_force_fraction"):
        GaitOptions.device(max_normal_force_fraction=-1.0)


def test_device_gait_meets_the_moment_and_force_targets_at_age_8():
    """Peak hip and knee moments ≤ 1.5× the normative peaks per joint, peak vertical ground
    force ≤ 1.4 child body weights, every contact criterion (the issue's targets)."""
    gait = device_gait(8)
    comparison = pedexo.compare_to_normative(gait)
    ratios = [comparison.row("moment", joint).peak_ratio for joint in JOINTS]
    assert max(ratios) <= 1.5, ratios
    vertical = comparison.row("grf", "vertical")
    assert vertical.gait_peak / comparison.weight <= 1.4
    assert gait.contact_valid()


def test_device_gait_walks_20_steps_in_mujoco():
    """MuJoCo (μ 0.6, τ 3 ms) on the same URDF walks the device gait 12 s. The step length
    matches the rigid gait's to 1 %; the period is a few percent longer, the compliance of
    the contact under the rolling foot (docs/mujoco_stiffness.txt)."""
    pytest.importorskip("mujoco")
    gait = device_gait(8)
    mj = simulate(gait.model, gait, duration=12.0, engine="mujoco")
    assert mj.outcome == "completed", mj.failure_detail
    assert len(mj.step_periods) >= 20
    assert np.mean(mj.step_lengths[-10:]) == pytest.approx(gait.step_length, rel=0.01)
    assert 1.0 <= np.mean(mj.step_periods[-10:]) / gait.step_period <= 1.10
