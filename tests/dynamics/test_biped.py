"""Physics of the pinned / extended biped (pedexo.biped) against independent truths.

Truths used: symmetry and definiteness of the inertia matrix, the projection M = J_φᵀ M_e J_φ
with J_φ from finite differences, the skew-symmetry of Ṁ − 2C, the Euler-Lagrange equations
written with finite differences of the energies, energy conservation and the work-energy
theorem along integrated trajectories, Pinocchio's constraint dynamics and a numpy KKT solve
as second implementations of the swing phase, equation (12) solved with numpy, conservation of
angular momentum about the impact point and Carnot's energy loss at impact, and frame
kinematics computed directly with Pinocchio from the joint names.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("hypothesis")

from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

import pedexo  # noqa: E402
from pedexo.dynamics.biped import BipedModel, Impact  # noqa: E402
from pedexo.dynamics.sagittal import sagittal_model  # noqa: E402
from pedexo.errors import InvalidInputError  # noqa: E402

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
XZ = [0, 2]
H = 1e-5  # finite-difference step [rad]


# -- models and states -----------------------------------------------------------------------


@functools.cache
def _biped(age: int, stance_leg: str = "left") -> BipedModel:
    if stance_leg == "left":
        return BipedModel.from_child(pedexo.Child.from_age(age))
    return BipedModel.from_urdf(_biped(age).urdf, stance_leg=stance_leg)


def biped(age: float, stance_leg: str = "left") -> BipedModel:
    """The model of a child of ``age``, built once per whole year (6 ... 11)."""
    return _biped(round(age), stance_leg)


AGES = st.floats(6.0, 11.0)
Q = st.tuples(
    st.floats(-0.3, 0.3),  # torso pitch
    st.floats(-0.6, 0.6),  # stance hip
    st.floats(0.0, 1.2),  # stance knee
    st.floats(-0.6, 0.6),  # swing hip
    st.floats(0.0, 1.2),  # swing knee
).map(np.array)
DQ = st.lists(st.floats(-3.0, 3.0), min_size=5, max_size=5).map(np.array)
U = st.lists(st.floats(-30.0, 30.0), min_size=4, max_size=4).map(np.array)


@st.composite
def pre_impact(draw) -> tuple[float, np.ndarray, np.ndarray]:
    """(age, q, dq) just before heel strike: stance foot behind the hip, the swing foot in
    front on the ground (E_v = 0, the swing hip angle found by root bracketing)."""
    age = draw(AGES)
    model = biped(age)
    pitch = draw(st.floats(-0.2, 0.2))
    leg = draw(st.floats(0.2, 0.45))  # stance-leg angle from the vertical, foot behind the hip
    q = np.array([pitch, leg - pitch, draw(st.floats(0.0, 0.2)), 0.0, draw(st.floats(0.0, 0.2))])

    def height(swing_hip: float) -> float:
        q[3] = swing_hip
        return model.swing_foot(q)[1]

    # Swing thigh vertical: foot below the ground; thigh 1.2 rad forward: above.
    q[3] = brentq(height, -pitch - 1.2, -pitch, xtol=1e-14)
    return age, q, draw(DQ)


def _downward(model: BipedModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """dq, or −dq, whichever moves the swing foot down."""
    vz = model.swing_foot_velocity(q, dq)[1]
    assume(abs(vz) > 1e-3)
    return dq if vz < 0 else -dq


# -- independent helpers ---------------------------------------------------------------------


def _fd(f, x: np.ndarray, h: float = H) -> np.ndarray:
    """Central-difference Jacobian of f at x; the last axis indexes x."""
    cols = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def _directional(f, x: np.ndarray, d: np.ndarray, h: float = H) -> np.ndarray:
    """Central-difference derivative of f at x along d (step h along d / |d|)."""
    n = float(np.linalg.norm(d))
    if n == 0.0:
        return np.zeros_like(np.asarray(f(x)))
    e = d / n
    return n * (np.asarray(f(x + h * e)) - np.asarray(f(x - h * e))) / (2 * h)


def _speed(dq: np.ndarray) -> float:
    """|dq|_∞, but not below 1e-8 rad/s: the floor of tolerances that scale with speed."""
    return max(float(np.abs(dq).max()), 1e-8)


def _close(actual, expected, tol: float, floor: float = 1.0) -> None:
    """|actual − expected| ≤ tol · max(|expected|_∞, floor), elementwise."""
    expected = np.asarray(expected, dtype=float)
    scale = max(float(np.max(np.abs(expected))), floor, 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=tol * scale)


def _names(model: BipedModel) -> list[str]:
    s, w = model.stance_leg, model.swing_leg
    return ["root_x", "root_z", "root_pitch", f"{s}_hip", f"{s}_knee", f"{w}_hip", f"{w}_knee"]


def _to_pin(model: BipedModel, xe: np.ndarray) -> np.ndarray:
    """Our extended vector in Pinocchio's order, mapped through the joint names."""
    out = np.zeros(7)
    for name, value in zip(_names(model), xe):
        out[model.model.joints[model.model.getJointId(name)].idx_v] = value
    return out


def _from_pin(model: BipedModel, xp: np.ndarray) -> np.ndarray:
    return np.array(
        [xp[model.model.joints[model.model.getJointId(n)].idx_v] for n in _names(model)]
    )


def _from_pin_cols(model: BipedModel, A: np.ndarray) -> np.ndarray:
    idx = [model.model.joints[model.model.getJointId(n)].idx_v for n in _names(model)]
    return A[:, idx]


def _pin_mass(model: BipedModel, data, qp: np.ndarray) -> np.ndarray:
    """M_e in Pinocchio's order from its upper triangle (what the C++ crba defines)."""
    M = pin.crba(model.model, data, qp).copy()
    return np.triu(M) + np.triu(M, 1).T


def _foot(model: BipedModel, data, qp, vp, foot: str):
    """World (x, z) position, velocity and x/z Jacobian rows (Pinocchio order) of a foot."""
    fid = model.model.getFrameId(f"{foot}_foot")
    pin.forwardKinematics(model.model, data, qp, vp)
    pin.computeJointJacobians(model.model, data, qp)
    pin.updateFramePlacements(model.model, data)
    p = data.oMf[fid].translation[XZ].copy()
    v = pin.getFrameVelocity(model.model, data, fid, LWA).linear[XZ].copy()
    J = pin.getFrameJacobian(model.model, data, fid, LWA)[XZ].copy()
    return p, v, J


def _angular_momentum(Me: np.ndarray, qe: np.ndarray, dqe: np.ndarray, point) -> float:
    """Angular momentum about +y through ``point``: the generalized momentum M_e dq_e paired
    with the generalized velocity of a unit rigid rotation of the whole biped about point."""
    r = qe[:2] - np.asarray(point)
    xi = np.array([r[1], -r[0], 1.0, 0.0, 0.0, 0.0, 0.0])  # ω ŷ × r = (r_z, −r_x)
    return float(xi @ Me @ dqe)


# -- inertia matrix (1) --------------------------------------------------------------------


@SETTINGS
@given(age=AGES, q=Q)
def test_mass_matrix_is_spd_and_the_projection_of_the_extended_one(age, q):
    model = biped(age)
    M = model.M(q)
    assert M.shape == (5, 5)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    qe = model.extended(q)
    np.testing.assert_array_equal(qe[2:], q)
    Jphi = _fd(model.extended, q)
    np.testing.assert_allclose(Jphi[2:], np.eye(5), atol=1e-9)
    Me = model.M_e(qe)
    np.testing.assert_allclose(Me, Me.T, rtol=0, atol=1e-12 * np.abs(Me).max())
    assert np.linalg.eigvalsh(Me).min() > 0
    _close(M, Jphi.T @ Me @ Jphi, 1e-8)
    # The pinned model's inertia is that of the whole biped: M_e[:2, :2] = m I.
    _close(Me[:2, :2], model.total_mass * np.eye(2), 1e-12)


@SETTINGS
@given(age=AGES, q=Q, shift=st.tuples(st.floats(-2, 2), st.floats(-1, 1)))
def test_extended_model_does_not_depend_on_hip_position(age, q, shift):
    model = biped(age)
    qe = model.extended(q)
    moved = qe.copy()
    moved[:2] += shift
    dqe = np.linspace(-1.0, 1.0, 7)
    _close(model.M_e(moved), model.M_e(qe), 1e-12)
    _close(model.C_e(moved, dqe), model.C_e(qe, dqe), 1e-12)
    _close(model.G_e(moved), model.G_e(qe), 1e-12)


@SETTINGS
@given(age=AGES, q=Q, dq=DQ)
def test_extended_state_pins_the_stance_foot_at_the_origin(age, q, dq):
    model = biped(age)
    qe, dqe = model.extended_state(q, dq)
    np.testing.assert_array_equal(dqe[2:], dq)
    data = model.model.createData()
    p, v, _ = _foot(model, data, _to_pin(model, qe), _to_pin(model, dqe), model.stance_leg)
    np.testing.assert_allclose(p, 0.0, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    _close(model.extended(q), qe, 0.0, floor=0.0)


# -- Coriolis matrix (2) and the Euler-Lagrange equations (3) --------------------------------


@SETTINGS
@given(age=AGES, q=Q, dq=DQ)
def test_mdot_minus_2c_is_skew_symmetric(age, q, dq):
    model = biped(age)
    M = model.M(q)
    scale = np.abs(M).max() * _speed(dq)
    Mdot = _directional(model.M, q, dq)
    N = Mdot - 2 * model.C(q, dq)
    _close(N + N.T, np.zeros((5, 5)), 1e-7, floor=scale)
    # Same for the extended model, in which Ṁ_e = dM_e/dt along dq_e.
    qe, dqe = model.extended_state(q, dq)
    Mdot_e = _directional(model.M_e, qe, dqe)
    N_e = Mdot_e - 2 * model.C_e(qe, dqe)
    _close(N_e + N_e.T, np.zeros((7, 7)), 1e-7, floor=np.abs(model.M_e(qe)).max() * _speed(dqe))


@SETTINGS
@given(age=AGES, q=Q, dq=DQ)
def test_coriolis_term_follows_from_the_kinetic_energy(age, q, dq):
    """Euler-Lagrange: C dq = Ṁ dq − ∂T/∂q with T = ½ dqᵀ M(q) dq, all by finite differences
    of M and of ``kinetic_energy``; also T = ½ dqᵀ M dq."""
    model = biped(age)
    M = model.M(q)
    T = model.kinetic_energy(q, dq)
    assert pytest.approx(0.5 * dq @ M @ dq, rel=1e-10, abs=1e-12) == T
    Mdot = _directional(model.M, q, dq)
    dT_dq = _fd(lambda x: model.kinetic_energy(x, dq), q)
    expected = Mdot @ dq - dT_dq
    _close(model.C(q, dq) @ dq, expected, 1e-7, floor=np.abs(M).max() * _speed(dq) ** 2)
    # Extended model: same law with C_e.
    qe, dqe = model.extended_state(q, dq)
    Me = model.M_e(qe)
    Mdot_e = _directional(model.M_e, qe, dqe)
    dTe = _fd(lambda x: 0.5 * dqe @ model.M_e(x) @ dqe, qe)
    floor = np.abs(Me).max() * _speed(dqe) ** 2
    _close(model.C_e(qe, dqe) @ dqe, Mdot_e @ dqe - dTe, 1e-7, floor=floor)


@SETTINGS
@given(age=AGES, q=Q, dq=DQ)
def test_bias_terms_equal_inverse_dynamics_and_gravity_is_the_potential_gradient(age, q, dq):
    model = biped(age)
    G = model.G(q)
    _close(model.C(q, dq) @ dq + G, model.inverse_dynamics(q, dq, np.zeros(5)), 1e-10)
    _close(G, _fd(model.potential_energy, q), 1e-8)
    qe = model.extended(q)
    # G_e: only the vertical root force is the full weight.
    _close(model.G_e(qe)[:2], [0.0, model.total_mass * model.g], 1e-12)
    # Potential energy m g z_CoM relative to the stance foot.
    assert model.potential_energy(q) == pytest.approx(
        model.total_mass * model.g * model.center_of_mass(q)[1], rel=1e-12
    )


@SETTINGS
@given(age=AGES, q=Q, dq=DQ, u=U, ddq=DQ)
def test_forward_and_inverse_dynamics_are_inverse(age, q, dq, u, ddq):
    model = biped(age)
    tau = model.inverse_dynamics(q, dq, ddq)
    _close(tau - model.inverse_dynamics(q, dq, np.zeros(5)), model.M(q) @ ddq, 1e-10)
    acc = model.forward_dynamics(q, dq, u)
    _close(model.inverse_dynamics(q, dq, acc), model.B @ u, 1e-9, floor=np.abs(tau).max())
    np.testing.assert_array_equal(model.B, np.vstack([np.zeros((1, 4)), np.eye(4)]))
    np.testing.assert_array_equal(model.B_e[2:], model.B)
    np.testing.assert_array_equal(model.B_e[:2], 0.0)


# -- energy along trajectories (4) -----------------------------------------------------------


def _rhs(model: BipedModel, u: np.ndarray):
    def f(_t, x):
        ddq = model.forward_dynamics(x[:5], x[5:10], u)
        return np.concatenate([x[5:10], ddq, [u @ x[6:10]]])  # last: work of the motors

    return f


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    age=AGES,
    q=st.lists(st.floats(-0.05, 0.05), min_size=5, max_size=5).map(np.array),
    dq=st.lists(st.floats(-0.3, 0.3), min_size=5, max_size=5).map(np.array),
)
def test_energy_is_conserved_without_input(age, q, dq):
    """Passive swing phase from near upright for 1 s (the knee buckles, the biped falls through
    the ground: the model has no ground but the pinned foot, and energy must be conserved)."""
    model = biped(age)
    q = q + np.array([0.0, 0.0, 0.05, 0.0, 0.05])  # knees flexed as they are in walking
    sol = solve_ivp(
        _rhs(model, np.zeros(4)),
        (0.0, 1.0),
        np.concatenate([q, dq, [0.0]]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
    )
    assert sol.success
    E = np.array([model.energy(x[:5], x[5:10]) for x in sol.y.T])
    T_max = max(model.kinetic_energy(x[:5], x[5:10]) for x in sol.y.T)
    assert T_max > 10.0  # the motion is not trivial
    assert np.max(np.abs(E - E[0])) <= 1e-6 * abs(E[0])


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(age=AGES, q=Q, dq=DQ, u=U)
def test_work_of_the_motors_equals_the_energy_change(age, q, dq, u):
    model = biped(age)
    sol = solve_ivp(
        _rhs(model, u),
        (0.0, 0.2),
        np.concatenate([q, dq, [0.0]]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
    )
    assert sol.success
    x0, x1 = sol.y[:, 0], sol.y[:, -1]
    dE = model.energy(x1[:5], x1[5:10]) - model.energy(x0[:5], x0[5:10])
    scale = max(abs(model.energy(x0[:5], x0[5:10])), abs(x1[10]), 1.0)
    assert abs(dE - x1[10]) <= 1e-8 * scale


# -- second implementations of the swing phase (5) -------------------------------------------


def _contact(model: BipedModel, foot: str):
    frame = model.model.frames[model.model.getFrameId(f"{foot}_foot")]
    contact = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D, model.model, frame.parentJoint, frame.placement, LWA
    )
    models = pin.StdVec_RigidConstraintModel()
    models.append(contact)
    datas = pin.StdVec_RigidConstraintData()
    datas.append(contact.createData())
    return models, datas


@SETTINGS
@given(age=AGES, q=Q, dq=DQ, u=U, leg=st.sampled_from(["left", "right"]))
def test_swing_dynamics_equal_pinocchio_constraint_dynamics(age, q, dq, u, leg):
    model = biped(age, leg)
    qe, dqe = model.extended_state(q, dq)
    qp, vp, tau = _to_pin(model, qe), _to_pin(model, dqe), _to_pin(model, model.B_e @ u)
    data = model.model.createData()
    models, datas = _contact(model, model.stance_leg)
    pin.initConstraintDynamics(model.model, data, models, datas)
    a = pin.constraintDynamics(
        model.model, data, qp, vp, tau, models, datas, pin.ProximalSettings(1e-14, 1e-12, 3)
    )
    ddqe = _from_pin(model, np.array(a))
    force = datas[0].contact_force.linear
    ddq = model.forward_dynamics(q, dq, u)
    _close(ddq, ddqe[2:], 1e-8)
    _close(model.stance_force(q, dq, u), force[XZ], 1e-8)


@SETTINGS
@given(age=AGES, q=Q, dq=DQ, u=U)
def test_swing_dynamics_equal_the_kkt_system(age, q, dq, u):
    """[M_e, −J_fᵀ; J_f, 0] [ddq_e; F] = [B_e u − h_e; −J̇_f dq_e] with x/z foot rows only."""
    model = biped(age)
    qe, dqe = model.extended_state(q, dq)
    qp, vp = _to_pin(model, qe), _to_pin(model, dqe)
    data = model.model.createData()
    Me = _pin_mass(model, data, qp)
    h = pin.rnea(model.model, data, qp, vp, np.zeros(7)).copy()
    _, _, J = _foot(model, data, qp, vp, model.stance_leg)
    pin.forwardKinematics(model.model, data, qp, vp, np.zeros(7))
    fid = model.model.getFrameId(f"{model.stance_leg}_foot")
    drift = pin.getFrameClassicalAcceleration(model.model, data, fid, LWA).linear[XZ]
    K = np.block([[Me, -J.T], [J, np.zeros((2, 2))]])
    rhs = np.concatenate([_to_pin(model, model.B_e @ u) - h, -drift])
    sol = np.linalg.solve(K, rhs)
    ddqe, F = _from_pin(model, sol[:7]), sol[7:]
    _close(model.forward_dynamics(q, dq, u), ddqe[2:], 1e-8)
    _close(model.stance_force(q, dq, u), F, 1e-8)
    # The hip acceleration implied by the pinned model: d/dt (J_φ dq) = J_φ ddq + J̇_φ dq.
    ddq = model.forward_dynamics(q, dq, u)
    hip_v = lambda s: model.hip(q + s * dq, dq + s * ddq)[1]  # noqa: E731
    h = H / max(1.0, np.abs(dq).max(), np.sqrt(np.abs(ddq).max()))  # keep h² ddq² small
    _close((hip_v(h) - hip_v(-h)) / (2 * h), ddqe[:2], 1e-6)


# -- impact map (6) --------------------------------------------------------------------------


@SETTINGS
@given(state=pre_impact(), leg=st.sampled_from(["left", "right"]))
def test_impact_map(state, leg):
    age, q, dq = state
    model = biped(age, leg)
    dq = _downward(model, q, dq)
    E = model.swing_foot(q)
    assert E[0] > 0.1
    assert abs(E[1]) < 1e-12
    result = model.impact(q, dq)
    assert isinstance(result, Impact)
    qe, dqe = model.extended_state(q, dq)
    qp = _to_pin(model, qe)
    data = model.model.createData()
    Me = _pin_mass(model, data, qp)
    plus = result.dq_extended

    # The new stance foot (the landing one) is at rest after the impact; Pinocchio kinematics.
    p_sw, v_sw, J_sw = _foot(model, data, qp, _to_pin(model, plus), model.swing_leg)
    _close(p_sw, E, 1e-12)
    np.testing.assert_allclose(v_sw, 0.0, atol=1e-9 * max(1.0, np.abs(dqe).max()))
    _, v_tr, _ = _foot(model, data, qp, _to_pin(model, plus), model.stance_leg)
    _close(result.trailing_foot_velocity, v_tr, 1e-9)

    # Equation (12) solved with numpy: M_e (dq⁺ − dq⁻) = J_swᵀ F, J_sw dq⁺ = 0.
    K = np.block([[Me, -J_sw.T], [-J_sw, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.concatenate([Me @ _to_pin(model, dqe), np.zeros(2)]))
    _close(plus, _from_pin(model, sol[:7]), 1e-9)
    _close(result.impulse, sol[7:], 1e-9)
    Me_ours = model.M_e(qe)
    J_ours = _from_pin_cols(model, J_sw)
    _close(Me_ours @ (plus - dqe), J_ours.T @ result.impulse, 1e-9)

    # Angular momentum about the impact point is conserved; the library's own momentum agrees.
    L_minus = _angular_momentum(Me_ours, qe, dqe, E)
    L_plus = _angular_momentum(Me_ours, qe, plus, E)
    assert L_plus == pytest.approx(L_minus, rel=1e-9, abs=1e-9)
    assert model.angular_momentum(qe, dqe, E) == pytest.approx(L_minus, rel=1e-10, abs=1e-10)
    assert model.angular_momentum(qe, plus, E) == pytest.approx(L_plus, rel=1e-10, abs=1e-10)

    # Kinetic energy: never gained; the loss is Carnot's ½ Δq̇ᵀ M_e Δq̇.
    T_minus = 0.5 * dqe @ Me_ours @ dqe
    T_plus = 0.5 * plus @ Me_ours @ plus
    jump = plus - dqe
    assert T_plus <= T_minus * (1 + 1e-12)
    assert T_minus - T_plus == pytest.approx(0.5 * jump @ Me_ours @ jump, rel=1e-8, abs=1e-10)
    assert model.kinetic_energy(q, dq) == pytest.approx(T_minus, rel=1e-10)

    # Relabelled post-impact pinned state: the former swing foot is the new stance foot.
    np.testing.assert_array_equal(result.q, model.relabel(q))
    np.testing.assert_array_equal(result.dq, model.relabel(plus[2:]))
    _close(model.swing_foot(result.q), -E, 1e-12)
    _close(model.extended(result.q)[:2], qe[:2] - E, 1e-12)
    _, dqe_new = model.extended_state(result.q, result.dq)
    _close(dqe_new[:2], plus[:2], 1e-9)  # the hip velocity is continuous through relabelling
    _close(model.swing_foot_velocity(result.q, result.dq), v_tr, 1e-9)
    assert model.kinetic_energy(result.q, result.dq) == pytest.approx(T_plus, rel=1e-9, abs=1e-12)

    # Validity flags from their definitions.
    F_T, F_N = result.impulse
    assert result.normal_ok == (F_N > 0)
    assert result.friction_ok == (abs(F_T) <= 0.6 * F_N)
    assert result.liftoff_ok == (v_tr[1] > 0)
    assert result.valid == (result.normal_ok and result.friction_ok and result.liftoff_ok)
    assert model.impact(q, dq, friction=10.0).friction_ok == (abs(F_T) <= 10.0 * F_N)


def test_a_typical_heel_strike_is_a_valid_impact():
    """Step of 0.25 rad per leg, body moving forward and the swing foot coming down."""
    model = biped(8)
    q = np.array([0.05, 0.2, 0.05, -0.3, 0.05])
    dq = np.array([0.0, 0.8, 0.0, -0.4, 0.3])
    assert model.swing_foot_velocity(q, dq)[1] < 0
    assert model.hip(q, dq)[1][0] > 0
    result = model.impact(q, dq)
    assert result.valid
    assert result.impulse[1] > 0


@pytest.mark.parametrize("foot", ["point", "rocker"])
def test_the_reset_map_is_the_impacts_state(foot):
    """Δ(x⁻) of :meth:`reset_map` (point feet: the impulse dynamics and one product) is the
    relabelled post-impact state of :meth:`impact` (the impulse, the hip's and the trailing
    foot's velocities assembled too); the landing foot is at rest after it."""
    child = pedexo.Child.from_age(8)
    model = BipedModel.from_child(child, foot=foot)
    q = np.array([0.05, 0.2, 0.05, -0.3, 0.05])
    for dq in (np.array([0.0, 0.8, 0.0, -0.4, 0.3]), np.array([0.3, 1.2, -0.5, -1.0, 0.9])):
        q_plus, dq_plus = model.reset_map(q, dq)
        full = model.impact(q, dq)
        np.testing.assert_allclose(q_plus, full.q, rtol=0, atol=1e-15)
        np.testing.assert_allclose(dq_plus, full.dq, rtol=0, atol=1e-12 * np.abs(full.dq).max())
        if foot == "point":  # the new stance foot (pinned after relabelling) does not move
            pinned_foot = model.hip(q_plus, dq_plus)[1]  # the hip's velocity over it
            np.testing.assert_allclose(pinned_foot, full.dq_extended[:2], atol=1e-9)


@SETTINGS
@given(x=st.lists(st.floats(-10, 10), min_size=5, max_size=5).map(np.array))
def test_relabelling_is_an_involution(x):
    model = biped(8)
    D = model.relabel_matrix
    np.testing.assert_array_equal(D @ D, np.eye(5))
    np.testing.assert_array_equal(model.relabel(x), D @ x)
    np.testing.assert_array_equal(model.relabel(model.relabel(x)), x)
    np.testing.assert_array_equal(model.relabel(x)[[0, 1, 2, 3, 4]], x[[0, 3, 4, 1, 2]])
    batch = np.stack([x, 2 * x, -x])
    np.testing.assert_array_equal(model.relabel(batch), batch @ D.T)


# -- kinematics (7) --------------------------------------------------------------------------


@SETTINGS
@given(age=AGES, q=Q, dq=DQ, leg=st.sampled_from(["left", "right"]))
def test_jacobians_equal_finite_differences(age, q, dq, leg):
    model = biped(age, leg)
    J = model.swing_foot_jacobian(q)
    _close(J, _fd(model.swing_foot, q), 1e-8)
    _close(model.swing_foot_velocity(q, dq), J @ dq, 1e-12)
    _close(model.phase_gradient(q), _fd(model.phase_variable, q), 1e-8)
    hip, hip_velocity = model.hip(q, dq)
    _close(hip, model.hip(q), 0.0, floor=0.0)
    _close(hip, model.extended(q)[:2], 0.0, floor=0.0)
    _close(hip_velocity, (model.hip(q + H * dq) - model.hip(q - H * dq)) / (2 * H), 1e-8)
    assert model.phase_variable(q) == hip[0]
    # Swing foot against Pinocchio's own kinematics, by joint names.
    data = model.model.createData()
    qe, dqe = model.extended_state(q, dq)
    p, v, _ = _foot(model, data, _to_pin(model, qe), _to_pin(model, dqe), model.swing_leg)
    _close(model.swing_foot(q), p, 1e-12)
    _close(model.swing_foot_velocity(q, dq), v, 1e-10)


# -- conventions (8) -------------------------------------------------------------------------


@pytest.mark.parametrize("age", [6, 8, 11])
def test_sign_conventions_and_segment_lengths(age):
    model = biped(age)
    child = pedexo.Child.from_age(age)
    L, l_thigh, l_shank = child.leg_length, child.thigh_length, child.shank_length
    zero = np.zeros(5)
    _close(model.hip(zero), [0.0, L], 1e-6)
    _close(model.swing_foot(zero), [0.0, 0.0], 1e-12)
    for a in (0.1, 0.3, 0.5):
        # Stance-hip extension with a straight leg puts the hip in front of the stance foot.
        _close(model.hip(np.array([0, a, 0, 0, 0])), [L * np.sin(a), L * np.cos(a)], 1e-6)
        # The stance leg's absolute angle is pitch + hip.
        _close(model.hip(np.array([a, -a, 0, 0, 0])), [0.0, L], 1e-6)
        _close(model.hip(np.array([a / 2, a / 2, 0, 0, 0])), [L * np.sin(a), L * np.cos(a)], 1e-6)
        # Stance-knee flexion with a vertical thigh: the knee is in front of the foot.
        _close(
            model.hip(np.array([0, 0, a, 0, 0])),
            [l_shank * np.sin(a), l_thigh + l_shank * np.cos(a)],
            1e-6,
        )
        # Swing-hip flexion (negative) swings the foot forward and up.
        E = model.swing_foot(np.array([0, 0, 0, -a, 0]))
        _close(E, [L * np.sin(a), L * (1 - np.cos(a))], 1e-6)
        # Swing-knee flexion moves the foot backward and up.
        E = model.swing_foot(np.array([0, 0, 0, 0, a]))
        _close(E, [-l_shank * np.sin(a), l_shank * (1 - np.cos(a))], 1e-6)
        # Forward trunk pitch with vertical legs moves the centre of mass forward.
        assert model.center_of_mass(np.array([a, -a, 0, -a, 0]))[0] > 0.01
    theta = [model.phase_variable(np.array([0, a, 0, 0, 0])) for a in np.linspace(-0.6, 0.6, 13)]
    assert np.all(np.diff(theta) > 0)
    assert model.phase_gradient(zero)[1] == pytest.approx(L, rel=1e-6)


@SETTINGS
@given(q=Q)
def test_switching_surface_is_vertical_then_horizontal_swing_foot_position(q):
    model = biped(8)
    E_h, E_v = model.swing_foot(q)
    assert model.switching_surface(q) == (E_v, E_h)


# -- stance on the right leg (9) -------------------------------------------------------------


@SETTINGS
@given(age=AGES, q=Q, dq=DQ, u=U)
def test_right_stance_model_has_the_same_dynamics(age, q, dq, u):
    left, right = biped(age, "left"), biped(age, "right")
    assert (right.stance_leg, right.swing_leg) == ("right", "left")
    _close(right.M(q), left.M(q), 1e-10)
    _close(right.C(q, dq), left.C(q, dq), 1e-10)
    _close(right.G(q), left.G(q), 1e-10)
    _close(right.forward_dynamics(q, dq, u), left.forward_dynamics(q, dq, u), 1e-9)
    _close(right.stance_force(q, dq, u), left.stance_force(q, dq, u), 1e-9)
    _close(right.swing_foot(q), left.swing_foot(q), 1e-12)
    _close(right.energy(q, dq), left.energy(q, dq), 1e-12)
    # The swap is physical: Pinocchio places the right foot at the origin, the left at E.
    data = right.model.createData()
    qp = np.zeros(7)
    qe = right.extended(q)
    for name, value in zip(_names(right), qe):
        qp[right.model.joints[right.model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(right.model, data, qp)
    right_foot = data.oMf[right.model.getFrameId("right_foot")].translation[XZ]
    left_foot = data.oMf[right.model.getFrameId("left_foot")].translation[XZ]
    np.testing.assert_allclose(right_foot, 0.0, atol=1e-12)
    _close(left_foot, right.swing_foot(q), 1e-12)


@SETTINGS
@given(state=pre_impact())
def test_right_stance_impact_equals_left_stance_impact(state):
    age, q, dq = state
    left, right = biped(age, "left"), biped(age, "right")
    dq = _downward(left, q, dq)
    a, b = left.impact(q, dq), right.impact(q, dq)
    _close(b.dq, a.dq, 1e-9)
    _close(b.impulse, a.impulse, 1e-9)
    _close(b.dq_extended, a.dq_extended, 1e-9)
    np.testing.assert_array_equal(b.q, a.q)


# -- input validation ------------------------------------------------------------------------


def test_bad_construction_is_rejected():
    urdf = biped(8).urdf
    with pytest.raises(InvalidInputError):
        BipedModel.from_urdf(urdf, stance_leg="middle")
    import pinocchio

    fixed = pinocchio.buildModelFromXML(urdf)  # no planar root: nq = 4
    with pytest.raises(InvalidInputError):
        BipedModel(fixed)
    assert sagittal_model(urdf).nq == 7
