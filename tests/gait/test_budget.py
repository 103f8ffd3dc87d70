"""The motors' budget and the assistance share."""

from __future__ import annotations

import csv
import dataclasses
import io
from importlib.resources import files

import numpy as np
import pytest

from pedexo.dynamics import ankle_moments
from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.gait.budget import (
    MotorBudget,
    assistance,
    assistance_if_known,
    assistance_share,
    normative_moments,
)


def test_normative_peaks():
    m = normative_moments()
    assert m["stance_hip"]["peak"] == pytest.approx(0.725, abs=1e-3)
    assert m["stance_knee"]["peak"] == pytest.approx(0.367, abs=1e-3)
    assert m["swing_hip"]["peak"] == pytest.approx(0.625, abs=1e-3)
    assert m["swing_knee"]["peak"] == pytest.approx(0.260, abs=1e-3)


def test_share_respects_the_limits():
    b = MotorBudget.actuator()
    assert b.peak == pytest.approx(21.1)
    t = np.linspace(0, 0.5, 201)
    u = np.column_stack([40 * np.sin(8 * t), 20 * np.cos(6 * t), 15 * t, -30 * t])
    omega = np.column_stack([10 * np.cos(8 * t), 3 * np.ones_like(t), 1 + 0 * t, 2 + 0 * t])
    s = assistance_share(t, u, omega, b)
    assert np.all(np.abs(s["exo"]) <= b.peak + 1e-12)
    assert np.all(np.abs(s["exo_power"]) <= b.power + 1e-9)
    assert np.all(s["exo_cycle_rms"] <= b.continuous + 1e-9)
    assert np.allclose(s["exo"] + s["child"], u)


def test_normative_rms_uses_the_sagittal_knee_block_only():
    """The RMS over each half is that of the file's first knee block (the second one, the
    frontal moment, must not be mixed in)."""
    text = files("pedexo.data").joinpath("schwartz2008", "joint_moments.csv").read_text()
    rows = [
        r
        for r in csv.DictReader(io.StringIO(text))
        if r["variable"] == "Knee Ext/Flexion" and r["speed"] == "Free"
    ][:51]
    c = np.array([float(r["gait_cycle"]) for r in rows])
    m = np.array([float(r["mean"]) for r in rows])
    stance = c <= 0.5
    rms = np.sqrt(np.trapezoid(m[stance] ** 2, c[stance]) / 0.5)
    assert normative_moments()["stance_knee"]["rms"] == pytest.approx(rms, rel=1e-12)


@pytest.fixture(scope="module")
def gait():
    from ..conftest import device_gait

    return device_gait(8)


def test_the_device_gaits_shares_are_within_the_motors_and_add_up(gait):
    """The exoskeleton's share of the default gait stays within the actuator (21.1 N m peak,
    5.9 N m RMS, 144 W); the child's is the rest, so the peaks add up to at least the gait's;
    the normative peaks are the feet issue's 0.725 / 0.367 / 0.625 / 0.260 N m/kg x 31.6 kg."""
    share = assistance(gait)
    assert np.all(share.exo_peak <= 21.1 + 1e-9) and np.all(share.exo_power_peak <= 144 + 1e-9)
    assert np.all(share.exo_cycle_rms <= 5.9 + 1e-9)
    assert np.all(share.exo_peak + share.child_peak >= share.torque_peak - 1e-9)
    assert np.all(share.child_peak <= share.torque_peak + 1e-9)
    expected = np.array([0.725, 0.367, 0.625, 0.260]) * 31.6
    np.testing.assert_allclose(share.normative_peak, expected, atol=1e-3 * 31.6)
    np.testing.assert_allclose(share.child_ratio, share.child_peak / share.normative_peak)
    # the stance hip's 24 N m is beyond the motor's peak: the child supplies the rest
    assert share.torque_peak[0] > 21.1 and share.child_peak[0] > 0
    assert share.within_speed and share.met and not np.any(share.shortfall)


def test_the_fraction_and_the_childs_capacity(gait):
    none = assistance(gait, fraction=0.0)
    np.testing.assert_allclose(none.exo_peak, 0.0)
    np.testing.assert_allclose(none.child_peak, none.torque_peak)
    unlimited = assistance(gait, budget=MotorBudget())
    np.testing.assert_allclose(unlimited.child_peak, 0.0, atol=1e-12)
    short = assistance(gait, child_capacity=0.0)  # a child who can supply nothing
    np.testing.assert_allclose(short.shortfall, short.child_peak)
    assert not short.met and short.to_dict()["shortfall"][0] == pytest.approx(short.child_peak[0])
    capable = assistance(gait, child_capacity=1.0)
    assert not np.any(capable.shortfall)
    # but the rigid foot asks more of the child's ankle than a typical child's push-off
    # (pedexo.dynamics.ankle_moments; Schwartz's stance peak 1.2261 N m/kg x 31.6 kg):
    # the exoskeleton drives no ankle, so that child is short there
    ankle = np.abs(ankle_moments(gait.model, gait.q, gait.stance_force)).max()
    assert capable.ankle_peak == ankle and capable.ankle_normative_peak == 1.2261 * 31.6
    assert capable.ankle_shortfall == pytest.approx(ankle - 1.2261 * 31.6) and not capable.met
    assert assistance(gait, child_capacity=1.5).met and short.ankle_shortfall == ankle
    for bad, name in (
        ({"fraction": 1.5}, "fraction = 1.5"),
        ({"child_capacity": -1.0}, "child_capacity = -1"),
    ):
        with pytest.raises(OutOfRangeError, match=name):
            assistance(gait, **bad)


def test_a_gait_without_a_childs_mass_has_no_shares(gait):
    """assistance refuses a gait that records no child's mass; assistance_if_known, which the
    reports use, gives None for it and assistance's own result otherwise."""
    bare = dataclasses.replace(gait, child={k: v for k, v in gait.child.items() if k != "mass"})
    with pytest.raises(InvalidInputError, match="mass"):
        assistance(bare)
    assert assistance_if_known(bare) is None
    known = assistance_if_known(gait, fraction=0.5, child_capacity=1.0)
    expected = assistance(gait, fraction=0.5, child_capacity=1.0)
    assert known is not None and known.to_dict() == expected.to_dict()
