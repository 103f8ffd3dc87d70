"""The two-domain gait (pedexo/gait/double_support.py): a transversal heel strike, and the gait
options' motor limits."""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.errors import OutOfRangeError
from pedexo.gait.budget import MotorBudget
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
from pedexo.gait.multidomain_transcription import motor_limits
from tests.conftest import two_domain_gait


def test_the_landing_foot_crosses_the_ground_at_the_least_speed_or_faster():
    """The periodic orbit must cross the switching surface transversally: the landing foot
    descends at min_touchdown_speed or faster (by its own kinematics, not the NLP's row), and
    the strike keeps the trailing foot down with both impulses pushing."""
    model, gait = two_domain_gait(8)
    q, dq = gait.gait.q[-1], gait.gait.dq[-1]
    v_z = model.swing_foot_velocity(q, dq)[1]
    assert v_z <= -DoubleSupportOptions().min_touchdown_speed + 1e-6
    assert gait.impulse_leading[1] > 0 and gait.impulse_trailing[1] >= -1e-9


def test_min_touchdown_speed_outside_its_range_is_refused():
    child = pedexo.Child.from_age(8)
    model = pedexo.BipedModel.from_child(child, foot="rocker")
    options = DoubleSupportOptions(gait=pedexo.GaitOptions.device(), min_touchdown_speed=0.5)
    with pytest.raises(OutOfRangeError, match=r"min_touchdown_speed = 0.5 m/s .*\[0, 0.4\]"):
        optimize_multidomain_gait(model, child, options=options)


def test_the_gait_options_motor_power_bounds_the_two_domain_gait():
    """GaitOptions.motor_power reaches the two-domain NLP as it reaches the single-domain one:
    at 80 % of the unbounded gait's peak joint power, no sample's |u q̇| exceeds it."""
    model, free = two_domain_gait(8)
    power = np.abs(free.gait.u * free.gait.dq[:, 1:]).max()
    limit = 0.8 * power
    child = pedexo.Child.from_age(8)
    options = DoubleSupportOptions(gait=pedexo.GaitOptions.device(motor_power=limit))
    bounded = optimize_multidomain_gait(model, child, options=options)
    assert np.abs(bounded.gait.u * bounded.gait.dq[:, 1:]).max() <= limit * (1 + 1e-6)


def test_motor_limits_take_the_tighter_of_the_budget_and_the_gait_options():
    gait = pedexo.GaitOptions(motor_power=100.0, motor_continuous_torque=None)
    assert motor_limits(DoubleSupportOptions(gait=pedexo.GaitOptions())) is None
    merged = motor_limits(DoubleSupportOptions(gait=gait, budget=MotorBudget(21.1, 5.9, 144.0)))
    assert merged == MotorBudget(21.1, 5.9, 100.0)
    alone = motor_limits(DoubleSupportOptions(gait=gait))
    assert alone == MotorBudget(None, None, 100.0, None)
