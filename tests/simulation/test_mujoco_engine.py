"""MuJoCo as an independent compliant-contact check of the same URDF, gait and controller.

The default gaits walk in MuJoCo under one-sided frictional contact (μ = 0.6, a firm shoe sole,
τ = 3 ms), and MuJoCo's steady step period and length agree with pedexo's rigid simulation of the
same controller within 3 %. MuJoCo's rigid-body dynamics agree with Pinocchio's to 1e-9 first,
so that what differs is the contact.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import pedexo
from pedexo.dynamics import ankle_moments
from pedexo.simulation.mujoco_engine import ContactParameters, MujocoWalker
from pedexo.simulation.mujoco_loop import debounce_liftoff

from ..conftest import default_gait

mujoco = pytest.importorskip("mujoco")

STEPS = 22
STEADY = 10


@functools.cache
def walks(age: float):
    """(MuJoCo walk, rigid 1 kHz walk) of STEPS steps of the default gait, default controller."""
    gait = default_gait(age)
    duration = (STEPS + 1.5) * gait.step_period
    common = {"duration": duration, "max_steps": STEPS, "control_rate": 1000}
    mj = pedexo.simulate(gait.model, gait, engine="mujoco", **common)
    rigid = pedexo.simulate(gait.model, gait, **common)
    return mj, rigid


def gait_weight(age: float) -> float:
    model = default_gait(age).model
    return model.total_mass * model.g


def test_mujoco_dynamics_match_pinocchio():
    gait = default_gait(8)
    walker = MujocoWalker(gait.model, ContactParameters())
    rng = np.random.default_rng(3)
    for stance in ("left", "right"):
        model = pedexo.BipedModel.from_urdf(gait.model.urdf, stance_leg=stance)
        for _ in range(6):
            q, dq = rng.uniform(-0.5, 0.5, 5), rng.uniform(-3, 3, 5)
            Me, bias = walker.dynamics_terms(q, dq, stance)
            qe, dqe = model.extended_state(q, dq)
            np.testing.assert_allclose(Me, model.M_e(qe), atol=1e-9)
            np.testing.assert_allclose(bias, model.C_e(qe, dqe) @ dqe + model.G_e(qe), atol=1e-9)


def test_mujoco_model_is_the_urdf_without_clamps():
    gait = default_gait(8)
    m = MujocoWalker(gait.model, ContactParameters()).m
    assert m.nq == m.nv == 7
    assert m.body_mass.sum() == pytest.approx(gait.model.total_mass, rel=1e-12)
    assert not m.jnt_limited.any() and not m.jnt_actfrclimited.any()
    assert not m.dof_damping.any() and not m.dof_frictionloss.any()
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    colliding = m.geom_contype > 0
    assert sorted(m.geom(i).name for i in np.flatnonzero(colliding)) == [
        "ground",
        "left_foot_sphere",
        "right_foot_sphere",
    ]
    assert set(m.geom_condim[colliding]) == {3}


@pytest.mark.parametrize("age", [8, 6, 11])
def test_default_gait_walks_in_mujoco(age):
    mj, _ = walks(age)
    assert mj.completed, mj.failure_detail
    assert len(mj.step_periods) >= 20
    assert mj.inputs["engine"]["name"] == "mujoco"
    # the stance foot stays loaded (1 kHz force-plate means) once each landing is over and
    # until the next touchdown begins: in the last sample before a registered impact the soft
    # contact of the landing foot already carries load (0-0.3 m g left on the stance foot,
    # decided by where the 1 kHz grid falls: 1e-11 N·m on the gait's torques moves it)
    since = mj.t - np.concatenate([[-1.0], mj.impact_times])[mj.step]
    until = np.concatenate([mj.impact_times, [np.inf]])[mj.step] - mj.t
    weight = gait_weight(age)
    assert mj.stance_force[(since > 0.02) & (until > 0.002), 1].min() > 0.1 * weight
    # every landing pushed, in the cone, and the trailing foot lifted (the last one is cut off
    # by max_steps before its 20 ms window ends)
    assert mj.impact_flags[:-1].all()
    # the trailing foot's contact time after each touchdown agrees with those flags: it
    # leaves within the 20 ms landing window (the single-domain gait has no double support)
    times = np.array(mj.stats["trailing_contact_times"][1:], dtype=float)
    assert len(times) >= len(mj.impact_times) - 1
    assert np.all((times > 0) & (times < 0.02))
    # the child's ankle under the point foot, from MuJoCo's contact wrench, is the moment of
    # the stance force at the point foot about the ankle (its contact sphere's radius, 1 mm,
    # is the lever between the two), outside the landings
    geometric = ankle_moments(mj.model, mj.q, mj.stance_force)
    lever = 0.001 * np.abs(mj.stance_force[:, 0]) + 0.002 * np.abs(mj.stance_force[:, 1])
    assert np.all(np.abs(mj.stance_ankle_moment - geometric)[since > 0.02] <= lever[since > 0.02])


def test_the_walks_file_keeps_the_measured_ankle_moment(tmp_path):
    mj, rigid = walks(8)
    loaded = pedexo.Simulation.load(mj.save(tmp_path / "walk.npz"))
    assert np.array_equal(loaded.stance_ankle_moment, mj.stance_ankle_moment)
    assert rigid.stance_ankle_moment is None  # the rigid engine's comes from the geometry
    np.testing.assert_array_equal(
        rigid.ankle_moments(), ankle_moments(rigid.model, rigid.q, rigid.stance_force)
    )


@pytest.mark.parametrize("age", [8, 6, 11])
def test_mujoco_step_period_and_length_match_rigid(age):
    mj, rigid = walks(age)
    assert rigid.completed, rigid.failure_detail
    T_mj, L_mj = np.mean(mj.step_periods[-STEADY:]), np.mean(mj.step_lengths[-STEADY:])
    T_r, L_r = np.mean(rigid.step_periods[-STEADY:]), np.mean(rigid.step_lengths[-STEADY:])
    assert abs(T_mj / T_r - 1) < 0.03, (T_mj, T_r)
    assert abs(L_mj / L_r - 1) < 0.03, (L_mj, L_r)


def test_the_paper_pd_law_alone_does_not_walk_in_mujoco():
    """The contact is what decides: without the feedforward the ground would have to pull."""
    gait = default_gait(8)
    sim = pedexo.simulate(gait.model, gait, pedexo.PhasePD(gait), duration=3.0, engine="mujoco")
    assert not sim.completed


def test_landing_liftoff_flag_ignores_a_flickering_contact():
    """A landing's lift-off flag follows the debounced trailing-foot record, not the raw
    contact test: a foot seen off for a physics step while it stays down (a stiff sole's
    flicker, here the double support of 60 ms) has not lifted off; one that left for good
    4 ms after the touchdown has, one that left after 30 ms has not, and a foot still down
    at the next touchdown (None) has not."""

    def landing():  # what close_landing left: a valid impulse, the raw window saw it off
        return {"normal_ok": True, "friction_ok": True, "liftoff_ok": True, "valid": True}

    impacts = [landing() for _ in range(4)]
    debounce_liftoff(impacts, [0.0002, 0.06, 0.004, 0.03, None])
    assert [i["liftoff_ok"] for i in impacts] == [False, True, False, False]
    assert [i["valid"] for i in impacts] == [False, True, False, False]
    cut_off = [landing()]  # the run ended before its foot was decided
    debounce_liftoff(cut_off, [0.0002])
    assert cut_off[0]["liftoff_ok"]
