"""The two-domain closed loop (pedexo/simulation/double_support.py) against the optimizer's
step, the work-energy law, the complementarity of the heel strike's contact modes, the exact
single-domain Poincaré analysis, the playback world and its own file."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import trapezoid

from pedexo.errors import InvalidInputError
from pedexo.simulation import Simulation, default_controller, poincare_analysis
from pedexo.simulation.double_support import TwoDomainLoop, simulate_double_support
from pedexo.simulation.options import SimOptions
from tests.conftest import default_gait, two_domain_gait


@functools.cache
def one_step():
    model, gait = two_domain_gait(8)
    sim = simulate_double_support(
        model, gait, duration=0.6, max_steps=1, rtol=1e-9, atol=1e-11, sample_time=2e-4
    )
    return model, gait, sim


def landing_descends(sim) -> bool:
    x = sim.pre_impact_states[0]
    return bool(sim.model.swing_foot_velocity(x[:5], x[5:])[1] < 0)


def test_closed_loop_step_reproduces_the_optimized_step():
    """On the gait the two-domain controller gives the optimized torques (the feedforward-PD
    law in single support), so the closed loop must walk the optimizer's step: the trailing
    foot lifts off when its normal force reaches 0 at the optimizer's T_d, and the heel strike
    comes at its step period with its pre-impact state (to the collocation's accuracy)."""
    _model, gait, sim = one_step()
    assert sim.outcome == "completed", sim.failure_detail
    ds = sim.stats["double_support"]
    assert ds["durations"][0] == pytest.approx(gait.T_ds, abs=1.5e-3)
    assert sim.step_periods[0] == pytest.approx(gait.step_period, abs=2e-3)
    x_end = np.concatenate([gait.gait.q[-1], gait.gait.dq[-1]])
    # (the double support's contact forces converge slowest in the index-3 collocation: with
    # the trailing contact held at its toe the lift-off comes 1.0 ms late, 0.1-0.2 ms early
    # without the sole, and the swing knee ends 0.6° and 0.46 rad/s off)
    x_sim = sim.pre_impact_states[0]
    assert np.max(np.abs(x_sim[:5] - x_end[:5])) < 2e-2
    assert np.max(np.abs(x_sim[5:] - x_end[5:])) < 0.06 * np.max(np.abs(x_end[5:]))
    # the landing foot's impulse pushes
    assert sim.impact_impulses[0][1] > 0
    first = sim.step == 0
    t_off = ds["durations"][0]
    assert np.all(sim.trailing_force[first & (sim.t < t_off - 1e-3), 1] > 0)
    assert np.all(sim.trailing_force[first & (sim.t > t_off)] == 0)
    # the strike descends (the optimizer's min_touchdown_speed) and, as designed, keeps the
    # trailing foot down: the next double support starts loaded
    assert landing_descends(sim) and sim.trailing_force[-1, 1] > 0
    assert sim.impact_flags[0].all()


def test_both_domains_obey_the_work_energy_law():
    """Rolling (or pinned) contacts do no work, so in each domain the change of the total
    energy equals the motors' work ∫ u·q̇ dt (samples every 0.2 ms, trapezoid rule)."""
    model, _gait, sim = one_step()
    t_off = sim.stats["double_support"]["durations"][0]
    E = np.array([model.energy(q, dq) for q, dq in zip(sim.q, sim.dq)])
    power = np.sum(sim.u * sim.dq[:, 1:], axis=1)
    k_off = int(np.searchsorted(sim.t, t_off))
    k_end = int(np.argmax(sim.t >= sim.impact_times[0]))
    for a, b in ((0, k_off), (k_off, k_end)):
        work = trapezoid(power[a : b + 1], sim.t[a : b + 1])
        assert abs(work) > 0.3  # the motors do work in both domains
        assert E[b] - E[a] == pytest.approx(work, abs=2e-3)


def test_the_trailing_foot_stays_where_it_is_in_double_support():
    model, _gait, sim = one_step()
    t_off = sim.stats["double_support"]["durations"][0]
    E = np.array([model.swing_foot(q) for q in sim.q[sim.t <= t_off]])
    assert np.max(np.abs(E[:, 1])) < 1e-7
    assert np.ptp(E[:, 0]) < 1e-7  # the rolling-referenced position: no slip


def test_file_keeps_the_trailing_force(tmp_path):
    _model, _gait, sim = one_step()
    loaded = Simulation.load(sim.save(tmp_path / "walk.npz"))
    assert np.array_equal(loaded.trailing_force, sim.trailing_force)
    assert loaded.stats["double_support"]["durations"] == sim.stats["double_support"]["durations"]


def test_heel_strike_mode_follows_the_impulses():
    """A perfectly inelastic strike has exactly one consistent contact mode for the trailing
    foot (the complementarity of its normal impulse and velocity): either the double impact's
    trailing impulse pushes (it stays down) or the single impact leaves it moving up (it lifts
    off); the loop's choice follows it. Checked at random pre-impact rates around the
    optimized strike, where both modes occur. Where the trailing foot barely takes part
    (|Λ_t,z| < 0.05 N·s and |v_z| < 1 mm/s) the strike's tangential coupling can admit both
    modes (rigid impacts with friction need not have one solution); the loop keeps it down."""
    model, gait, _sim = one_step()
    mu = SimOptions().ground_friction
    loop = TwoDomainLoop(model, lambda q, dq: np.zeros(4), SimOptions().validated())
    x = np.concatenate([gait.gait.q[-1], gait.gait.dq[-1]])
    rng = np.random.default_rng(3)
    modes, checked = set(), 0
    for _ in range(60):
        xx = x.copy()
        xx[5:] += 2.0 * rng.standard_normal(5)
        _q, _dq, lam_l, lam_t = loop.double.impact(xx[:5], xx[5:])
        v_up = model.impact(xx[:5], xx[5:]).trailing_foot_velocity[1]
        lifts = v_up > 0
        if abs(lam_t[1]) > 0.05 or abs(v_up) > 1e-3:
            assert (lam_t[1] >= 0) != lifts
            checked += 1
        _domain, _x, info = loop.heel_strike(xx)
        stays = all(lam[1] >= 0 and abs(lam[0]) <= mu * lam[1] for lam in (lam_l, lam_t))
        assert info["double_support"] == stays
        if not stays:
            assert info["valid"] == (lifts and info["normal_ok"] and info["friction_ok"])
        modes.add(info["double_support"])
    assert modes == {True, False} and checked >= 50
    # the landing foot's velocity projected to 0: no impulse, both feet stay, rates unchanged
    J = model.swing_foot_jacobian(x[:5])
    dq = x[5:] - np.linalg.pinv(J) @ (J @ x[5:])
    domain, x_plus, info = loop.heel_strike(np.concatenate([x[:5], dq]))
    assert info["double_support"] and info["valid"] and domain in ("double", "single")
    assert np.max(np.abs(info["impulse"])) < 1e-9
    assert np.allclose(x_plus[5:], model.relabel(dq), atol=1e-9)


@pytest.mark.parametrize(
    ("name", "value"), [("control_rate", 1000.0), ("push", (0.1, 5.0)), ("engine", "mujoco")]
)
def test_unmodelled_options_are_refused(name, value):
    model, gait, _sim = one_step()
    with pytest.raises(InvalidInputError, match=name):
        simulate_double_support(model, gait.gait, **{name: value})


def test_return_map_agrees_with_the_exact_poincare_analysis_in_single_support():
    """On a single-domain gait every heel strike lifts the trailing foot, so the two-domain
    loop's return map is the single-domain Poincaré map: along the exact analysis's dominant
    eigenvector v (its chart vector lifted onto S), P'(x*) v = λ v (central differences)."""
    gait = default_gait(8)
    model = gait.model
    exact = poincare_analysis(model, gait)
    lam, V = np.linalg.eig(exact.jacobian)
    k = int(np.argmax(np.abs(lam)))
    assert abs(lam[k].imag) < 1e-12
    v = np.insert(np.real(V[:, k]), exact.chart_index, 0.0)
    x = exact.fixed_point
    grad = model.swing_foot_jacobian(x[:5])[1]  # the dropped coordinate keeps v on S
    v[exact.chart_index] = -(grad @ v[:5]) / grad[exact.chart_index]
    options = SimOptions(rtol=1e-10, atol=1e-12, integrator="DOP853").validated()
    loop = TwoDomainLoop(model, default_controller(gait), options)
    h = 1e-4  # the map's noise at these tolerances is ~1e-10: smaller steps amplify it
    modes: list[bool] = []
    derivative = (loop.return_map(x + h * v, modes)[0] - loop.return_map(x - h * v, modes)[0]) / (
        2 * h
    )
    assert modes == [False, False]  # both strikes lift the trailing foot
    assert np.max(np.abs(derivative - lam[k].real * v)) < 1e-3 * np.max(np.abs(v))
    # and the map's fixed point is the exact analysis's
    assert np.max(np.abs(loop.return_map(x)[0] - x)) < 1e-5


def test_playback_world_keeps_the_trailing_foot_in_place_during_double_support():
    """The world configurations that playback and export draw: in double support the trailing
    arc's centre stays at height R and rolls without slipping (x_C − R φ constant)."""
    model, _gait, sim = one_step()
    t, q_world = sim.world_trajectory()
    t_off = sim.stats["double_support"]["durations"][0]
    frame = model.model.getFrameId(f"{model.swing_leg}_foot")
    data = model.model.createData()
    R = model.foot_radius
    rolled = []
    for ti, qw in zip(t, q_world):
        if ti > t_off:
            break
        pin.framesForwardKinematics(model.model, data, qw)
        c = data.oMf[frame]
        phi = np.arctan2(c.rotation[0, 2], c.rotation[0, 0])
        assert c.translation[2] == pytest.approx(R, abs=1e-7)
        rolled.append(c.translation[0] - R * phi)
    assert len(rolled) > 50
    assert np.ptp(rolled) < 1e-7
