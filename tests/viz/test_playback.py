"""Browser playback: the loopback meshcat server, the animated scene, the exported page.

The browser tests load the pages in headless Chromium (Debian package ``chromium``) through
Playwright and read the scene through the page's ``window.viewer``. Link poses in the browser
are checked against a second forward-kinematics implementation (yourdfpy) and the URDF's own
materials, not against the Pinocchio computation that produced them.
"""

from __future__ import annotations

import gc
import io
import ipaddress
import math
import os
import pathlib
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pedexo.errors import InvalidInputError, OutOfRangeError
from pedexo.viz.offline import OfflineWindow, numbered_objects, offline_visualizer
from pedexo.viz.playback import (
    LOOP_FOREVER,
    LoopbackViewer,
    animate,
    export_html_trajectory,
    js_quaternions,
    play_trajectory,
)

from ..conftest import planar_model, urdf_for

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
]
ROOT_NODE = "pedexo"  # default robot node of pedexo.playback.animate

# A small planar biped with primitive visuals of every supported kind, one of them
# translucent, a visual with an offset origin and a fixed-joint child link.
SMALL_URDF = """<?xml version="1.0"?>
<robot name="small_biped">
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="hat">
    <inertial><origin xyz="0 0 0.25"/><mass value="10"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.05"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.12 0.2 0.5"/></geometry>
      <material name="shirt"><color rgba="0.2 0.4 0.8 0.5"/></material></visual>
  </link>
  <joint name="head_joint" type="fixed"><parent link="hat"/><child link="head"/>
    <origin xyz="0.02 0 0.58"/></joint>
  <link name="head">
    <inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual><geometry><sphere radius="0.08"/></geometry>
      <material name="skin"><color rgba="0.95 0.8 0.7 1"/></material></visual>
  </link>
  <link name="left_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="3"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry>
      <material name="red"/></visual>
  </link>
  <link name="left_shank">
    <inertial><origin xyz="0 0 -0.18"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/></inertial>
    <visual><origin xyz="0 0 -0.18"/><geometry><cylinder radius="0.03" length="0.36"/></geometry>
      <material name="red"/></visual>
    <visual><origin xyz="0.03 0 -0.36" rpy="0 0.3 0"/><geometry><box size="0.1 0.05 0.02"/>
      </geometry><material name="red"/></visual>
  </link>
  <link name="right_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="3"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry>
      <material name="green"><color rgba="0.1 0.7 0.2 1"/></material></visual>
  </link>
  <link name="right_shank">
    <inertial><origin xyz="0 0 -0.18"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/></inertial>
    <visual><origin xyz="0 0 -0.18"/><geometry><cylinder radius="0.03" length="0.36"/></geometry>
      <material name="green"><color rgba="0.1 0.7 0.2 1"/></material></visual>
  </link>
  <joint name="left_hip" type="revolute"><parent link="hat"/><child link="left_thigh"/>
    <origin xyz="0 0.08 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="10"/></joint>
  <joint name="left_knee" type="revolute"><parent link="left_thigh"/><child link="left_shank"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2" effort="50" velocity="10"/></joint>
  <joint name="right_hip" type="revolute"><parent link="hat"/><child link="right_thigh"/>
    <origin xyz="0 -0.08 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="10"/></joint>
  <joint name="right_knee" type="revolute"><parent link="right_thigh"/><child link="right_shank"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2" effort="50" velocity="10"/></joint>
</robot>
"""


# ----------------------------------------------------------------------------- helpers


def _walk(urdf: str, n: int = 41, duration: float = 0.8, x0: float = 0.4):
    """A plausible stepping motion: times (n,), q (n, nq), with the hip at leg height."""
    import pinocchio as pin

    model = planar_model(urdf)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    # The point feet (frames "*foot*") if the URDF has them, else the lowest frame (knee)
    # plus a shank.
    feet = [f for f in range(model.nframes) if "foot" in model.frames[f].name]
    lowest = min(data.oMf[f].translation[2] for f in feet or range(model.nframes))
    leg = -lowest if feet else -lowest + 0.36
    t = np.linspace(0.0, duration, n)
    s = np.sin(2.0 * np.pi * t / duration)
    q = np.zeros((n, model.nq))
    q[:, 0] = x0 + 0.6 * t  # [m] forward
    q[:, 1] = leg - 0.02 + 0.01 * np.cos(4.0 * np.pi * t / duration)
    q[:, 2] = 0.05
    q[:, 3] = 0.3 * s  # left hip
    q[:, 4] = 0.25 * (1.0 + s)  # left knee (flexion positive)
    q[:, 5] = -0.3 * s
    q[:, 6] = 0.25 * (1.0 - s)
    return t, q


def _joint_names(urdf: str) -> list[str]:
    """The URDF's hinge joints in Pinocchio's configuration order (after x, z, pitch)."""
    hinges = {j.get("name") for j in ET.fromstring(urdf).findall("joint")} - {None}
    return [n for n in planar_model(urdf).names if n in hinges]


def _visuals_from_urdf(urdf: str) -> list[tuple[str, int, np.ndarray]]:
    """(link, index of the visual in its link, rgba) for every <visual>, read from the XML."""
    root = ET.fromstring(urdf)
    named = {
        m.get("name"): m.find("color").get("rgba")
        for m in root.findall("material")
        if m.find("color") is not None
    }
    out = []
    for link in root.findall("link"):
        for i, vis in enumerate(link.findall("visual")):
            mat = vis.find("material")
            rgba = "1 1 1 1"
            if mat is not None:
                color = mat.find("color")
                rgba = color.get("rgba") if color is not None else named.get(mat.get("name"))
            out.append((link.get("name"), i, np.array([float(v) for v in rgba.split()])))
    return out


def _urdfpy_visual_poses(urdf: str, q: np.ndarray) -> dict[str, np.ndarray]:
    """World pose of each visual ('<link>_<i>'), by yourdfpy forward kinematics."""
    import yourdfpy

    robot = yourdfpy.URDF.load(io.StringIO(urdf), load_meshes=False, build_scene_graph=True)
    names = _joint_names(urdf)
    robot.update_cfg({n: float(v) for n, v in zip(names, q[3:], strict=True)})
    x, z, pitch = q[:3]
    c, s = math.cos(pitch), math.sin(pitch)
    base = np.array([[c, 0, s, x], [0, 1, 0, 0], [-s, 0, c, z], [0, 0, 0, 1.0]])
    poses = {}
    for link_name, link in robot.link_map.items():
        T_link = base @ robot.get_transform(link_name, robot.base_link)
        for i, vis in enumerate(link.visuals):
            origin = np.eye(4) if vis.origin is None else vis.origin
            poses[f"{link_name}_{i}"] = T_link @ origin
    return poses


def _listening_addresses(pid: int) -> set[tuple[str, int]]:
    """(address, port) of the TCP sockets process ``pid`` listens on (IPv4 and IPv6)."""
    try:
        import psutil
    except ImportError:
        psutil = None
    if psutil is not None:
        return {
            (c.laddr.ip, c.laddr.port)
            for c in psutil.Process(pid).net_connections(kind="tcp")
            if c.status == psutil.CONN_LISTEN
        }
    # /proc fallback: socket inodes of the process, matched in /proc/net/tcp{,6}.
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for table, family in (("/proc/net/tcp", 4), ("/proc/net/tcp6", 6)):
        if not os.path.exists(table):
            continue
        with open(table) as f:
            next(f)
            for line in f:
                fields = line.split()
                local, state, inode = fields[1], fields[3], fields[9]
                if state != "0A" or inode not in inodes:  # 0A: LISTEN
                    continue
                hex_ip, hex_port = local.split(":")
                raw = bytes.fromhex(hex_ip)
                if family == 4:
                    ip = socket.inet_ntop(socket.AF_INET, raw[::-1])
                else:
                    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
                    ip = socket.inet_ntop(socket.AF_INET6, words)
                found.add((ip, int(hex_port, 16)))
    return found


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie has exited: not alive
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return True


def _wait_gone(pid: int, deadline: float) -> bool:
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        if not _pid_alive(pid):
            return True
        time.sleep(0.1)
    return not _pid_alive(pid)


def _non_loopback_ipv4() -> str | None:
    """An IPv4 address of this machine outside 127/8, if it has one."""
    try:
        import psutil

        for addrs in psutil.net_if_addrs().values():
            for a in addrs:
                if a.family == socket.AF_INET and not ipaddress.ip_address(a.address).is_loopback:
                    return a.address
    except ImportError:
        pass
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET address: no packet is sent for UDP connect
            ip = s.getsockname()[0]
        return None if ipaddress.ip_address(ip).is_loopback else ip
    except OSError:
        return None


def _png_pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


# JavaScript: pose of a scene node relative to the /meshcat node (the scene animate() built).
_JS_RELATIVE_POSE = """(path) => {
    const root = viewer.scene_tree.find(["meshcat"]).object;
    viewer.scene.updateMatrixWorld(true);
    const node = viewer.scene_tree.find(path).object;
    const m = root.matrixWorld.clone().invert().multiply(node.matrixWorld);
    return Array.from(m.elements);  // column-major
}"""

_JS_COUNT_MESHES = """(path) => {
    let n = 0;
    viewer.scene_tree.find(path).object.traverse(o => { if (o.isMesh) n += 1; });
    return n;
}"""

_JS_MATERIALS = """(path) => {
    const out = {};
    const visuals = viewer.scene_tree.find(path);
    for (const [name, child] of Object.entries(visuals.children)) {
        child.object.traverse(o => {
            if (o.isMesh) out[name] = [o.material.color.r, o.material.color.g,
                o.material.color.b, o.material.opacity, o.material.transparent];
        });
    }
    return out;
}"""


def _pose(page, path: list[str]) -> np.ndarray:
    return np.array(page.evaluate(_JS_RELATIVE_POSE, path)).reshape(4, 4).T


def _seek(page, t: float) -> None:
    page.evaluate("(t) => { viewer.animator.pause(); viewer.animator.seek(t); }", t)


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing (Debian package 'chromium'): browser tests skipped")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    # Playwright gives the browser a fresh temporary profile itself.
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def real_urdf() -> str:
    return urdf_for(8)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, real_urdf):
    """The real child + exoskeleton URDF, exported with ghost and footprints."""
    t, q = _walk(real_urdf)
    ghost = q.copy()
    ghost[:, 0] += 0.15
    footprints = [(0.45, 0.0), (0.75, 0.0), (1.05, 0.0)]
    path = tmp_path_factory.mktemp("page") / "gait.html"
    out = export_html_trajectory(
        real_urdf, t, q, path, ghost_q=ghost, footprints=footprints, title="test gait"
    )
    return {"path": out, "t": t, "q": q, "ghost": ghost, "footprints": footprints}


def _open(browser, url: str, requests: list[str] | None = None):
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    if requests is not None:
        page.on("request", lambda r: requests.append(r.url))
    page.goto(url)
    page.wait_for_function("window.viewer !== undefined && viewer.animator.actions.length > 0")
    return page


# ----------------------------------------------------------------------------- export


def test_export_writes_a_self_contained_page(exported):
    path = exported["path"]
    assert path.is_absolute() and path.is_file()
    text = path.read_text(encoding="utf-8")
    assert "<title>test gait</title>" in text
    assert "<script src" not in text.replace(" ", "").lower()
    size = path.stat().st_size
    assert 500_000 < size < 5_000_000, size  # the viewer JS is ~0.85 MB; frames add a bit
    # atomic write: no temporary file left next to it
    assert sorted(p.name for p in path.parent.iterdir()) == ["gait.html"]


def test_offline_page_is_the_servers_page(real_urdf):
    """The page is written without a server (pedexo.viz.offline): it must be the page meshcat's
    own server makes of the same scene, byte for byte (objects numbered, not timed, in both)."""
    t, q = _walk(real_urdf, n=9)

    def scene(vis):
        with numbered_objects():
            animate(vis, real_urdf, t, q, footprints=[(0.45, 0.0)])
            return vis.static_html()

    page = scene(offline_visualizer())
    with LoopbackViewer() as viewer:
        served = scene(viewer.visualizer)
    assert page == served and len(page) > len(OfflineWindow().get_scene()) + 10_000


def test_quaternions_are_meshcats():
    """The animation's quaternions, all frames at once (Shepperd's method), against meshcat's
    own js_quaternion (an eigendecomposition per matrix): random rotations in 3-D, and the
    planar ones about +y up to ±180° where the trace is smallest."""
    from meshcat.animation import js_quaternion
    from scipy.spatial.transform import Rotation

    pitches = Rotation.from_euler("y", [[0.0], [1.0], [-2.5], [np.pi - 1e-9], [-np.pi + 1e-9]])
    R = np.concatenate([Rotation.random(500, random_state=3).as_matrix(), pitches.as_matrix()])
    T = np.tile(np.eye(4), (len(R), 1, 1))
    T[:, :3, :3] = R
    T[:, :3, 3] = np.random.default_rng(3).normal(size=(len(R), 3))
    mine = js_quaternions(T.reshape(101, 5, 4, 4)).reshape(-1, 4)
    theirs = np.array([js_quaternion(x) for x in T])
    assert np.all(mine[:, 3] >= 0.0) and mine.shape == theirs.shape
    assert np.abs(mine - theirs).max() < 1e-12


def test_the_same_scene_gives_the_same_page(tmp_path, real_urdf):
    """Exported twice, the page is the same file (meshcat would name its objects by time)."""
    t, q = _walk(real_urdf, n=9)
    a = export_html_trajectory(real_urdf, t, q, tmp_path / "a.html")
    b = export_html_trajectory(real_urdf, t, q, tmp_path / "b.html")
    assert a.read_bytes() == b.read_bytes()
    vis = offline_visualizer()  # without the numbering, two pages of one scene differ
    animate(vis, real_urdf, t, q)
    other = offline_visualizer()
    animate(other, real_urdf, t, q)
    assert vis.static_html() != other.static_html()


def test_failed_export_leaves_existing_file_untouched(tmp_path):
    t, q = _walk(SMALL_URDF)
    path = tmp_path / "page.html"
    path.write_text("previous")
    with pytest.raises(InvalidInputError):
        export_html_trajectory(SMALL_URDF, t, q[:, :5], path)
    assert path.read_text() == "previous"
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]


@pytest.mark.parametrize(
    ("change", "error"),
    [
        (lambda t, q: (t[::-1], q), InvalidInputError),  # times not increasing
        (lambda t, q: (t, q[:-1]), InvalidInputError),  # len(q) != len(times)
        (lambda t, q: (t, np.where(q == q[0, 0], np.nan, q)), InvalidInputError),
    ],
)
def test_bad_trajectories_are_rejected(change, error):
    t, q = _walk(SMALL_URDF)
    t, q = change(t, q)
    with pytest.raises(error), LoopbackViewer() as viewer:
        from pedexo.viz.playback import animate

        animate(viewer.visualizer, SMALL_URDF, t, q)


def test_bad_options_are_rejected(tmp_path):
    t, q = _walk(SMALL_URDF)
    with pytest.raises(OutOfRangeError):
        export_html_trajectory(SMALL_URDF, t, q, tmp_path / "a.html", repetitions=0)
    with pytest.raises(OutOfRangeError):
        export_html_trajectory(SMALL_URDF, t, q, tmp_path / "a.html", framerate=-5)
    with pytest.raises(InvalidInputError):
        export_html_trajectory(SMALL_URDF, t, q, tmp_path / "a.html", ghost_color=(1, 0, 0))
    mesh_urdf = SMALL_URDF.replace(
        '<sphere radius="0.08"/>', '<mesh filename="/nonexistent/head.stl"/>'
    )
    with pytest.raises(InvalidInputError):
        export_html_trajectory(mesh_urdf, t, q, tmp_path / "a.html")
    with pytest.raises(InvalidInputError):
        export_html_trajectory(SMALL_URDF, t, q, tmp_path / "missing_dir" / "a.html")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- in the browser


def test_page_plays_offline_from_file(browser, exported, real_urdf):
    requests: list[str] = []
    page = _open(browser, exported["path"].as_uri(), requests)
    try:
        # Every visual of the URDF is a mesh under the robot's node, and the ghost has them too.
        n_visuals = len(_visuals_from_urdf(real_urdf))
        assert page.evaluate(_JS_COUNT_MESHES, ["meshcat", ROOT_NODE]) == n_visuals
        assert page.evaluate(_JS_COUNT_MESHES, ["meshcat", "ghost"]) == n_visuals
        assert page.evaluate(_JS_COUNT_MESHES, ["meshcat", "footprints"]) == 3
        # The animation loops: repetitions is infinite, and it has the trajectory's duration.
        forever, duration = page.evaluate(
            "() => { const a = viewer.animator.actions[0];"
            " return [a.repetitions === Infinity, a._clip.duration]; }"
        )
        assert forever
        assert duration == pytest.approx(exported["t"][-1] - exported["t"][0], rel=1e-6)
        # While playing, a shank moves.
        shank = ["meshcat", ROOT_NODE, "visuals", "left_shank_0"]
        p1 = _pose(page, shank)[:3, 3]
        page.wait_for_timeout(300)
        p2 = _pose(page, shank)[:3, 3]
        assert np.linalg.norm(p2 - p1) > 1e-3
        # Nothing was fetched but the file itself (all script inlined).
        assert all(u.startswith(("file:", "data:")) for u in requests), requests
    finally:
        page.close()


def test_link_poses_match_independent_kinematics(browser, exported, real_urdf):
    page = _open(browser, exported["path"].as_uri())
    t, q, ghost = exported["t"], exported["q"], exported["ghost"]
    try:
        for k in (0, 13, len(t) - 1):
            _seek(page, float(t[k] - t[0]))
            expected = _urdfpy_visual_poses(real_urdf, q[k])
            expected_ghost = _urdfpy_visual_poses(real_urdf, ghost[k])
            for name, T in expected.items():
                got = _pose(page, ["meshcat", ROOT_NODE, "visuals", name])
                np.testing.assert_allclose(got, T, atol=2e-5, err_msg=f"{name} at t[{k}]")
                got = _pose(page, ["meshcat", "ghost", "visuals", name])
                np.testing.assert_allclose(got, expected_ghost[name], atol=2e-5)
    finally:
        page.close()


def test_materials_ground_and_footprints(browser, exported, real_urdf):
    page = _open(browser, exported["path"].as_uri())
    try:
        materials = page.evaluate(_JS_MATERIALS, ["meshcat", ROOT_NODE, "visuals"])
        visuals = _visuals_from_urdf(real_urdf)
        assert len(materials) == len(visuals)
        for link, i, rgba in visuals:
            r, g, b, opacity, transparent = materials[f"{link}_{i}"]
            # colours go through an 8-bit integer on the way
            np.testing.assert_allclose([r, g, b], rgba[:3], atol=1.5 / 255)
            assert opacity == pytest.approx(rgba[3], abs=1e-6)
            assert transparent == (rgba[3] < 1.0)
        ghost = page.evaluate(_JS_MATERIALS, ["meshcat", "ghost", "visuals"])
        assert all(m[3] < 0.5 and m[4] for m in ghost.values())
        # Ground: top face at z = 0 and spanning every foot position of the walk.
        ground = page.evaluate(
            """() => { let p = null; viewer.scene_tree.find(["meshcat", "ground"]).object
                .traverse(o => { if (o.isMesh) p = o.geometry.parameters; }); return p; }"""
        )
        T = _pose(page, ["meshcat", "ground"])
        # three.js BoxGeometry: width, height, depth along meshcat's x, y, z
        assert T[2, 3] + ground["depth"] / 2 == pytest.approx(0.0, abs=1e-9)
        x_feet = [
            _urdfpy_visual_poses(real_urdf, qk)[name][0, 3]
            for qk in exported["q"]
            for name in ("left_shank_0", "right_shank_0")
        ]
        assert T[0, 3] - ground["width"] / 2 < min(x_feet)
        assert T[0, 3] + ground["width"] / 2 > max(x_feet)
        for k, (x, z) in enumerate(exported["footprints"]):
            P = _pose(page, ["meshcat", "footprints", str(k)])
            assert P[0, 3] == pytest.approx(x) and P[2, 3] > z  # lying on the ground
    finally:
        page.close()


def test_screenshot_shows_the_robot_inside_the_frame(browser, exported):
    page = _open(browser, exported["path"].as_uri())
    try:
        for k in (0, len(exported["t"]) - 1):  # the side view follows the walker
            _seek(page, float(exported["t"][k] - exported["t"][0]))
            page.evaluate("() => viewer.render()")
            with_robot = _png_pixels(page.screenshot())
            page.evaluate(
                """() => { for (const n of ["pedexo", "ghost"])
                    viewer.scene_tree.find(["meshcat", n]).object.visible = false;
                    viewer.render(); }"""
            )
            without = _png_pixels(page.screenshot())
            page.evaluate(
                """() => { for (const n of ["pedexo", "ghost"])
                    viewer.scene_tree.find(["meshcat", n]).object.visible = true; }"""
            )
            assert with_robot.std() > 10.0  # not a blank page
            changed = np.abs(with_robot - without).max(axis=2) > 25
            h, w = changed.shape
            assert changed.sum() > 0.01 * h * w  # the robot covers > 1 % of the view
            rows, cols = np.nonzero(changed)
            # entirely inside the frame, and not a speck: > 25 % of the height
            assert rows.min() > 0 and rows.max() < h - 1 and cols.min() > 0
            assert cols.max() < w - 1
            assert rows.max() - rows.min() > 0.25 * h
    finally:
        page.close()


def test_framerate_resamples_to_uniform_frames(browser, tmp_path):
    rng = np.random.default_rng(3)
    t, q = _walk(SMALL_URDF, n=30)
    t = np.sort(np.concatenate([[0.0, 0.8], rng.uniform(0.0, 0.8, 28)]))  # uneven samples
    path = export_html_trajectory(SMALL_URDF, t, q, tmp_path / "p.html", framerate=25.0)
    page = _open(browser, path.as_uri())
    try:
        times = page.evaluate("() => Array.from(viewer.animator.actions[0]._clip.tracks[0].times)")
        np.testing.assert_allclose(times, np.arange(21) / 25.0, atol=1e-6)  # 0.8 s at 25 Hz
        # at a frame between samples the pose is the linear interpolation of q
        _seek(page, 0.4)
        q_mid = np.array([np.interp(0.4, t, q[:, j]) for j in range(q.shape[1])])
        expected = _urdfpy_visual_poses(SMALL_URDF, q_mid)
        for name in ("left_shank_1", "head_0", "right_thigh_0"):
            got = _pose(page, ["meshcat", ROOT_NODE, "visuals", name])
            np.testing.assert_allclose(got, expected[name], atol=2e-5)
    finally:
        page.close()


def test_live_viewer_serves_the_scene_over_http(browser, capsys):
    t, q = _walk(SMALL_URDF)
    viewer = play_trajectory(SMALL_URDF, t, q, repetitions=LOOP_FOREVER)
    try:
        assert viewer.url in capsys.readouterr().out
        page = browser.new_page()
        try:
            page.goto(viewer.url)
            page.wait_for_function(
                "(n) => { let k = 0; if (window.viewer === undefined) return false;"
                " viewer.scene_tree.find(['meshcat', 'pedexo']).object"
                ".traverse(o => { if (o.isMesh) k += 1; }); return k == n; }",
                arg=len(_visuals_from_urdf(SMALL_URDF)),
                timeout=20_000,
            )
        finally:
            page.close()
    finally:
        viewer.close()


# ----------------------------------------------------------------------------- the server


def test_loopback_viewer_listens_on_127_0_0_1_only():
    with LoopbackViewer() as viewer:
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.url.endswith("/static/")
        web_port = int(viewer.url.split(":")[2].split("/")[0])
        zmq_port = int(viewer.zmq_url.rsplit(":", 1)[1])
        with urllib.request.urlopen(viewer.url, timeout=10) as r:
            assert r.status == 200 and b"MeshCat" in r.read()
        listening = _listening_addresses(viewer.pid)
        assert {("127.0.0.1", web_port), ("127.0.0.1", zmq_port)} <= listening
        assert {ip for ip, _ in listening} == {"127.0.0.1"}, listening
        other = _non_loopback_ipv4()
        if other is not None:
            with pytest.raises(OSError), socket.create_connection((other, web_port), timeout=2):
                pass
        # the client really talks to this server
        viewer.visualizer["probe"].set_transform(np.eye(4))
        assert "<script>" in viewer.visualizer.static_html()
        # another site's name resolving to 127.0.0.1 (DNS rebinding) is refused
        for host, status in ((f"localhost:{web_port}", 200), (f"evil.example:{web_port}", 403)):
            request = urllib.request.Request(viewer.url, headers={"Host": host})
            try:
                with urllib.request.urlopen(request, timeout=10) as r:
                    got = r.status
            except urllib.error.HTTPError as error:
                got = error.code
            assert got == status, host


def test_close_and_garbage_collection_stop_the_server():
    viewer = LoopbackViewer()
    pid = viewer.pid
    assert _pid_alive(pid)
    viewer.close()
    assert viewer.closed and not _pid_alive(pid)
    viewer.close()  # idempotent

    viewer = LoopbackViewer()
    pid = viewer.pid
    del viewer
    gc.collect()
    assert not _pid_alive(pid)


def test_server_dies_with_a_killed_parent(tmp_path):
    script = (
        "import os, signal, sys\n"
        "from pedexo.viz.playback import LoopbackViewer\n"
        "v = LoopbackViewer()\n"
        "print(v.pid, flush=True)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"  # no atexit, no finalizer
    )
    repo = pathlib.Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(repo))
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == -9, proc.stderr
    server_pid = int(proc.stdout.split()[0])
    assert _wait_gone(server_pid, deadline=15.0), f"meshcat server {server_pid} orphaned"


def test_gait_renders_inline_in_a_notebook():
    """``Gait._repr_html_``: an iframe whose page is the self-contained player (no server)."""
    import html as html_module
    import re

    from ..conftest import default_gait

    markup = default_gait(8)._repr_html_()
    assert markup.startswith("<iframe srcdoc=") and 'sandbox="allow-scripts"' in markup
    page = html_module.unescape(re.search(r'srcdoc="(.*?)" style', markup, re.S).group(1))
    assert "<script" in page and "animation" in page.lower() and len(page) > 500_000
