"""The child's ankle under the rigid foot: its moment against Pinocchio's inverse dynamics of the
same biped with a revolute ankle added to the stance shank (a massless foot on it, the ground
force applied at the contact point that the test finds on the foot's own arc)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pedexo
from pedexo.dynamics import BipedModel, ankle_moments, knee_to_ankle

from ..conftest import device_gait


def _with_ankle(model: BipedModel) -> tuple[pin.Model, int, int]:
    """(model with an ankle about +y at knee_to_ankle below the stance knee, the ankle joint,
    the stance foot's frame re-hung on the ankle), the foot massless."""
    base = model.model
    foot = base.frames[model.stance_foot_frame]
    knee = foot.parentJoint
    ankle_in_knee = pin.SE3(np.eye(3), np.array([0.0, 0.0, -knee_to_ankle(model)]))
    m = pin.Model(base)
    ankle = m.addJoint(knee, pin.JointModelRY(), ankle_in_knee, "stance_ankle")
    m.appendBodyToJoint(ankle, pin.Inertia.Zero(), pin.SE3.Identity())
    placement = ankle_in_knee.actInv(foot.placement)
    frame = m.addFrame(pin.Frame("stance_sole", ankle, placement, pin.FrameType.OP_FRAME))
    return m, ankle, frame


def _contact(model: BipedModel, data: pin.Data, frame: int, q: np.ndarray) -> np.ndarray:
    """The foot's ground contact (x, z) [m]: the arc's lowest point while it rolls, its heel or
    toe edge beyond; the point foot itself."""
    placement = data.oMf[frame]
    radius = model.foot_radius
    if not radius:
        return placement.translation[[0, 2]]
    heel, toe = model.sole_pitch_range
    # the arc's point at the angle e from the foot's own down axis is the lowest one at the
    # foot's pitch e; past the sole the foot stands on the edge at e = heel or toe
    e = min(max(float(model.stance_pitch_gradient @ q), heel), toe)
    point = np.array([radius * np.sin(e), 0.0, -radius * np.cos(e)])
    return (placement.translation + placement.rotation @ point)[[0, 2]]


def _rnea_ankle_torque(model: BipedModel, q: np.ndarray, force: np.ndarray) -> float:
    """The ankle joint's torque that holds the massless foot still under ``force`` at the
    contact, at rest (Pinocchio's RNEA with the force as an external one on the foot)."""
    m, ankle, frame = _with_ankle(model)
    data = m.createData()
    config = np.zeros(m.nq)
    config[model.pin_index] = model.extended(q)
    pin.framesForwardKinematics(m, data, config)
    contact = _contact(model, data, frame, q)
    assert abs(contact[1]) < 1e-12  # the foot touches the ground there
    joint = data.oMi[ankle]
    F = np.array([force[0], 0.0, force[1]])
    lever = np.array([contact[0], 0.0, contact[1]]) - joint.translation
    external = [pin.Force.Zero() for _ in range(m.njoints)]
    external[ankle] = pin.Force(joint.rotation.T @ F, joint.rotation.T @ np.cross(lever, F))
    zero = np.zeros(m.nv)
    tau = pin.rnea(m, data, config, zero, zero, external)
    return float(tau[m.joints[ankle].idx_v])


@pytest.mark.parametrize("foot", ["point", "rocker"])
def test_the_ankle_moment_is_the_torque_that_holds_a_foot_on_an_ankle(foot):
    child = pedexo.Child.from_age(8)
    model = BipedModel.from_child(child, pedexo.fit_exoskeleton(child), foot=foot)
    rng = np.random.default_rng(3)
    cases = []
    for pitch in (-0.5, -0.2, 0.0, 0.15, 0.4, 0.7):  # heel edge, sole and toe edge (rocker)
        q = np.array([pitch, 0.3, -0.1, 0.4, 0.2]) + 0.05 * rng.standard_normal(5)
        q[0] += pitch - float(model.stance_pitch_gradient @ q)  # set the stance shank's pitch
        cases.append((q, np.array([rng.uniform(-80, 80), rng.uniform(50, 500)])))
    moments = ankle_moments(model, [q for q, _ in cases], [f for _, f in cases])
    for (q, force), moment in zip(cases, moments):
        assert moment == pytest.approx(_rnea_ankle_torque(model, q, force), abs=1e-9)
    if foot == "rocker":  # plantarflexor when the contact is ahead of the ankle, and conversely
        assert moments[-1] > 0 > moments[0]


def test_the_knee_to_ankle_length_is_winters_share_of_the_childs_shank():
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    for foot in ("point", "rocker"):
        model = BipedModel.from_child(child, fit, foot=foot)
        assert knee_to_ankle(model) == pytest.approx(child.knee_to_ankle, rel=1e-12)


def test_the_device_gaits_ankle_carries_a_childs_stance_moment():
    """The rocker stands for the ankle and foot (their roll-over shape): the moment its contact
    asks of the child's ankle rises through stance to the push-off's plantarflexor peak, within
    1.5x Schwartz's (issue 11's bound on the joint moments)."""
    gait = device_gait(8)
    comparison = pedexo.compare_to_normative(gait)
    row = comparison.row("moment", "stance ankle")
    trace = comparison.traces["moment:stance ankle"]
    assert 0.8 < row.peak_ratio < 1.5
    late = trace.cycle > 0.4
    assert trace.gait[late].max() == pytest.approx(trace.gait.max())  # the late-stance peak
    assert row.inside_sd > 0.5
    power = comparison.row("power", "stance ankle")
    assert power.gait_peak == 0.0 and power.normative_peak > 1.0 * gait.child["mass"]
