"""A gait's kinetics against the normative ones: the moments against Pinocchio's RNEA, the
powers against the energy balance, the ground force against the momentum balance, the scaling
against the raw CSV, and the table's figures against gaits built to match or double the data."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from importlib.resources import files

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import trapezoid

from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.gait import NormativeOptions, compare_to_normative
from pedexo.gait.budget import normative_moments
from pedexo.gait.normative import FORMAT, FORMAT_VERSION

from ..conftest import default_gait, planar_model

JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee")


def _raw(
    name: str, variable: str, speed: str = "Free"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The first 51 rows of ``variable`` in the shipped file, as (cycle, mean, sd)."""
    text = files("pedexo.data").joinpath("schwartz2008", name).read_text(encoding="utf-8")
    rows = [
        r
        for r in csv.DictReader(io.StringIO(text))
        if r["variable"] == variable and r["speed"] == speed
    ][:51]
    a = np.array([[float(r["gait_cycle"]), float(r["mean"]), float(r["sd"])] for r in rows])
    return a[:, 0], a[:, 1], a[:, 2]


@pytest.fixture(scope="module")
def gait():
    return default_gait(8)


@pytest.fixture(scope="module")
def comparison(gait):
    return compare_to_normative(gait)


def test_normative_peaks_are_the_issues(comparison):
    """Stance = first half of the leg's cycle, swing = second half [N·m/kg]."""
    expected = {"stance hip": 0.725, "stance knee": 0.367, "swing hip": 0.625, "swing knee": 0.260}
    budget = normative_moments()
    for name, peak in expected.items():
        row = comparison.row("moment", name)
        assert row.normative_peak / comparison.mass == pytest.approx(
            peak, abs=5e-4 + 1e-9
        )  # 3 d.p.
        assert row.normative_peak / comparison.mass == pytest.approx(
            budget[name.replace(" ", "_")]["peak"], rel=1e-12
        )
    assert comparison.row("grf", "vertical").normative_peak / comparison.weight == pytest.approx(
        1.10, abs=0.01
    )


def test_normative_curves_are_the_csv_scaled_to_the_mass_with_pedexos_signs(gait):
    for mass in (31.6, 47.0):
        c = compare_to_normative(gait, mass=mass)
        weight = mass * 9.81
        for key, name, variable, scale in (
            ("moment:hip", "joint_moments.csv", "Hip Ext/Flexion", mass),
            ("moment:knee", "joint_moments.csv", "Knee Ext/Flexion", -mass),  # flexion +
            ("power:hip", "joint_powers.csv", "Hip", mass),
            ("power:knee", "joint_powers.csv", "Knee", mass),
            ("moment:ankle", "joint_moments.csv", "Ankle Dorsi/Plantarflexion", mass),
            ("power:ankle", "joint_powers.csv", "Ankle", mass),
            ("grf:vertical", "ground_reaction_forces.csv", "Vertical", weight),
            ("grf:horizontal", "ground_reaction_forces.csv", "Anterior/Posterior", weight),
        ):
            cycle, mean, sd = _raw(name, variable)
            curve = c.normative_cycle[key]
            assert np.array_equal(curve[0], cycle)
            assert np.allclose(curve[1], scale * mean, rtol=1e-12, atol=0)
            assert np.allclose(curve[2], abs(scale) * np.abs(sd), rtol=1e-12, atol=0)


def test_moments_are_pinocchios_inverse_dynamics_at_the_samples(gait, comparison):
    """u = Bᵀ-rows of Tᵀ RNEA(θ, θ̇, θ̈) on the chain rooted at the stance foot (and the
    unactuated row is zero: the gait is a motion of the model)."""
    rooted = gait.model.rooted
    T = rooted.T
    for k in range(0, len(gait.t), 5):
        tau = T.T @ pin.rnea(
            rooted.model, rooted.data, T @ gait.q[k], T @ gait.dq[k], T @ gait.ddq[k]
        )
        assert abs(tau[0]) < 1e-6
        for i, name in enumerate(JOINTS):
            assert comparison.traces[f"moment:{name}"].gait[k] == pytest.approx(
                tau[i + 1], abs=1e-6
            )


def test_powers_add_up_to_the_rate_and_the_change_of_the_energy(gait, comparison):
    """Σ u ω = q̇ᵀ(M q̈ + C q̇ + G) at every sample, and ∫ Σ u ω dt = ΔE over the swing phase
    (the pinned stance foot does no work)."""
    model = gait.model
    total = sum(comparison.traces[f"power:{name}"].gait for name in JOINTS)
    for k in range(0, len(gait.t), 5):
        q, dq = gait.q[k], gait.dq[k]
        rate = dq @ (model.M(q) @ gait.ddq[k] + model.C(q, dq) @ dq + model.G(q))
        assert total[k] == pytest.approx(rate, abs=1e-5)
    work = trapezoid(total, gait.t)
    change = model.energy(gait.q[-1], gait.dq[-1]) - model.energy(gait.q[0], gait.dq[0])
    assert work == pytest.approx(change, abs=0.01 * trapezoid(np.abs(total), gait.t))


def _com_velocity(gait, k: int) -> np.ndarray:
    """The centre of mass's velocity (x, z) [m/s] of sample k, on the floating planar model."""
    model = planar_model(gait.urdf)
    data = model.createData()
    qe, dqe = gait.model.extended_state(gait.q[k], gait.dq[k])  # stance leg left: Pinocchio order
    pin.centerOfMass(model, data, qe, dqe)
    assert np.allclose(data.com[0][[0, 2]], gait.model.center_of_mass(gait.q[k]), atol=1e-12)
    return np.array(data.vcom[0])[[0, 2]]


def test_ground_force_is_the_rate_of_the_momentum(gait, comparison):
    """∫(F − m g) dt = m Δv_com over the swing phase; with the impact's impulse a periodic step
    has the model's weight as its mean vertical force and no mean horizontal force."""
    m, g = gait.model.total_mass, gait.model.g
    fx = comparison.traces["grf:horizontal"].gait
    fz = comparison.traces["grf:vertical"].gait
    dv = _com_velocity(gait, len(gait.t) - 1) - _com_velocity(gait, 0)
    scale = m * g * gait.step_period  # the weight's impulse over a step [N·s]
    assert trapezoid(fx, gait.t) == pytest.approx(m * dv[0], abs=1e-3 * scale)
    assert trapezoid(fz - m * g, gait.t) == pytest.approx(m * dv[1], abs=1e-3 * scale)
    mean = comparison.mean_ground_force * comparison.weight  # [N], impulse included
    assert mean[1] == pytest.approx(m * g, rel=1e-3)
    assert mean[0] == pytest.approx(0.0, abs=1e-3 * m * g)
    assert comparison.model_mass == pytest.approx(m)


def test_time_maps_the_step_onto_half_a_cycle_of_each_leg(gait):
    tau = gait.t / gait.step_period
    for start in (0.0, 0.05):
        c = compare_to_normative(gait, cycle_start=start)
        stance, swing = c.traces["moment:stance hip"], c.traces["moment:swing knee"]
        assert np.allclose(stance.cycle, start + 0.5 * tau)
        assert np.allclose(swing.cycle, start + 0.5 + 0.5 * tau)
        assert c.row("moment", "swing hip").window == pytest.approx((start + 0.5, start + 1.0))
        cycle, mean, _ = _raw("joint_moments.csv", "Knee Ext/Flexion")
        wrapped = np.where(swing.cycle > 1, swing.cycle - 1, swing.cycle)
        assert np.allclose(swing.mean, -c.mass * np.interp(wrapped, cycle, mean))
    assert np.array_equal(c.traces["grf:vertical"].gait, gait.stance_force[:, 1])


def test_a_gait_on_the_normative_mean_scores_zero_and_twice_it_scores_its_rms(gait):
    """Replace the torques by the normative moments at the gait's samples: RMS difference 0,
    all inside ±1 SD, peak ratio ≤ 1 (and near 1); doubled, the RMS difference is the
    normative RMS over each half (the budget's, from the data samples)."""
    tau = gait.t / gait.step_period
    u = np.empty_like(gait.u)
    for i, (name, variable, sign) in enumerate(
        (
            ("stance", "Hip Ext/Flexion", 1),
            ("stance", "Knee Ext/Flexion", -1),
            ("swing", "Hip Ext/Flexion", 1),
            ("swing", "Knee Ext/Flexion", -1),
        )
    ):
        cycle, mean, _ = _raw("joint_moments.csv", variable)
        u[:, i] = (
            sign * 31.6 * np.interp(0.5 * tau + (0.5 if name == "swing" else 0.0), cycle, mean)
        )
    on_mean = compare_to_normative(dataclasses.replace(gait, u=u))
    doubled = compare_to_normative(dataclasses.replace(gait, u=2 * u))
    budget = normative_moments()
    for name in JOINTS:
        row = on_mean.row("moment", name)
        assert row.rms_difference == pytest.approx(0.0, abs=1e-12)
        assert row.inside_sd == pytest.approx(1.0)
        assert 0.9 < row.peak_ratio <= 1.0 + 1e-12
        rms = budget[name.replace(" ", "_")]["rms"]
        assert doubled.row("moment", name).rms_difference == pytest.approx(rms, rel=0.03)
        assert doubled.row("moment", name).peak_ratio == pytest.approx(2 * row.peak_ratio)


def test_files_carry_the_table_and_the_format_version(comparison, tmp_path):
    path = comparison.save(tmp_path / "normative.csv")
    rows = list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))
    assert [(r["quantity"], r["name"]) for r in rows] == [
        (r.quantity, r.name) for r in comparison.rows
    ]
    for r, row in zip(rows, comparison.rows):
        assert float(r["peak_ratio"]) == row.peak_ratio
        assert float(r["rms_difference"]) == row.rms_difference
        assert r["format"] == FORMAT and int(r["format_version"]) == FORMAT_VERSION
        assert float(r["mass"]) == comparison.mass
    data = json.loads(comparison.save(tmp_path / "normative.json").read_text(encoding="utf-8"))
    assert data["format"] == FORMAT and data["format_version"] == FORMAT_VERSION
    assert data["rows"][0]["peak_ratio"] == comparison.rows[0].peak_ratio
    assert len(data["traces"]["grf:vertical"]["gait"]) == len(
        comparison.traces["grf:vertical"].gait
    )
    with pytest.raises(InvalidInputError, match=r"\.csv or \.json"):
        comparison.save(tmp_path / "normative.txt")
    text = comparison.table()
    assert "stance knee" in text and "N·m/kg" in text and "31.6 kg" in text


def test_bad_options_are_one_line_errors(gait):
    with pytest.raises(InvalidInputError, match="mass"):
        compare_to_normative(gait, mass=-3.0)
    with pytest.raises(InvalidInputError, match="mass"):
        compare_to_normative(gait, NormativeOptions(mass="heavy"))  # type: ignore[arg-type]
    with pytest.raises(OutOfRangeError, match="cycle_start"):
        compare_to_normative(gait, cycle_start=0.3)
    with pytest.raises(InvalidInputError, match="speed"):
        compare_to_normative(gait, speed="brisk")
    with pytest.raises(InvalidInputError, match="cycle_start, mass, speed"):
        compare_to_normative(gait, weight=30.0)
    with pytest.raises(InvalidInputError, match="mass"):
        compare_to_normative(dataclasses.replace(gait, child={}))
    assert compare_to_normative(dataclasses.replace(gait, child={}), mass=30.0).mass == 30.0
    assert compare_to_normative(gait, speed="very_fast").speed == "Very Fast"
