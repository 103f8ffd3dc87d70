"""Derivatives of the closed loop's right-hand side and of the impact map.

Independent truth: central finite differences of the functions the simulator itself uses
(``ClosedLoop.rhs``, ``ClosedLoop.impact``, ``actuator_friction``), which share no code with
Pinocchio's analytic derivatives.
"""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.errors import InvalidInputError
from pedexo.fitting import actuator_friction, actuator_friction_slope
from pedexo.simulation import SimOptions, simulate
from pedexo.simulation.closed_loop import ClosedLoop
from pedexo.simulation.controllers import FeedforwardPD, PhasePD
from pedexo.simulation.iofl import IOFL
from pedexo.simulation.jacobians import ClosedLoopJacobian, ImpactJacobian
from pedexo.simulation.stability import jacobian_fd

from ..conftest import default_gait


@pytest.fixture(scope="module")
def gait():
    return default_gait(8)


@pytest.fixture(scope="module")
def states(gait):
    """States of a real closed-loop step (not on the manifold: the loop's own errors)."""
    sim = simulate(gait.model, gait, duration=0.6 * gait.step_period)
    return [np.concatenate([sim.q[k], sim.dq[k]]) for k in (3, 60, 140, 250)]


@pytest.mark.parametrize(
    ("make", "options", "derivative"),
    [
        (FeedforwardPD, {}, "analytic"),
        (PhasePD, {"check_stance_force": False}, "analytic"),
        (FeedforwardPD, {"friction": True, "reflected_inertia": True}, "analytic"),
        (IOFL, {}, "finite differences (of the torque by phase)"),
    ],
    ids=["ff-pd", "pd", "ff-pd-friction-armature", "iofl"],
)
def test_closed_loop_jacobian_matches_central_differences_of_the_rhs(
    gait, states, make, options, derivative
):
    loop = ClosedLoop(gait.model, make(gait), SimOptions(**options).validated())
    jac = ClosedLoopJacobian(loop)
    assert jac.controller_derivative == derivative
    for x in states:
        f, A = jac(x)
        np.testing.assert_allclose(f, loop.rhs(0.0, x), rtol=1e-12, atol=1e-9)
        # f is linear-ish in x at a 1e-7 step: the truncation error is ≈ 1e-14 |f'''| and
        # the rounding error ≈ 1e-16 |f| / 1e-7; both far below 1e-6 of A's scale (≈ 1e5)
        A_fd = jacobian_fd(lambda y: np.array(loop.rhs(0.0, y)), x, 1e-7)
        np.testing.assert_allclose(A, A_fd, rtol=1e-5, atol=1e-9 * np.max(np.abs(A_fd)))


def test_impact_jacobian_matches_central_differences_and_repeats(gait):
    loop = ClosedLoop(gait.model, FeedforwardPD(gait), SimOptions().validated())
    ij = ImpactJacobian(gait.model)
    x = np.concatenate([gait.q[-1], gait.dq[-1]]) + 1e-3 * np.sin(np.arange(10))
    D = ij(x)
    D_fd = jacobian_fd(lambda y: loop.impact(y)[0], x, 1e-6)
    np.testing.assert_allclose(D, D_fd, rtol=1e-6, atol=1e-7)
    # Pinocchio 4.1.0 accumulates ∂v⁺/∂q over calls unless reset: the same state twice
    np.testing.assert_array_equal(ij(x), D)


def test_actuator_friction_slope_is_its_derivative():
    w = np.array([-3.0, -0.2, -0.04, -1e-3, 0.0, 2e-3, 0.03, 0.11, 0.5, 4.0])
    h = 1e-7
    fd = (actuator_friction(w + h) - actuator_friction(w - h)) / (2 * h)
    np.testing.assert_allclose(actuator_friction_slope(w), fd, rtol=1e-6, atol=1e-8)


def test_rocker_feet_are_refused():
    child = pedexo.Child.from_age(8)
    model = pedexo.BipedModel.from_child(child, foot="rocker")
    with pytest.raises(InvalidInputError, match="point feet"):
        ImpactJacobian(model)
