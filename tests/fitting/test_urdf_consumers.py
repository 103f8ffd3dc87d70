"""The URDF as other programs read it: Pinocchio, yourdfpy, urdf_parser_py, MuJoCo, pybullet.

Every consumer must find the same links with the same masses and inertias (the feet included:
an empty link gets a default 1 kg in pybullet), MuJoCo the collision shapes and the named feet,
and pedexo's planar Pinocchio model the dynamics of the URDF before the base_link, the foot
bodies and the collision shapes were added (to 1e-12).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import pedexo
from pedexo.errors import InvalidInputError
from pedexo.fitting.config import child_config, exoskeleton_config, urdf_dir

EXO_MASS = 0.775 + 2 * (1.244 + 0.138)
JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")

CHILDREN = {
    "age8": (pedexo.Child.from_age(8), True),
    "age8_no_exo": (pedexo.Child.from_age(8), False),
    "measured": (
        pedexo.Child(height=1.40, mass=35.0, age=9, thigh_length=0.35, shank_length=0.40),
        True,
    ),
}
# (name, child key, build_urdf keywords): the default file and every optional part.
VARIANTS = [
    ("age8", "age8", {}),
    ("age8_no_exo", "age8_no_exo", {}),
    ("measured", "measured", {}),
    ("fixed_ros", "age8", {"base": "fixed", "transmissions": True, "ros2_control": True}),
]


@pytest.fixture(scope="module", params=VARIANTS, ids=[v[0] for v in VARIANTS])
def variant(request):
    """(child, exo, URDF text, the links' inertials as written in the URDF)."""
    _, key, kwargs = request.param
    child, exo = CHILDREN[key]
    urdf = pedexo.build_urdf(child, exo=exo, **kwargs)
    return child, exo, urdf, _inertials(urdf)


def _inertials(urdf: str) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Link name → (mass, CoM in the link frame, 3 × 3 inertia about the CoM), from the XML."""
    out = {}
    for link in ET.fromstring(urdf).iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        assert inertial.find("origin").get("rpy") == "0 0 0"
        com = np.array([float(v) for v in inertial.find("origin").get("xyz").split()])
        i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        tensor = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        out[link.get("name")] = (float(inertial.find("mass").get("value")), com, tensor)
    return out


def _total(child, exo) -> float:
    return child.mass + (EXO_MASS if exo else 0.0)


def _close(actual, expected, rtol=1e-12, atol=1e-15) -> None:
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=atol)


# -- the URDF itself -------------------------------------------------------------------------


def test_every_link_is_a_physical_body_and_the_feet_are_tiny(variant):
    child, exo, urdf, inertials = variant
    root = ET.fromstring(urdf)
    links = {link.get("name") for link in root.iter("link")}
    assert set(inertials) == links - {"world"}  # world: the fixed base's empty ROS root
    assert sum(m for m, _, _ in inertials.values()) == pytest.approx(_total(child, exo), 1e-12)
    assert inertials["base_link"][0] == 0.0 and not inertials["base_link"][2].any()
    foot = child_config()["foot"]
    for side in ("left", "right"):
        mass, com, tensor = inertials[f"{side}_foot"]
        assert mass == foot["mass"] and not com.any()
        _close(tensor, np.eye(3) * 0.4 * mass * foot["contact_radius"] ** 2, atol=0)
        named = [c for c in root.iter("collision") if c.get("name") == f"{side}_foot_contact"]
        assert len(named) == 1 and named[0].find("origin").get("xyz") == "0 0 0"
        assert float(named[0].find("geometry/sphere").get("radius")) == foot["contact_radius"]
        # The foot's mass is taken out of the shank: shank + foot is Winter's shank.
        shank_mass, shank_com, shank_i = inertials[f"{side}_shank"]
        tip = np.array([0.0, 0.0, -child.shank_length])
        merged = shank_mass + mass
        com_merged = (shank_mass * shank_com + mass * tip) / merged
        iyy = shank_i[1, 1] + tensor[1, 1]
        iyy += (
            shank_mass * (shank_com[2] - com_merged[2]) ** 2 + mass * (tip[2] - com_merged[2]) ** 2
        )
        part = child.shank
        assert (merged, -com_merged[2], iyy) == pytest.approx(
            (part.mass, part.com, part.inertia), rel=1e-12
        )
    for name, (mass, _, tensor) in inertials.items():
        if mass == 0:
            continue
        eig = np.linalg.eigvalsh(tensor)
        assert eig.min() > 0, name
        assert eig.max() <= eig.sum() - eig.max() + 1e-15, f"{name}: triangle inequality"
    for name in links - {"world", "base_link"} - {f"{s}_foot" for s in ("left", "right")}:
        link = next(k for k in root.iter("link") if k.get("name") == name)
        assert link.find("collision") is not None, f"{name} has no collision shape"


def test_out_of_plane_inertias_follow_de_leva_and_the_box_sections(variant):
    child, exo, _, inertials = variant
    gyration = child_config()["de_leva_gyration"]
    for name, segment in (("hat", "hat"), ("left_thigh", "thigh"), ("right_thigh", "thigh")):
        k = np.mean([lo**2 / ((s**2 + t**2) / 2) for s, t, lo in gyration[segment].values()])
        _, _, tensor = inertials[name]
        assert tensor[0, 0] == tensor[1, 1]
        assert tensor[2, 2] == pytest.approx(k * tensor[1, 1], rel=1e-12)
    # iyy is the paper's sagittal inertia (Winter's; the shank + foot merged: see the dynamics).
    assert inertials["left_thigh"][2][1, 1] == pytest.approx(child.thigh.inertia, rel=1e-12)
    assert inertials["hat"][2][1, 1] == pytest.approx(child.hat.inertia, rel=1e-12)
    if not exo:
        return
    cfg = exoskeleton_config()
    for link, part in (("exo_hip_cradle", "hip_cradle"), ("left_exo_shank", "shank")):
        m, iyy, (a, b) = cfg[part]["mass"], cfg[part]["inertia"], cfg[part]["section"]
        _close(
            np.diag(inertials[link][2]),
            [iyy + m * (b * b - a * a) / 12, iyy, m * (a * a + b * b) / 12],
        )


def test_no_machine_path_and_a_provenance_comment(variant):
    child, _, urdf, _ = variant
    assert str(urdf_dir()) not in urdf
    assert os.path.expanduser("~") not in urdf
    assert "autogenerated by xacro" not in urdf
    first = re.search(r"<!--(.*?)-->", urdf, re.S).group(1)
    assert f"pedexo {pedexo.__version__}" in first
    assert "xacro pedexo.urdf.xacro " in first and "base:=" in first
    for name, value in pedexo.xacro_args(child).items():
        if name not in ("exo", "base", "transmissions", "ros2_control"):
            assert f"{name}:={value}" in first


def test_base_argument():
    root = ET.fromstring(pedexo.build_urdf(pedexo.Child.from_age(8), base="fixed"))
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["world_joint"].get("type") == "fixed"
    assert joints["world_joint"].find("parent").get("link") == "world"
    assert joints["world_joint"].find("child").get("link") == "base_link"
    assert joints["hat_joint"].find("parent").get("link") == "base_link"
    floating = ET.fromstring(pedexo.build_urdf(pedexo.Child.from_age(8)))
    children = {j.find("child").get("link") for j in floating.iter("joint")}
    roots = {k.get("name") for k in floating.iter("link")} - children
    assert roots == {"base_link"}
    with pytest.raises(InvalidInputError):
        pedexo.build_urdf(pedexo.Child.from_age(8), base="hanging")
    with pytest.raises(InvalidInputError):
        pedexo.build_urdf(pedexo.Child.from_age(8), transmissions="yes")


def test_xacro_rejects_a_bad_base():
    import xacro

    from pedexo.fitting.config import xacro_entry_file
    from pedexo.fitting.urdf import _XACRO_LOCK

    with _XACRO_LOCK, pytest.raises(xacro.XacroException, match="base:=hanging"):
        xacro.process_file(str(xacro_entry_file()), mappings={"base": "hanging"})


def test_transmissions_and_ros2_control():
    act = exoskeleton_config()["actuator"]
    child = pedexo.Child.from_age(8)
    plain = ET.fromstring(pedexo.build_urdf(child))
    assert plain.find("transmission") is None and plain.find("ros2_control") is None
    root = ET.fromstring(pedexo.build_urdf(child, transmissions=True, ros2_control=True))
    drake = "{http://drake.mit.edu}"
    transmissions = root.findall("transmission")
    assert [t.find("joint").get("name") for t in transmissions] == list(JOINTS)
    for t in transmissions:
        actuator = t.find("actuator")
        assert float(actuator.find("mechanicalReduction").text) == act["gear_ratio"]
        ratio = float(actuator.find(f"{drake}gear_ratio").get("value"))
        rotor = float(actuator.find(f"{drake}rotor_inertia").get("value"))
        assert rotor * ratio**2 == pytest.approx(act["reflected_inertia"], rel=1e-12)
    (system,) = root.findall("ros2_control")
    assert system.find("hardware/plugin").text == "mock_components/GenericSystem"
    assert [j.get("name") for j in system.findall("joint")] == list(JOINTS)
    for joint in system.findall("joint"):
        (command,) = joint.findall("command_interface")
        assert command.get("name") == "effort"
        limits = {p.get("name"): float(p.text) for p in command.findall("param")}
        assert limits == {"min": -act["peak_torque"], "max": act["peak_torque"]}
        params = {p.get("name"): float(p.text) for p in joint.findall("param")}
        assert params["velocity_limit"] == pytest.approx(1176 * np.pi / 180, rel=1e-5)
        for name in ("reflected_inertia", "viscous_friction", "coulomb_friction"):
            assert params[name] == act[name]
        states = [s.get("name") for s in joint.findall("state_interface")]
        assert states == ["position", "velocity", "effort"]
    ratios = [float(t.find("joint/mechanical_reduction").text) for t in system.iter("transmission")]
    assert ratios == [act["gear_ratio"]] * 4


# -- Pinocchio: the planar model's dynamics are those of the URDF before this change -------


@pytest.mark.parametrize("base", ["floating", "fixed"])
@pytest.mark.parametrize("key", list(CHILDREN))
def test_planar_dynamics_unchanged(key, base):
    """M, nonLinearEffects and the feet's placements against the URDF of pedexo 3f13928."""
    import pinocchio as pin

    from pedexo.dynamics.sagittal import sagittal_model

    child, exo = CHILDREN[key]
    model = sagittal_model(pedexo.build_urdf(child, exo=exo, base=base))
    data = model.createData()
    golden = np.array(_GOLDEN[key].split(), dtype=float).reshape(len(STATES), 80)
    for (q, v), numbers in zip(STATES, golden):
        q, v = np.array(q), np.array(v)
        M, nle, feet = numbers[:49].reshape(7, 7), numbers[49:56], numbers[56:].reshape(2, 3, 4)
        _close(pin.crba(model, data, q), M, atol=1e-12)
        _close(pin.nonLinearEffects(model, data, q, v), nle, atol=1e-12)
        pin.framesForwardKinematics(model, data, q)
        for name, placement in zip(("left_foot", "right_foot"), feet):
            frame = data.oMf[model.getFrameId(name)]
            _close(np.hstack([frame.rotation, frame.translation[:, None]]), placement, atol=1e-12)


def test_pinocchio_reads_every_link(variant):
    import pinocchio as pin

    child, exo, urdf, inertials = variant
    model = pin.buildModelFromXML(urdf)
    assert sum(i.mass for i in model.inertias) == pytest.approx(_total(child, exo), rel=1e-12)
    for name in inertials:
        assert model.existBodyName(name), name
    masses = {f.name: f.inertia.mass for f in model.frames if f.type == pin.FrameType.FIXED_JOINT}
    assert masses["left_foot_joint"] == inertials["left_foot"][0]


# -- the other consumers ---------------------------------------------------------------------


def test_yourdfpy(variant):
    import yourdfpy

    child, exo, urdf, inertials = variant
    robot = yourdfpy.URDF.load(io.StringIO(urdf), load_meshes=False)
    total = sum(link.inertial.mass for link in robot.robot.links if link.inertial is not None)
    assert total == pytest.approx(_total(child, exo), rel=1e-12)
    assert robot.validate()
    assert set(JOINTS) == set(robot.actuated_joint_names)
    links = {link.name: link for link in robot.robot.links}
    for name, (mass, com, tensor) in inertials.items():
        inertial = links[name].inertial
        assert inertial.mass == mass
        _close(inertial.origin[:3, 3], com)
        _close(inertial.inertia, tensor)
    assert len(links["left_foot"].collisions) == 1
    assert sum(len(link.collisions) for link in links.values()) == urdf.count("<collision")


def test_urdf_parser_py(variant):
    urdf_parser = pytest.importorskip("urdf_parser_py.urdf")

    child, exo, urdf, inertials = variant
    with contextlib.redirect_stderr(io.StringIO()):  # "Unknown tag" for <mujoco>, <ros2_control>
        robot = urdf_parser.URDF.from_xml_string(urdf.encode())
    assert robot.get_root() == ("world" if "world_joint" in urdf else "base_link")
    links = {link.name: link for link in robot.links}
    for name, (mass, com, tensor) in inertials.items():
        inertial = links[name].inertial
        assert inertial.mass == mass
        _close(inertial.origin.xyz, com)
        i = inertial.inertia
        _close([i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz], [*np.diag(tensor), 0, 0, 0])
    total = sum(link.inertial.mass for link in robot.links if link.inertial is not None)
    assert total == pytest.approx(_total(child, exo), rel=1e-12)


def test_mujoco(variant):
    mujoco = pytest.importorskip("mujoco")

    child, exo, urdf, inertials = variant
    model = mujoco.MjModel.from_xml_string(urdf)
    bodies = {model.body(i).name: i for i in range(model.nbody)}
    assert set(inertials) <= set(bodies)  # fixed links kept as bodies, the feet by name
    assert model.body_mass.sum() == pytest.approx(_total(child, exo), rel=1e-12)
    for name, (mass, com, tensor) in inertials.items():
        b = bodies[name]
        assert model.body_mass[b] == pytest.approx(mass, rel=1e-12, abs=1e-18), name
        _close(model.body_ipos[b], com)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, model.body_iquat[b])
        rotation = rotation.reshape(3, 3)
        _close(rotation @ np.diag(model.body_inertia[b]) @ rotation.T, tensor, atol=1e-18)
    assert model.ngeom == urdf.count("<collision")  # collision shapes only, visuals discarded
    assert model.nu == 0 and model.njnt == 4
    shank = child.shank_length
    for side in ("left", "right"):
        geom = model.geom(f"{side}_foot_contact")
        assert geom.bodyid[0] == bodies[f"{side}_foot"]
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert geom.size[0] == child_config()["foot"]["contact_radius"]
        _close(model.body_pos[bodies[f"{side}_foot"]], [0, 0, -shank])
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0  # no shapes overlap in the standing pose


def test_mujoco_ground_touches_only_the_foot_spheres():
    """A ground just below the feet of the standing model touches the two contact spheres."""
    mujoco = pytest.importorskip("mujoco")

    child = pedexo.Child.from_age(8)
    spec = mujoco.MjSpec.from_string(pedexo.build_urdf(child))
    radius = child_config()["foot"]["contact_radius"]
    sole = -(child.thigh_length + child.shank_length) - radius
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], pos=[0, 0, sole + 1e-4]
    )
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    touching = sorted(
        model.geom(int(c.geom[i])).name for c in data.contact[: data.ncon] for i in (0, 1)
    )
    assert touching == ["", "", "left_foot_contact", "right_foot_contact"]


def test_pybullet(variant, tmp_path):
    pybullet = pytest.importorskip("pybullet")

    child, exo, urdf, inertials = variant
    path = tmp_path / "pedexo.urdf"
    path.write_text(urdf)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(
            str(path), flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
        )
        names = {-1: pybullet.getBodyInfo(body, physicsClientId=client)[0].decode()}
        for j in range(pybullet.getNumJoints(body, physicsClientId=client)):
            names[j] = pybullet.getJointInfo(body, j, physicsClientId=client)[12].decode()
        total, shapes = 0.0, 0
        for index, name in names.items():
            info = pybullet.getDynamicsInfo(body, index, physicsClientId=client)
            total += info[0]
            shapes += len(pybullet.getCollisionShapeData(body, index, physicsClientId=client))
            if name.endswith("_foot"):
                (sphere,) = pybullet.getCollisionShapeData(body, index, physicsClientId=client)
                assert sphere[2] == pybullet.GEOM_SPHERE
                assert sphere[3][0] == child_config()["foot"]["contact_radius"]
            if name in inertials:
                mass, com, tensor = inertials[name]
                assert info[0] == mass, name
                _close(info[2], np.diag(tensor))
                _close(info[3], com)
            else:
                assert name == "world" and info[0] == 0.0
        assert set(inertials) <= set(names.values())
        assert total == pytest.approx(_total(child, exo), rel=1e-12)
        assert shapes == urdf.count("<collision")
    finally:
        pybullet.disconnect(client)


# -- reference values ------------------------------------------------------------------------

# States (q, v) of the planar model: x, z, pitch, left hip, left knee, right hip, right knee.
STATES = [
    ([0.1, 0.7, 0.2, -0.3, 0.4, 0.25, 0.9], [0.3, -0.2, 0.5, -1.1, 0.8, 1.3, -0.6]),
    ([-0.05, 0.68, -0.15, 0.45, 0.05, -0.6, 1.4], [-0.4, 0.1, -0.7, 2.0, -1.5, -0.9, 2.2]),
]
# sagittal_model(build_urdf(child, exo=exo)) at pedexo commit 3f13928 (the URDF before
# base_link, the foot bodies and the collision shapes): for each state of STATES, M (7 × 7, row
# by row), nonLinearEffects (7), and the world placements [R | p] (3 × 4, row by row) of
# left_foot and right_foot; 80 numbers per state.
_GOLDEN = {
    "age8": """
    35.138999999999996 0 5.1948069297220281 -1.7502061627501617
    -0.43530075888727582 -1.2897383258767443 -0.099790783852761147 0
    35.138999999999996 -0.64714279111483852 0.0027237016864432584 0.13465430420641281
    1.0194002596173215 0.44459007162464032 5.1948069297220281 -0.64714279111483852
    6.7615303297633007 0.78616067266530676 0.28557188432029113 0.69784093691017268
    0.24141201644272414 -1.7502061627501617 0.0027237016864432584 0.78616067266530676
    0.78616067266530676 0.28557188432029113 0 0
    -0.43530075888727582 0.13465430420641281 0.28557188432029113 0.28557188432029113
    0.14974355745818857 0 0 -1.2897383258767443
    1.0194002596173215 0.69784093691017268 0 0
    0.69784093691017268 0.24141201644272414 -0.099790783852761147 0.44459007162464032
    0.24141201644272414 0 0 0.24141201644272414
    0.14974355745818857 2.04316917939218 347.14480888606448 -6.1221638748902487
    0.045096248107159842 1.3416325506484545 10.208246718229095 4.7357029111274267
    0.95533648912560598 0 0.2955202066613396 0.021051661125768256
    0 1 0 0.11360599999999998
    -0.2955202066613396 0 0.95533648912560598 0.018302018820139598
    0.21900668709304155 0 0.97572335782665909 -0.40811962865879875
    0 1 0 -0.11360599999999998
    -0.97572335782665909 0 0.21900668709304155 0.32612206496884416
    35.138999999999996 0 5.2877083074823608 -1.6905111108606579
    -0.42802683602583541 -1.329669270597841 -0.36273698910364477 0
    35.138999999999996 1.1773522754766452 0.5467741424700685 0.15624199170153963
    -0.62503643560054334 0.27575425484509503 5.2877083074823608 1.1773522754766452
    6.651236903875378 0.80907425414989509 0.29702867506258535 0.56463392953766156
    0.17480851275646855 -1.6905111108606579 0.5467741424700685 0.80907425414989509
    0.80907425414989509 0.29702867506258535 0 0
    -0.42802683602583541 0.15624199170153963 0.29702867506258535 0.29702867506258535
    0.14974355745818857 0 0 -1.329669270597841
    -0.62503643560054334 0.56463392953766156 0 0
    0.56463392953766156 0.17480851275646855 -0.36273698910364477 0.27575425484509503
    0.17480851275646855 0 0 0.17480851275646855
    0.14974355745818857 -0.92525248271223148 345.39937599703325 11.881699112153246
    5.3760154958216813 1.5451899127385396 -5.8118953017042827 3.0771779021825849
    0.93937271284737889 0 0.3428978074554514 -0.27473951832477483
    0 1 0 0.11360599999999998
    -0.3428978074554514 0 0.93937271284737889 0.017150386180597943
    0.79608379854905598 0 0.60518640573603943 -0.057234627475780814
    0 1 0 -0.11360599999999998
    -0.60518640573603943 0 0.79608379854905598 0.14347894713659098
    """,
    "age8_no_exo": """
    31.600000000000001 0 5.6227516503366646 -1.4815056190734399
    -0.42013956880485237 -1.0568176439496135 -0.096315147728594591 0
    31.600000000000001 -0.73777826329285312 0.023472583910368827 0.12996439852669728
    0.89308093827286295 0.42910534193593119 5.6227516503366646 -0.73777826329285312
    6.5996195009156509 0.70831319156345174 0.27871603833592862 0.62306956416437909
    0.23609422463639224 -1.4815056190734399 0.023472583910368827 0.70831319156345174
    0.70831319156345174 0.27871603833592862 0 0
    -0.42013956880485237 0.12996439852669728 0.27871603833592862 0.27871603833592862
    0.14761850745818852 0 0 -1.0568176439496135
    0.89308093827286295 0.62306956416437909 0 0
    0.62306956416437909 0.23609422463639224 -0.096315147728594591 0.42910534193593119
    0.23609422463639224 0 0 0.23609422463639224
    0.14761850745818852 1.6744712008295721 311.60535053299424 -7.0191799521470042
    0.24800273521621452 1.2949045224843336 8.9618121281571756 4.57076202705219
    0.95533648912560598 0 0.2955202066613396 0.021051661125768256
    0 1 0 0.11360599999999998
    -0.2955202066613396 0 0.95533648912560598 0.018302018820139598
    0.21900668709304155 0 0.97572335782665909 -0.40811962865879875
    0 1 0 -0.11360599999999998
    -0.97572335782665909 0 0.21900668709304155 0.32612206496884416
    31.600000000000001 0 5.6707940392639049 -1.4321717262515794
    -0.41311899107294736 -1.130592057641532 -0.35010313922067127 0
    31.600000000000001 1.2494599449098376 0.4660301547518082 0.15080020349722159
    -0.46095076684038772 0.26614994658606411 5.6707940392639049 1.2494599449098376
    6.4931675100828921 0.73042871065723503 0.28977379788282021 0.49450205423783594
    0.17181046967312064 -1.4321717262515794 0.4660301547518082 0.73042871065723503
    0.73042871065723503 0.28977379788282021 0 0
    -0.41311899107294736 0.15080020349722159 0.28977379788282021 0.28977379788282021
    0.14761850745818852 0 0 -1.130592057641532
    -0.46095076684038772 0.49450205423783594 0 0
    0.49450205423783594 0.17181046967312064 -0.35010313922067127 0.26614994658606411
    0.17181046967312064 0 0 0.17181046967312064
    0.14761850745818852 -0.61704674691135608 309.82436931002474 12.577516458282208
    4.5834934125345654 1.4913721384705678 -4.2133502184068323 2.9700021664644112
    0.93937271284737889 0 0.3428978074554514 -0.27473951832477483
    0 1 0 0.11360599999999998
    -0.3428978074554514 0 0.93937271284737889 0.017150386180597943
    0.79608379854905598 0 0.60518640573603943 -0.057234627475780814
    0 1 0 -0.11360599999999998
    -0.60518640573603943 0 0.79608379854905598 0.14347894713659098
    """,
    "measured": """
    38.539000000000001 0 6.0913721443518485 -2.0506216046947192
    -0.5095707512806632 -1.5114188293677064 -0.11681685285530573 0
    38.539000000000001 -0.75972119948480699 0.003007873067615574 0.15762870511191854
    1.1941145339978005 0.52044498472459277 6.0913721443518485 -0.75972119948480699
    8.4366510974212545 0.99265705840630225 0.35863973994231108 0.88084929211271346
    0.30273585679551684 -2.0506216046947192 0.003007873067615574 0.99265705840630225
    0.99265705840630225 0.35863973994231108 0 0
    -0.5095707512806632 0.15762870511191854 0.35863973994231108 0.35863973994231108
    0.18668879719999992 0 0 -1.5114188293677064
    1.1941145339978005 0.88084929211271346 0 0
    0.88084929211271346 0.30273585679551684 -0.11681685285530573 0.52044498472459277
    0.30273585679551684 0 0 0.30273585679551684
    0.18668879719999992 2.3935608646795572 380.91612466468848 -7.1663732849415682
    0.052771136408376718 1.5725094864648708 11.977491358907741 5.5793753048490311
    0.95533648912560598 0 0.2955202066613396 0.016733613161853997
    0 1 0 0.12039999999999998
    -0.2955202066613396 0 0.95533648912560598 -0.030386053497551468
    0.21900668709304155 0 0.97572335782665909 -0.44252728006959419
    0 1 0 -0.12039999999999998
    -0.97572335782665909 0 0.21900668709304155 0.29724083933934642
    38.539000000000001 0 6.2006224432975863 -1.9806697877521358
    -0.50105576879651459 -1.5578575131895926 -0.42462632164327491 0
    38.539000000000001 1.3796150362598603 0.6405978846034468 0.18289963310989293
    -0.73291136864158402 0.32280279770116888 6.2006224432975863 1.3796150362598603
    8.2970258881748666 1.0216643503968585 0.37314338593758928 0.7122167908757715
    0.21841960617704581 -1.9806697877521358 0.6405978846034468 1.0216643503968585
    1.0216643503968585 0.37314338593758928 0 0
    -0.50105576879651459 0.18289963310989293 0.37314338593758928 0.37314338593758928
    0.18668879719999992 0 0 -1.5578575131895926
    -0.73291136864158402 0.7122167908757715 0 0
    0.7122167908757715 0.21841960617704581 -0.42462632164327491 0.32280279770116888
    0.21841960617704581 0 0 0.21841960617704581
    0.18668879719999992 -1.0843482533705071 378.86993387425969 13.954156230288442
    6.2996605831153794 1.8100139562098103 -6.7851231369502916 3.6376625895050752
    0.93937271284737889 0 0.3428978074554514 -0.29059119531364941
    0 1 0 0.12039999999999998
    -0.3428978074554514 0 0.93937271284737889 -0.030116856332913555
    0.79608379854905598 0 0.60518640573603943 -0.053500996286248853
    0 1 0 -0.12039999999999998
    -0.60518640573603943 0 0.79608379854905598 0.10547537647454036
    """,
}
