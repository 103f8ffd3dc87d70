"""The compiled loop (CasADi graphs of dynamics + controller, batched Dormand–Prince steps).

Independent truths: the Python loop on Pinocchio (``compiled=False``, the reference: a second
implementation of the dynamics, the controller and the event functions, the same algorithm);
Pinocchio's pinned dynamics and the Python controllers at random states; the C build against
CasADi's virtual machine (the same operations: identical numbers).
"""

from __future__ import annotations

import numpy as np
import pytest

from pedexo.native import compiler
from pedexo.simulation import compiled_loop, simulate
from pedexo.simulation.closed_loop import ClosedLoop
from pedexo.simulation.compiled_loop import compiled_loop_for
from pedexo.simulation.compiled_model import CompiledModel
from pedexo.simulation.controllers import FeedforwardPD, PhasePD
from pedexo.simulation.iofl import IOFL
from pedexo.simulation.options import SimOptions

from ..conftest import default_gait, device_gait, paper_gait


@pytest.fixture(scope="module")
def gait():
    return default_gait(8)


def _pair(gait, controller=None, **options):
    """(reference, compiled) runs of the same loop."""
    runs = [simulate(gait.model, gait, controller, compiled=c, **options) for c in (False, True)]
    assert runs[0].stats["loop"] == "python" and runs[1].stats["loop"] != "python"
    return runs


def _assert_agree(ref, fast, atol=1e-7):
    """Outcome, failure time, impacts, contact episodes and samples within ``atol`` (the
    integrator's tolerances are rtol 1e-4, atol 1e-6: the two loops agree far closer)."""
    assert fast.outcome == ref.outcome, (ref.failure_detail, fast.failure_detail)
    if ref.failure_time is None:
        assert fast.failure_time is None
    else:
        assert fast.failure_time == pytest.approx(ref.failure_time, abs=1e-9)
    np.testing.assert_allclose(fast.impact_times, ref.impact_times, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.step_periods, ref.step_periods, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.post_impact_states, ref.post_impact_states, atol=atol)
    assert [e["kind"] for e in fast.contact_episodes] == [e["kind"] for e in ref.contact_episodes]
    for a, b in zip(fast.contact_episodes, ref.contact_episodes):
        assert a["start"] == pytest.approx(b["start"], abs=1e-9)
        assert a["end"] == pytest.approx(b["end"], abs=1e-9)
    assert fast.t.shape == ref.t.shape
    np.testing.assert_allclose(fast.t, ref.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.q, ref.q, rtol=0, atol=atol)
    np.testing.assert_allclose(fast.dq, ref.dq, rtol=0, atol=100 * atol)
    np.testing.assert_allclose(fast.u, ref.u, rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(fast.stance_force, ref.stance_force, rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(
        fast.stance_free_acceleration, ref.stance_free_acceleration, rtol=1e-6, atol=1e-4
    )
    assert abs(fast.stats["steps"] - ref.stats["steps"]) <= 2


@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "1 kHz hold"])
def test_default_walk_agrees_with_the_python_loop(gait, sampled):
    ref, fast = _pair(gait, duration=3.0, control_rate=1000 if sampled else None)
    assert ref.outcome == "completed" and len(ref.impact_times) >= 5
    _assert_agree(ref, fast)
    assert fast.stats["evaluations"] == ref.stats["evaluations"]


@pytest.mark.parametrize(
    "options",
    [{}, {"control_rate": 1000}, {"check_stance_force": False}],
    ids=["continuous", "1 kHz hold", "no contact checks"],
)
def test_paper_mode_gait_agrees_with_the_python_loop(options):
    """The paper-mode gait (no contact margins): its stance foot lifts off at once, which both
    loops report the same way (and without the checks both walk the same)."""
    gait = paper_gait(8)
    ref, fast = _pair(gait, duration=2.0, **options)
    _assert_agree(ref, fast)


def test_contact_failures_and_episodes_agree(gait):
    """The paper's PD law alone makes the ground pull: the lasting episode (continuous), the
    control-tick check at μ = 0.6 (sampled) and a push that the ground cannot react to end
    both loops alike; tolerated episodes are the same."""
    pd = PhasePD(gait)
    for options in (
        {"contact_grace": 1e-3},
        {"contact_grace": 0.01, "duration": 0.6},
        {"control_rate": 1000, "ground_friction": 0.6},
        {"control_rate": 500, "contact_grace": 0.004, "duration": 0.6},
    ):
        ref, fast = _pair(gait, pd, **{"duration": 1.2, **options})
        assert ref.contact_episodes or ref.outcome != "completed"
        _assert_agree(ref, fast)
    # contact violations that start or end at a control tick (the tick's own check) in
    # mid-walk: the compiled loop checks them inside its batch
    for options in ({"ground_friction": 0.4}, {"dq0": 1.1 * gait.dq[0]}):
        ref, fast = _pair(gait, duration=1.0, control_rate=1000, **options)
        ticks = [e[k] * 1000 for e in ref.contact_episodes for k in ("start", "end") if e[k] > 0.1]
        assert any(abs(t - round(t)) < 1e-6 for t in ticks)
        _assert_agree(ref, fast)
    ref, fast = _pair(gait, duration=1.2, push=(0.7, -5.0))
    assert ref.outcome == "push_contact"
    _assert_agree(ref, fast)
    ref, fast = _pair(gait, duration=1.2, push=(0.7, 3.0), control_rate=1000)
    _assert_agree(ref, fast)


def test_actuator_options_agree(gait):
    ref, fast = _pair(gait, duration=1.2, friction=True, saturate=True, reflected_inertia=True)
    _assert_agree(ref, fast)
    ref, fast = _pair(gait, PhasePD(gait, smooth=True), duration=1.0, check_stance_force=False)
    _assert_agree(ref, fast)


@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "1 kHz hold"])
def test_rocker_walk_agrees_with_the_python_loop(sampled):
    """Rocker feet (device mode): the rolling constraint written as the hip's
    position over the arc's centre, against PinnedDynamics' KKT system with the rolling
    constraint in the Python loop."""
    gait = device_gait(8)
    options = {"control_rate": 1000} if sampled else {}
    ref, fast = _pair(gait, FeedforwardPD(gait), duration=2.0, **options)
    assert ref.completed and len(ref.step_periods) >= 3
    _assert_agree(ref, fast)


def test_graphs_match_pinocchio_and_the_controllers(gait):
    """The CasADi right-hand side, contact force, free foot acceleration, torques and event
    functions against PinnedDynamics and the controllers' Python closures at random states."""
    rng = np.random.default_rng(3)
    rocker = device_gait(8)
    for options in (SimOptions(), SimOptions(friction=True, saturate=True, reflected_inertia=True)):
        o = options.validated()
        laws = (FeedforwardPD(gait), PhasePD(gait), PhasePD(gait, smooth=True))
        for law in (*laws, FeedforwardPD(rocker), PhasePD(rocker)):  # point, then rocker feet
            walk = law.gait
            loop = ClosedLoop(walk.model, law, o)
            cm = CompiledModel(loop.model, law, o, loop.h_min)
            for _ in range(20):
                k = rng.integers(len(walk.t))
                x = np.concatenate([walk.q[k], walk.dq[k]]) + rng.normal(0, 0.03, 10)
                theta, theta_dot = loop.dynamics.set_state(x[:5], x[5:])
                tau = loop.torque(x, theta, theta_dot)
                dx = loop.rhs(0.0, x)
                g = loop.observe(0.0, x.copy())
                th, thd = (float(v) for v in cm.kinematics(x))
                assert th == pytest.approx(theta, abs=1e-12)
                assert thd == pytest.approx(theta_dot, abs=1e-12)
                u = np.asarray(cm.torque(x, th, thd)).ravel()
                tau_c = np.asarray(cm.joint_torque(x, u)).ravel()
                np.testing.assert_allclose(tau_c, tau, rtol=1e-12, atol=1e-9)
                dx_c, g_c = (np.asarray(v).ravel() for v in cm.events(x, tau_c, np.ones(8)))
                np.testing.assert_allclose(dx_c, dx, rtol=1e-10, atol=1e-9)
                np.testing.assert_allclose(g_c, g, rtol=1e-10, atol=1e-8)


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
def test_the_c_build_equals_the_virtual_machine(gait, tmp_path, monkeypatch):
    """The C build runs the virtual machine's operations in the same order: same numbers."""
    monkeypatch.setenv("PEDEXO_CACHE", str(tmp_path))  # an empty cache: built here
    monkeypatch.setattr(compiled_loop, "_CACHE", {})  # and a loop of its own in this process
    o = SimOptions(duration=1.5, control_rate=1000, atol=2e-6).validated()
    law = FeedforwardPD(gait)
    loop = ClosedLoop(gait.model, law, o)
    assert loop.compiled is not None and loop.compiled.backend == "casadi-vm"
    vm = simulate(gait.model, gait, law, o)
    assert loop.compiled.compile() and loop.compiled.backend == "c"
    assert list(tmp_path.glob("loop-*.so"))
    c = simulate(gait.model, gait, law, o)
    assert (vm.stats["loop"], c.stats["loop"]) == ("casadi-vm", "c")
    for name in ("t", "q", "dq", "u", "stance_force", "stance_free_acceleration"):
        assert np.array_equal(getattr(vm, name), getattr(c, name)), name
    np.testing.assert_array_equal(vm.impact_times, c.impact_times)


def test_built_once_per_content_and_fallbacks(gait):
    o = SimOptions().validated()
    loop = ClosedLoop(gait.model, FeedforwardPD(gait), o)
    a = loop.compiled
    b = compiled_loop_for(gait.model, FeedforwardPD(gait), o, loop.h_min)
    assert a is b  # a new controller with the same tables reuses the built loop
    other = ClosedLoop(gait.model, FeedforwardPD(gait, P=1000.0), o).compiled
    assert other is not a
    # what the graphs do not reproduce runs in the Python loop
    for controller, options in (
        (IOFL(gait), {}),
        (lambda q, dq: np.zeros(4), {}),
        (FeedforwardPD(gait), {"integrator": "DOP853"}),
        (FeedforwardPD(gait), {"compiled": False}),
    ):
        sim = simulate(gait.model, gait, controller, duration=0.05, **options)
        assert sim.stats["loop"] == "python"
