"""SimOptions: one home for the simulation's defaults, validated once."""

from __future__ import annotations

import dataclasses
import inspect
import math

import pytest

from pedexo.conventions import DEFAULT_GROUND_FRICTION
from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.simulation import DEFAULT_CONTROL_RATE, SimOptions, simulate


def test_defaults_and_documentation():
    o = SimOptions()
    assert o.duration == 5.0 and o.ground_friction == DEFAULT_GROUND_FRICTION
    assert o.check_stance_force is True and o.control_rate is None
    doc = inspect.getdoc(simulate)
    for name in SimOptions.names():  # help(simulate) lists every option
        assert f"{name}:" in doc or f"{name}," in doc or f", {name}" in doc, name


def test_validated_normalizes_the_control_rate():
    o = SimOptions(control_rate=True).validated()
    assert o.control_rate == DEFAULT_CONTROL_RATE
    assert o.sample_time == pytest.approx(1.0 / DEFAULT_CONTROL_RATE)
    assert SimOptions(control_rate=False).validated().control_rate is None
    assert SimOptions(control_rate=250).validated().sample_time == pytest.approx(4e-3)


def test_replace_and_round_trip():
    o = SimOptions().replace(duration=2.0, push=(0.5, 3.0)).validated()
    assert o.duration == 2.0 and o.push == (0.5, 3.0)
    back = SimOptions(**{**o.to_dict(), "push": tuple(o.to_dict()["push"])})
    assert dataclasses.astuple(back) == dataclasses.astuple(o)


@pytest.mark.parametrize(
    ("overrides", "error", "named"),
    [
        ({"durations": 1.0}, InvalidInputError, "durations"),
        ({"duration": -1.0}, OutOfRangeError, "duration = -1"),
        ({"duration": math.inf}, OutOfRangeError, "duration = inf"),
        ({"duration": "long"}, InvalidInputError, "'long'"),
        ({"control_rate": 0.1}, OutOfRangeError, "control_rate = 0.1"),
        ({"ground_friction": math.nan}, OutOfRangeError, "ground_friction = nan"),
        ({"push": (1.0,)}, InvalidInputError, "push"),
        ({"integrator": "Euler"}, InvalidInputError, "'Euler'"),
        ({"max_steps": 0}, OutOfRangeError, "max_steps = 0"),
        ({"max_steps": 2.5}, InvalidInputError, "max_steps = 2.5"),
        (
            {"max_step": 0.0},
            OutOfRangeError,
            "max_step = 0 s is outside the allowed range [1e-06, 5]",
        ),
        ({"max_step": math.nan}, OutOfRangeError, "max_step = nan"),
        ({"max_step": 6.0}, OutOfRangeError, "max_step = 6 s is outside"),
        (
            {"duration": 2.0, "max_step": 3.0},
            OutOfRangeError,
            "[1e-06, 2] s (at most the duration)",
        ),
        ({"rtol": 0.0}, OutOfRangeError, "rtol = 0 is outside the allowed range (0, 1]"),
        ({"rtol": math.inf}, OutOfRangeError, "rtol = inf"),
        ({"atol": -1.0}, OutOfRangeError, "atol = -1 is outside the allowed range (0, 1]"),
        ({"atol": math.nan}, OutOfRangeError, "atol = nan"),
        ({"fall_pitch": 0.0}, OutOfRangeError, "fall_pitch = 0 rad"),
        ({"fall_pitch": math.inf}, OutOfRangeError, "fall_pitch = inf"),
        ({"fall_height": math.nan}, OutOfRangeError, "fall_height = nan"),
        ({"scuff_tolerance": -0.001}, OutOfRangeError, "scuff_tolerance = -0.001 m"),
        ({"scuff_tolerance": math.inf}, OutOfRangeError, "scuff_tolerance = inf"),
        ({"min_phase_rate": math.nan}, OutOfRangeError, "min_phase_rate = nan"),
        (
            {"push": (-1.0, 5.0)},
            OutOfRangeError,
            "push time = -1 s is outside the allowed range [0, 5]",
        ),
        ({"push": (6.0, 5.0)}, OutOfRangeError, "push time = 6 s"),
        ({"push": (1.0, math.nan)}, OutOfRangeError, "push impulse = nan"),
        ({"push": "early"}, InvalidInputError, "push"),
        (
            {"saturate": "no"},
            InvalidInputError,
            "saturate = 'no' is invalid: expected true or false",
        ),
        ({"compiled": "false"}, InvalidInputError, "compiled = 'false'"),
        ({"check_stance_force": 0}, InvalidInputError, "check_stance_force = 0"),
    ],
)
def test_bad_options_name_the_value(overrides, error, named):
    with pytest.raises(error) as info:
        SimOptions().replace(**overrides).validated()
    assert named in str(info.value)


def test_the_default_max_step_suits_a_short_run():
    short = SimOptions(duration=0.005).validated()  # 10 ms steps: the run's end cuts the step
    assert short.max_step == SimOptions().max_step
    assert SimOptions(push=(0, 1)).validated().push == (0.0, 1.0)
