"""The rocker's contact on its sole (pedexo/simulation/sole.py, pedexo/dynamics/rocker.py): the
sole's range against the foot's world kinematics in Pinocchio, the optimizer's sole_contact rows,
and the off_sole failure of an over-rolling walk in the rigid simulation and in MuJoCo."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import pedexo
from pedexo.dynamics.rocker import sole_extent
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
from pedexo.simulation import SimOptions, default_controller
from pedexo.simulation.closed_loop import ClosedLoop
from pedexo.simulation.double_support import simulate_double_support
from pedexo.simulation.hybrid import run_hybrid
from pedexo.simulation.result import build_simulation
from pedexo.simulation.sole import SOLE_TOLERANCE, contact_along_sole


@functools.cache
def rocker_model(radius_fraction: float | None = None) -> tuple[pedexo.Child, pedexo.BipedModel]:
    """The 8-year-old on rocker feet (the default arc, or one of ``radius_fraction`` heights)."""
    child = pedexo.Child.from_age(8)
    radius = None if radius_fraction is None else radius_fraction * child.height
    fit = pedexo.fit_exoskeleton(child)
    return child, pedexo.BipedModel.from_child(child, fit, foot="rocker", rocker_radius=radius)


@functools.cache
def device_gait(radius_fraction: float | None, sole_contact: bool) -> pedexo.Gait:
    child, model = rocker_model(radius_fraction)
    options = pedexo.GaitOptions.device(sole_contact=sole_contact)
    return pedexo.optimize_gait(model, child, fit=pedexo.fit_exoskeleton(child), options=options)


def test_sole_range_is_where_the_arc_touches_the_ground():
    """At random stance poses the ground contact is the arc's lowest point in the world
    (Pinocchio's placement of the foot frame, the arc's centre): its place along the foot is
    contact_along_sole's R sin φ; and at either end of sole_pitch_range the arc's lowest point
    is the sole's heel or toe (the URDF's visual box), so beyond it the foot would stand on
    its edge."""
    _, model = rocker_model()
    heel, toe = sole_extent(model.urdf)
    assert heel < 0 < toe and toe - heel == pytest.approx(0.152 * 1.321, rel=0.01)
    R, frame = model.foot_radius, model.stance_foot_frame
    rng = np.random.default_rng(5)
    for q in np.array([0.05, -0.3, 0.2, 0.3, 0.1]) + 0.2 * rng.standard_normal((8, 5)):
        qe = model.extended(q)
        data = model.model.createData()
        pin.framesForwardKinematics(model.model, data, model._to_pin(qe))
        placement = data.oMf[frame]
        lowest = placement.rotation.T @ np.array([0.0, 0.0, -R])  # world down, foot axes
        assert lowest[0] == pytest.approx(contact_along_sole(model, q)[0], abs=1e-12)
    arc = np.linspace(heel, toe, 401)
    for pitch, end in zip(model.sole_pitch_range, (heel, toe)):
        # the arc's points (x, -sqrt(R^2 - x^2)) of the foot, pitched by the shank about +y
        c, s = np.cos(pitch), np.sin(pitch)
        z = -s * arc - c * np.sqrt(R**2 - arc**2)
        assert arc[np.argmin(z)] == pytest.approx(end, abs=1e-3)


def test_optimizer_keeps_the_contact_on_the_sole():
    """An arc of 0.20 H rolls past the toe unless sole_contact holds it: with the rows the
    gait's contact stays on the sole at every sample; without them it runs beyond the toe."""
    _, model = rocker_model(0.20)
    heel, toe = sole_extent(model.urdf)
    held = contact_along_sole(model, device_gait(0.20, True).q)
    free = contact_along_sole(model, device_gait(0.20, False).q)
    assert held.min() >= heel - 1e-6 and held.max() <= toe + 1e-6
    assert free.max() > toe + 0.015  # 1.9 cm past the toe


@pytest.mark.parametrize("engine", ["pedexo", "mujoco"])
def test_walk_past_the_toe_fails_in_both_engines(engine):
    """The gait that rolls past the toe is a failed walk (off_sole), in the rigid model and in
    MuJoCo alike, at the sample where its contact leaves the sole; the gait that keeps it on
    the sole walks."""
    _, model = rocker_model(0.20)
    _, toe = sole_extent(model.urdf)
    over = pedexo.simulate(model, device_gait(0.20, False), duration=2.0, engine=engine)
    assert over.outcome == "off_sole" and "past the toe" in over.failure_detail
    along = contact_along_sole(model, over.q)
    assert along[-1] > toe + SOLE_TOLERANCE and np.all(along[:-1] <= toe + SOLE_TOLERANCE)
    assert over.t[-1] == pytest.approx(over.failure_time) and over.failure_time < 0.6
    held = pedexo.simulate(model, device_gait(0.20, True), duration=2.0, engine=engine)
    assert held.completed, held.failure_detail
    assert len(held.step_periods) >= 3


def test_double_support_checks_the_trailing_foot_too():
    """Without the sole rows the two-domain gait's trailing rocker rolls past its toe in double
    support (where a child's heel rises): the two-domain closed loop ends that walk with
    off_sole on the trailing foot, and its trailing force has one row per kept sample."""
    child, model = rocker_model()
    options = DoubleSupportOptions(gait=pedexo.GaitOptions.device(sole_contact=False))
    gait = optimize_multidomain_gait(
        model, child, fit=pedexo.fit_exoskeleton(child), options=options
    ).gait
    sim = simulate_double_support(model, gait, duration=0.6, max_steps=1)
    assert sim.outcome == "off_sole" and "trailing foot's contact" in sim.failure_detail
    assert "past the toe" in sim.failure_detail
    assert sim.trailing_force.shape == (len(sim.t), 2) and sim.trailing_force[-1, 1] > 0


def test_a_landing_off_the_sole_keeps_its_impact(tmp_path):
    """When the first sample off the sole is a step's post-impact row (the new stance foot
    lands behind its heel), the walk ends there with that impact kept: every sample's step
    has its impact, so the playback world and the file still work. (The rigid run's record
    with that row's torso pitched back beyond the heel's range.)"""
    _child, model = rocker_model()
    gait = device_gait(None, True)
    opts = SimOptions(duration=1.2).validated()
    controller = default_controller(gait)
    rec = run_hybrid(ClosedLoop(model, controller, opts), np.r_[gait.q[0], gait.dq[0]], 0.0, 1.2)
    post = int(np.argmax(np.asarray(rec.step) == 1))  # the first step's post-impact row
    x = np.array(rec.x[post], dtype=float)
    heel_pitch = model.sole_pitch_range[0]
    x[0] += (heel_pitch - 0.05) - x[:5] @ model.stance_pitch_gradient  # torso: k_st[0] = 1
    rec.x[post] = x
    sim = build_simulation(rec, model, gait, controller, opts)
    assert sim.outcome == "off_sole" and "behind the heel" in sim.failure_detail
    assert len(sim.t) == post + 1 and len(sim.impact_times) == 1 == sim.step[-1]
    assert sim.world_trajectory() is not None
    assert len(pedexo.Simulation.load(sim.save(tmp_path / "walk.npz")).impact_times) == 1
