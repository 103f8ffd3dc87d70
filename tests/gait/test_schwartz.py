"""The Schwartz et al. 2008 tables: the loader against the raw files and the data's physics."""

from __future__ import annotations

import csv
import io
from importlib.resources import files

import numpy as np
import pytest

from pedexo.errors import InvalidInputError
from pedexo.gait.schwartz import SPEEDS, TABLES, schwartz_curve


def _raw(name: str) -> list[dict[str, str]]:
    text = files("pedexo.data").joinpath("schwartz2008", name).read_text(encoding="utf-8")
    return list(csv.DictReader(io.StringIO(text)))


def _first_block(name: str, variable: str, speed: str) -> np.ndarray:
    """(cycle, mean, sd) rows of the first 51 rows of ``variable`` at ``speed``, file order."""
    rows = [r for r in _raw(name) if r["variable"] == variable and r["speed"] == speed][:51]
    return np.array([[float(r["gait_cycle"]), float(r["mean"]), float(r["sd"])] for r in rows])


def test_the_kinetic_tables_are_shipped_as_in_the_shared_data():
    for name in TABLES:
        assert len(_raw(name)) > 500, name


@pytest.mark.parametrize(
    ("name", "variable"),
    [
        ("joint_moments.csv", "Hip Ext/Flexion"),
        ("joint_moments.csv", "Knee Ext/Flexion"),
        ("joint_powers.csv", "Knee"),
        ("ground_reaction_forces.csv", "Vertical"),
    ],
)
def test_curves_are_the_files_first_block(name, variable):
    for speed in ("Free", "Very Fast"):
        curve = schwartz_curve(name, variable, speed)
        raw = _first_block(name, variable, speed)
        assert np.array_equal(curve.cycle, raw[:, 0])
        assert np.array_equal(curve.mean, raw[:, 1])
        assert np.array_equal(curve.sd, np.abs(raw[:, 2]))
        assert np.allclose(np.diff(curve.cycle), 0.02) and curve.cycle[-1] == 1.0


def test_the_sd_is_never_negative_and_the_vertical_forces_sd_is_flipped():
    raw_name = "ground_reaction_forces.csv"
    raw = _first_block(raw_name, "Vertical", "Free")
    assert np.all(raw[:, 2] < 0)  # the file's convention for this one variable
    assert np.array_equal(schwartz_curve("ground_reaction_forces.csv", "Vertical").sd, -raw[:, 2])
    for name in TABLES:  # the README's claim: every other sd of the files is >= 0
        rows = [r for r in _raw(name) if (name, r["variable"]) != (raw_name, "Vertical")]
        assert all(float(r["sd"]) >= 0 for r in rows), name


def test_the_sagittal_knee_block_is_the_one_whose_power_is_the_knee_power():
    """Power = moment × extension rate: the first knee block (and extensor-positive moments) is
    the sagittal moment of the powers file; the second block is not."""
    knee = schwartz_curve("joint_angles.csv", "Knee Flex/Extension")
    rate = -np.gradient(np.radians(knee.mean), knee.cycle)  # extension rate per cycle
    power = schwartz_curve("joint_powers.csv", "Knee").mean
    rows = [r for r in _raw("joint_moments.csv") if r["variable"] == "Knee Ext/Flexion"]
    second = np.array([float(r["mean"]) for r in rows if r["speed"] == "Free"][51:])
    first = schwartz_curve("joint_moments.csv", "Knee Ext/Flexion").mean
    assert np.corrcoef(first * rate, power)[0, 1] > 0.98
    assert np.corrcoef(second * rate, power)[0, 1] < 0.5


def test_both_feet_carry_one_body_weight_on_average():
    """Momentum over a cycle of steady walking: the mean vertical force of both feet is 1 BW
    and the mean anterior force 0 (the data's independent truth for its units)."""
    for speed in SPEEDS:
        for variable, expected in (("Vertical", 1.0), ("Anterior/Posterior", 0.0)):
            f = schwartz_curve("ground_reaction_forces.csv", variable, speed)
            both = f.mean[:26] + f.mean[25:]  # F(c) + F(c + 0.5), c in [0, 0.5]
            mean = np.trapezoid(both, f.cycle[:26]) / 0.5
            assert mean == pytest.approx(expected, abs=0.03), (speed, variable)


def test_unknown_names_are_one_line_errors():
    with pytest.raises(InvalidInputError, match="Hip Ext/Flexion"):
        schwartz_curve("joint_moments.csv", "Hip Flexion")
    with pytest.raises(InvalidInputError, match="table"):
        schwartz_curve("moments.csv", "Hip Ext/Flexion")
    with pytest.raises(InvalidInputError, match="speed"):
        schwartz_curve("joint_powers.csv", "Hip", "brisk")
