"""Device mode, the default (``GaitOptions.device()`` on rocker feet, the feet issue): the
8-year-old's gait against the issue's targets for moments and ground force (Schwartz 2008 scaled
to the child's mass), contact-valid, and the same gait walked in MuJoCo on the same URDF."""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.dynamics import ankle_moments
from pedexo.gait import GaitOptions, normative_torque_weights
from pedexo.gait.budget import normative_peaks
from pedexo.simulation import simulate
from pedexo.simulation.sole import HEEL, sole_contact_mode

from ..conftest import device_gait

JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee")


def test_device_options():
    options = GaitOptions.device(n_sd=1.5)
    assert options.torque_weights == normative_torque_weights()
    assert options.max_normal_force_fraction == 1.2 and options.n_sd == 1.5
    assert options.max_moment_ratio == 1.45
    with pytest.raises(pedexo.OutOfRangeError, match="max_normal_force_fraction"):
        GaitOptions.device(max_normal_force_fraction=-1.0)
    with pytest.raises(pedexo.OutOfRangeError, match="max_moment_ratio"):
        GaitOptions.device(max_moment_ratio=0.0)


def test_joint_torque_bounds_are_the_normative_peaks_times_the_ratio():
    """The feet issue's normative peaks at free speed [N·m/kg] (stance hip, stance knee, swing
    hip, swing knee: 0.725, 0.367, 0.625, 0.260) × the ratio × the child's mass; the lower of
    that and the torque limit per joint."""
    issue = np.array([0.725, 0.367, 0.625, 0.260])
    bounds = GaitOptions(max_moment_ratio=1.5).joint_torque_bounds(31.6)
    np.testing.assert_allclose(bounds, 1.5 * issue * 31.6, rtol=5e-3)
    limited = GaitOptions(max_moment_ratio=1.5, torque_limit=21.1).joint_torque_bounds(31.6)
    np.testing.assert_allclose(limited, np.minimum(21.1, 1.5 * issue * 31.6), rtol=5e-3)
    assert np.all(GaitOptions().joint_torque_bounds(None) == np.inf)
    with pytest.raises(pedexo.InvalidInputError, match="mass"):
        GaitOptions(max_moment_ratio=1.5).joint_torque_bounds(None)


def test_the_moment_bound_moves_the_optimum_within_the_target():
    """On the earlier rocker (0.3 leg lengths, the arc under the shank axis, no mass scaling)
    the 11-year-old's optimum loads the stance hip to about 1.85× its normative peak; with
    ``max_moment_ratio`` 1.45 every joint is within the 1.5× target (Schwartz's moments scaled
    to the child's mass, computed from the gait), at almost the same objective: the bound
    costs less than 1 % of it. (That rocker predates the sole: its arc under the shank axis
    touches down behind the heel, and with the contact held on the sole IPOPT does not
    converge at offset 0, docs/rocker_geometry.txt; sole_contact off, so the foot lands on its
    heel's edge and pivots about it until the arc takes over.)"""
    child = pedexo.Child.from_age(11)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(
        child, fit, foot="rocker", rocker_radius=0.3 * child.leg_length, rocker_offset=0.0
    )
    gaits = {
        ratio: pedexo.optimize_gait(
            model,
            child,
            fit=fit,
            options=GaitOptions.device(
                max_moment_ratio=ratio, torque_reference_mass=None, sole_contact=False
            ),
        )
        for ratio in (1.45, None)
    }
    for ratio, gait in gaits.items():
        comparison = pedexo.compare_to_normative(gait)
        ratios = [comparison.row("moment", joint).peak_ratio for joint in JOINTS]
        assert (max(ratios) <= 1.5) == (ratio is not None), ratios
    bounded = gaits[1.45]
    bound = GaitOptions.device().joint_torque_bounds(child.mass)
    assert np.all(np.max(np.abs(bounded.u), axis=0) <= bound * (1 + 1e-6))
    assert bounded.stats["objective"] < 1.01 * gaits[None].stats["objective"]
    assert bounded.contact_valid()


@pytest.mark.parametrize("age", [6, 8, 11])
def test_device_gait_meets_the_angle_moment_and_force_targets(age):
    """The feet issue's targets at ages 6, 8 and 11 on the default rocker (the children's
    roll-over shape, ``urdf/config/child.yaml``): joint angles within 5° RMS of Schwartz per
    joint, peak hip and knee moments ≤ 1.5× the normative peaks, peak vertical ground force
    ≤ 1.4 child body weights, every contact criterion."""
    gait = device_gait(age)
    assert np.all(gait.rms_to_reference() <= 5.0), gait.rms_to_reference()
    comparison = pedexo.compare_to_normative(gait)
    ratios = [comparison.row("moment", joint).peak_ratio for joint in JOINTS]
    assert max(ratios) <= 1.5, ratios
    assert comparison.row("grf", "vertical").gait_peak / comparison.weight <= 1.4
    assert gait.contact_valid()


def test_torque_scale_follows_the_childs_mass():
    """(m_ref / m)²: the 8-year-old of Table 1 unscaled in device mode, a child twice as heavy
    at a quarter; without a reference mass, 1."""
    device = GaitOptions.device()
    assert device.torque_scale(pedexo.Child.from_age(8).mass) == pytest.approx(1.0, abs=1e-3)
    assert device.torque_scale(2 * device.torque_reference_mass) == pytest.approx(0.25)
    assert GaitOptions().torque_scale(None) == 1.0
    with pytest.raises(pedexo.InvalidInputError, match="mass"):
        device.torque_scale(None)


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
    # the child's ankle (pedexo.dynamics.ankle): MuJoCo's contact wrench on the stance foot,
    # taken about the ankle, is the moment the rigid model's contact point gives at MuJoCo's
    # states and forces (its sole mesh presses where the arc touches), outside the landings
    since = mj.t - np.concatenate([[-1.0], mj.impact_times])[mj.step]
    until = np.concatenate([mj.impact_times, [np.inf]])[mj.step] - mj.t
    quiet = since > 0.02
    measured = mj.stance_ankle_moment
    geometric = ankle_moments(gait.model, mj.q, mj.stance_force)
    assert np.abs(measured - geometric)[quiet].max() < 1.0
    assert np.array_equal(mj.ankle_moments(), measured)
    # and it peaks as the optimized gait's does up to 15 ms before each touchdown (in the last
    # 15 ms MuJoCo's stance force rises: README, device mode)
    designed = ankle_moments(gait.model, gait.q, gait.stance_force).max()
    assert measured[quiet & (until > 0.015)].max() == pytest.approx(designed, rel=0.1)


def test_within_every_limit_of_the_actuator_the_8_year_old_still_walks():
    """With the actuator's limits as constraints (21.1 N m peak, 144 W, 5.9 N m per motor over
    a stride) the 8-year-old's device-mode gait still exists: the exoskeleton alone supplies
    it, the child nothing, it stays contact-valid and MuJoCo walks it 20 steps."""
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
    limits = {"torque_limit": 21.1, "motor_power": 144.0, "motor_continuous_torque": 5.9}
    gait = pedexo.optimize_gait(model, child, fit=fit, options=GaitOptions.device(**limits))
    share = pedexo.assistance(gait)
    np.testing.assert_allclose(share.child_peak, 0.0, atol=1e-6)
    assert share.met and gait.contact_valid()
    assert np.max(np.abs(gait.u * gait.dq[:, 1:5])) <= 144.0 * (1 + 1e-6)
    walk = pedexo.simulate(model, gait, duration=12.0, engine="mujoco")
    assert walk.completed and len(walk.step_periods) >= 20, walk.failure_detail


def test_a_fast_step_needs_the_heel_edge():
    """README: at Fast speed the 8-year-old's device-mode step lands on its heel's edge and
    pivots about it (a child's heel rocker); it is contact-valid with every moment within
    1.5 times the normative peak at that speed. Holding the contact on the arc
    (``sole_contact``) no such step exists: the failure names the sole's bound."""
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
    gait = pedexo.optimize_gait(model, child, "Fast", fit=fit, options=GaitOptions.device())
    assert gait.contact_valid()
    assert np.any(sole_contact_mode(model, gait.q) == HEEL)
    # the endless arc's gait, solved first, left the sole: the pivots' gait was solved after
    assert 0 < gait.stats["arc_iterations"] < gait.stats["iterations"]
    ratios = gait.peak_torques() / (normative_peaks("Fast") * child.mass)
    assert np.all(ratios <= 1.45 * (1 + 1e-6))
    held = GaitOptions.device(sole_contact=True, max_iter=150)
    with pytest.raises(pedexo.SolverError, match="Maximum_Iterations_Exceeded") as failed:
        pedexo.optimize_gait(model, child, "Fast", fit=fit, options=held)
    assert "on or past their bounds there: sole_contact (upper)" in str(failed.value)
