"""Closed-loop hybrid simulation: dynamics, events, impacts, failures, options, files.

Independent truths: the BipedModel (a second dynamics implementation: pinned M, C, G, forward
dynamics, contact force, impact map); conservation laws (energy with u ≡ 0, angular momentum
about the landing foot at impacts, the work of friction, the armature's kinetic energy, the
angular impulse of a push); solve_ivp's DOP853 at tight tolerances; the optimized gait itself
(input-output linearization reproduces it).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import pedexo
from pedexo.dynamics import PinnedDynamics
from pedexo.errors import InvalidInputError
from pedexo.simulation import (
    OUTCOMES,
    Simulation,
    actuator_friction,
    gait_world_trajectory,
    simulate,
)
from pedexo.simulation.controllers import FeedforwardPD, PhasePD
from pedexo.simulation.iofl import IOFL

from ..conftest import default_gait

FAILURES = set(OUTCOMES) - {"completed"}
CONTACT = {"stance_slip", "ground_pulls", "stance_liftoff"}


def _gait8():
    return default_gait(8)


@functools.cache
def _paper_run():
    """The paper's experiment (PD, start on the manifold, no contact checks), 10 s."""
    gait = _gait8()
    return simulate(gait.model, gait, duration=10.0, check_stance_force=False)


@pytest.fixture(scope="module")
def gait():
    return _gait8()


def _states(gait, n=6, seed=1):
    rng = np.random.default_rng(seed)
    rows = rng.choice(len(gait.t), n, replace=False)
    return [(gait.q[k] + rng.normal(0, 0.05, 5), gait.dq[k] + rng.normal(0, 0.5, 5)) for k in rows]


# -- the paper's experiment ------------------------------------------------------------------
def test_default_closed_loop_is_periodic(gait):
    sim = _paper_run()
    assert sim.outcome == "completed" and sim.failure_time is None
    assert len(sim.step_periods) >= 15
    last = sim.step_periods[-3:]
    assert np.ptp(last) < 1e-3  # steady-state step periods agree to 1 ms
    assert np.ptp(sim.step_lengths[-3:]) < 1e-3
    assert sim.impact_flags.all()
    assert sim.steady_state_period() == pytest.approx(np.mean(last))
    k = sim.transient_steps()
    assert k is not None and k < len(sim.step_periods)
    assert np.all(np.abs(sim.step_periods[k:] - sim.steady_state_period()) < 1e-3)
    # stance legs alternate at the impacts, starting with the model's
    assert sim.stance_leg[0] == gait.model.stance_leg
    for k in range(1, len(sim.step_periods)):
        assert sim.stance_leg[sim.step_rows(k)[0]] != sim.stance_leg[sim.step_rows(k - 1)[0]]
    # each step's rows run from its post-impact to its pre-impact state
    rows = sim.step_rows(1)
    np.testing.assert_allclose(sim.q[rows[0]], sim.post_impact_states[0][:5])
    np.testing.assert_allclose(sim.q[rows[-1]], sim.pre_impact_states[1][:5])
    np.testing.assert_allclose(np.diff(sim.impact_times), sim.step_periods[1:], atol=1e-12)


def test_default_tolerances_against_a_tight_reference(gait):
    """Default dopri5 (rtol 1e-4) against solve_ivp's DOP853 at 1e-11 over five steps."""
    model = gait.model
    fast = simulate(model, gait, duration=2.5, check_stance_force=False)
    ref = simulate(
        model,
        gait,
        duration=2.5,
        check_stance_force=False,
        integrator="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    assert len(fast.step_periods) == len(ref.step_periods) >= 4
    np.testing.assert_allclose(fast.step_periods, ref.step_periods, atol=2e-4)
    steps = range(1, len(ref.step_periods))
    np.testing.assert_allclose(
        fast.rms_errors("reference", steps)["deg"],
        ref.rms_errors("reference", steps)["deg"],
        atol=2e-3,
    )
    np.testing.assert_allclose(fast.u[-1], ref.u[-1], rtol=0.05, atol=1.0)


def test_backends_agree_at_tight_tolerances(gait):
    model = gait.model
    a = simulate(model, gait, duration=1.0, check_stance_force=False, rtol=1e-9, atol=1e-11)
    b = simulate(
        model,
        gait,
        duration=1.0,
        check_stance_force=False,
        integrator="DOP853",
        rtol=1e-9,
        atol=1e-11,
    )
    np.testing.assert_allclose(a.impact_times, b.impact_times, atol=1e-7)
    np.testing.assert_allclose(a.q, b.q, atol=1e-6)
    np.testing.assert_allclose(a.stance_force, b.stance_force, rtol=1e-4, atol=1e-3)


def test_fast_path_equals_a_plain_callable(gait):
    """The fused PD right-hand side and a plain ``controller(q, dq)`` give the same run."""
    pd = PhasePD(gait)
    a = simulate(gait.model, gait, pd, duration=1.0, check_stance_force=False)
    b = simulate(gait.model, gait, lambda q, dq: pd(q, dq), duration=1.0, check_stance_force=False)
    np.testing.assert_allclose(a.q, b.q, atol=1e-10)
    np.testing.assert_allclose(a.u, b.u, atol=1e-7)
    np.testing.assert_allclose(a.stance_force, b.stance_force, atol=1e-6)
    k = len(a.t) // 3
    np.testing.assert_allclose(a.u[k], pd(a.q[k], a.dq[k]), atol=1e-9)
    np.testing.assert_allclose(
        a.stance_force[k], gait.model.stance_force(a.q[k], a.dq[k], a.u[k]), atol=1e-6
    )
    assert a.inputs["controller"]["name"] == "pd"


def test_iofl_stays_on_the_manifold_and_reproduces_the_gait(gait):
    io = IOFL(gait)
    sim = simulate(
        gait.model, gait, io, duration=1.5, check_stance_force=False, rtol=1e-9, atol=1e-11
    )
    assert sim.outcome == "completed"
    y = np.array([io.error(q, dq)[0] for q, dq in zip(sim.q, sim.dq)])
    assert np.degrees(np.abs(y).max()) < 1e-3
    # the hybrid zero dynamics' orbit is the optimized step
    np.testing.assert_allclose(sim.step_periods, gait.step_period, atol=1e-3)
    np.testing.assert_allclose(sim.pre_impact_states[0][:5], gait.q[-1], atol=1e-3)
    steps = range(len(sim.step_periods))
    assert np.all(sim.rms_errors("reference", steps)["deg"] < 1e-3)
    assert np.all(sim.rms_errors("optimized", steps)["deg"] < 0.05)


# -- impacts and conservation ----------------------------------------------------------------
def test_impacts_conserve_angular_momentum_and_lose_energy(gait):
    """Equation (12): L about the landing foot is continuous, kinetic energy does not rise."""
    model = gait.model
    sim = _paper_run()
    assert len(sim.impact_times) >= 10
    for k, (xm, xp) in enumerate(zip(sim.pre_impact_states, sim.post_impact_states)):
        qe_m, dqe_m = model.extended_state(xm[:5], xm[5:])
        landing = model.swing_foot(xm[:5])
        assert landing[1] == pytest.approx(0.0, abs=1e-9)  # on S
        assert landing[0] > 0
        assert landing[0] == pytest.approx(sim.step_lengths[k], abs=1e-12)
        qe_p, dqe_p = model.extended_state(xp[:5], xp[5:])  # pinned at the new stance foot
        L_before = model.angular_momentum(qe_m, dqe_m, landing)
        L_after = model.angular_momentum(qe_p, dqe_p, np.zeros(2))
        assert L_after == pytest.approx(L_before, rel=1e-8, abs=1e-9)
        T_before = model.kinetic_energy(xm[:5], xm[5:])
        T_after = model.kinetic_energy(xp[:5], xp[5:])
        assert T_after <= T_before + 1e-9
        np.testing.assert_allclose(xp[:5], model.relabel(xm[:5]))  # configuration is kept
        assert sim.impact_impulses[k, 1] > 0


def test_energy_is_conserved_without_torques(gait):
    model = gait.model
    sim = simulate(
        model,
        gait,
        lambda q, dq: np.zeros(4),
        duration=1.0,
        check_stance_force=False,
        rtol=1e-10,
        atol=1e-12,
    )
    assert sim.outcome in FAILURES  # it collapses
    assert sim.failure_time < 1.0
    rows = sim.step_rows(0)
    energy = np.array([model.energy(q, dq) for q, dq in zip(sim.q[rows], sim.dq[rows])])
    scale = abs(energy).max()
    assert np.abs(energy - energy[0]).max() < 1e-7 * scale


def test_actuator_friction_dissipates_its_work(gait):
    """u ≡ 0 with friction: ΔE = −∫ Σ τ_f(ω) ω dt, and E never rises."""
    from scipy.integrate import trapezoid

    model = gait.model
    sim = simulate(
        model,
        gait,
        lambda q, dq: np.zeros(4),
        duration=0.15,
        friction=True,
        check_stance_force=False,
        rtol=1e-10,
        atol=1e-12,
        sample_time=1e-4,
    )
    rows = sim.step_rows(0)
    t, q, dq = sim.t[rows], sim.q[rows], sim.dq[rows]
    energy = np.array([model.energy(a, b) for a, b in zip(q, dq)])
    power = np.sum(actuator_friction(dq[:, 1:]) * dq[:, 1:], axis=1)
    dissipated = trapezoid(power, t)
    assert dissipated > 0.01
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-3)
    assert np.all(np.diff(energy) < 1e-9)


def test_friction_model_of_section_2_2():
    a = pedexo.actuator()
    w = np.radians(400.0)  # the paper: kinetic friction below 0.5 N·m at 400 deg/s
    assert actuator_friction(w) == pytest.approx(
        a.viscous_friction * w + a.coulomb_friction, rel=1e-6
    )
    assert actuator_friction(w) < 0.5
    assert actuator_friction(-w) == pytest.approx(-actuator_friction(w))
    peak = max(actuator_friction(np.linspace(0, 1, 2001)))
    assert a.coulomb_friction < peak <= a.static_friction  # the static bump near rest


def test_reflected_inertia_energy_includes_the_rotors(gait):
    """u ≡ 0 with armature: E + ½ a Σ q̇_a² is conserved (and E alone is not)."""
    model = gait.model
    a = pedexo.actuator().reflected_inertia
    sim = simulate(
        model,
        gait,
        lambda q, dq: np.zeros(4),
        duration=0.15,
        reflected_inertia=True,
        check_stance_force=False,
        rtol=1e-10,
        atol=1e-12,
    )
    rows = sim.step_rows(0)
    q, dq = sim.q[rows], sim.dq[rows]
    body = np.array([model.energy(x, v) for x, v in zip(q, dq)])
    total = body + 0.5 * a * np.sum(dq[:, 1:] ** 2, axis=1)
    assert np.abs(total - total[0]).max() < 1e-7 * abs(total).max()
    assert np.abs(body - body[0]).max() > 1e3 * np.abs(total - total[0]).max()


# -- failures --------------------------------------------------------------------------------
def test_no_torque_is_a_fall(gait):
    sim = simulate(
        gait.model, gait, lambda q, dq: np.zeros(4), duration=2.0, check_stance_force=False
    )
    assert sim.outcome == "fall"
    assert 0 < sim.failure_time < 1.0
    assert sim.t[-1] == pytest.approx(sim.failure_time)
    q = sim.q[-1]
    hip_height = gait.model.hip(q)[1]
    leg = PinnedDynamics(gait.model).leg_length
    assert abs(q[0]) >= 1.0 - 1e-6 or hip_height <= 0.6 * leg + 1e-6
    assert "hip height" in sim.failure_detail or "pitch" in sim.failure_detail


def test_a_deliberately_bad_gain_fails(gait):
    sim = simulate(gait.model, gait, PhasePD(gait, D=-15.0), duration=2.0, check_stance_force=False)
    assert sim.outcome in FAILURES
    assert 0 < sim.failure_time < 0.5


def test_a_large_backward_push_fails_and_a_small_one_is_absorbed(gait):
    model = gait.model
    small = simulate(model, gait, duration=2.0, push=(0.7, -5.0), check_stance_force=False)
    assert small.outcome == "completed"
    big = simulate(model, gait, duration=3.0, push=(0.7, -60.0), check_stance_force=False)
    assert big.outcome in FAILURES
    assert 0.7 <= big.failure_time < 3.0
    # the push: dq⁺ − dq⁻ = M⁻¹ J_hipᵀ P, i.e. the angular momentum about the stance foot
    # jumps by the moment of P at the hip, z_hip · P (about +y)
    rec = small.push_records[0]
    xm, xp = np.array(rec["x_minus"]), np.array(rec["x_plus"])
    np.testing.assert_allclose(xp[:5], xm[:5])
    L = [model.angular_momentum(*model.extended_state(x[:5], x[5:]), np.zeros(2)) for x in (xm, xp)]
    z_hip = model.hip(xm[:5])[1]
    assert L[1] - L[0] == pytest.approx(z_hip * -5.0, rel=1e-9)
    # with the contact checks on, the ground would have to pull: reported as such
    checked = simulate(model, gait, duration=2.0, push=(0.7, -5.0), contact_grace=1.0)
    ground = np.array(checked.push_records[0]["ground_impulse"])
    if ground[1] < 0 or abs(ground[0]) > 0.6 * ground[1]:
        assert checked.outcome == "push_contact"
        assert checked.failure_time == pytest.approx(0.7)
    else:
        assert checked.outcome != "push_contact"
    # the ground's share follows from the whole body's linear momentum balance
    p = [
        model.M_e(model.extended(x[:5]))[:2] @ model.extended_state(x[:5], x[5:])[1]
        for x in (xm, xp)
    ]
    np.testing.assert_allclose(
        p[1] - p[0], np.array([-5.0, 0.0]) + rec["ground_impulse"], atol=1e-9
    )


def test_contact_episodes_are_where_the_force_leaves_the_cone(gait):
    """Tolerated episodes: the sampled force is outside the cone inside each episode, the
    backends agree on them, and a lasting one is the failure."""
    model = gait.model
    pd = PhasePD(gait)  # the paper's law alone: the ground must pull (the default does not)
    runs = [
        simulate(model, gait, pd, duration=1.2, sample_time=2e-4, contact_grace=0.01, **kw)
        for kw in ({}, {"integrator": "DOP853", "rtol": 1e-8, "atol": 1e-10})
    ]
    a, b = (r.contact_episodes for r in runs)
    assert len(a) == len(b) >= 2
    for ea, eb in zip(a, b):
        assert ea["kind"] == eb["kind"]
        assert ea["start"] == pytest.approx(eb["start"], abs=1e-4)
        assert ea["end"] == pytest.approx(eb["end"], abs=1e-4)
    sim = runs[1]
    fx, fz = sim.stance_force.T
    outside = {
        "stance_slip": np.abs(fx) > 0.6 * fz,
        "ground_pulls": fz <= 0,
        "stance_liftoff": sim.stance_free_acceleration[:, 1] > 0,
    }
    for ep in sim.contact_episodes:
        inside = (sim.t > ep["start"] + 1e-6) & (sim.t < ep["end"] - 1e-6)
        assert inside.any() and np.all(outside[ep["kind"]][inside])
        assert ep["end"] - ep["start"] < 0.01  # shorter than the grace
    strict = simulate(model, gait, pd, duration=1.2, contact_grace=1e-3)
    assert strict.outcome in CONTACT
    first = min(e["start"] for e in a if e["end"] - e["start"] > 1e-3)
    assert strict.failure_time == pytest.approx(first + 1e-3, abs=1e-4)


def test_walking_backwards_is_reported_at_once(gait):
    sim = simulate(gait.model, gait, dq0=-gait.dq[0], duration=1.0)
    assert sim.outcome == "phase_not_increasing"
    assert sim.failure_time == 0.0


def test_invalid_impact_and_contact_failures(gait):
    model = gait.model
    slippery = simulate(model, gait, duration=2.0, ground_friction=0.05, check_stance_force=False)
    assert slippery.outcome == "invalid_impact"
    assert slippery.failure_time == pytest.approx(slippery.impact_times[0])
    assert not slippery.impact_flags[0, 1]  # friction
    it, inn = slippery.impact_impulses[0]
    assert abs(it) > 0.05 * inn
    strict = simulate(model, gait, duration=2.0, ground_friction=0.3, contact_grace=0.0)
    assert strict.outcome in CONTACT
    fx, fz = strict.stance_force[-1]
    az = strict.stance_free_acceleration[-1, 1]
    assert fz <= 1e-6 or abs(fx) >= 0.3 * fz - 1e-6 or az >= -1e-6


def test_swing_foot_dragged_into_the_ground_is_scuffing(gait):
    pd = PhasePD(gait)
    sim = simulate(
        gait.model,
        gait,
        lambda q, dq: pd(q, dq) + np.array([0, 0, 0, -200.0]),
        duration=2.0,
        check_stance_force=False,
    )
    assert sim.outcome == "scuffing"
    eh, ev = gait.model.swing_foot(sim.q[-1])
    assert ev == pytest.approx(-0.005, abs=1e-6) and eh <= 0


# -- options ---------------------------------------------------------------------------------
def test_discrete_controller_converges_to_the_continuous_one(gait):
    model = gait.model
    opts = {"duration": 0.6, "check_stance_force": False, "rtol": 1e-9, "atol": 1e-11}
    ref = simulate(model, gait, **opts)
    errors = []
    for rate in (250.0, 1000.0, 4000.0):
        zoh = simulate(model, gait, control_rate=rate, **opts)
        assert zoh.outcome == "completed"
        assert len(zoh.impact_times) == len(ref.impact_times) == 1
        errors.append(
            abs(zoh.impact_times[0] - ref.impact_times[0])
            + np.abs(zoh.pre_impact_states[0] - ref.pre_impact_states[0]).max()
        )
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.1 * errors[0]  # first order in the control period (16x: ~1/16)
    # the held torques are the controller's at the ticks
    zoh = simulate(model, gait, control_rate=True, duration=0.2, check_stance_force=False)
    assert zoh.inputs["options"]["control_rate"] == 1000.0
    pd = FeedforwardPD(gait)  # the default controller
    np.testing.assert_allclose(np.diff(zoh.t[:50]), 1e-3, atol=1e-12)
    for k in (0, 17, 49):
        np.testing.assert_allclose(zoh.u[k], pd(zoh.q[k], zoh.dq[k]), rtol=1e-6, atol=1e-6)


def test_saturation_clips_at_the_peak_torque(gait):
    model = gait.model
    free = simulate(model, gait, duration=1.0, check_stance_force=False)
    clipped = simulate(model, gait, duration=1.0, saturate=True, check_stance_force=False)
    peak = pedexo.actuator().peak_torque
    assert peak == pytest.approx(21.1)
    assert np.abs(free.u).max() > peak
    assert np.abs(clipped.u).max() <= peak + 1e-12
    summary = free.torque_summary(range(len(free.step_periods)))
    assert summary["peak_ratio"].max() > 1 and summary["peak_rating"] == peak


def test_model_mismatch_is_recorded(gait):
    from pedexo.dynamics.biped import BipedModel

    other = BipedModel.from_child(pedexo.Child.from_age(9))
    sim = simulate(other, gait, duration=1.0, check_stance_force=False)
    assert sim.inputs["model"]["same_as_gait"] is False
    assert sim.outcome in OUTCOMES
    same = simulate(gait.model, gait, duration=1.0, check_stance_force=False)
    assert same.inputs["model"]["same_as_gait"] is True
    assert not np.allclose(sim.q[-1], same.q[-1], atol=1e-6)


def test_bad_options_raise(gait):
    with pytest.raises(InvalidInputError):
        simulate(gait.model, gait, integrator="Euler")
    with pytest.raises(InvalidInputError):
        simulate(gait.model, gait, push=(1.0,))
    with pytest.raises(pedexo.OutOfRangeError):
        simulate(gait.model, gait, duration=-1.0)


# -- metrics, files, playback ---------------------------------------------------------------
def test_transient_steps_of_a_known_sequence():
    periods = np.array([0.40, 0.45, 0.5004, 0.4999, 0.5002, 0.5001])
    sim = Simulation(
        t=np.zeros(1),
        q=np.zeros((1, 5)),
        dq=np.zeros((1, 5)),
        u=np.zeros((1, 4)),
        stance_force=np.zeros((1, 2)),
        stance_free_acceleration=np.zeros((1, 2)),
        stance_leg=np.array(["left"]),
        step=np.zeros(1, int),
        impact_times=np.cumsum(periods),
        step_periods=periods,
        step_lengths=np.full(6, 0.5),
        impact_impulses=np.zeros((6, 2)),
        impact_flags=np.ones((6, 3), bool),
        trailing_foot_velocities=np.zeros((6, 2)),
        pre_impact_states=np.zeros((6, 10)),
        post_impact_states=np.zeros((6, 10)),
    )
    assert sim.steady_state_period() == pytest.approx((0.4999 + 0.5002 + 0.5001) / 3)
    assert sim.transient_steps() == 2
    np.testing.assert_array_equal(sim.steady_steps(), [2, 3, 4, 5])
    periods[-1] = 0.51  # not settled
    assert sim.transient_steps() is None


def test_metrics_of_the_paper_run(gait):
    sim = _paper_run()
    m = sim.metrics()
    assert m["outcome"] == "completed" and m["steps"] == len(sim.step_periods)
    for key in ("rms_reference", "rms_optimized"):
        deg, pct = np.array(m[key]["deg"]), np.array(m[key]["percent"])
        assert deg.shape == (4,) and np.all(deg > 0) and np.all(deg < 10)
        np.testing.assert_allclose(pct, 100 * deg / sim.joint_ranges())
    ranges = sim.joint_ranges()
    np.testing.assert_allclose(ranges, np.degrees(np.ptp(gait.q[:, 1:], axis=0)))
    torques = m["torques"]
    assert torques["peak_rating"] == 21.1 and torques["continuous_rating"] == 5.9
    assert set(torques["motor_rms"]) == {"left_hip", "left_knee", "right_hip", "right_knee"}
    assert m["contact"]["min_impulse_normal"] > 0
    tau, q = sim.steady_state_step()
    assert tau[0] == 0.0 and tau[-1] == 1.0 and q.shape == (len(tau), 5)


def test_save_load_round_trip(gait, tmp_path):
    sim = simulate(gait.model, gait, duration=1.2, push=(0.3, 2.0))
    path = sim.save(tmp_path / "run.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary file left
    back = Simulation.load(path)
    for name in Simulation._ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(sim, name))
    assert back.outcome == sim.outcome and back.failure_time == sim.failure_time
    assert back.inputs["options"] == sim.inputs["options"]
    assert back.inputs["controller"] == sim.inputs["controller"]
    assert back.push_records[0]["impulse"] == 2.0
    assert back.contact_episodes == sim.contact_episodes
    assert back.version == pedexo.__version__
    assert back.gait.step_period == pytest.approx(gait.step_period)
    np.testing.assert_allclose(back.world_trajectory()[1], sim.world_trajectory()[1])
    with pytest.raises(pedexo.PedexoError):
        Simulation.load(tmp_path / "missing.npz")


def _feet(model, q_pin):
    import pinocchio as pin

    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, q_pin)
    out = {}
    for leg in ("left", "right"):
        p = data.oMf[model.model.getFrameId(f"{leg}_foot")].translation
        out[leg] = np.array([p[0], p[2]])
    return out


def test_world_trajectory_keeps_the_stance_foot_planted(gait):
    model = gait.model
    sim = _paper_run()
    times, q_pin = sim.world_trajectory()
    assert q_pin.shape == (len(times), 7) and np.all(np.diff(times) > 0)
    assert list(model.model.names[1:]) == [
        "root_x",
        "root_z",
        "root_pitch",
        "left_hip",
        "left_knee",
        "right_hip",
        "right_knee",
    ]
    keep = np.ones(len(sim.t), bool)
    keep[:-1] = np.diff(sim.t) > 0
    legs = sim.stance_leg[keep]
    steps = sim.step[keep]
    landed = np.concatenate([[0.0], np.cumsum(sim.step_lengths)])
    for i in range(0, len(times), 97):
        feet = _feet(model, q_pin[i])
        np.testing.assert_allclose(feet[legs[i]], [landed[steps[i]], 0.0], atol=1e-9)
    # the hip moves forward overall
    assert q_pin[-1, 0] > q_pin[0, 0] + 0.9 * np.sum(sim.step_lengths)


def test_gait_world_trajectory_alternates_legs(gait):
    model = gait.model
    times, q_pin = gait_world_trajectory(gait, steps=3)
    n = len(gait.t)
    assert len(times) == 3 * (n - 1) + 1 and np.all(np.diff(times) > 0)
    assert times[-1] == pytest.approx(3 * gait.step_period)
    first, second = model.stance_leg, "right" if model.stance_leg == "left" else "left"
    np.testing.assert_allclose(_feet(model, q_pin[0])[first], [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(_feet(model, q_pin[n])[second], [gait.step_length, 0.0], atol=1e-9)
    # continuity across the step boundary (the relabelled configuration is the same body pose)
    np.testing.assert_allclose(
        q_pin[n - 1], q_pin[n - 2] + (q_pin[n - 2] - q_pin[n - 3]), atol=0.05
    )


def test_sampled_control_checks_the_contact_at_every_tick(gait):
    """With a zero-order hold the torques, hence the stance force, jump at the control ticks:
    a contact violation that starts at a tick is seen there (it used to be missed, because
    the integrator only looks for sign changes inside a segment: μ = 0.6 passed where μ = 0.8
    failed with "|F_x|/F_z = 0.437 > μ = 0.8"). A lower μ can only fail earlier."""
    pd = PhasePD(gait)  # the paper's law alone leaves the cone
    runs = {
        mu: simulate(gait.model, gait, pd, duration=2.0, control_rate=1000, ground_friction=mu)
        for mu in (0.6, 0.8, 1.0)
    }
    end = {mu: (r.failure_time if r.failure_time is not None else np.inf) for mu, r in runs.items()}
    assert end[0.6] <= end[0.8] <= end[1.0]
    for mu, r in runs.items():
        if r.outcome == "stance_slip":
            ratio = float(r.failure_detail.split("= ")[1].split(" >")[0])
            assert ratio > mu
