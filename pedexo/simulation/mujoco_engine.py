"""The walk in MuJoCo: one-sided frictional, compliant foot contacts instead of a pinned foot.

An independent check of a gait and a controller on another physics engine, from the *same* URDF
(``simulate(..., engine="mujoco")``, ``pedexo simulate --engine mujoco``). Loaded on first use
(``pedexo._lazy``); it needs the ``mujoco`` package (``pip install pedexo[mujoco]``).

Model (:func:`build_spec`): MuJoCo's URDF importer reads the URDF (full double precision; the
links joined by fixed joints stay separate welded bodies, so that the feet keep their names),
and the result is edited into a planar robot: a root of three joints on ``base_link`` (slide x,
slide z, hinge about +y, in this order, like :func:`pedexo.dynamics.sagittal_model`); every
joint's range, damping, dry friction and the force clamp that the importer makes of ``<limit
effort=…>`` removed (the controller alone decides the torques; the actuator's friction and
reflected inertia enter when :class:`~pedexo.simulation.SimOptions` asks for them, as in the
rigid simulation); the URDF's foot contact spheres the only colliding geometry, ``condim=3``,
elliptic friction cone, μ the ground's; a ground plane one sphere radius below z = 0. A rocker
foot's URDF collision cylinder becomes its sole, a convex mesh of the arc from the heel to the
toe of the URDF's sole box (:func:`sole_arc_vertices`), so that the foot pivots about its heel
or toe beyond them as the rigid model's does; the ground plane is then at z = 0.

Contact (:class:`ContactParameters`): MuJoCo makes the penetration a critically damped response
with time constant τ (``solref``). τ = 3 ms by default: with the landing foot's effective mass
m = 1/G_zz (its Delassus matrix; 7.4, 9.2, 12.3 kg at ages 6, 8, 11), τ = √(m/k) is a sole
stiffness k ≈ 0.8–1.4 MN/m, the firm end of shoe heels in compression tests (the energy/force
ratios of 112 shoes: 0.6 J/kN for barefoot shoes, ≈ 0.8 MN/m secant at 1 kN, to 9–11 J/kN for
cushioned running shoes, ≈ 0.05–0.1 MN/m; Fuss, Scharl & Nagengast, Bioengineering 12(5):467,
2025, doi:10.3390/bioengineering12050467). Children's everyday shoes are thin and flexible rather
than cushioned (Walther et al., Foot Ankle Surg. 14:180, 2008). The rigid impact map a gait is
optimized with assumes a landing much shorter than the joints' closed-loop response (≈ 4 ms at
the paper's swing-knee gain); softer soles leave that regime (τ = 5–10 ms still walk, with
periods 0.6–7.5 % shorter). ``solimp`` d ≥ 0.99: MuJoCo lets a fraction 1 − d of the
unconstrained acceleration through every contact row, the tangential ones too; with d = 0.9–0.95
the stance foot creeps millimetres per step and the walk slows by 10–30 %.

Simulation (:func:`simulate_mujoco`): physics step 0.1 ms, the controller sampled at the control
rate (1 kHz by default) with zero-order hold. The stance leg is the foot with ground contact; a
touchdown of the swing foot in front of the stance foot is an impact: the landing foot becomes
the stance foot and the pinned coordinates are relabelled (the motors keep their held torques
until the next tick, as in the rigid simulation). Outcomes: ``completed``; ``fall`` (hip below
``fall_height`` × leg length, or |torso pitch| > ``fall_pitch``); ``stance_slip`` (the stance
foot slides on its friction cone's edge faster than 5 cm/s for longer than 10 ms);
``stance_liftoff`` (no foot on the ground for longer than 5 ms).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any, cast

import mujoco
import numpy as np

from ..conventions import LEGS, ROOT_JOINTS, leg_joints
from ..dynamics import BipedModel
from ..dynamics.rocker import sole_extent, sole_offset, sole_pitch_range
from ..errors import InvalidInputError
from ..fitting import actuator
from ..gait import Gait
from .controllers import Controller
from .mujoco_loop import TIMESTEP, run_ticks
from .options import DEFAULT_CONTROL_RATE, SimOptions
from .result import Simulation, build_simulation

__all__ = ["ContactParameters", "MujocoWalker", "build_spec", "simulate_mujoco"]

FOOT_LINKS = ("left_foot", "right_foot")
"""The URDF links that hold the contact spheres."""


@dataclass(frozen=True)
class ContactParameters:
    """The feet's ground contact in MuJoCo (see the module for the sources).

    Attributes:
        friction: μ of the ground [-].
        timeconst: τ of ``solref`` [s]; dampratio: its damping ratio [-].
        solimp: MuJoCo's impedance (d0, d_width, width, midpoint, power).
    """

    friction: float = 0.6
    timeconst: float = 0.003
    dampratio: float = 1.0
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)


_FOOT_GEOMS = (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER)


def _foot_radius(spec: Any, foot: str) -> tuple[float, bool]:
    """(radius [m], rocker?) of a foot's contact geom: the point foot's sphere, or the rocker
    foot's cylinder (axis y) centred on the foot frame."""
    for geom in spec.body(foot).geoms:
        if geom.type in _FOOT_GEOMS:
            return float(geom.size[0]), geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER
    raise InvalidInputError("urdf", foot, "a foot link with a contact sphere (a pedexo URDF)")


SOLE_ARC_POINTS = 481
"""Vertices along each side of a rocker's sole mesh in MuJoCo: the arc's chords then sag
R (1 − cos(Δ/2)) ≈ 0.1 µm between vertices (Δ the sole's pitch range / 480; 0.24 m arc). The
contact steps from vertex to vertex as the foot rolls, each step a small landing on MuJoCo's
stiff contact: with 61 vertices (7 µm) the 8-year-old's device walk was 4.2 % slower than the
rigid one and its stance force reached 1.89 body weights outside the landings; with 241,
3.0 % and 1.38; with 481, 2.7 % and 1.30 (the whole cylinder: 3.5 % and 1.33)."""


def sole_arc_vertices(radius: float, sole: tuple[float, float], width: float) -> np.ndarray:
    """(2 n, 3) vertices [m] in the foot frame (the arc's centre) of a rocker's sole: the arc of
    radius R from the heel to the toe (``sole`` (x_heel, x_toe) along the foot,
    :func:`~pedexo.dynamics.rocker.sole_extent`), on both sides (y = ±width/2). Their convex
    hull, MuJoCo's collision shape of a mesh, is the arc and its chord: the foot rolls on the
    arc and pivots about its heel or toe edge, as the rigid model's foot
    (:func:`~pedexo.dynamics.rocker.sole_offset`)."""
    heel, toe = sole_pitch_range(sole, radius)
    a = np.linspace(heel, toe, SOLE_ARC_POINTS)
    side = [
        np.column_stack([radius * np.sin(a), np.full_like(a, y), -radius * np.cos(a)])
        for y in (-0.5 * width, 0.5 * width)
    ]
    return np.vstack(side)


def _add_sole_mesh(spec: Any, name: str, radius: float, sole, width: float) -> str:
    mesh = spec.add_mesh()
    mesh.name = name
    mesh.uservert = sole_arc_vertices(radius, sole, width).ravel().tolist()
    return name


def _sub(element: ET.Element, tag: str) -> ET.Element:
    """``element.find(tag)``, typed as present (pedexo's URDF has it)."""
    return cast(ET.Element, element.find(tag))


def _attr(element: ET.Element, key: str) -> str:
    """``element.get(key)``, typed as present (pedexo's URDF has it)."""
    return cast(str, element.get(key))


def _fold_feet_into_shanks(robot: ET.Element) -> None:
    """Move each foot link's token inertial (1e-4 kg, there so that URDF consumers do not give
    an empty link 1 kg) into its shank, exactly (mass, centre of mass, parallel axes).

    MuJoCo scales a contact's regularization by the inverse weight of the body that holds the
    geom, so a token mass on the foot body would set the sole's softness; with the foot body
    massless the contact behaves as tuned, and the dynamics stay the URDF's.
    """
    links = {link.get("name"): link for link in robot.findall("link")}
    for joint in robot.findall("joint"):
        child = _sub(joint, "child").get("link")
        if child not in FOOT_LINKS or joint.get("type") != "fixed":
            continue
        foot, shank = links[child], links[_sub(joint, "parent").get("link")]
        offset = np.array([float(v) for v in _attr(_sub(joint, "origin"), "xyz").split()])
        parts = [_inertial(shank), _inertial(foot)]
        parts[1] = (parts[1][0], parts[1][1] + offset, parts[1][2])
        mass = parts[0][0] + parts[1][0]
        com = (parts[0][0] * parts[0][1] + parts[1][0] * parts[1][1]) / mass
        inertia = np.zeros((3, 3))
        for m, c, i in parts:
            r = c - com
            inertia += i + m * (r @ r * np.eye(3) - np.outer(r, r))
        for link in (shank, foot):
            for inertial in link.findall("inertial"):
                link.remove(inertial)
        element = ET.SubElement(shank, "inertial")
        ET.SubElement(element, "origin", xyz=" ".join(repr(float(v)) for v in com), rpy="0 0 0")
        ET.SubElement(element, "mass", value=repr(float(mass)))
        names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        values = (inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2])
        ET.SubElement(
            element,
            "inertia",
            {n: repr(float(v)) for n, v in zip(names, (*values, inertia[2, 2]))},
        )


def _inertial(link: ET.Element) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass [kg], centre of mass (3,) [m], inertia about it (3 × 3) [kg·m²]) of a URDF link."""
    inertial = link.find("inertial")
    if inertial is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    origin = inertial.find("origin")
    if origin is not None and any(float(v) for v in origin.get("rpy", "0 0 0").split()):
        raise InvalidInputError("urdf", link.get("name"), "inertials without rotation (pedexo's)")
    com = np.array(
        [float(v) for v in (_attr(origin, "xyz") if origin is not None else "0 0 0").split()]
    )
    a = {k: float(v) for k, v in _sub(inertial, "inertia").attrib.items()}
    inertia = np.array(
        [
            [a["ixx"], a["ixy"], a["ixz"]],
            [a["ixy"], a["iyy"], a["iyz"]],
            [a["ixz"], a["iyz"], a["izz"]],
        ]
    )
    return float(_attr(_sub(inertial, "mass"), "value")), com, inertia


def build_spec(urdf: str, contact: ContactParameters, *, armature: float = 0.0) -> Any:
    """The ``mujoco.MjSpec`` of the planar biped on a ground plane, from the pedexo URDF text
    (see the module); ``armature`` [kg·m²] on the actuated joints (the reflected inertia)."""
    robot = ET.fromstring(urdf.encode() if urdf.lstrip().startswith("<?xml") else urdf)
    for old in robot.findall("mujoco"):
        robot.remove(old)
    _fold_feet_into_shanks(robot)
    ET.SubElement(
        ET.SubElement(robot, "mujoco"),
        "compiler",
        discardvisual="true",
        fusestatic="false",
        balanceinertia="false",
        inertiafromgeom="false",
    )
    spec = mujoco.MjSpec.from_string(ET.tostring(robot, encoding="unicode"))
    opt = spec.option
    opt.timestep = TIMESTEP
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.gravity = [0.0, 0.0, -9.81]
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.iterations = 100
    opt.tolerance = 1e-12
    opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    actuated = set(leg_joints(LEGS[0]))
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        for attr in ("damping", "frictionloss", "stiffness"):  # scalars or arrays by version
            value = getattr(joint, attr)
            setattr(joint, attr, np.zeros_like(value) if np.ndim(value) else 0.0)
        joint.armature = float(armature) if joint.name in actuated else 0.0
    base = spec.worldbody.first_body()
    for name, kind, axis in zip(
        ROOT_JOINTS,
        (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE),
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
    ):
        base.add_joint(name=name, type=kind, axis=axis, limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 0, 0
    solref = [float(contact.timeconst), float(contact.dampratio)]
    solimp = [float(v) for v in contact.solimp]
    friction = [float(contact.friction), 0.0, 0.0]
    radius, rocker = _foot_radius(spec, "left_foot")
    sole = sole_extent(urdf) if rocker else None
    for leg in LEGS:
        body = spec.body(f"{leg}_foot")
        for geom in body.geoms:
            if geom.type not in _FOOT_GEOMS:
                continue
            if sole is not None:  # the arc between heel and toe, not the URDF's whole circle
                width = 2.0 * float(geom.size[1])
                spec.delete(geom)
                geom = body.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_MESH,
                    meshname=_add_sole_mesh(spec, f"{leg}_sole_arc", radius, sole, width),
                )
            geom.name = f"{leg}_foot_sphere"
            geom.contype, geom.conaffinity, geom.condim = 1, 0, 3
            geom.friction, geom.solref, geom.solimp = friction, solref, solimp
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        # the point foot's frame is its sphere's centre (ground one radius below); the rocker
        # foot's frame is its arc's centre, which the pinned model keeps at z = R: ground at 0
        pos=[0.0, 0.0, 0.0 if rocker else -radius],
        contype=1,
        conaffinity=1,
        condim=3,
        friction=friction,
        solref=solref,
        solimp=solimp,
    )
    return spec


class MujocoWalker:
    """The biped of a URDF in MuJoCo, with the maps to and from pinned coordinates.

    Attributes:
        m, d: MuJoCo's model and data; model: the pedexo :class:`~pedexo.BipedModel`.
    """

    def __init__(self, model: BipedModel, contact: ContactParameters, *, armature: float = 0.0):
        if model.urdf is None:
            raise InvalidInputError("model", "no URDF", "a BipedModel built from a pedexo URDF")
        self.model = model
        self.contact = contact
        self.spec = build_spec(model.urdf, contact, armature=armature)
        self.m = self.spec.compile()
        self.d = mujoco.MjData(self.m)
        m = self.m

        def joint(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

        self.order: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for stance in LEGS:
            ids = [joint(n) for n in (*ROOT_JOINTS, *leg_joints(stance))]
            self.order[stance] = (m.jnt_qposadr[ids].copy(), m.jnt_dofadr[ids].copy())
        self.foot_geom = {
            leg: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot_sphere")
            for leg in LEGS
        }
        self.foot_body = {
            leg: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_foot") for leg in LEGS
        }
        self.rocker_radius = (
            0.0
            if m.geom_type[self.foot_geom["left"]] == mujoco.mjtGeom.mjGEOM_SPHERE
            else float(model.foot_radius)
        )
        self._sole_range = model.sole_pitch_range
        self._geom_leg = {g: leg for leg, g in self.foot_geom.items()}
        self._jac = np.zeros((3, m.nv))

    def set_pinned_state(self, q: np.ndarray, dq: np.ndarray, stance: str) -> None:
        """The robot in the pinned state (q, dq) with the ``stance`` foot at the origin."""
        qe, dqe = self.model.extended_state(np.asarray(q, float), np.asarray(dq, float))
        qi, vi = self.order[stance]
        mujoco.mj_resetData(self.m, self.d)
        self.d.qpos[qi] = qe
        self.d.qvel[vi] = dqe
        mujoco.mj_forward(self.m, self.d)

    def pinned_state(self, stance: str) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq) (5,) each: the pinned coordinates with ``stance`` as the stance leg."""
        qi, vi = self.order[stance]
        return self.d.qpos[qi[2:]].copy(), self.d.qvel[vi[2:]].copy()

    def foot_position(self, leg: str) -> np.ndarray:
        """(x, z) of the foot frame [m]."""
        return self.d.xpos[self.foot_body[leg]][[0, 2]]

    def foot_offset(self, leg: str) -> tuple[float, float]:
        """o(φ) (x, z) [m] of a foot (:func:`~pedexo.dynamics.rocker.sole_offset`): its frame
        over its ground origin; (0, 0) for point feet."""
        return sole_offset(self.foot_pitch(leg), self.rocker_radius, self._sole_range)[0]

    def hip_height(self, stance: str) -> float:
        """Height [m] of the hip joint centre above the ``stance`` foot's ground contact, as
        the rigid model's (:attr:`pedexo.dynamics.PinnedDynamics.hip_height`): above the
        point foot, or above the lowest point of the rocker's sole (its arc's, or the heel's
        or toe's edge when it pivots)."""
        qi = self.order[stance][0]
        foot_z = float(self.d.xpos[self.foot_body[stance], 2]) - self.foot_offset(stance)[1]
        return float(self.d.qpos[qi[1]]) - foot_z

    def foot_pitch(self, leg: str) -> float:
        """Absolute pitch φ of the foot (its shank) about +y [rad]."""
        R = self.d.xmat[self.foot_body[leg]]
        return math.atan2(R[2], R[0])

    def step_length(self, stance: str, swing: str) -> float:
        """E_h at a touchdown [m]: the swing foot's origin ahead of the stance foot's, as in the
        rigid model (:meth:`pedexo.BipedModel.swing_foot`). A rocker foot's origin is the arc
        point under the foot frame when the shank is upright, so it adds o_x(φ_st) − o_x(φ_sw)
        (R (φ_st − φ_sw) on the soles) to the distance between the two foot frames, and the
        step lengths add up to the walked distance."""
        gap = float(self.foot_position(swing)[0] - self.foot_position(stance)[0])
        if not self.rocker_radius:
            return gap
        return gap + self.foot_offset(stance)[0] - self.foot_offset(swing)[0]

    def contacts(self) -> tuple[dict[str, np.ndarray], dict[str, bool]]:
        """(ground force on each foot in world axes (x, z) [N], which feet touch the ground):
        the feet bodies' external forces of ``mj_rnePostConstraint`` (``cfrc_ext``: only the
        foot's contact geom sits on a foot body), and a pass over the active contacts for
        their penetration."""
        d = self.d
        if d.ncon == 0:
            return {leg: np.zeros(2) for leg in LEGS}, {leg: False for leg in LEGS}
        mujoco.mj_rnePostConstraint(self.m, d)
        ext = d.cfrc_ext  # per body (torque, force), world axes: the force on the body
        forces = {leg: ext[body, 3:6:2].copy() for leg, body in self.foot_body.items()}
        touching = {leg: False for leg in LEGS}
        con = d.contact
        for (g1, g2), dist in zip(con.geom.tolist(), con.dist.tolist()):
            if dist < 0:
                for g in (g1, g2):
                    leg = self._geom_leg.get(g)
                    if leg is not None:
                        touching[leg] = True
        return forces, touching

    def foot_forces(self) -> dict[str, np.ndarray]:
        """Ground force on each foot in world axes (x, z) [N]."""
        return self.contacts()[0]

    def touching(self) -> dict[str, bool]:
        """Which feet touch the ground."""
        return self.contacts()[1]

    def foot_speed(self, leg: str) -> float:
        """Horizontal speed [m/s] of the foot's material contact point: the point foot, or the
        rocker's arc point at its bottom on the sole, its heel or toe edge beyond."""
        body = self.foot_body[leg]
        point = self.d.xpos[body].copy()
        if self.rocker_radius:
            phi = self.foot_pitch(leg)
            d = phi - min(max(phi, self._sole_range[0]), self._sole_range[1])
            point[0] -= self.rocker_radius * math.sin(d)
            point[2] -= self.rocker_radius * math.cos(d)
        mujoco.mj_jac(self.m, self.d, self._jac, None, point, body)
        return float(self._jac[0] @ self.d.qvel)

    def dynamics_terms(
        self, q: np.ndarray, dq: np.ndarray, stance: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's (M_e (7 × 7), bias C_e q̇_e + G_e (7,)) at the pinned state, in the
        extended order (x, z, pitch, stance hip, stance knee, swing hip, swing knee)."""
        self.set_pinned_state(q, dq, stance)
        _, vi = self.order[stance]
        M = np.zeros((self.m.nv, self.m.nv))
        mujoco.mj_fullM(self.m, self.d, M)
        return M[np.ix_(vi, vi)], self.d.qfrc_bias[vi].copy()


def simulate_mujoco(
    model: BipedModel,
    gait: Gait,
    controller: Controller,
    options: SimOptions,
    x0: np.ndarray,
    contact: ContactParameters | None = None,
) -> Simulation:
    """Walk from the pinned state x0 (10,) in MuJoCo under ``options`` (validated); the result
    is a :class:`~pedexo.simulation.Simulation` like the rigid engine's.

    Samples are the control ticks (and the touchdowns); the stance force is MuJoCo's on the
    stance foot, averaged over the physics steps until the next sample (what a force plate
    sampled at the control rate reads; the instantaneous force of a stiff sole chatters). A
    compliant landing has no instantaneous impulse: ``impact_impulses`` is the
    landing foot's force integrated over the step's first 20 ms, ``impact_flags`` say whether
    it pushed (normal), stayed in the cone (friction) and the trailing foot left the ground
    within those 20 ms (and stayed off for 5 ms: a stiff sole's contact flickers); the free
    foot acceleration is not defined (NaN).
    ``stats["trailing_contact_times"]`` [s]: how long the trailing foot stayed on the ground
    from the start and after each touchdown until it left for at least 5 ms (the double
    support; a stiff sole's contact flickers; None if it never left before the next
    touchdown).
    """
    o = options
    if o.push is not None:
        raise InvalidInputError("push", o.push, "none with engine='mujoco' (not supported)")
    act = actuator()
    if contact is None:
        contact = ContactParameters(friction=o.ground_friction, timeconst=o.contact_time_constant)
    walker = MujocoWalker(
        model, contact, armature=act.reflected_inertia if o.reflected_inertia else 0.0
    )
    rate = o.control_rate if o.control_rate is not None else DEFAULT_CONTROL_RATE
    substeps = max(1, round(1.0 / (rate * TIMESTEP)))
    period = substeps * TIMESTEP
    stance = model.stance_leg
    walker.set_pinned_state(x0[:5], x0[5:], stance)
    leg_length = float(model.extended(np.zeros(5))[1])  # hip height with straight legs
    record = run_ticks(walker, controller, o, stance, substeps, period, leg_length, act.peak_torque)
    sim = build_simulation(record, model, gait, controller, o)
    sim.inputs["engine"] = {
        "name": "mujoco",
        "version": mujoco.__version__,
        "timestep": TIMESTEP,
        "control_period": period,
        "friction": contact.friction,
        "solref": [contact.timeconst, contact.dampratio],
        "solimp": list(contact.solimp),
        "cone": "elliptic",
        "condim": 3,
    }
    return sim
