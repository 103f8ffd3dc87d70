"""The motors' budget and the assistance share."""

from __future__ import annotations

import csv
import io
from importlib.resources import files

import numpy as np
import pytest

from pedexo.gait.budget import MotorBudget, assistance_share, normative_moments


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
