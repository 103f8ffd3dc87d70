"""The rocker on its sole (pedexo/simulation/sole.py, pedexo/dynamics/rocker.py): the sole's
range against the foot's world kinematics in Pinocchio, the optimizer's sole_contact rows, and
walks whose feet pivot about their heel or toe, in the rigid simulation and in MuJoCo."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import pedexo
from pedexo.dynamics.rocker import sole_extent
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
from pedexo.simulation.closed_loop import ClosedLoop
from pedexo.simulation.controllers import FeedforwardPD
from pedexo.simulation.double_support import simulate_double_support
from pedexo.simulation.events import Event
from pedexo.simulation.options import SimOptions
from pedexo.simulation.sole import (
    EDGE_TOLERANCE,
    HEEL,
    ROLLING,
    TOE,
    contact_along_sole,
    sole_contact_mode,
)


@functools.cache
def rocker_model() -> tuple[pedexo.Child, pedexo.BipedModel]:
    """The 8-year-old on the default rocker feet."""
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    return child, pedexo.BipedModel.from_child(child, fit, foot="rocker")


@functools.cache
def device_gait(speed: str, sole_contact: bool) -> pedexo.Gait:
    child, model = rocker_model()
    options = pedexo.GaitOptions.device(sole_contact=sole_contact)
    fit = pedexo.fit_exoskeleton(child)
    return pedexo.optimize_gait(model, child, speed, fit=fit, options=options)


def test_sole_range_is_where_the_arc_touches_the_ground():
    """At random stance poses on the sole the ground contact is the arc's lowest point in the
    world (Pinocchio's placement of the foot frame, the arc's centre): its place along the foot
    is contact_along_sole's R sin φ; and at either end of sole_pitch_range the arc's lowest
    point is the sole's heel or toe (the URDF's visual box), so beyond it the foot stands on
    that edge, where contact_along_sole stays."""
    _, model = rocker_model()
    heel, toe = sole_extent(model.urdf)
    assert heel < 0 < toe and toe - heel == pytest.approx(0.152 * 1.321, rel=0.01)
    R, frame = model.foot_radius, model.stance_foot_frame
    rng = np.random.default_rng(5)
    modes = set()
    poses = np.array([0.05, -0.3, 0.2, 0.3, 0.1]) + 0.2 * rng.standard_normal((12, 5))
    poses[:, 1] = np.linspace(-0.6, 0.9, 12)  # the stance hip: heel, arc and toe
    for q in poses:
        mode = int(sole_contact_mode(model, q)[0])
        modes.add(mode)
        along = contact_along_sole(model, q)[0]
        if mode != ROLLING:
            assert along == pytest.approx(toe if mode == TOE else heel, abs=1e-12)
            continue
        data = model.model.createData()
        pin.framesForwardKinematics(model.model, data, model._to_pin(model.extended(q)))
        lowest = data.oMf[frame].rotation.T @ np.array([0.0, 0.0, -R])  # world down, foot axes
        assert lowest[0] == pytest.approx(along, abs=1e-12)
    assert modes == {HEEL, ROLLING, TOE}
    arc = np.linspace(heel, toe, 401)
    for pitch, end in zip(model.sole_pitch_range, (heel, toe)):
        # the arc's points (x, -sqrt(R^2 - x^2)) of the foot, pitched by the shank about +y
        c, s = np.cos(pitch), np.sin(pitch)
        z = -s * arc - c * np.sqrt(R**2 - arc**2)
        assert arc[np.argmin(z)] == pytest.approx(end, abs=1e-3)


def test_the_sole_rows_hold_the_contact_on_the_arc():
    """With the sole rows the free-speed gait rolls on its arc at every sample; the fast step
    does not exist so (test_device), and without them it lands behind the heel, on the
    heel's edge, and pivots about it until the arc takes over (a child's heel rocker)."""
    _, model = rocker_model()
    assert np.all(sole_contact_mode(model, device_gait("Free", True).q) == ROLLING)
    fast = sole_contact_mode(model, device_gait("Fast", False).q)
    pivot = np.flatnonzero(fast == HEEL)
    assert len(pivot) >= 2 and np.all(pivot == np.arange(len(pivot)))  # from the landing on
    assert not np.any(fast == TOE)


def test_a_pull_on_an_edge_is_named_a_lift_off_from_it():
    """Where the ground would have to pull a stance rocker that stands on its toe's or heel's
    edge (the rigid foot pivots there), the failure says that the foot lifts off from that
    edge; on the arc it is the plain pull."""
    gait = device_gait("Free", False)
    model = gait.model
    loop = ClosedLoop(model, FeedforwardPD(gait), SimOptions())
    k = model.stance_pitch_gradient
    j = int(np.argmax(np.abs(k)))
    heel, toe = model.sole_pitch_range
    x = np.concatenate([gait.q[40], gait.dq[40]])
    for pitch, words in (
        (toe, "on its toe's edge: the stance foot lifts off from its toe"),
        (toe - 0.5 * EDGE_TOLERANCE, "from its toe"),
        (toe + 0.01, "from its toe"),
        (heel - 0.01, "on its heel's edge: the stance foot lifts off from its heel"),
        (0.5 * (heel + toe), None),
    ):
        y = x.copy()
        y[j] += (pitch - float(k @ x[:5])) / k[j]
        outcome, detail = loop.failure_detail(Event.NORMAL, y)
        assert outcome == "ground_pulls" and detail.startswith("the ground pulls: stance normal")
        assert (words in detail) if words else ("edge" not in detail), detail


def test_on_the_arc_the_pivoting_and_the_held_gaits_are_one():
    """At free speed the device gait never reaches a sole's edge: with the foot free to pivot
    (device mode) the optimizer's endless-arc gait is the answer as it is (no second solve),
    and it is the gait with the contact held on the arc, to the solver's tolerance."""
    free, held = device_gait("Free", False), device_gait("Free", True)
    assert free.stats["arc_iterations"] == free.stats["iterations"]
    assert held.stats["arc_iterations"] is None
    assert free.step_period == pytest.approx(held.step_period, rel=1e-6)
    assert np.max(np.abs(free.u - held.u)) < 1e-3


@pytest.mark.parametrize("engine", ["pedexo", "mujoco"])
def test_a_walk_on_the_heel_edge_in_both_engines(engine):
    """The fast step walks in the rigid model and in MuJoCo (its sole a mesh of the arc, heel
    to toe): every landing stands on the heel's edge, then rolls; the period within 0.5 % of
    the design in the rigid model and within 8 % in MuJoCo, whose compliant contact slows the
    rocker's walks (README: the device-mode walks' +3.5 %)."""
    _, model = rocker_model()
    gait = device_gait("Fast", False)
    walk = pedexo.simulate(model, gait, duration=3.0, engine=engine)
    assert walk.completed, walk.failure_detail
    assert len(walk.step_periods) >= 6
    period = np.mean(walk.step_periods[2:])
    tolerance = 5e-3 if engine == "pedexo" else 0.08
    assert period == pytest.approx(gait.step_period, rel=tolerance)
    modes = sole_contact_mode(model, walk.q)
    for t in walk.impact_times:
        after = np.flatnonzero(walk.t > t)[:3]
        assert np.all(modes[after] == HEEL), (t, modes[after])
    assert np.mean(modes == ROLLING) > 0.9


def test_double_support_pivots_the_trailing_foot_about_its_toe():
    """Without the sole rows the two-domain gait's trailing rocker rolls onto its toe and then
    pivots about it (the heel rises) in double support, in the optimizer and in the rigid
    two-domain closed loop, which walks it at the optimizer's period (0.6 %)."""
    child, model = rocker_model()
    options = DoubleSupportOptions(gait=pedexo.GaitOptions.device(sole_contact=False))
    gait = optimize_multidomain_gait(
        model, child, fit=pedexo.fit_exoskeleton(child), options=options
    )
    trailing = sole_contact_mode(model, gait.Z_ds[:, :5], model.swing_pitch_gradient)
    assert trailing[0] == ROLLING and trailing[-1] == TOE
    sim = simulate_double_support(model, gait, duration=1.5)
    assert sim.completed, sim.failure_detail
    assert np.allclose(sim.step_periods, gait.step_period, rtol=6e-3)
    in_ds = sim.trailing_force[:, 1] > 0
    modes = sole_contact_mode(model, sim.q[in_ds], model.swing_pitch_gradient)
    assert np.any(modes == TOE)
