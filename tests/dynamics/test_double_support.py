"""The double-support domain's CasADi functions against Pinocchio (point and rocker feet)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import pedexo
from pedexo.dynamics.biped import BipedModel
from pedexo.dynamics.casadi_twin import BipedCasadi
from pedexo.dynamics.double_support import DoubleSupportCasadi, DoubleSupportModel

FEET = ("point", "rocker")


@functools.cache
def models(foot: str = "point"):
    biped = BipedModel.from_child(pedexo.Child.from_age(8), foot=foot)
    return biped, DoubleSupportCasadi(BipedCasadi(biped)), DoubleSupportModel(biped)


@pytest.mark.parametrize("foot", FEET)
def test_forward_and_residual(foot):
    _biped, ds, dm = models(foot)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = np.array([0.05, -0.2, 0.1, 0.25, 0.05]) + 0.05 * rng.standard_normal(5)
        dq, u = rng.standard_normal(5), 10 * rng.standard_normal(4)
        a, fl, ft = dm.forward(q, dq, u)
        a2, fl2, ft2 = (np.asarray(v).ravel() for v in ds.forward(q, dq, u))
        assert np.allclose(a, a2, atol=1e-8)
        assert np.allclose(fl, fl2, atol=1e-8)
        assert np.allclose(ft, ft2, atol=1e-8)
        assert np.max(np.abs(np.asarray(ds.residual(q, dq, a, u, ft)).ravel())) < 1e-9
        # the trailing foot does not accelerate: J_E q̈ + J̇_E q̇ = 0
        J = np.asarray(ds.trailing_jacobian(q)).reshape(2, 5)
        acc = J @ a + np.asarray(ds.trailing_drift(q, dq)).ravel()
        assert np.max(np.abs(acc)) < 1e-9


@pytest.mark.parametrize("foot", FEET)
def test_double_contact_impact_against_pinocchio(foot):
    biped, ds, dm = models(foot)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = np.array([0.05, -0.2, 0.1, 0.25, 0.05]) + 0.05 * rng.standard_normal(5)
        dq = rng.standard_normal(5)
        _, dq_plus, lam_l, lam_t = dm.impact(q, dq)
        _, dq2, lam_l2, lam_t2 = (np.asarray(v).ravel() for v in ds.impact(q, dq))
        assert np.allclose(dq_plus, dq2, atol=1e-6)
        assert np.allclose(lam_l, lam_l2, atol=1e-5)
        assert np.allclose(lam_t, lam_t2, atol=1e-5)
        J = np.asarray(ds.trailing_jacobian(biped.relabel(q)))
        assert np.max(np.abs(J @ dq2)) < 1e-10  # both feet at rest after the strike

    # the landing foot's and the trailing foot's material points at rest (Pinocchio's Jacobians)
    _, _, J_all, _, _, _ = dm._terms(biped.relabel(q), dq2)
    _, dqe2 = biped.extended_state(biped.relabel(q), dq2)
    assert np.max(np.abs(J_all @ dqe2)) < 1e-9


def _world_feet(biped: BipedModel, q: np.ndarray) -> np.ndarray:
    """(leading C_x, C_z, trailing C_x, C_z, leading φ, trailing φ) in the world [m, rad]."""
    qe = biped.extended(q)
    x = np.empty(7)
    x[np.asarray(biped.pin_index)] = qe
    model, data = biped.model, biped.model.createData()
    pin.framesForwardKinematics(model, data, x)
    out = []
    for frame in (biped.stance_foot_frame, biped.swing_foot_frame):
        out += [data.oMf[frame].translation[0], data.oMf[frame].translation[2]]
    out += [biped.stance_pitch_gradient @ q, biped.swing_pitch_gradient @ q]
    return np.array(out)


def test_rocker_double_support_rolls_both_feet():
    """Integrating the double-support domain of rocker feet (Pinocchio's KKT solve) keeps both
    arcs' centres at height R and moves each forward by R Δφ, the rolling law, and conserves
    energy when no torque acts (rolling contact does no work)."""
    biped, _, dm = models("rocker")
    R = biped.foot_radius
    q0 = np.array([0.02, -0.25, 0.15, 0.3, 0.2])
    # put the trailing foot on the ground: solve E_z(q) = 0 for the trailing hip and knee
    for _ in range(30):
        E, J = biped.swing_foot(q0), biped.swing_foot_jacobian(q0)
        q0[3:5] -= np.linalg.pinv(J[1:2, 3:5]) @ E[1:2]
    assert abs(biped.swing_foot(q0)[1]) < 1e-12 and -0.6 < biped.swing_foot(q0)[0] < -0.2
    J = biped.swing_foot_jacobian(q0)
    _, _, V = np.linalg.svd(J)
    dq0 = V[2:].T @ np.array([0.4, -0.3, 0.2])  # a velocity consistent with both contacts

    def rhs(_t, x):
        return np.concatenate([x[5:], dm.forward(x[:5], x[5:], np.zeros(4))[0]])

    sol = solve_ivp(rhs, (0, 0.15), np.concatenate([q0, dq0]), rtol=1e-10, atol=1e-12)
    start, end = _world_feet(biped, sol.y[:5, 0]), _world_feet(biped, sol.y[:5, -1])
    assert np.allclose(end[[1, 3]], R, atol=1e-8)
    assert np.allclose(start[[1, 3]], R, atol=1e-8)
    rolled = end[[0, 2]] - start[[0, 2]]
    assert np.allclose(rolled, R * (end[[4, 5]] - start[[4, 5]]), atol=1e-7)
    assert np.max(np.abs(rolled)) > 1e-3  # the feet did roll
    energies = [biped.energy(x[:5], x[5:]) for x in sol.y.T]
    assert np.ptp(energies) < 1e-6 * abs(energies[0])


def _double_support_state(biped: BipedModel, rng: np.random.Generator):
    """A pinned state with the swing foot on the ground behind the stance foot (the swing hip
    solved for it) and rates that keep it there (J_E q̇ = 0)."""
    q = np.array([0.05, -0.25, 0.1, 0.0, 0.15]) + 0.03 * rng.standard_normal(5)

    def height(hip: float) -> float:
        q[3] = hip
        return float(biped.swing_foot(q)[1])

    grid = np.linspace(-0.2, 0.8, 41)
    signs = np.sign([height(h) for h in grid])
    k = int(np.flatnonzero((signs[:-1] < 0) & (signs[1:] > 0))[-1])  # behind: the last root
    q[3] = brentq(height, grid[k], grid[k + 1])
    assert biped.swing_foot(q)[0] < -0.1
    J = biped.swing_foot_jacobian(q)
    dq = rng.standard_normal(5)
    return q, dq - np.linalg.pinv(J) @ (J @ dq)


@pytest.mark.parametrize("foot", FEET)
def test_torque_response_is_the_forward_solution_and_affine_in_u(foot):
    biped, _ds, dm = models(foot)
    rng = np.random.default_rng(4)
    q, dq = _double_support_state(biped, rng)
    u, du = 10 * rng.standard_normal(4), rng.standard_normal(4)
    sol, S, qe, dqe = dm.torque_response(q, dq, u)
    a, fl, ft = dm.forward(q, dq, u)
    assert np.allclose(sol[2:7], a, atol=1e-10)
    assert np.allclose(sol[7:9], fl, atol=1e-9) and np.allclose(sol[9:11], ft, atol=1e-9)
    assert np.allclose(dm.torque_response(q, dq, u + du)[0], sol + S @ du, atol=1e-9)
    assert np.allclose(np.concatenate([qe, dqe]), np.concatenate(biped.extended_state(q, dq)))


@pytest.mark.parametrize("foot", FEET)
def test_load_split_moves_the_biped_as_u_does_and_shares_the_horizontal_force(foot):
    """The torque direction that moves nothing changes only the feet's internal force: the
    accelerations (by the forward solve of the new torques), both normal forces and the total
    horizontal force stay. With friction None both feet's friction ratios are equal (to the
    total's); with μ above both ratios the torques are kept; with μ between the total's ratio
    and the larger foot's, both feet end inside the cone, one on its edge; with μ below the
    total's, no split can, and the ratios are equal."""
    biped, _ds, dm = models(foot)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(100):
        if checked == 4:
            break
        q, dq = _double_support_state(biped, rng)
        u = 1.5 * rng.standard_normal(4)
        a, fl, ft = dm.forward(q, dq, u)
        if fl[1] <= 0 or ft[1] <= 0:
            continue  # a foot the torques pull: not double support
        checked += 1
        total = abs(fl[0] + ft[0]) / (fl[1] + ft[1])
        larger = max(abs(fl[0]) / fl[1], abs(ft[0]) / ft[1])
        assert larger > total + 1e-3  # the cases below differ
        for friction in (None, 1.1 * larger, 0.5 * (total + larger), 0.5 * total):
            u2, fl2, ft2 = dm.load_split(q, dq, u, friction=friction)
            a2, fl3, ft3 = dm.forward(q, dq, u2)
            assert np.allclose(a2, a, atol=1e-8)
            assert np.allclose(fl3, fl2, atol=1e-8) and np.allclose(ft3, ft2, atol=1e-8)
            assert fl2[1] == pytest.approx(fl[1], rel=1e-10, abs=1e-8)
            assert ft2[1] == pytest.approx(ft[1], rel=1e-10, abs=1e-8)
            assert fl2[0] + ft2[0] == pytest.approx(fl[0] + ft[0], rel=1e-10, abs=1e-8)
            ratios = np.array([abs(fl2[0]) / fl2[1], abs(ft2[0]) / ft2[1]])
            if friction is None or friction < total:
                assert ratios == pytest.approx([total, total], abs=1e-9)
            elif friction > larger:
                assert np.array_equal(u2, u)
            else:
                assert ratios.max() == pytest.approx(friction, abs=1e-9)
    assert checked == 4
