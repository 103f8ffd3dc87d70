"""The pinned model rooted at the stance foot (pedexo.dynamics.rooted) against independent
truths: the extended model's kinetic and potential energy, the Christoffel identity for C
(finite differences of M), Pinocchio's constrained dynamics with the foot pinned, and the
armature's kinetic energy."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import pedexo
from pedexo.dynamics import PinnedDynamics


@functools.cache
def biped(stance_leg: str = "left", armature: float = 0.0) -> pedexo.BipedModel:
    urdf = pedexo.build_urdf(pedexo.Child.from_age(8))
    return pedexo.BipedModel.from_urdf(urdf, stance_leg=stance_leg).with_armature(armature)


def states(n: int = 4, seed: int = 11):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (
            0.4 * rng.standard_normal(5),
            2.0 * rng.standard_normal(5),
            20 * rng.standard_normal(4),
        )


LEGS = pytest.mark.parametrize("leg", ["left", "right"])


@LEGS
def test_inertia_is_the_extended_models_kinetic_energy(leg):
    model = biped(leg)
    assert model.rooted is not None
    for q, dq, _ in states():
        qe, _ = model.extended_state(q, dq)
        Jphi = np.column_stack([model.extended_state(q, e)[1] for e in np.eye(5)])
        assert np.allclose(model.M(q), Jphi.T @ model.M_e(qe) @ Jphi, atol=1e-12)
        _, dqe = model.extended_state(q, dq)
        assert dq @ model.M(q) @ dq == pytest.approx(dqe @ model.M_e(qe) @ dqe, rel=1e-12)


@pytest.mark.parametrize("armature", [0.0, 0.02])
def test_pinned_chain_agrees_with_the_rooted_chain_over_repeated_calls(armature):
    """M and G of the mimic chain (q as its configuration) equal Tᵀ M_r(Tq) T and Tᵀ G_r(Tq)
    of the plain rooted chain, call after call on the same data (Pinocchio 4.1.0's default
    CRBA convention drifts from the second call on a mimic chain)."""
    rooted = biped("left", armature).rooted
    T = rooted.T
    for q, dq, _ in states(40, seed=3):
        Mr = pin.crba(rooted.model, rooted.model.createData(), T @ q)
        Gr = pin.computeGeneralizedGravity(rooted.model, rooted.model.createData(), T @ q)
        assert np.allclose(rooted.M(q), T.T @ Mr @ T, atol=1e-12)
        assert np.allclose(rooted.G(q), T.T @ Gr, atol=1e-10)
        rooted.C(q, dq)  # other calls on the model in between


@LEGS
def test_coriolis_by_christoffel_identities(leg):
    """C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q and Ṁ = C + Cᵀ, with M's derivatives by central
    differences."""
    model = biped(leg)
    h = 1e-6
    for q, dq, _ in states():
        Mdot = (model.M(q + h * dq) - model.M(q - h * dq)) / (2 * h)
        grad = np.array(
            [
                (dq @ model.M(q + h * e) @ dq - dq @ model.M(q - h * e) @ dq) / (2 * h)
                for e in np.eye(5)
            ]
        )
        C = model.C(q, dq)
        assert np.allclose(C @ dq, Mdot @ dq - 0.5 * grad, atol=1e-6)
        assert np.allclose(Mdot, C + C.T, atol=1e-6)


@LEGS
def test_gravity_is_the_gradient_of_the_potential_energy(leg):
    model = biped(leg)
    data = model.model.createData()

    def potential(q):
        qe = model.extended(q)
        com = pin.centerOfMass(model.model, data, model._to_pin(qe))
        return model.total_mass * model.g * com[2]

    h = 1e-6
    for q, _, _ in states():
        grad = [(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(5)]
        assert np.allclose(model.G(q), grad, atol=1e-6)


@LEGS
@pytest.mark.parametrize("armature", [0.0, 0.02])
def test_forward_dynamics_and_ground_force_against_constrained_dynamics(leg, armature):
    """The rooted chain's ABA against Pinocchio's constraintDynamics on the extended model
    with the stance foot pinned (PinnedDynamics), accelerations and contact force."""
    model = biped(leg, armature)
    dyn = PinnedDynamics(model)
    for q, dq, u in states():
        dyn.set_state(q, dq)
        assert np.allclose(model.forward_dynamics(q, dq, u), dyn.acceleration(u)[2:], atol=1e-9)
        assert np.allclose(model.stance_force(q, dq, u), dyn.contact_force(), atol=1e-8)


def test_armature_adds_to_the_actuated_joints_only():
    plain, heavy = biped("left"), biped("left", 0.02)
    for q, _, _ in states(2):
        assert np.allclose(heavy.M(q) - plain.M(q), 0.02 * np.diag([0, 1, 1, 1, 1]), atol=1e-12)


def test_rocker_feet_keep_the_projection():
    child = pedexo.Child.from_age(8)
    rocker = pedexo.BipedModel.from_child(child, foot="rocker")
    assert rocker.rooted is None
    q, dq, _ = next(states())
    _, dqe = rocker.extended_state(q, dq)
    qe = rocker.extended(q)
    assert dq @ rocker.M(q) @ dq == pytest.approx(dqe @ rocker.M_e(qe) @ dqe, rel=1e-12)


def test_an_impact_keeps_its_numbers_after_the_next_one():
    """Each Impact owns its arrays: none is a view of Pinocchio's data of a later call."""
    model = biped("left")
    q, dq = np.array([0.05, 0.2, 0.05, -0.3, 0.05]), np.array([0.0, 0.8, 0.0, -0.4, 0.3])
    first = model.impact(q, dq)
    kept = {k: np.copy(getattr(first, k)) for k in ("q", "dq", "impulse", "dq_extended")}
    kept["trailing_foot_velocity"] = np.copy(first.trailing_foot_velocity)
    model.impact(1.1 * q, 1.3 * dq)
    for name, value in kept.items():
        np.testing.assert_array_equal(getattr(first, name), value, err_msg=name)
