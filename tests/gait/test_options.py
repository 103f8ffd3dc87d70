"""GaitOptions.validated: every field checked, the message naming the value and its range."""

from __future__ import annotations

import math

import pytest

from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.gait import GaitOptions

NAN, INF = math.nan, math.inf


@pytest.mark.parametrize(
    ("overrides", "error", "words"),
    [
        ({"max_velocity": -1.0}, OutOfRangeError, ["max_velocity = -1", "(0, 1000] rad/s"]),
        ({"max_velocity": NAN}, OutOfRangeError, ["max_velocity = nan", "(0, 1000]"]),
        ({"max_velocity": 0.0}, OutOfRangeError, ["max_velocity = 0", "(0, 1000]"]),
        ({"torso_pitch": (0.35, -0.35)}, OutOfRangeError, ["torso_pitch upper bound = -0.35"]),
        ({"torso_pitch": (0.3, 0.3)}, OutOfRangeError, ["torso_pitch upper bound = 0.3"]),
        ({"torso_pitch": (NAN, 0.3)}, OutOfRangeError, ["torso_pitch[0] = nan", "[-1.5708"]),
        ({"torso_pitch": (0.1,)}, InvalidInputError, ["torso_pitch", "2 numbers"]),
        ({"min_normal_force": NAN}, OutOfRangeError, ["min_normal_force = nan", "[0, 10000] N"]),
        ({"min_liftoff_velocity": NAN}, OutOfRangeError, ["min_liftoff_velocity = nan"]),
        ({"min_phase_rate": NAN}, OutOfRangeError, ["min_phase_rate = nan", "(0, 10] m/s"]),
        ({"min_phase_rate": 0.0}, OutOfRangeError, ["min_phase_rate = 0"]),
        ({"weights": (1.0, 1.0, 1.0, NAN)}, OutOfRangeError, ["weights[3] = nan"]),
        ({"weights": (1.0, 1.0, 1.0, INF)}, OutOfRangeError, ["weights[3] = inf"]),
        ({"torque_weights": (1.0, -1.0, 1.0, 1.0)}, OutOfRangeError, ["torque_weights[1] = -1"]),
        ({"torque_weights": (1.0, 1.0)}, InvalidInputError, ["torque_weights", "4 numbers"]),
        ({"weights": "1111"}, InvalidInputError, ["weights", "4 numbers"]),
        ({"max_iter": 0}, OutOfRangeError, ["max_iter = 0", "[1, 100000]"]),
        ({"max_iter": 2.5}, InvalidInputError, ["max_iter", "an integer"]),
        ({"degree": 2.5}, InvalidInputError, ["degree", "an integer"]),
        ({"torque_limit": INF}, OutOfRangeError, ["torque_limit = inf"]),
        ({"torque_limit": 0.0}, OutOfRangeError, ["torque_limit = 0"]),
        ({"max_touchdown_velocity": (0.8, NAN)}, OutOfRangeError, ["max_touchdown_velocity[1]"]),
        ({"friction": 0.0}, OutOfRangeError, ["friction = 0 is outside", "(0, 2]"]),
        ({"friction": 0.3}, OutOfRangeError, ["friction = 0.3 is", "design_friction = 0.4"]),
        ({"design_friction": 0.7}, OutOfRangeError, ["design_friction = 0.7", "(0, 0.6]"]),
        ({"design_friction": 0.0}, OutOfRangeError, ["design_friction = 0 is"]),
        ({"min_normal_force_fraction": 2.0}, OutOfRangeError, ["min_normal_force_fraction = 2"]),
        ({"max_normal_force_fraction": 0.1}, OutOfRangeError, ["max_normal_force_fraction = 0.1"]),
        ({"linear_controls": "no"}, InvalidInputError, ["linear_controls = 'no'", "true or false"]),
        ({"bound_step_period": "false"}, InvalidInputError, ["bound_step_period = 'false'"]),
        ({"verbose": 1}, InvalidInputError, ["verbose = 1", "true or false"]),
    ],
)
def test_bad_options_name_the_value_and_range(overrides, error, words):
    with pytest.raises(error) as info:
        GaitOptions.from_overrides(overrides)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_good_options_pass():
    GaitOptions().validated()
    GaitOptions.paper().validated()
    GaitOptions(friction=0.3, design_friction=0.3, torso_pitch=(-0.2, 0.4)).validated()
    GaitOptions(min_normal_force_fraction=2.0, max_normal_force_fraction=None).validated()
    GaitOptions(max_iter=1, linear_controls=False, torque_limit=50.0).validated()
