"""Export a gait or a simulation for other tools: OpenSim motion (.mot), CSV and MATLAB (.mat).

One verb, :func:`export`. A :class:`~pedexo.Gait` (one step of the pinned model) is exported as
``steps`` repetitions with alternating legs, each stance foot where the previous swing foot
landed (as :func:`pedexo.simulation.gait_world_trajectory` places it); a
:class:`~pedexo.Simulation` as it walked (up to its failure, if any). Either way the rows are the
whole walk in the world frame with the legs named by their **physical** side (left, right), not
by role (stance, swing), and the duplicated sample at each impact (or push) is dropped, the
post-event one kept, so that time increases strictly. :func:`walk_table` returns those columns.

Conventions of pedexo (:mod:`pedexo.conventions`): x forward, y left, z up; every joint rotates
about +y, so hip extension, knee flexion and forward trunk pitch are positive; the hip angle is
the thigh relative to the torso (HAT: head, arms, trunk and pelvis in one link), the knee angle
the shank relative to the thigh, 0 when straight; ``hip_x``/``hip_z`` is the hip joint centre
(the origin of the torso link, the Pinocchio ``root_x``/``root_z`` coordinates of
:func:`pedexo.simulation.world.world_configurations`), the ground at z = 0.

OpenSim (.mot). The coordinates are those of gait2392 (Delp et al., IEEE Trans. Biomed. Eng.
37(8):757-767, 1990; Anderson & Pandy, 1999), and of its planar version gait10dof18musc, as
defined in ``Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim`` and
``Models/Gait10dof18musc/gait10dof18musc.osim`` of github.com/opensim-org/opensim-models:

* OpenSim's ground frame is x forward, y up, z to the right, so pedexo's (x, y, z) is OpenSim's
  (x, −z, y) and a rotation about pedexo's +y is a rotation about OpenSim's −z;
* ``pelvis_tilt`` is the ``ground_pelvis`` rotation about +z (axis ``0 0 1``): positive tilts
  the pelvis's forward axis up, i.e. a **posterior** tilt (backward lean);
  ``pelvis_tilt = −torso_pitch`` (a forward-leaning trunk has a negative tilt). pedexo's torso
  is pelvis and trunk in one: the export leaves ``lumbar_extension`` at its default 0;
* ``hip_flexion_r/l`` is the femur's rotation about the pelvis's +z (axis ``0 0 1``), positive
  in flexion: ``hip_flexion = −hip`` (pedexo's hip is positive in extension);
* ``knee_angle_r/l`` is the tibia's rotation about the femur's +z (axis ``0 0 1``), range
  −2.0944…0.17453 rad (−120°…10°): negative in flexion, ``knee_angle = −knee``;
* ``pelvis_tx``/``pelvis_ty`` are the forward position and height of the **hip joint centre**
  (pedexo's ``hip_x``/``hip_z``), not of OpenSim's pelvis origin (in the unscaled gait2392 the
  hip centres sit at (−0.0707, −0.0661, ±0.0835) m in the pelvis frame); ``pelvis_ty`` is the
  height above pedexo's point feet (the ground at 0). The coordinates not written
  (``pelvis_tz``, ``pelvis_list``, ``pelvis_rotation``, hip ad/abduction and rotation, ankles,
  ``lumbar_extension``) keep the model's defaults.

``opensim_model="rajagopal2016"`` writes the knee as in ``Models/Rajagopal/Rajagopal2016.osim``
(Rajagopal et al., IEEE Trans. Biomed. Eng. 63(10):2068-2079, 2016), whose ``knee_angle_r/l``
range 0…2.0944 rad is positive in flexion: ``knee_angle = +knee``; its pelvis and hip
coordinates are those of gait2392 (both rotations about +z).

The .mot file is an OpenSim Storage file with a version-1 header (the name, ``version=1``,
``nRows``, ``nColumns`` counting the time column, ``inDegrees=yes``, ``endheader``), then one
tab-separated line of column labels and the rows; angles in degrees, positions in metres.
OpenSim reads further ``key=value`` header lines as metadata (opensim-core's
``STOFileAdapter``/``DelimFileAdapter``), which carry the provenance here.

The CSV file (SI units, pedexo signs, one header row, no comment row so that
``pandas.read_csv(path)`` reads it without options) and the MATLAB file (the same columns as
N × 1 arrays, plus ``columns``, ``units``, ``coordinates`` and ``provenance``) are described in
``docs/formats.md``, with the columns of :data:`COLUMNS`.
"""

from __future__ import annotations

import csv
import os
import re
from pathlib import Path
from typing import IO, Any

import numpy as np
import scipy.io

from ._files import write_atomic
from ._version import __version__
from .conventions import LEGS, MOTORS, ROOT_JOINTS, leg_joints
from .errors import InvalidInputError, OutOfRangeError
from .gait import Gait
from .gait.gait import FORMAT as GAIT_FORMAT
from .gait.gait import FORMAT_VERSION as GAIT_FORMAT_VERSION
from .simulation import Simulation
from .simulation.result import FORMAT as SIMULATION_FORMAT
from .simulation.result import FORMAT_VERSION as SIMULATION_FORMAT_VERSION
from .simulation.world import world_configurations

__all__ = [
    "COLUMNS",
    "DEFAULT_STEPS",
    "FORMATS",
    "MAX_STEPS",
    "MOT_COLUMNS",
    "OPENSIM_MODELS",
    "export",
    "export_format",
    "walk_table",
]

FORMATS: tuple[str, ...] = ("mot", "csv", "mat")
"""The export formats, named as their file suffixes."""

OPENSIM_MODELS: tuple[str, ...] = ("gait2392", "rajagopal2016")
"""The OpenSim models whose knee sign the .mot file can follow (see the module docstring)."""

DEFAULT_STEPS = 4
"""Steps a :class:`~pedexo.Gait` is repeated for, when not given."""

MAX_STEPS = 1000
"""Most steps a :class:`~pedexo.Gait` can be repeated for."""

MOT_COLUMNS: tuple[str, ...] = (
    "time",
    "pelvis_tilt",
    "pelvis_tx",
    "pelvis_ty",
    "hip_flexion_r",
    "hip_flexion_l",
    "knee_angle_r",
    "knee_angle_l",
)
"""Columns of the .mot file, OpenSim coordinate names (time [s], angles [deg], positions [m])."""

_ANGLE = "rotation about +y (y left)"
COLUMNS: dict[str, tuple[str, str]] = {
    "time": ("s", "time from the start of the walk"),
    "step": ("-", "index of the step (0 first); a step starts just after an impact"),
    "stance_leg": ("-", "the physical stance leg, 'left' or 'right'"),
    "hip_x": ("m", "hip joint centre, forward position in the world (first stance foot at 0)"),
    "hip_z": ("m", "hip joint centre, height above the ground (z = 0)"),
    "torso_pitch": ("rad", f"torso (HAT) pitch to the vertical, forward positive ({_ANGLE})"),
    "left_hip": ("rad", f"left thigh to the torso, extension positive ({_ANGLE})"),
    "left_knee": ("rad", f"left shank to the thigh, flexion positive ({_ANGLE})"),
    "right_hip": ("rad", f"right thigh to the torso, extension positive ({_ANGLE})"),
    "right_knee": ("rad", f"right shank to the thigh, flexion positive ({_ANGLE})"),
    "torso_pitch_rate": ("rad/s", "time derivative of torso_pitch"),
    "left_hip_rate": ("rad/s", "time derivative of left_hip"),
    "left_knee_rate": ("rad/s", "time derivative of left_knee"),
    "right_hip_rate": ("rad/s", "time derivative of right_hip"),
    "right_knee_rate": ("rad/s", "time derivative of right_knee"),
    "left_hip_torque": ("N·m", "torque of the left hip motor on the thigh, same sign as left_hip"),
    "left_knee_torque": ("N·m", "torque of the left knee motor on the shank, as left_knee"),
    "right_hip_torque": ("N·m", "torque of the right hip motor on the thigh, as right_hip"),
    "right_knee_torque": ("N·m", "torque of the right knee motor on the shank, as right_knee"),
    "stance_force_x": ("N", "ground force on the stance foot, forward component"),
    "stance_force_z": ("N", "ground force on the stance foot, vertical component (up)"),
}
"""The columns of :func:`walk_table` (and of the CSV and MAT files), in order: (unit, meaning).

Torques are those the motors apply (after saturation, before the actuator friction; the held
torques of a discrete controller). A Gait and a Simulation have the same columns.
"""

_WORLD = ("hip_x", "hip_z", "torso_pitch")


def _positive_steps(steps: Any) -> int:
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)):
        raise InvalidInputError("steps", steps, f"a whole number of steps in [1, {MAX_STEPS}]")
    OutOfRangeError.check("steps", int(steps), 1, MAX_STEPS)
    return int(steps)


def _gait_rows(gait: Gait, steps: Any) -> dict[str, np.ndarray]:
    """Pinned rows of ``steps`` repetitions of the gait's step (pre-impact rows dropped)."""
    k_max = DEFAULT_STEPS if steps is None else _positive_steps(steps)
    model = gait.model
    first = LEGS.index(model.stance_leg)
    n = len(gait.t)
    T, L = gait.step_period, gait.step_length
    parts: dict[str, list] = {k: [] for k in ("t", "q", "dq", "u", "f", "leg", "step", "x")}
    for k in range(k_max):
        rows = slice(0, n if k == k_max - 1 else n - 1)
        m = len(gait.t[rows])
        parts["t"].append(gait.t[rows] - gait.t[0] + k * T)
        parts["q"].append(gait.q[rows])
        parts["dq"].append(gait.dq[rows])
        parts["u"].append(gait.u[rows])
        parts["f"].append(gait.stance_force[rows])
        parts["leg"].append(np.full(m, LEGS[(first + k) % 2]))
        parts["step"].append(np.full(m, k))
        parts["x"].append(np.full(m, k * L))
    return {name: np.concatenate(values) for name, values in parts.items()}


def _simulation_rows(sim: Simulation, steps: Any) -> dict[str, np.ndarray]:
    """Pinned rows of the simulation, the first of each pair of equal times dropped."""
    if steps is not None:
        raise InvalidInputError(
            "steps", steps, "None for a Simulation (it is exported as it walked)"
        )
    if sim.model is None:
        raise InvalidInputError(
            "simulation", "without a model", "a Simulation with its model (simulate's result)"
        )
    if len(sim.t) == 0:
        raise InvalidInputError("simulation", "no samples", "a Simulation with samples")
    keep = np.ones(len(sim.t), dtype=bool)
    keep[:-1] = np.diff(sim.t) > 0  # the post-impact (post-push) row of equal times is kept
    foot_x = np.concatenate([[0.0], np.cumsum(sim.step_lengths)])
    step = np.asarray(sim.step, dtype=int)[keep]
    return {
        "t": np.asarray(sim.t, dtype=float)[keep],
        "q": np.asarray(sim.q, dtype=float)[keep],
        "dq": np.asarray(sim.dq, dtype=float)[keep],
        "u": np.asarray(sim.u, dtype=float)[keep],
        "f": np.asarray(sim.stance_force, dtype=float)[keep],
        "leg": np.asarray(sim.stance_leg).astype(str)[keep],
        "step": step,
        "x": foot_x[step],
    }


def _by_side(by_role: np.ndarray, legs: np.ndarray) -> dict[str, np.ndarray]:
    """Columns (stance hip, stance knee, swing hip, swing knee) → physical motors."""
    out = {name: np.empty(len(legs)) for name in MOTORS}
    for leg in LEGS:
        rows = legs == leg
        for k, name in enumerate(leg_joints(leg)):
            out[name][rows] = by_role[rows, k]
    return out


def walk_table(result: Gait | Simulation, *, steps: int | None = None) -> dict[str, np.ndarray]:
    """The whole walk of ``result`` as the columns of :data:`COLUMNS` (each (M,), SI units).

    Args:
        result: a :class:`~pedexo.Gait` (repeated for ``steps`` steps, default
            :data:`DEFAULT_STEPS`, legs alternating from ``gait.model.stance_leg``) or a
            :class:`~pedexo.Simulation` (as it walked; ``steps`` must be None).

    Time increases strictly: the pre-impact sample of each impact (and the pre-push sample of
    each push) is dropped and the one just after kept. Legs are named by their physical side.
    """
    if isinstance(result, Gait):
        rows = _gait_rows(result, steps)
        model = result.model
    elif isinstance(result, Simulation):
        rows = _simulation_rows(result, steps)
        model = result.model
    else:
        raise InvalidInputError("result", type(result).__name__, "a pedexo Gait or Simulation")
    legs = rows["leg"]
    bad = sorted(set(legs.tolist()) - set(LEGS))
    if bad:
        raise InvalidInputError("stance_leg", bad[0], "'left' or 'right'")
    t, q_pin = world_configurations(model, rows["t"], rows["q"], legs, rows["x"])
    pm = model.model
    index = {name: pm.joints[pm.getJointId(name)].idx_q for name in (*ROOT_JOINTS, *MOTORS)}
    table: dict[str, np.ndarray] = {"time": t, "step": rows["step"], "stance_leg": legs}
    for column, joint in zip(_WORLD, ROOT_JOINTS):
        table[column] = q_pin[:, index[joint]].copy()
    for name in MOTORS:
        table[name] = q_pin[:, index[name]].copy()
    rates = _by_side(rows["dq"][:, 1:], legs)
    torques = _by_side(rows["u"], legs)
    table["torso_pitch_rate"] = rows["dq"][:, 0].copy()
    table.update({f"{name}_rate": rates[name] for name in MOTORS})
    table.update({f"{name}_torque": torques[name] for name in MOTORS})
    table["stance_force_x"] = rows["f"][:, 0].copy()
    table["stance_force_z"] = rows["f"][:, 1].copy()
    assert tuple(table) == tuple(COLUMNS)
    return table


def _opensim_columns(table: dict[str, np.ndarray], opensim_model: str) -> dict[str, np.ndarray]:
    """The :data:`MOT_COLUMNS` of a :func:`walk_table` (degrees and metres, OpenSim signs)."""
    knee_sign = -1.0 if opensim_model == "gait2392" else 1.0
    deg = np.degrees
    return {
        "time": table["time"],
        "pelvis_tilt": -deg(table["torso_pitch"]),
        "pelvis_tx": table["hip_x"],
        "pelvis_ty": table["hip_z"],
        "hip_flexion_r": -deg(table["right_hip"]),
        "hip_flexion_l": -deg(table["left_hip"]),
        "knee_angle_r": knee_sign * deg(table["right_knee"]),
        "knee_angle_l": knee_sign * deg(table["left_knee"]),
    }


def _provenance(result: Gait | Simulation, steps: int | None) -> dict[str, Any]:
    out: dict[str, Any] = {"pedexo_version": __version__}
    if isinstance(result, Gait):
        out["source_format"] = GAIT_FORMAT
        out["source_format_version"] = GAIT_FORMAT_VERSION
        out["steps"] = DEFAULT_STEPS if steps is None else int(steps)
    else:
        out["source_format"] = SIMULATION_FORMAT
        out["source_format_version"] = SIMULATION_FORMAT_VERSION
        out["outcome"] = result.outcome
    out["source_pedexo_version"] = result.version or "unknown"
    return out


def _number(value: Any) -> str:
    return repr(float(value))


def _write_mot(
    stream: IO[str], name: str, columns: dict[str, np.ndarray], header: dict[str, Any]
) -> None:
    n = len(columns["time"])
    lines = [name, "version=1", f"nRows={n}", f"nColumns={len(columns)}", "inDegrees=yes"]
    lines += [f"{key}={value}" for key, value in header.items()]
    lines += ["endheader", "\t".join(columns)]
    stream.write("\n".join(lines) + "\n")
    cells = [[_number(v) for v in values] for values in columns.values()]
    stream.writelines("\t".join(row) + "\n" for row in zip(*cells))


def _write_csv(stream: IO[str], table: dict[str, np.ndarray]) -> None:
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(table)
    cells = [
        values.tolist() if values.dtype.kind in "iU" else [_number(v) for v in values]
        for values in table.values()
    ]
    writer.writerows(zip(*cells))


def _write_mat(stream: IO[bytes], table: dict[str, np.ndarray], provenance: dict) -> None:
    data: dict[str, Any] = {}
    for name, values in table.items():
        data[name] = np.array(values.tolist(), dtype=object) if name == "stance_leg" else values
    data["columns"] = np.array(list(table), dtype=object)
    data["units"] = {name: unit for name, (unit, _) in COLUMNS.items()}
    data["coordinates"] = {name: meaning for name, (_, meaning) in COLUMNS.items()}
    data["provenance"] = {key: str(value) for key, value in provenance.items()}
    scipy.io.savemat(stream, data, oned_as="column", do_compression=True)


def export_format(path: str | os.PathLike[str], format: str | None = None) -> str:
    """The format :func:`export` writes to ``path``: ``format``, or by default the suffix of
    ``path``; an :class:`InvalidInputError` for an unknown format or a suffix of another
    format (a MAT file named ``.csv``; ``walk.txt`` with format ``"csv"`` is fine)."""
    path = Path(path)
    allowed = ", ".join(repr(f) for f in FORMATS)
    suffix = path.suffix.lower().lstrip(".")
    if format is None:
        if suffix not in FORMATS:
            raise InvalidInputError(
                "format",
                path.suffix or str(path),
                f"a path ending in .mot, .csv or .mat, or format one of {allowed}",
            )
        return suffix
    if not isinstance(format, str) or format.lower().lstrip(".") not in FORMATS:
        raise InvalidInputError("format", format, f"one of {allowed}")
    kind = format.lower().lstrip(".")
    if suffix in FORMATS and suffix != kind:
        raise InvalidInputError(
            "path", str(path), f"a file name ending in .{kind} (the format {kind!r} written)"
        )
    return kind


def export(
    result: Gait | Simulation,
    path: str | os.PathLike[str],
    format: str | None = None,
    *,
    steps: int | None = None,
    opensim_model: str = "gait2392",
) -> Path:
    """Write the walk of a gait or a simulation as an OpenSim .mot, a CSV or a MATLAB .mat file.

    Args:
        result: a :class:`~pedexo.Gait` or a :class:`~pedexo.Simulation`.
        path: the file to write (through a temporary file and a rename: no half-written file).
        format: ``"mot"``, ``"csv"`` or ``"mat"``; by default the suffix of ``path``.
        steps: steps a Gait is repeated for (default :data:`DEFAULT_STEPS`, at most
            :data:`MAX_STEPS`); must be None for a Simulation.
        opensim_model: the knee sign of the .mot file, ``"gait2392"`` (flexion negative, also
            gait2354 and gait10dof18musc) or ``"rajagopal2016"`` (flexion positive); see the
            module docstring for every convention and its source.

    Returns:
        The path written.

    Raises:
        InvalidInputError: ``result``, ``format``, ``steps`` or ``opensim_model`` not allowed.
        OutOfRangeError: ``steps`` outside [1, MAX_STEPS].
        PedexoError: the file cannot be written.
    """
    target = Path(path)
    kind = export_format(target, format)
    if opensim_model not in OPENSIM_MODELS:
        allowed = ", ".join(repr(m) for m in OPENSIM_MODELS)
        raise InvalidInputError("opensim_model", opensim_model, f"one of {allowed}")
    table = walk_table(result, steps=steps)
    provenance = _provenance(result, steps)
    if kind == "mot":
        header = {**provenance, "opensim_model": opensim_model}
        header["pelvis_translation"] = "hip_joint_centre"
        name = re.sub(r"[=\s]+", "_", target.stem) or "pedexo"
        columns = _opensim_columns(table, opensim_model)
        return write_atomic(target, lambda stream: _write_mot(stream, name, columns, header))
    if kind == "csv":
        return write_atomic(target, lambda stream: _write_csv(stream, table))
    return write_atomic(target, lambda stream: _write_mat(stream, table, provenance), binary=True)
