"""The optimizer's CasADi dynamics agree with the Pinocchio model they are built from."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pedexo
from pedexo.dynamics.biped import BipedModel
from pedexo.dynamics.casadi_twin import BipedCasadi

RTOL = 1e-9


@functools.cache
def models(age: int) -> tuple[BipedModel, BipedCasadi]:
    biped = BipedModel.from_child(pedexo.Child.from_age(age))
    return biped, BipedCasadi(biped)


def rel_error(a, b) -> float:
    a = np.asarray(a, dtype=float).ravel()
    b = np.asarray(b, dtype=float).ravel()
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


angles = st.tuples(
    st.floats(-0.3, 0.3),
    st.floats(-0.6, 0.6),
    st.floats(0.0, 1.2),
    st.floats(-0.6, 0.6),
    st.floats(0.0, 1.2),
)
rates = st.tuples(*[st.floats(-3.0, 3.0)] * 5)
torques = st.tuples(*[st.floats(-20.0, 20.0)] * 4)


@settings(max_examples=30, deadline=None)
@given(age=st.sampled_from([6, 7, 8, 9, 10, 11]), q=angles, dq=rates, ddq=rates, u=torques)
def test_casadi_matches_pinocchio(age, q, dq, ddq, u):
    biped, sym = models(age)
    q, dq, ddq, u = map(np.array, (q, dq, ddq, u))
    ddq_u = biped.forward_dynamics(q, dq, u)
    checks = {
        "extended": (sym.extended(q), biped.extended(q)),
        "M": (sym.mass_matrix(q), biped.M(q)),
        "bias": (sym.bias(q, dq), biped.C(q, dq) @ dq + biped.G(q)),
        "inverse_dynamics": (sym.inverse_dynamics(q, dq, ddq), biped.inverse_dynamics(q, dq, ddq)),
        "forward_dynamics": (sym.forward_dynamics(q, dq, u), ddq_u),
        "stance_force": (sym.stance_force(q, dq, ddq_u), biped.stance_force(q, dq, u)),
        "swing_foot": (sym.swing_foot(q), biped.swing_foot(q)),
        "swing_foot_velocity": (sym.swing_foot_velocity(q, dq), biped.swing_foot_velocity(q, dq)),
        "hip_velocity": (sym.hip_velocity(q, dq), biped.hip(q, dq)[1]),
        "phase": (sym.phase(q), biped.phase_variable(q)),
    }
    impact = biped.impact(q, dq)
    q_plus, dq_plus, impulse, trailing = sym.impact(q, dq)
    checks["impact q"] = (q_plus, impact.q)
    checks["impact dq"] = (dq_plus, impact.dq)
    checks["impact impulse"] = (impulse, impact.impulse)
    checks["impact trailing"] = (trailing, impact.trailing_foot_velocity)
    for name, (casadi_value, pinocchio_value) in checks.items():
        assert rel_error(casadi_value, pinocchio_value) <= RTOL, name


def test_exact_jacobians_match_finite_differences():
    _biped, sym = models(8)
    rng = np.random.default_rng(1)
    x = np.concatenate([[0.05, -0.2, 0.3, 0.25, 0.4], rng.uniform(-1, 1, 5)])
    q, dq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5)
    for name, fn in [("inverse_dynamics_free", None), ("impact", sym.impact)]:
        expr = sym.inverse_dynamics(q, dq, ca.DM.zeros(5)) if fn is None else ca.vertcat(*fn(q, dq))
        xs = ca.vertcat(q, dq)
        J = ca.Function("J", [xs], [ca.jacobian(expr, xs)])(x).full()
        f = ca.Function("f", [xs], [expr])
        eps = 1e-6
        fd = np.column_stack(
            [
                (f(x + eps * e).full() - f(x - eps * e).full()).ravel() / (2 * eps)
                for e in np.eye(10)
            ]
        )
        assert np.allclose(J, fd, rtol=1e-6, atol=1e-6), name


def test_hessian_of_lagrangian_is_symmetric():
    _, sym = models(8)
    q, dq, ddq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5), ca.SX.sym("ddq", 5)
    lam = ca.DM(np.arange(1.0, 6.0))
    x = ca.vertcat(q, dq, ddq)
    scalar = ca.dot(lam, sym.inverse_dynamics(q, dq, ddq))
    H = ca.Function("H", [x], [ca.hessian(scalar, x)[0]])(np.linspace(-0.5, 0.7, 15)).full()
    assert np.allclose(H, H.T, atol=1e-10)
    assert np.abs(H).max() > 0


@pytest.mark.parametrize("name", ["swing_foot", "impact", "inverse_dynamics", "stance_force"])
def test_functions_are_sx(name):
    _, sym = models(8)
    assert sym.functions[name].is_a("SXFunction")


@settings(max_examples=25, deadline=None)
@given(angles, rates, torques)
def test_free_foot_acceleration_matches_pinocchio_aba(q, dq, u):
    """The optimizer's no-lift-off quantity: the stance foot's acceleration with its contact
    removed, CasADi (J_f M_e⁻¹ (B_e u − h_e) + J̇_f q̇_e) against Pinocchio (ABA + classical
    frame acceleration), and −G F with the Delassus matrix on the pinned dynamics."""
    biped, sym = models(8)
    q, dq, u = np.array(q), np.array(dq), np.array(u)
    truth = biped.free_foot_acceleration(q, dq, u)
    assert rel_error(sym.free_foot_acceleration(q, dq, u), truth) < RTOL
    force = biped.stance_force(q, dq, u)
    G = np.asarray(sym.delassus(q))
    assert np.all(np.linalg.eigvalsh(G) > 0)
    assert rel_error(-G @ force, truth) < 1e-8


@functools.cache
def parametric(foot: str = "point") -> tuple[BipedModel, BipedCasadi]:
    """The parametric twin built for the 8-year-old (point or rocker feet)."""
    biped = BipedModel.from_child(pedexo.Child.from_age(8), foot=foot)
    return biped, BipedCasadi(biped, parametric=True)


@settings(max_examples=20, deadline=None)
@given(
    age=st.sampled_from([6, 7, 9.5, 11]),
    foot=st.sampled_from(["point", "rocker"]),
    q=angles,
    dq=rates,
    ddq=rates,
    u=torques,
)
def test_parametric_twin_of_another_child_matches_pinocchio(age, foot, q, dq, ddq, u):
    """The twin built once for the 8-year-old, with another child's parameters, against
    Pinocchio on that child's own model (a different URDF: segment lengths, masses, inertias,
    exoskeleton parts, rocker radius)."""
    _, sym = parametric(foot)
    other = BipedModel.from_child(pedexo.Child.from_age(age), foot=foot)
    p = sym.parameter_values(other)
    q, dq, ddq, u = map(np.array, (q, dq, ddq, u))
    ddq_u = other.forward_dynamics(q, dq, u)
    impact = other.impact(q, dq)
    _, dq_plus, impulse, trailing = sym.impact(q, dq, p)
    checks = {
        "M": (sym.mass_matrix(q, p), other.M(q)),
        "inverse_dynamics": (
            sym.inverse_dynamics(q, dq, ddq, p),
            other.inverse_dynamics(q, dq, ddq),
        ),
        "forward_dynamics": (sym.forward_dynamics(q, dq, u, p), ddq_u),
        "stance_force": (sym.stance_force(q, dq, ddq_u, p), other.stance_force(q, dq, u)),
        "swing_foot": (sym.swing_foot(q, p), other.swing_foot(q)),
        "hip_velocity": (sym.hip_velocity(q, dq, p), other.hip(q, dq)[1]),
        "free_foot": (
            sym.free_foot_acceleration(q, dq, u, p),
            other.free_foot_acceleration(q, dq, u),
        ),
        "impact dq": (dq_plus, impact.dq),
        "impact impulse": (impulse, impact.impulse),
        "impact trailing": (trailing, impact.trailing_foot_velocity),
    }
    for name, (casadi_value, pinocchio_value) in checks.items():
        assert rel_error(casadi_value, pinocchio_value) <= RTOL, name
    assert float(ca.Function("m", [sym.parameters], [sym.total_mass])(p)) == pytest.approx(
        other.total_mass, rel=1e-12
    )


def test_parametric_twin_refuses_another_structure():
    _, sym = parametric("point")
    rocker = BipedModel.from_child(pedexo.Child.from_age(8), foot="rocker")
    child = pedexo.Child.from_age(8)
    right = BipedModel.from_urdf(pedexo.build_urdf(child), stance_leg="right")
    no_exo = BipedModel.from_child(child, exo=False)
    for other in (rocker, right, no_exo):
        with pytest.raises(pedexo.InvalidInputError):
            sym.parameter_values(other)
    assert len(sym.parameter_names) == sym.parameters.numel() > 20
