"""Rocker feet: the rolling pinned kinematics, Pinocchio against CasADi against finite
differences, the fast evaluator against the model, and the MuJoCo geometry."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import pedexo
from pedexo.dynamics.biped import BipedModel
from pedexo.dynamics.casadi_twin import BipedCasadi
from pedexo.dynamics.pinned import PinnedDynamics
from pedexo.dynamics.rocker import foot_radius, inelastic_impact


@functools.cache
def rocker(age: float = 8) -> tuple[BipedModel, BipedCasadi, PinnedDynamics]:
    child = pedexo.Child.from_age(age)
    biped = BipedModel.from_child(child, pedexo.fit_exoskeleton(child), foot="rocker")
    return biped, BipedCasadi(biped), PinnedDynamics(biped)


def states(n: int = 6, seed: int = 3):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.array([0.05, -0.2, 0.1, 0.25, 0.05]) + 0.15 * rng.standard_normal(5)
        yield q, 2.0 * rng.standard_normal(5), 15.0 * rng.standard_normal(4)


def pivot_states(seed: int = 5):
    """States whose stance foot stands on its toe (two) or its heel (one): the stance shank's
    pitch moved past the sole's range by the stance hip angle alone."""
    biped, _, _ = rocker()
    (heel, toe), k = biped.sole_pitch_range, biped.stance_pitch_gradient
    rng = np.random.default_rng(seed)
    j = int(np.argmax(np.abs(k[1:]))) + 1  # a coordinate that turns the stance shank
    for target in (toe + 0.05, toe + 0.3, heel - 0.1):
        q = np.array([0.05, -0.2, 0.1, 0.25, 0.05]) + 0.05 * rng.standard_normal(5)
        q[j] += (target - float(k @ q)) / k[j]
        yield q, 2.0 * rng.standard_normal(5), 15.0 * rng.standard_normal(4)


def test_radius_and_offset_from_the_urdf():
    """The default arc: radius 0.18 H (roll-over shapes: children's 22 %, adults' 20 % (SD 7 %)
    of the height), its centre 0.1 foot lengths (Winter: 0.152 H) in front of the shank axis."""
    child = pedexo.Child.from_age(8)
    biped, _, _ = rocker(8)
    assert biped.foot_radius == pytest.approx(0.18 * child.height, rel=1e-9)
    foot = biped.model.frames[biped.model.getFrameId("left_foot")].placement.translation
    assert foot[0] == pytest.approx(0.1 * 0.152 * child.height, rel=1e-9)
    assert foot_radius(pedexo.build_urdf(child)) == 0.0
    custom = pedexo.build_urdf(child, foot="rocker", rocker_radius=0.15, rocker_offset=0.0)
    assert foot_radius(custom) == pytest.approx(0.15)
    model = pedexo.BipedModel.from_urdf(custom)
    assert model.model.frames[model.model.getFrameId("right_foot")].placement.translation[0] == 0
    with pytest.raises(pedexo.PedexoError):
        pedexo.build_urdf(child, foot="flat")
    with pytest.raises(pedexo.PedexoError, match="rocker offset"):
        pedexo.build_urdf(child, rocker_offset=0.02)  # point feet have no arc
    with pytest.raises(pedexo.OutOfRangeError, match="rocker offset"):
        pedexo.build_urdf(child, foot="rocker", rocker_offset=0.5)


def test_point_urdf_unchanged_by_the_new_arguments():
    child = pedexo.Child.from_age(8)
    assert pedexo.build_urdf(child) == pedexo.build_urdf(child, foot="point")


def test_rolling_without_slipping_and_pivoting_at_the_sole_edges():
    """The material contact point is at rest; the hip velocity J_φ q̇ is the derivative of the
    hip position q_e(q). On the sole the arc's centre is at (R φ, R); past the toe or behind
    the heel the foot stands on that edge, a fixed point of the foot at (R φ_edge, 0), the
    point the rolling contact left (Pinocchio's placement of the foot frame, the edge point
    from the URDF's sole, not the offset map)."""
    import pinocchio as pin

    biped, _, _ = rocker()
    R, (heel, toe) = biped.foot_radius, biped.sole_pitch_range
    seen = set()
    for q, dq, _ in [*states(), *pivot_states()]:
        qe, dqe = biped.extended_state(q, dq)
        biped._prepare(q)
        J = biped.contact_point_jacobian(biped.stance_foot_frame, biped.stance_pitch_gradient)
        assert np.max(np.abs(J @ dqe)) < 1e-12
        h = 1e-6
        fd = (biped.extended(q + h * dq) - biped.extended(q - h * dq)) / (2 * h)
        assert np.max(np.abs(fd - dqe)) < 1e-8
        pin.framesForwardKinematics(biped.model, biped.data, biped._to_pin(qe))
        frame = biped.data.oMf[biped.stance_foot_frame]
        phi = float(biped.stance_pitch_gradient @ q)
        edge = min(max(phi, heel), toe)
        x_along = R * np.sin(edge)  # on the sole, from the arc's centre
        assert biped.sole[0] - 1e-12 <= x_along <= biped.sole[1] + 1e-12
        point = frame.translation + frame.rotation @ np.array([x_along, 0, -R * np.cos(edge)])
        assert point[[0, 2]] == pytest.approx([R * edge, 0.0], abs=1e-12)
        # nothing of the sole below the ground: its lowest point is the contact
        arc = np.linspace(heel, toe, 41)
        sole = (
            frame.translation[2]
            + (frame.rotation @ np.array([R * np.sin(arc), np.zeros_like(arc), -R * np.cos(arc)]))[
                2
            ]
        )
        assert sole.min() > -1e-12
        seen.add("toe" if phi > toe else "heel" if phi < heel else "sole")
        assert biped.extended(q)[0] == pytest.approx(biped.phase_variable(q))
    assert R > 0 and seen == {"toe", "heel", "sole"}


def test_casadi_matches_pinocchio_with_rockers():
    biped, sym, _ = rocker()
    for q, dq, u in [*states(), *pivot_states()]:
        ddq = biped.forward_dynamics(q, dq, u)
        assert np.allclose(np.asarray(sym.forward_dynamics(q, dq, u)).ravel(), ddq, atol=1e-8)
        assert np.allclose(np.asarray(sym.extended(q)).ravel(), biped.extended(q), atol=1e-12)
        assert np.allclose(np.asarray(sym.swing_foot(q)).ravel(), biped.swing_foot(q), atol=1e-12)
        force = np.asarray(sym.stance_force(q, dq, ddq)).ravel()
        assert np.allclose(force, biped.stance_force(q, dq, u), atol=1e-8)
        assert np.allclose(
            np.asarray(sym.free_foot_acceleration(q, dq, u)).ravel(),
            biped.free_foot_acceleration(q, dq, u),
            atol=1e-8,
        )
        impact = biped.impact(q, dq)
        _, dq_plus, impulse, trailing = (np.asarray(v).ravel() for v in sym.impact(q, dq))
        assert np.allclose(dq_plus, impact.dq, atol=1e-9)
        assert np.allclose(impulse, impact.impulse, atol=1e-9)
        assert np.allclose(trailing, impact.trailing_foot_velocity, atol=1e-9)


def test_swing_foot_jacobian_by_finite_differences():
    biped, _, _ = rocker()
    h = 1e-6
    for q, _, _ in [*states(3), *pivot_states()]:
        fd = np.column_stack(
            [
                (biped.swing_foot(q + h * e) - biped.swing_foot(q - h * e)) / (2 * h)
                for e in np.eye(5)
            ]
        )
        assert np.max(np.abs(fd - biped.swing_foot_jacobian(q))) < 1e-8


def test_rocker_impact_stops_the_landing_contact_point():
    biped, _, _ = rocker()
    for q, dq, _ in [*states(3), *pivot_states()]:
        impact = biped.impact(q, dq)
        biped._prepare(q)
        J = biped.contact_point_jacobian(biped.swing_foot_frame, biped.swing_pitch_gradient)
        assert np.max(np.abs(J @ impact.dq_extended)) < 1e-10


def test_fast_evaluator_matches_the_model():
    biped, _, dyn = rocker()
    for q, dq, u in [*states(), *pivot_states()]:
        theta, theta_dot = dyn.set_state(q, dq)
        assert theta == pytest.approx(biped.phase_variable(q), abs=1e-12)
        assert theta_dot == pytest.approx(biped.hip(q, dq)[1][0], abs=1e-12)
        a = dyn.acceleration(u)
        assert np.allclose(a[2:], biped.forward_dynamics(q, dq, u), atol=1e-8)
        assert np.allclose(dyn.contact_force(), biped.stance_force(q, dq, u), atol=1e-8)
        assert np.allclose(dyn.swing_foot(), biped.swing_foot(q), atol=1e-12)
        assert np.allclose(
            dyn.free_foot_acceleration(), biped.free_foot_acceleration(q, dq, u), atol=1e-8
        )
        M, _, _ = dyn.mass_matrix()
        assert np.allclose(M, biped.M(q), atol=1e-10)


def test_point_feet_unchanged():
    """R = 0 is the point foot: the pinned kinematics of a point-footed model are those of
    its foot frame."""
    child = pedexo.Child.from_age(8)
    biped = BipedModel.from_child(child)
    assert biped.foot_radius == 0.0
    q = np.array([0.05, -0.2, 0.1, 0.25, 0.05])
    foot = biped.extended(q)
    assert foot[1] > 0.6


def test_mujoco_sole_is_the_arc_from_heel_to_toe():
    """In MuJoCo the rocker is a convex mesh (the URDF's arc from the sole's heel to its toe,
    its chord on top) on the foot frame: at every state the model puts on its stance foot,
    rolling or standing on an edge, MuJoCo's lowest sole point touches the ground plane and
    its material contact point is at rest; the hip heights agree."""
    mujoco_engine = pytest.importorskip("pedexo.simulation.mujoco_engine")
    import mujoco

    biped, _, dyn = rocker()
    walker = mujoco_engine.MujocoWalker(biped, mujoco_engine.ContactParameters())
    g = walker.foot_geom["left"]
    assert walker.m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    assert walker.rocker_radius == pytest.approx(biped.foot_radius)
    mesh = walker.m.geom_dataid[g]
    start, count = walker.m.mesh_vertadr[mesh], walker.m.mesh_vertnum[mesh]
    local = walker.m.mesh_vert[start : start + count]  # in the mesh's frame
    heel, toe = biped.sole
    # between two vertices the polygon's chord sags below the arc by R (1 − cos(Δ/2))
    step = np.diff(biped.sole_pitch_range)[0] / (mujoco_engine.SOLE_ARC_POINTS - 1)
    sag = biped.foot_radius * (1 - np.cos(step / 2))
    assert sag < 1e-5
    for q, dq, _ in [*states(3), *pivot_states()]:
        walker.set_pinned_state(q, dq, "left")
        rot = walker.d.geom_xmat[g].reshape(3, 3)
        world = walker.d.geom_xpos[g] + local @ rot.T
        assert -5e-8 < world[:, 2].min() < sag + 5e-8  # MuJoCo keeps vertices in float32
        assert walker.foot_speed("left") == pytest.approx(0.0, abs=1e-12)
        dyn.set_state(q, dq)
        assert walker.hip_height("left") == pytest.approx(dyn.hip_height, abs=1e-12)
    # the vertices lie on the arc (radius R about the foot frame), heel to toe
    body = walker.foot_body["left"]
    walker.set_pinned_state(*next(states(1))[:2], "left")
    frame = walker.d.xpos[body], walker.d.xmat[body].reshape(3, 3)
    rot = walker.d.geom_xmat[g].reshape(3, 3)
    in_foot = (walker.d.geom_xpos[g] + local @ rot.T - frame[0]) @ frame[1]
    assert np.hypot(in_foot[:, 0], in_foot[:, 2]) == pytest.approx(biped.foot_radius, abs=5e-8)
    assert in_foot[:, 0].min() == pytest.approx(heel, abs=5e-8)
    assert in_foot[:, 0].max() == pytest.approx(toe, abs=5e-8)


def test_kkt_impact_matches_pinocchio_impulse_dynamics_for_point_feet():
    """With R = 0 the rocker's KKT impact is the point foot's: Pinocchio's impulseDynamics."""
    child = pedexo.Child.from_age(8)
    biped = BipedModel.from_child(child, pedexo.fit_exoskeleton(child))
    for q, dq, _ in [*states(3), *pivot_states()]:
        impact = biped.impact(q, dq)
        Jphi = biped._prepare(q)
        J = biped.contact_point_jacobian(biped.swing_foot_frame, biped.swing_pitch_gradient)
        dqe_plus, impulse = inelastic_impact(biped._mass_matrix_pin(), J, Jphi @ dq)
        assert np.allclose(dqe_plus, impact.dq_extended, atol=1e-9)
        assert np.allclose(impulse, impact.impulse, atol=1e-9)


def test_passive_roll_onto_the_toe_conserves_energy():
    """Without torques the pinned biped conserves its mechanical energy (Pinocchio's kinetic
    and potential energy of the extended state) while its stance rocker rolls onto its toe and
    pivots about it: the contact point's velocity is continuous at the edge (no impact), and
    the pivot's contact acceleration (o'' φ̇², the drift that jumps there) is the one that
    keeps the edge point still."""
    from scipy.integrate import solve_ivp

    biped, _, dyn = rocker()
    k, toe = biped.stance_pitch_gradient, biped.sole_pitch_range[1]
    q = np.array([0.05, -0.2, 0.1, 0.25, 0.05])
    q[1] += (toe - 0.02 - float(k @ q)) / k[1]  # 0.02 rad before the toe
    dq = np.array([0.0, 1.5, 0.0, -1.0, 0.5])  # the stance shank pitching forward
    rhs = dyn.make_rhs(lambda x, theta, rate: np.zeros(4))
    sol = solve_ivp(rhs, (0.0, 0.06), np.r_[q, dq], method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success
    pitch = sol.y[:5].T @ k
    assert pitch[0] < toe < pitch[-1]  # it rolled onto the toe and pivots about it
    energy = [biped.energy(x[:5], x[5:]) for x in sol.y.T]
    assert np.ptp(energy) < 1e-7 * abs(energy[0]) + 1e-9
