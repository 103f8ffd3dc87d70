"""Controllers: the phase-based PD law (18) and input-output linearization of the same outputs.

Independent truths: the paper's gains; the PD formula evaluated with the Gait's own spline and
the BipedModel's phase (a second implementation); output dynamics ÿ obtained by finite
differences through BipedModel.forward_dynamics (a second dynamics implementation).
"""

from __future__ import annotations

import numpy as np
import pytest

from pedexo.errors import InvalidInputError, PedexoError
from pedexo.gait import Manifold
from pedexo.simulation import simulate
from pedexo.simulation.controllers import (
    PAPER_D,
    PAPER_P,
    Controller,
    FeedforwardPD,
    PhaseController,
    PhasePD,
    default_controller,
)
from pedexo.simulation.iofl import IOFL

from ..conftest import default_gait


def _gait8():
    return default_gait(8)


@pytest.fixture(scope="module")
def gait():
    return _gait8()


def _perturbed(gait, k: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return gait.q[k] + rng.normal(0, 0.02, 5), gait.dq[k] + rng.normal(0, 0.2, 5)


def _output(gait, manifold, q):
    """y(q) = q_a − h(s(q)) with the phase from the BipedModel."""
    return q[1:] - manifold.evaluate(gait.phase(q))[0]


def test_paper_gains_are_the_defaults(gait):
    pd = PhasePD(gait)
    np.testing.assert_array_equal(pd.P, [9000.0, 6000.0, 4500.0, 3000.0])
    np.testing.assert_array_equal(pd.D, [15.0] * 4)
    assert PAPER_P == (9000.0, 6000.0, 4500.0, 3000.0) and PAPER_D == 15.0
    assert pd.describe()["P"] == [9000.0, 6000.0, 4500.0, 3000.0]


def test_pd_matches_equation_18_with_the_gaits_spline(gait):
    model = gait.model
    pd = PhasePD(gait, P=[100.0, 200.0, 300.0, 400.0], D=[1.0, 2.0, 3.0, 4.0])
    low, high = gait.phase_range
    outside = 0
    for k in (0, 1, 7, 30, len(gait.t) - 2, len(gait.t) - 1):
        q, dq = _perturbed(gait, k, seed=k)
        s = (model.phase_variable(q) - low) / (high - low)
        s_dot = float(model.phase_gradient(q) @ dq) / (high - low)
        inside = min(max(s, 0.0), 1.0)
        d = s - inside  # outside [0, 1]: second-order Taylor polynomial of the end piece
        side = 1.0 if inside == 1.0 else 0.0
        curvature = gait.d2h(inside - 1e-12) if side else gait.d2h(inside + 1e-12)
        h = gait.h(inside) + gait.dh(inside) * d + 0.5 * curvature * d**2
        e = h - q[1:]
        e_dot = (gait.dh(inside) + curvature * d) * s_dot - dq[1:]
        expected = pd.P * e + pd.D * e_dot
        np.testing.assert_allclose(pd(q, dq), expected, rtol=1e-9, atol=1e-9)
        e2, e2_dot = pd.error(q, dq)
        np.testing.assert_allclose(e2, e, atol=1e-12)
        np.testing.assert_allclose(e2_dot, e_dot, atol=1e-10)
        outside += not 0.0 <= s <= 1.0
    assert outside >= 1  # the extension is exercised


def test_pd_restores_towards_the_manifold(gait):
    """Positive gains give torques that push a swing joint back to h(s).

    The swing joints do not move the phase θ (hip over the stance foot), so displacing one
    changes only its own error; on the manifold the law gives no torque.
    """
    pd = PhasePD(gait)
    q, dq = gait.q[20].copy(), gait.dq[20].copy()
    np.testing.assert_allclose(pd(q, dq), 0.0, atol=1e-6)
    np.testing.assert_allclose(gait.model.phase_gradient(q)[3:], 0.0, atol=1e-15)
    for j in (2, 3):
        for sign in (-1.0, 1.0):
            qp = q.copy()
            qp[1 + j] += sign * 0.01
            e, _ = pd.error(qp, dq)
            np.testing.assert_allclose(e[j], -sign * 0.01, atol=1e-9)
            assert np.sign(pd(qp, dq)[j]) == -sign


def test_manifold_cubic_is_the_gaits_and_smooth_is_c2(gait):
    cubic, smooth = Manifold(gait), Manifold(gait, smooth=True)
    s = np.linspace(0.0, 1.0, 997)
    np.testing.assert_allclose(cubic(s), gait.h(s), atol=1e-12)
    # same values and slopes at the knots, within a hundredth of a degree in between
    for v in gait.s[::5]:
        h1, d1, _ = cubic.evaluate(v)
        h2, d2, _ = smooth.evaluate(v)
        np.testing.assert_allclose(h2, h1, atol=1e-10)
        np.testing.assert_allclose(d2, d1, atol=1e-8)
    assert np.degrees(np.abs(smooth(s) - cubic(s)).max()) < 0.01
    # C²: d²h/ds² continuous at interior knots and at both ends (quadratic extensions)
    eps = 1e-9
    for v in [*gait.s[1:-1:7], 0.0, 1.0]:
        left, right = smooth.evaluate(v - eps)[2], smooth.evaluate(v + eps)[2]
        np.testing.assert_allclose(left, right, rtol=1e-5, atol=1e-4)
    jumps = [
        np.abs(cubic.evaluate(v - eps)[2] - cubic.evaluate(v + eps)[2]).max() for v in gait.s[1:-1]
    ]
    assert max(jumps) > 1e-2  # the cubic is only C¹: the smooth version is not vacuous
    # an array of phases (vectorized) gives evaluate's values, on the knots and on the
    # quadratic extensions past both ends too
    wide = np.concatenate([np.linspace(-0.1, 1.1, 301), gait.s])
    for m in (cubic, smooth):
        np.testing.assert_allclose(m(wide), [m.evaluate(v)[0] for v in wide], rtol=0, atol=1e-14)
        assert m(wide[:300].reshape(-1, 2)).shape == (150, 2, 4) and m(0.5).shape == (4,)
    # derivatives are consistent with the values (finite differences)
    for m in (cubic, smooth):
        for v in (-0.05, 0.123, 0.5, 0.871, 1.04):
            h = 1e-6
            fd = (m.evaluate(v + h)[0] - m.evaluate(v - h)[0]) / (2 * h)
            np.testing.assert_allclose(m.evaluate(v)[1], fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("smooth", [True, False])
def test_iofl_imposes_the_linear_output_dynamics(gait, smooth):
    """With u = IOFL(q, dq), ÿ from BipedModel.forward_dynamics equals −kp y − kd ẏ."""
    model = gait.model
    io = IOFL(gait, kp=[300.0, 400.0, 500.0, 600.0], kd=[30.0, 35.0, 40.0, 45.0], smooth=smooth)
    for k in (5, 33, 60):
        q, dq = _perturbed(gait, k, seed=k)
        u = io(q, dq)
        ddq = model.forward_dynamics(q, dq, u)

        def y(dt, q=q, dq=dq, ddq=ddq):
            return _output(gait, io.manifold, q + dq * dt + 0.5 * ddq * dt**2)

        h = 1e-5
        y_dot = (y(h) - y(-h)) / (2 * h)
        y_ddot = (y(h) - 2 * y(0.0) + y(-h)) / h**2
        e, e_dot = io.error(q, dq)  # desired minus actual: y = −e, ẏ = −ė
        np.testing.assert_allclose(y_dot, -e_dot, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(y_ddot, io.kp * e + io.kd * e_dot, rtol=2e-3, atol=2e-2)


def test_iofl_on_the_gait_gives_the_optimized_torques(gait):
    """On the optimized motion y = ẏ = 0, and IOFL's feedforward reproduces the optimizer's
    torques (the smooth manifold carries the gait's accelerations)."""
    io = IOFL(gait)
    for k in range(0, len(gait.t), 4):
        np.testing.assert_allclose(io(gait.q[k], gait.dq[k]), gait.u[k], rtol=1e-5, atol=1e-4)


def test_iofl_decoupling_matrix_by_finite_differences(gait):
    """L_g L_f y = ∂ÿ/∂u, L_f² y = ÿ at u = 0 (forward dynamics of the BipedModel)."""
    model = gait.model
    io = IOFL(gait)
    q, dq = _perturbed(gait, 40, seed=3)
    LgLf, Lf2 = io.decoupling(q, dq)

    def y_ddot(u):
        ddq = model.forward_dynamics(q, dq, u)

        def y(dt):
            return _output(gait, io.manifold, q + dq * dt + 0.5 * ddq * dt**2)

        h = 1e-5
        return (y(h) - 2 * y(0.0) + y(-h)) / h**2

    base = y_ddot(np.zeros(4))
    np.testing.assert_allclose(Lf2, base, rtol=2e-3, atol=2e-2)
    for j in range(4):
        u = np.zeros(4)
        u[j] = 10.0
        np.testing.assert_allclose(LgLf[:, j], (y_ddot(u) - base) / 10.0, rtol=5e-3, atol=5e-3)


def test_iofl_defaults_are_critically_damped(gait):
    io = IOFL(gait, epsilon=0.08)
    np.testing.assert_allclose(io.kp, 1 / 0.08**2)
    np.testing.assert_allclose(io.kd, 2 / 0.08)
    np.testing.assert_allclose(io.kd**2, 4 * io.kp)  # double real pole at −1/ε


def test_iofl_reports_a_singular_decoupling_matrix(gait):
    io = IOFL(gait)
    q, dq = gait.q[10], gait.dq[10]
    assert np.all(np.isfinite(io(q, dq)))
    io.min_hadamard = 1.0 + 1e-9  # |det| / Π‖col‖ <= 1 always: every matrix counts as singular
    with pytest.raises(PedexoError, match="singular"):
        io(q, dq)


def test_gain_validation(gait):
    PhasePD(gait, P=np.diag([1.0, 2.0, 3.0, 4.0]), D=2.0)
    with pytest.raises(InvalidInputError):
        PhasePD(gait, P=[1.0, 2.0])
    with pytest.raises(InvalidInputError):
        PhasePD(gait, P=np.ones((4, 4)))
    with pytest.raises(InvalidInputError):
        IOFL(gait, epsilon=0.0)


# -- the public controller protocol ----------------------------------------------------------
class _Recorder:
    """A user controller that is only a callable with the protocol's optional hooks."""

    def __init__(self, gait):
        self.law = PhasePD(gait)
        self.resets = 0
        self.impacts: list[tuple[np.ndarray, np.ndarray]] = []

    def __call__(self, q, dq):
        return self.law(q, dq)

    def reset(self):
        self.resets += 1

    def on_impact(self, x_minus, x_plus):
        self.impacts.append((x_minus, x_plus))


def test_protocol_hooks_are_called_once_per_start_and_impact(gait):
    recorder = _Recorder(gait)
    sim = simulate(gait.model, gait, recorder, duration=1.2, check_stance_force=False)
    assert recorder.resets == 1
    assert len(recorder.impacts) == len(sim.impact_times) >= 2
    np.testing.assert_array_equal([x for x, _ in recorder.impacts], sim.pre_impact_states)
    np.testing.assert_array_equal([x for _, x in recorder.impacts], sim.post_impact_states)
    # the same torques as the PD law through its fast path (the simulator computes the phase)
    fast = simulate(gait.model, gait, PhasePD(gait), duration=1.2, check_stance_force=False)
    np.testing.assert_allclose(sim.impact_times, fast.impact_times, atol=1e-9)


def test_protocol_classes(gait):
    pd = PhasePD(gait)
    assert isinstance(pd, Controller) and isinstance(pd, PhaseController)
    assert isinstance(IOFL(gait), PhaseController)
    assert isinstance(lambda q, dq: np.zeros(4), Controller)
    assert not isinstance(lambda q, dq: np.zeros(4), PhaseController)
    q, dq = _perturbed(gait, 5)
    theta, theta_dot = gait.model.phase_variable(q), gait.model.phase_gradient(q) @ dq
    np.testing.assert_allclose(
        pd.torque_at_phase(np.concatenate([q, dq]), theta, theta_dot), pd(q, dq), atol=1e-9
    )


def test_default_controller_is_the_paper_pd_law(gait):
    law = default_controller(gait)
    assert isinstance(law, PhasePD)
    assert tuple(law.P) == PAPER_P and set(law.D) == {PAPER_D}
    assert law.gait is gait and law.model.same_kinematics(gait.model)


# -- derivatives for the exact Poincaré sensitivities ---------------------------------------
def _torque_fd(law, x, theta, theta_dot, h=1e-6):
    """Central differences of torque_at_phase in x (at fixed θ, θ̇), θ and θ̇."""
    du_dx = np.column_stack(
        [
            (
                law.torque_at_phase(x + h * e, theta, theta_dot)
                - law.torque_at_phase(x - h * e, theta, theta_dot)
            )
            / (2 * h)
            for e in np.eye(10)
        ]
    )
    du_dth = (
        law.torque_at_phase(x, theta + h, theta_dot) - law.torque_at_phase(x, theta - h, theta_dot)
    ) / (2 * h)
    du_dthd = (
        law.torque_at_phase(x, theta, theta_dot + h) - law.torque_at_phase(x, theta, theta_dot - h)
    ) / (2 * h)
    return du_dx, du_dth, du_dthd


@pytest.mark.parametrize(
    "make",
    [
        lambda g: PhasePD(g),
        lambda g: PhasePD(g, smooth=True),
        lambda g: FeedforwardPD(g),
        lambda g: FeedforwardPD(g, impact_window=0.0),
    ],
    ids=["pd", "pd-smooth", "ff-pd", "ff-pd-no-window"],
)
@pytest.mark.parametrize("s", [-0.03, 0.004, 0.011, 0.37, 0.81, 1.04])
def test_torque_derivatives_at_phase_match_central_differences(gait, make, s):
    """Inside a piece (away from the knots by more than the difference step), including the
    impact window (s < 0.02) and the extensions beyond [0, 1]."""
    law = make(gait)
    knots = law.phase_breakpoints()
    theta = law.theta_min + s * (law.theta_max - law.theta_min)
    assert np.min(np.abs(knots - theta)) > 1e-5
    q, dq = _perturbed(gait, 20)
    x = np.concatenate([q, dq])
    exact = law.torque_derivatives_at_phase(x, theta, 1.1)
    for got, want in zip(exact, _torque_fd(law, x, theta, 1.1)):
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4 * max(1.0, np.max(np.abs(want))))


def test_phase_breakpoints_are_where_the_torque_kinks(gait):
    """∂u/∂θ jumps at a breakpoint (the cubic manifold is only C¹, the feedforward C⁰) and is
    continuous half-way between two of them."""
    law = FeedforwardPD(gait)
    knots = law.phase_breakpoints()
    assert np.all(np.diff(knots) > 0)
    span = law.theta_max - law.theta_min
    np.testing.assert_allclose(knots[[0, -1]], [law.theta_min, law.theta_max], atol=1e-12)
    assert np.any(np.isclose(knots, law.theta_min + law.impact_window * span))
    x = np.concatenate([gait.q[30], gait.dq[30]])
    k = 30
    jump = (
        law.torque_derivatives_at_phase(x, knots[k] + 1e-9, 1.0)[1]
        - (law.torque_derivatives_at_phase(x, knots[k] - 1e-9, 1.0)[1])
    )
    mid = 0.5 * (knots[k] + knots[k + 1])
    smooth = (
        law.torque_derivatives_at_phase(x, mid + 1e-9, 1.0)[1]
        - (law.torque_derivatives_at_phase(x, mid - 1e-9, 1.0)[1])
    )
    assert np.max(np.abs(jump)) > 1e3 * np.max(np.abs(smooth))
