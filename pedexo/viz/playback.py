"""Browser playback of planar walking trajectories with meshcat (low level).

The trajectories are configurations ``q`` of the Pinocchio model
``pedexo.biped.sagittal_model(urdf)`` (the URDF under a sagittal planar root: prismatic x,
prismatic z, revolute y), i.e. ``q = [x, z, pitch, joint angles...]`` in world coordinates
[m, m, rad, rad...], sampled at ``times`` [s].

* :func:`animate` loads the URDF's primitive visuals (boxes, cylinders, spheres, URDF
  colours incl. alpha) into a ``meshcat.Visualizer`` and sends one looping
  ``meshcat.animation.Animation`` (one frame per sample) together with a ground plane, a side
  camera, optional footprints and an optional semi-transparent ghost robot.
* :func:`export_html_trajectory` writes the same scene as one self-contained HTML page (the
  viewer's JavaScript inlined; plays offline from ``file://``).
* :func:`play_trajectory` serves it live on 127.0.0.1 (:class:`LoopbackViewer`).

Scene layout (meshcat paths below the visualizer's root, ``/meshcat`` by default):
``<root_node>/visuals/<geometry name>`` for the robot (the names Pinocchio's
``MeshcatVisualizer`` gives), ``<ghost_node>/visuals/...`` for the ghost, ``ground``,
``footprints/<k>``; the camera is ``/Cameras/default``.
"""

from __future__ import annotations

import html as _html
import math
import os
import pathlib
import warnings
import webbrowser
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import coal
import numpy as np
import pinocchio as pin

from ._imports import without_unusable_trimesh

with warnings.catch_warnings(), without_unusable_trimesh():
    warnings.simplefilter("ignore", DeprecationWarning)  # meshcat 0.3.2 imports zmq.eventloop
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer
    from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from .._files import write_atomic
from ..conventions import LEGS
from ..dynamics import sagittal_model
from ..errors import InvalidInputError, OutOfRangeError
from ..gait import Gait, reference_gait
from ..simulation import Simulation, gait_world_trajectory
from ..simulation.world import world_configurations
from ._meshcat_server import LoopbackViewer
from .offline import numbered_objects, offline_visualizer

__all__ = [
    "LOOP_FOREVER",
    "LoopbackViewer",
    "animate",
    "export_html",
    "export_html_trajectory",
    "html_page",
    "html_page_trajectory",
    "notebook_html",
    "play",
    "play_trajectory",
]

#: ``repetitions`` value that loops the animation until the page is closed.
LOOP_FOREVER = math.inf

_GROUND_COLOR = 0xD8D8D0
_GROUND_THICKNESS = 0.01  # [m]
_GROUND_WIDTH = 0.8  # [m] along y
_GROUND_MARGIN = 0.6  # [m] beyond the walked range, both ends
_FOOTPRINT_SIZE = (0.07, 0.05, 0.004)  # [m] along x, y, z
_FOOTPRINT_COLOR = 0xC0392B
_GHOST_COLOR = (0.35, 0.55, 0.95, 0.35)  # RGBA
_CAMERA_FOV = 75.0  # [deg] vertical field of view of meshcat's default camera
_MAX_FRAMES = 100_000


@dataclass
class _Robot:
    model: Any
    data: Any
    visual_model: Any
    visual_data: Any


def _load_robot(urdf: str) -> _Robot:
    """Pinocchio model with the sagittal planar root, and the URDF's visual geometry."""
    if not isinstance(urdf, str) or "<robot" not in urdf:
        raise InvalidInputError("urdf", _short(urdf), "a URDF document as a string")
    try:
        model = sagittal_model(urdf)
        visual_model = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    except (RuntimeError, ValueError) as exc:
        raise InvalidInputError("urdf", _short(urdf), f"a valid URDF ({exc})") from exc
    package = pathlib.Path(__file__).resolve().parents[1]
    primitives = (coal.Box, coal.Sphere, coal.Cylinder, coal.Capsule, coal.Cone)
    for geometry in visual_model.geometryObjects:
        if isinstance(geometry.geometry, primitives):
            continue
        mesh = str(getattr(geometry, "meshPath", "") or "")
        if not mesh or not pathlib.Path(mesh).resolve().is_relative_to(package):
            # a page is self-contained: a mesh would be copied into it, so a crafted file
            # could embed any local file; only pedexo's own meshes may be used
            raise InvalidInputError(
                "urdf mesh", mesh, "no mesh outside the pedexo package (primitives only)"
            )
    return _Robot(model, model.createData(), visual_model, pin.GeometryData(visual_model))


def _short(value: object) -> object:
    return value[:60] + "..." if isinstance(value, str) and len(value) > 60 else value


def _as_times(times: object) -> np.ndarray:
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError("times", _short(times), "a 1-D array of numbers [s]") from exc
    if t.ndim != 1 or t.size < 1:
        raise InvalidInputError("times", t.shape, "a non-empty 1-D array [s]")
    if not np.all(np.isfinite(t)):
        raise InvalidInputError("times", "non-finite entries", "finite times [s]")
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        raise InvalidInputError("times", "not increasing", "strictly increasing times [s]")
    return t


def _as_configurations(name: str, q: object, n: int, nq: int) -> np.ndarray:
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, _short(q), f"an ({n}, {nq}) array") from exc
    if a.shape != (n, nq):
        raise InvalidInputError(name, f"shape {a.shape}", f"shape ({n}, {nq}) = (len(times), nq)")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(name, "non-finite entries", "finite configurations")
    return a


def _resample(t: np.ndarray, qs: list[np.ndarray], framerate: float) -> tuple[np.ndarray, ...]:
    """Linear interpolation of each configuration column at ``framerate`` [Hz]."""
    n = math.floor((t[-1] - t[0]) * framerate + 1e-9) + 1
    if n > _MAX_FRAMES:
        raise OutOfRangeError("number of frames", n, 1, _MAX_FRAMES, "", "lower the framerate")
    tn = t[0] + np.arange(n) / framerate
    out = [np.column_stack([np.interp(tn, t, a[:, j]) for j in range(a.shape[1])]) for a in qs]
    return (tn, *out)


def _placements(robot: _Robot, q: np.ndarray) -> np.ndarray:
    """World transforms (N, G, 4, 4) of every visual geometry (meshcat's scaling applied)."""
    geoms = list(robot.visual_model.geometryObjects)
    out = np.empty((q.shape[0], len(geoms), 4, 4))
    for i, qi in enumerate(q):
        pin.forwardKinematics(robot.model, robot.data, qi)
        pin.updateGeometryPlacements(robot.model, robot.data, robot.visual_model, robot.visual_data)
        for g, geom in enumerate(geoms):
            T = robot.visual_data.oMg[g].homogeneous
            out[i, g] = applyScalingOnHomegeneousTransform(T, geom.meshScale)
    return out


def _bounding_radius(geometry: Any) -> float:
    """Radius [m] of a sphere about the geometry's origin that contains it (0 if unknown)."""
    if isinstance(geometry, coal.Box):
        return float(np.linalg.norm(geometry.halfSide))
    if isinstance(geometry, (coal.Cylinder, coal.Capsule, coal.Cone)):
        extra = geometry.radius if isinstance(geometry, coal.Capsule) else 0.0
        return float(math.hypot(geometry.radius, geometry.halfLength) + extra)
    if isinstance(geometry, coal.Sphere):
        return float(geometry.radius)
    return 0.0


def _load_visuals(vis: Any, robot: _Robot, node: str, color: Sequence[float] | None) -> Any:
    """Create the meshcat objects of the robot's visuals under ``node``; return the helper."""
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
    viz.initViewer(viewer=vis)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        viz.loadViewerModel(rootNodeName=node, visual_color=None if color is None else list(color))
    unsupported = [str(w.message) for w in caught if "not supported" in str(w.message)]
    if unsupported:
        raise InvalidInputError(
            "urdf", unsupported[0], "visuals made of boxes, cylinders and spheres only"
        )
    return viz


def animate(
    vis: Any,
    urdf: str,
    times: Sequence[float] | np.ndarray,
    q: np.ndarray,
    *,
    framerate: float | None = None,
    ground: bool = True,
    footprints: Sequence[Sequence[float]] | np.ndarray | None = None,
    ghost_q: np.ndarray | None = None,
    repetitions: float = LOOP_FOREVER,
    follow_camera: bool = True,
    root_node: str = "pedexo",
    ghost_node: str = "ghost",
    ghost_color: Sequence[float] = _GHOST_COLOR,
) -> None:
    """Show a planar walking trajectory in a meshcat visualizer, as a looping animation.

    Args:
        vis: a ``meshcat.Visualizer`` (e.g. ``LoopbackViewer().visualizer``).
        urdf: URDF text; its visuals must be primitives (box, cylinder, sphere).
        times: sample times, shape (N,), strictly increasing [s].
        q: configurations, shape (N, nq): ``[x, z, pitch, joint angles...]`` of
            ``pedexo.biped.sagittal_model(urdf)`` [m, m, rad, rad...].
        framerate: None: one animation frame per sample, keyed at its time (real-time
            playback). A number: resample ``q`` linearly at this rate [Hz] first (fewer frames
            for a densely sampled simulation; playback is still real time).
        ground: draw a thin ground box whose top face is z = 0, spanning the walked range in x.
            (meshcat's grid and axes are always hidden.)
        footprints: (x, z) points [m] drawn as small flat boxes on the ground, e.g. the stance
            foot positions.
        ghost_q: optional second trajectory, shape (N, nq), drawn as a semi-transparent copy
            of the robot (e.g. the reference gait next to a simulated one).
        repetitions: how many times the animation plays; ``LOOP_FOREVER`` (the default) loops
            until the page is closed.
        follow_camera: True: the side view follows the walker at its mean forward speed;
            False: a fixed view frames the whole walked range. (Implemented by moving the
            node ``vis`` itself, as meshcat's camera always aims at the world origin: world
            coordinates in the scene are relative to ``vis``.)
        root_node, ghost_node: meshcat node names of the robot and of the ghost.
        ghost_color: RGBA of the ghost, components in [0, 1].

    The camera looks along +y (the robot's left side faces away from the viewer), so walking
    in +x moves left to right on screen.
    """
    robot = _load_robot(urdf)
    t = _as_times(times)
    qs = [_as_configurations("q", q, t.size, robot.model.nq)]
    if ghost_q is not None:
        qs.append(_as_configurations("ghost_q", ghost_q, t.size, robot.model.nq))
    if framerate is not None:
        OutOfRangeError.check("framerate", float(framerate), 1e-3, 1e4, "Hz")
        if t.size > 1:
            t, *qs = _resample(t, qs, float(framerate))
        fps = float(framerate)
    else:
        fps = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 30.0
    if not (repetitions >= 1):
        raise OutOfRangeError("repetitions", float(repetitions), 1, None)
    if footprints is not None:
        fp = np.asarray(footprints, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(fp)):
            raise InvalidInputError("footprints", "non-finite entries", "finite (x, z) pairs [m]")
    else:
        fp = np.zeros((0, 2))
    if len(ghost_color) != 4 or not all(0.0 <= float(c) <= 1.0 for c in ghost_color):
        raise InvalidInputError("ghost_color", ghost_color, "4 numbers (RGBA) in [0, 1]")

    # Remove what an earlier call may have drawn, then load the visuals.
    for node in (root_node, ghost_node, "ground", "footprints"):
        vis[node].delete()
    viz = _load_visuals(vis, robot, root_node, None)
    geoms = list(robot.visual_model.geometryObjects)
    names = [viz.getViewerNodeName(g, _visual_type()) for g in geoms]
    tracks = [(names, _placements(robot, qs[0]))]
    if ghost_q is not None:
        ghost = _load_visuals(vis, robot, ghost_node, ghost_color)
        tracks.append(
            ([ghost.getViewerNodeName(g, _visual_type()) for g in geoms], _placements(robot, qs[1]))
        )

    # Extent of the scene [m]: geometry origins padded by their bounding radii.
    radii = np.array([_bounding_radius(g.geometry) for g in geoms])
    x_lo = min(float(np.min(P[:, :, 0, 3] - radii)) for _, P in tracks)
    x_hi = max(float(np.max(P[:, :, 0, 3] + radii)) for _, P in tracks)
    z_hi = max(float(np.max(P[:, :, 2, 3] + radii)) for _, P in tracks)
    if fp.size:
        x_lo, x_hi = min(x_lo, float(fp[:, 0].min())), max(x_hi, float(fp[:, 0].max()))
    height = max(z_hi, 0.2)

    # Static pose (what shows before the animation starts or when it is paused).
    for node_names, P in tracks:
        for name, T in zip(node_names, P[0], strict=True):
            vis[name].set_transform(T)

    if ground:
        length = (x_hi - x_lo) + 2.0 * _GROUND_MARGIN
        box = mg.Box([length, _GROUND_WIDTH, _GROUND_THICKNESS])
        vis["ground"].set_object(box, mg.MeshLambertMaterial(color=_GROUND_COLOR))
        vis["ground"].set_transform(
            _translation(0.5 * (x_lo + x_hi), 0.0, -0.5 * _GROUND_THICKNESS)
        )
    for k, (x, z) in enumerate(fp):
        node = vis[f"footprints/{k}"]
        node.set_object(
            mg.Box(list(_FOOTPRINT_SIZE)), mg.MeshLambertMaterial(color=_FOOTPRINT_COLOR)
        )
        node.set_transform(_translation(x, 0.0, z + 0.5 * _FOOTPRINT_SIZE[2]))

    # Side camera. meshcat's camera is /Cameras/default/rotated/<object>, "rotated" turning
    # three.js' y-up into z-up (camera position (a, b, c) is world (a, -c, b)), and its orbit
    # controls always aim it at the world origin (three.js lookAt takes a world point; the
    # controls' target cannot be set through meshcat commands). So the camera stays put,
    # a distance d along -y from the origin and slightly above it, and instead the whole
    # scene under `vis` is shifted by -(camera target): with follow_camera the scene slides
    # back at the walker's mean forward speed, which looks like a camera tracking the walker.
    aspect = 1.6  # typical page; only sizes the fixed camera's view of a long walk
    tan_half_fov = math.tan(math.radians(_CAMERA_FOV) / 2.0)
    d = 2.2 * height / (2.0 * tan_half_fov)  # the view is 2.2 robot heights tall
    x_root = qs[0][:, 0]
    if follow_camera and t.size > 1:
        speed, offset = np.polyfit(t - t[0], x_root, 1)
        target_x = offset + speed * (t - t[0])
    else:
        d = max(d, 1.1 * (x_hi - x_lo) / (2.0 * tan_half_fov * aspect))
        target_x = np.full(t.size, 0.5 * (x_lo + x_hi))
    target_z = 0.5 * height
    vis.set_transform(_translation(-target_x[0], 0.0, -target_z))
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.15 * d, d])
    vis["/Grid"].set_property("visible", False)  # fixed in the world: would not move along
    vis["/Axes"].set_property("visible", False)

    if t.size < 2:
        return
    anim = Animation(default_framerate=fps)
    keys = (t - t[0]) * fps  # [frames]
    # what frame[name].set_transform(T) keys, with the quaternions of all frames at once
    poses = [(names, P[..., :3, 3].tolist(), js_quaternions(P).tolist()) for names, P in tracks]
    for i, key in enumerate(keys):
        with anim.at_frame(vis, float(key)) as frame:
            for node_names, positions, quaternions in poses:
                for name, p, quat in zip(node_names, positions[i], quaternions[i], strict=True):
                    node = frame[name]
                    node.set_property("position", "vector3", p)
                    node.set_property("quaternion", "quaternion", quat)
            if follow_camera:
                frame.set_property("position", "vector3", [-float(target_x[i]), 0.0, -target_z])
    vis.set_animation(anim, play=True, repetitions=repetitions)


def js_quaternions(transforms: np.ndarray) -> np.ndarray:
    """The rotations of homogeneous transforms (..., 4, 4) as unit quaternions (..., 4) in
    three.js order (x, y, z, w), w ≥ 0: what ``meshcat.animation.js_quaternion`` gives one
    matrix at a time (by an eigendecomposition), for all at once by Shepperd's method (the
    largest of w, x, y, z from the diagonal, the others from the off-diagonal terms)."""
    R = transforms[..., :3, :3]
    R = R / np.linalg.norm(R, axis=-2, keepdims=True)  # meshcat's scaling, if any, removed
    d0, d1, d2 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    a = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    b = R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1]
    largest = np.stack([1 + d0 + d1 + d2, 1 + d0 - d1 - d2, 1 - d0 + d1 - d2, 1 - d0 - d1 + d2])
    k = largest.argmax(axis=0)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(largest, k[None], 0)[0], 1e-300))
    candidates = np.stack(  # (w, x, y, z) by the largest component, each divided by s
        [
            np.stack([s * s / 4, a[0], a[1], a[2]]),
            np.stack([a[0], s * s / 4, b[0], b[1]]),
            np.stack([a[1], b[0], s * s / 4, b[2]]),
            np.stack([a[2], b[1], b[2], s * s / 4]),
        ]
    )
    wxyz = np.take_along_axis(candidates, k[None, None], 0)[0] / s
    wxyz *= np.where(wxyz[0] < 0, -1.0, 1.0)
    return np.moveaxis(wxyz[[1, 2, 3, 0]], 0, -1)


def _visual_type() -> Any:
    return pin.GeometryType.VISUAL


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def html_page_trajectory(
    urdf: str,
    times: Sequence[float] | np.ndarray,
    q: np.ndarray,
    *,
    title: str = "pedexo gait",
    **options: Any,
) -> str:
    """A self-contained HTML page (about 1 MB: the viewer's JavaScript is inlined) that plays
    the trajectory offline; ``urdf``, ``times``, ``q``, ``**options`` as for :func:`animate`."""
    visualizer = offline_visualizer()  # the page needs the scene, not a server
    with numbered_objects():  # the same scene, the same page
        animate(visualizer, urdf, times, q, **options)
        page = visualizer.static_html()
    return page.replace("<title>MeshCat</title>", f"<title>{_html.escape(title)}</title>", 1)


def export_html_trajectory(
    urdf: str,
    times: Sequence[float] | np.ndarray,
    q: np.ndarray,
    path: str | os.PathLike[str],
    *,
    title: str = "pedexo gait",
    **options: Any,
) -> pathlib.Path:
    """Write a self-contained HTML page that plays the trajectory in a browser, offline.

    Args:
        urdf, times, q, **options: as for :func:`animate`.
        path: output file (its directory must exist); written atomically (temporary file in
            the same directory, then renamed), so a reader never sees a partial page.
        title: the page title.

    Returns:
        The absolute path of the page (about 1 MB: the viewer's JavaScript is inlined, plus
        roughly 100 bytes per frame and visual).
    """
    out = pathlib.Path(path).expanduser().absolute()
    if not out.parent.is_dir():
        raise InvalidInputError("path", str(path), "a file in an existing directory")
    page = html_page_trajectory(urdf, times, q, title=title, **options)
    write_atomic(out, lambda stream: stream.write(page))
    return out


def play_trajectory(
    urdf: str,
    times: Sequence[float] | np.ndarray,
    q: np.ndarray,
    *,
    open_browser: bool = False,
    **options: Any,
) -> LoopbackViewer:
    """Serve the trajectory live on 127.0.0.1 and print the viewer's URL.

    Args:
        urdf, times, q, **options: as for :func:`animate`.
        open_browser: also open the URL in the default web browser.

    Returns:
        The running :class:`LoopbackViewer`. Keep a reference to it: the server stops when it
        is closed or garbage collected, and when the Python process exits.
    """
    viewer = LoopbackViewer()
    try:
        animate(viewer.visualizer, urdf, times, q, **options)
    except BaseException:
        viewer.close()
        raise
    print(f"pedexo viewer: {viewer.url}", flush=True)
    if open_browser:
        webbrowser.open(viewer.url, new=2)
    return viewer


# -- gaits and simulations ---------------------------------------------------------------


@dataclass(frozen=True)
class _Scene:
    urdf: str
    times: np.ndarray
    q: np.ndarray
    footprints: np.ndarray
    ghost_q: np.ndarray


def _scene(result: Any, steps: int) -> _Scene:
    """World trajectories of a Gait (repeated ``steps`` times) or a Simulation, with the
    footprints of every step and the normative reference (Schwartz et al.) as a ghost."""
    if isinstance(result, Gait):
        model = result.model
        times, q = gait_world_trajectory(result, steps)
        lengths = np.full(steps, result.step_length)
        first = LEGS.index(model.stance_leg)
        n = len(result.t)
        pinned, stance, foot_x = [], [], []
        for k in range(steps):
            rows = slice(0, n if k == steps - 1 else n - 1)
            ref = result.reference[rows]
            pinned.append(np.column_stack([result.q[rows, 0], ref]))
            stance += [LEGS[(first + k) % 2]] * len(ref)
            foot_x.append(np.full(len(ref), k * result.step_length))
        _, ghost = world_configurations(
            model, times, np.concatenate(pinned), np.array(stance), np.concatenate(foot_x)
        )
    elif isinstance(result, Simulation):
        model = result.model
        times, q = result.world_trajectory()
        lengths = np.asarray(result.step_lengths)
        keep = np.ones(len(result.t), dtype=bool)
        keep[:-1] = np.diff(result.t) > 0
        gait = result.gait
        reference = reference_gait(gait.options.get("speed", "Free"))
        s = np.clip([gait.phase(x) for x in result.q[keep]], 0.0, 1.0)
        pinned_q = np.column_stack([result.q[keep, 0], reference.evaluate(s)])
        foot_x = np.concatenate([[0.0], np.cumsum(lengths)])[result.step[keep]]
        _, ghost = world_configurations(model, times, pinned_q, result.stance_leg[keep], foot_x)
    else:
        raise InvalidInputError("result", type(result).__name__, "a pedexo Gait or Simulation")
    steps_x = np.concatenate([[0.0], np.cumsum(lengths)])
    footprints = np.column_stack([steps_x, np.zeros_like(steps_x)])
    # pedexo's models carry their URDF text (a Gait's model is built from it)
    return _Scene(cast(str, model.urdf), times, q, footprints, ghost)


def _overlay_options(scene: _Scene, footprints: bool, ghost: bool, framerate: float | None):
    return {
        "footprints": scene.footprints if footprints else None,
        "ghost_q": scene.ghost_q if ghost else None,
        "framerate": framerate,
    }


def html_page(
    result: Any,
    *,
    steps: int = 4,
    footprints: bool = True,
    ghost: bool = False,
    framerate: float | None = 60.0,
    title: str | None = None,
) -> str:
    """A self-contained page (offline) that plays a gait or simulation; the arguments are
    those of :func:`export_html`."""
    scene = _scene(result, steps)
    return html_page_trajectory(
        scene.urdf,
        scene.times,
        scene.q,
        title=title or f"pedexo: {type(result).__name__.lower()}",
        **_overlay_options(scene, footprints, ghost, framerate),
    )


def export_html(
    result: Any,
    path: str | os.PathLike[str],
    *,
    steps: int = 4,
    footprints: bool = True,
    ghost: bool = False,
    framerate: float | None = 60.0,
    title: str | None = None,
) -> pathlib.Path:
    """Write a self-contained page (offline, ``file://``) that plays a gait or simulation.

    Args:
        result: a :class:`~pedexo.Gait` (its step repeated ``steps`` times with alternating
            legs) or a :class:`~pedexo.simulation.Simulation`.
        path: the page to write (atomically).
        footprints: mark the stance foot of every step.
        ghost: overlay the normative reference gait (Schwartz et al. 2008) as a ghost.
        framerate: animation frame rate [1/s]; ``None``: one frame per sample.
    """
    out = pathlib.Path(path).expanduser().absolute()
    if not out.parent.is_dir():
        raise InvalidInputError("path", str(path), "a file in an existing directory")
    page = html_page(
        result, steps=steps, footprints=footprints, ghost=ghost, framerate=framerate, title=title
    )
    write_atomic(out, lambda stream: stream.write(page))
    return out


def notebook_html(result: Any, *, height: int = 420) -> str:
    """An ``<iframe>`` with the self-contained player of a gait or simulation, for a Jupyter
    cell (``_repr_html_``): no server stays running, the page plays offline."""
    page = html_page(result, framerate=30.0)
    return (
        f'<iframe srcdoc="{_html.escape(page, quote=True)}" style="width: 100%; '
        f'height: {int(height)}px; border: 0" sandbox="allow-scripts"></iframe>'
    )


def play(
    result: Any,
    *,
    steps: int = 4,
    footprints: bool = True,
    ghost: bool = False,
    framerate: float | None = 60.0,
    open_browser: bool = False,
) -> LoopbackViewer:
    """Play a gait or simulation live in the browser (server on 127.0.0.1; URL printed).

    Returns the :class:`LoopbackViewer`; ``close()`` it (or leave the ``with`` block) when done.
    """
    scene = _scene(result, steps)
    return play_trajectory(
        scene.urdf,
        scene.times,
        scene.q,
        open_browser=open_browser,
        **_overlay_options(scene, footprints, ghost, framerate),
    )
