"""The swing phase with its sensitivities: the step integrator against the hybrid loop, and
the variational equations with the saltation against finite differences of the step.

Independent truths: the hybrid loop (:func:`run_hybrid`, the simulator's own integrator and
event handling) for the step and its failures; central finite differences of the landing
state and time for the sensitivities; the classical Runge–Kutta method's fourth order.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from pedexo.errors import SolverError
from pedexo.simulation import SimOptions
from pedexo.simulation.closed_loop import ClosedLoop
from pedexo.simulation.controllers import FeedforwardPD, PhasePD
from pedexo.simulation.hybrid import run_hybrid
from pedexo.simulation.jacobians import ClosedLoopJacobian, StanceKinematics
from pedexo.simulation.sensitivity import integrate_swing, swing_record, swing_sensitivity

from ..conftest import default_gait, paper_gait


def _loop(mode: str, rtol: float = 1e-9, **options) -> ClosedLoop:
    if mode == "default":
        gait = default_gait(8)
        law = FeedforwardPD(gait)
    else:
        gait = paper_gait(8)
        law = PhasePD(gait)
        options.setdefault("check_stance_force", False)
    opts = SimOptions(duration=1.5, rtol=rtol, atol=rtol * 1e-2, **options).validated()
    return ClosedLoop(gait.model, law, opts)


@functools.cache
def _start(mode: str) -> np.ndarray:
    """A post-impact state of the closed loop's own cycle (after three steps)."""
    loop = _loop(mode, 1e-7)
    gait = default_gait(8) if mode == "default" else paper_gait(8)
    x0 = np.concatenate([gait.q[0], gait.dq[0]])
    rec = run_hybrid(loop, x0, 0.0, 5.0, max_impacts=3, record_samples=False)
    return rec.impacts[-1]["x_plus"]


@pytest.mark.parametrize("compiled", [False, True])
def test_the_step_is_the_hybrid_loops(compiled):
    """Python steps (knot-aligned) against the hybrid loop's Python integrator; the compiled
    loop's step (which is the hybrid loop's run) against those Python steps."""
    loop = _loop("default", compiled=compiled)
    x0 = _start("default")
    traj = integrate_swing(loop, x0, 1.5)
    python = _loop("default", compiled=False)
    reference = integrate_swing(python, x0, 1.5) if compiled else None
    rec = run_hybrid(python, x0, 0.0, 1.5, max_impacts=1)
    imp = rec.impacts[0]
    # two Dormand–Prince runs at rtol 1e-9 on different step sequences
    np.testing.assert_allclose(traj.x_minus, imp["x_minus"], atol=1e-7)
    assert traj.time == pytest.approx(imp["time"], abs=1e-9)
    assert traj.step_length == pytest.approx(imp["step_length"], abs=1e-9)
    assert traj.impact["valid"]
    if reference is None:  # knot-aligned steps: few rejected
        assert traj.rejected < 0.1 * traj.steps
    else:  # the dense outputs of both agree along the step
        for t in np.linspace(0.0, traj.time, 37):
            np.testing.assert_allclose(traj.state(t), reference.state(t), atol=1e-7)
        # the compiled θ at each step's end is Pinocchio's phase there
        kin = StanceKinematics(loop.model)
        for k in range(0, traj.steps, 97):
            x = traj.dense(k, float(traj.t_end[k]))
            assert traj.theta_end[k] == pytest.approx(kin.update(x[:5], x[5:])[0], abs=1e-12)
    # its record is the hybrid loop's: the same sample times, states, torques and forces
    mine = swing_record(loop, traj)
    assert mine.t[:-2] == rec.t[:-2] and mine.step == rec.step
    np.testing.assert_allclose(mine.t[-2:], rec.t[-2:], atol=1e-9)
    # (the rates reach tens of rad/s just before the landing: 1e-9 × |dq| per step)
    np.testing.assert_allclose(np.array(mine.x), np.array(rec.x), atol=1e-6)
    np.testing.assert_allclose(mine.u, rec.u, atol=1e-4)
    np.testing.assert_allclose(mine.force, rec.force, atol=1e-3)


@pytest.mark.parametrize(
    ("options", "scale", "outcome"),
    [
        ({}, 0.6, "stance_slip"),  # slips after 9 ms
        ({}, 1.5, "ground_pulls"),  # at the start
        ({"ground_friction": 0.35, "contact_grace": 0.01}, 1.0, "stance_slip"),  # too long
    ],
)
def test_the_step_fails_where_the_hybrid_loop_fails(options, scale, outcome):
    gait = default_gait(8)
    loop = _loop("default", 1e-8, **options)
    x0 = np.concatenate([gait.q[0], scale * gait.dq[0]])
    rec = run_hybrid(loop, x0, 0.0, 1.5, max_impacts=1, record_samples=False)
    assert rec.outcome == outcome
    with pytest.raises(SolverError) as failure:
        integrate_swing(loop, x0, 1.5)
    assert failure.value.status == outcome


def _landing(loop: ClosedLoop, x0: np.ndarray) -> np.ndarray:
    traj = integrate_swing(loop, x0, 1.5)
    return np.concatenate([traj.x_minus, [traj.time]])


@pytest.mark.parametrize("mode", ["default", "paper"])
def test_sensitivity_of_the_step_with_the_saltation_matches_central_differences(mode):
    """Perturbations of the initial state move the landing time; the landing state's
    sensitivity is right only with the event-time correction (saltation).

    Truth: central differences of the landing (rtol 1e-10) along two directions, step 1e-5;
    the map is C¹ but not C² (the torques kink at the knots), so their error is O(step):
    ≈ 1e-3 (comparing steps 1e-5 and 3e-5), against entries of ≈ 10–100.
    """
    loop = _loop(mode)
    x0 = _start(mode)
    traj = integrate_swing(loop, x0, 1.5)
    jac = ClosedLoopJacobian(loop)
    S = swing_sensitivity(jac, traj, np.eye(10), 2.5e-4)
    Phi = swing_sensitivity(jac, traj, np.eye(10), 2.5e-4, saltation=False)
    fine = _loop(mode, 1e-10)
    rng = np.random.default_rng(1)
    for v in rng.normal(size=(2, 10)):
        v /= np.linalg.norm(v)
        eps = 1e-5
        d = (_landing(fine, x0 + eps * v) - _landing(fine, x0 - eps * v)) / (2 * eps)
        dx, dT = d[:10], d[10]
        assert abs(dT) > 1e-3  # the landing time moves
        scale = np.max(np.abs(dx))
        np.testing.assert_allclose(S @ v, dx, atol=2e-4 * scale)
        # the flow's sensitivity alone misses f⁻ dT: far off
        assert np.max(np.abs(Phi @ v - dx)) > 100 * 2e-4 * scale
        # and dT itself is −∇E_v·Φ_q v / Ė_v
        x = traj.x_minus
        f = np.array(loop.rhs(traj.time, x))
        grad = loop.model.swing_foot_jacobian(x[:5])[1]
        assert -(grad @ (Phi[:5] @ v)) / (grad @ f[:5]) == pytest.approx(dT, rel=1e-3)


def test_variational_equations_converge_at_fourth_order():
    """A jumps at every knot of the controller (its torque kinks there); the grid ends at
    each crossing and A is evaluated one-sided, so the classical Runge–Kutta method keeps
    its order: halving the step divides the error by about 16 (by 2 if a step straddled a
    knot with a stage on the wrong side)."""
    loop = _loop("paper")
    traj = integrate_swing(loop, _start("paper"), 1.5)
    jac = ClosedLoopJacobian(loop)
    S = {h: swing_sensitivity(jac, traj, np.eye(10), h) for h in (1e-3, 5e-4, 2.5e-4, 1.25e-4)}
    e1 = np.max(np.abs(S[1e-3] - S[1.25e-4]))
    e2 = np.max(np.abs(S[5e-4] - S[1.25e-4]))
    e3 = np.max(np.abs(S[2.5e-4] - S[1.25e-4]))
    # against the finest, the errors are (1 − 2⁻⁴)… of the true ones: ratios ≈ 16 and 15
    assert e1 / e2 > 8 and e2 / e3 > 8
