"""The two-domain controller (pedexo/simulation/two_domain_control.py) against the optimizer's
torques and step, the phase law it replaces in double support, and MuJoCo on the same URDF."""

from __future__ import annotations

import functools
import json
import pickle

import numpy as np
import pytest

from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.simulation import FeedforwardPD, simulate
from pedexo.simulation.double_support import simulate_double_support
from pedexo.simulation.two_domain_control import TwoDomainController
from tests.conftest import two_domain_gait

DURATION = 2.5  # [s]: five steps of the 8-year-old


@functools.cache
def walks():
    """The rigid two-domain walk of the 8-year-old's gait with the two-domain controller (the
    default for a MultiDomainGait) and with the single-domain default, FeedforwardPD, alone."""
    model, gait = two_domain_gait(8)
    new = simulate_double_support(model, gait, duration=DURATION, rtol=1e-8, atol=1e-10)
    plain = simulate_double_support(model, gait.gait, duration=DURATION, rtol=1e-8, atol=1e-10)
    return model, gait, new, plain


def test_on_the_gait_the_law_gives_the_optimized_torques():
    """On the gait's own double support the law's corrections vanish (to the splines'
    accuracy) and the feet's forces are inside the design cone, so u = u*(s): the optimizer's
    torques at its samples. In single support it is FeedforwardPD, exactly."""
    _model, gait = two_domain_gait(8)
    controller = TwoDomainController(gait)
    n = len(gait.t_ds)
    controller.on_contact(True)
    for q, dq, u in zip(gait.gait.q[:n], gait.gait.dq[:n], gait.gait.u[:n]):
        assert np.max(np.abs(controller(q, dq) - u)) < 0.5  # of a 33 N·m peak
    controller.reset()
    phase_law = FeedforwardPD(gait.gait)
    for q, dq in zip(gait.gait.q[::5], gait.gait.dq[::5]):
        assert np.array_equal(controller(q, dq), phase_law(q, dq))


def test_the_lift_off_is_bumpless():
    """The double-support law leaves the trailing leg's joints to the closed chain: in MuJoCo
    they reach the lift-off about 1° off the single-support path, and the paper's stiff PD
    answered with one tick of up to 75 N·m. At a lift-off state with the swing knee 1° off,
    the law gives the feed-forward torques there (where FeedforwardPD is 50 N·m away); over
    the window the difference to FeedforwardPD shrinks with b(σ), and from its end on the law
    is FeedforwardPD again."""
    _model, gait = two_domain_gait(8)
    controller = TwoDomainController(gait)
    phase_law = controller.single
    n = len(gait.t_ds)
    q0, dq0 = gait.gait.q[n - 1].copy(), gait.gait.dq[n - 1]
    q0[4] += np.radians(1.0)
    controller.on_contact(True)
    controller(q0, dq0)
    controller.on_contact(False)
    s0 = phase_law.phase(q0, dq0)[0]
    assert np.allclose(controller(q0, dq0), phase_law.feedforward(s0), atol=1e-12)
    kick = phase_law(q0, dq0) - phase_law.feedforward(s0)
    assert abs(kick[3]) > 40.0
    gaps = []
    for q, dq in zip(gait.gait.q[n:], gait.gait.dq[n:]):
        sigma = (phase_law.phase(q, dq)[0] - s0) / controller.liftoff_window
        gap = controller(q, dq) - phase_law(q, dq)
        b = 0.0 if sigma >= 1 else 1 - 3 * sigma**2 + 2 * sigma**3
        assert np.allclose(gap, -b * kick, atol=1e-9)
        gaps.append(np.max(np.abs(gap)))
    assert gaps[0] > 1.0 and gaps[-1] == 0.0 and np.all(np.diff(gaps) <= 1e-12)


def test_rigid_walk_keeps_the_optimized_step_where_the_phase_law_slips():
    """FeedforwardPD's four PD outputs on double support's three degrees of freedom squeeze the
    feet: the trailing foot slips as it unloads, within a few steps. The two-domain law walks
    on: every contact valid (the walk completes), the periods within 0.1 % of the optimizer's
    and each double support within 1 ms of its T_d, both feet inside the design cone (the load
    split puts one on its edge). The optimizer's trailing rocker rolls onto its toe as it
    unloads; there the rigid foot would pivot, which would need the ground to pull it, so it
    leaves from its toe, a few per cent of body weight before the design's zero."""
    model, gait, new, plain = walks()
    assert plain.outcome == "stance_slip" and len(plain.step_periods) < 5
    assert "foot slips in double support" in plain.failure_detail
    assert new.outcome == "completed", new.failure_detail
    assert len(new.step_periods) >= 5
    assert np.allclose(new.step_periods, gait.step_period, rtol=1e-3)
    summary = new.stats["double_support"]
    assert np.allclose(summary["durations"], gait.T_ds, atol=1e-3)
    weight = model.total_mass * model.g
    edges = summary["edge_liftoffs"]
    assert len(edges) == len(summary["durations"])
    assert all(0 < e["normal_force"] < 0.1 * weight for e in edges)
    in_ds = new.trailing_force[:, 1] > 0.01 * weight
    for force in (new.stance_force[in_ds], new.trailing_force[in_ds]):
        assert np.max(np.abs(force[:, 0]) / force[:, 1]) <= gait.options["design_friction"] + 1e-9
    # and the torques stay the optimizer's (its peaks within 1.5 N·m)
    assert np.allclose(np.abs(new.u).max(axis=0), np.abs(gait.gait.u).max(axis=0), atol=1.5)


def test_mujoco_walks_the_two_domain_gait_with_it():
    """The same gait and law in MuJoCo (compliant, one-sided frictional contacts, μ = 0.6,
    12 s), told the contact state by the trailing foot's contact: at least 20 steps, the mean
    period within 2 % of the optimizer's, and the trailing foot down for the optimizer's double
    support (within 10 %) after every touchdown."""
    model, gait = two_domain_gait(8)
    walk = simulate(
        model,
        gait.gait,
        TwoDomainController(gait),
        engine="mujoco",
        duration=12.0,
        ground_friction=0.6,
    )
    assert walk.outcome == "completed", walk.failure_detail
    assert len(walk.step_periods) >= 20
    assert np.mean(walk.step_periods) == pytest.approx(gait.step_period, rel=0.02)
    down = np.array(walk.stats["trailing_contact_times"], dtype=float)
    assert np.allclose(down[:-1], gait.T_ds, rtol=0.1)
    # the swing knee within 3 times the optimizer's peak (4 times, in one tick at a lift-off,
    # before the lift-off's PD torque faded out)
    assert np.abs(walk.u[:, 3]).max() < 3.0 * np.abs(gait.gait.u[:, 3]).max()


def test_pickles_describes_itself_and_refuses_bad_input():
    _model, gait = two_domain_gait(8)
    controller = TwoDomainController(gait, frequency=20.0)
    controller.on_contact(True)
    copy = pickle.loads(pickle.dumps(controller))  # the reported domain travels too
    q, dq = gait.gait.q[3], gait.gait.dq[3]
    assert copy.double_support and np.array_equal(copy(q, dq), controller(q, dq))
    n = len(gait.t_ds)
    lifted = gait.gait.q[n - 1] + np.array([0, 0, 0, 0, 0.02])
    controller.on_contact(False)
    controller(lifted, gait.gait.dq[n - 1])
    copy = pickle.loads(pickle.dumps(controller))  # and a lift-off's fade
    q, dq = gait.gait.q[n + 2], gait.gait.dq[n + 2]
    assert np.array_equal(copy(q, dq), controller(q, dq))
    assert not np.allclose(controller(q, dq), controller.single(q, dq))
    summary = json.loads(json.dumps(controller.describe()))
    assert summary["name"] == "TwoDomainController" and summary["frequency"] == 20.0
    for name, value in (
        ("frequency", 0.0),
        ("speed_gain", -1.0),
        ("friction", 3.0),
        ("max_correction", -1.0),
        ("liftoff_window", 2.0),
    ):
        with pytest.raises(OutOfRangeError, match=name):
            TwoDomainController(gait, **{name: value})
    with pytest.raises(InvalidInputError, match="MultiDomainGait"):
        TwoDomainController(gait.gait)  # the concatenated Gait alone
    with pytest.raises(InvalidInputError, match="a Gait"):
        simulate(_model, gait)  # the single-domain simulator, given the two-domain gait
