"""The two-domain gait's heel strike (pedexo/gait/double_support.py): a transversal landing."""

from __future__ import annotations

import pytest

import pedexo
from pedexo.errors import OutOfRangeError
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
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
