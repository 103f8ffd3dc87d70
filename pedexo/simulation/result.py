"""The result of a closed-loop simulation, :class:`Simulation`: samples, steps, impacts,
outcome and the inputs that made it, saved to and loaded from a self-describing NPZ file."""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from .._files import jsonable, write_atomic
from .._lazy import viz
from .._loading import (
    ANGLE_BOUND,
    RATE_BOUND,
    BadFileError,
    bounded,
    check_format,
    float_array,
    increasing_times,
    number,
    require,
)
from .._version import __version__
from ..conventions import ACTUATED, COORDINATES, LEGS, UNITS
from ..dynamics import BipedModel, ankle_moments
from ..errors import PedexoError
from ..gait import Gait
from .events import OUTCOMES
from .metrics import SimulationMetrics
from .options import SimOptions
from .world import world_configurations

__all__ = ["FORMAT", "FORMAT_VERSION", "RunRecord", "Simulation", "build_simulation"]

FORMAT = "pedexo-simulation"
FORMAT_VERSION = 2
"""2: ``stance_free_acceleration`` and the outcomes ``ground_pulls`` / ``stance_liftoff`` (the
latter was F_N ≤ 0 in version 1, now the free acceleration); version 1 files still load."""


@dataclass
class RunRecord:
    """What one run of the hybrid loop collected (the raw material of a :class:`Simulation`).

    Attributes: sample times, states, held torques (or ``None``), step index per sample; the
    impact and push records; the contact episodes; outcome, failure time and detail;
    integrator statistics. ``u`` and ``force`` are filled at the end (all samples at once);
    ``ankle_moment`` per sample by the engines that measure it (MuJoCo), else ``None``.
    """

    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    u: Any = field(default_factory=list)
    force: Any = field(default_factory=list)
    free_acceleration: Any = field(default_factory=list)
    step: list = field(default_factory=list)
    impacts: list = field(default_factory=list)
    pushes: list = field(default_factory=list)
    contact_episodes: list = field(default_factory=list)
    outcome: str = "completed"
    failure_time: float | None = None
    detail: str = ""
    stats: dict = field(default_factory=dict)
    ankle_moment: Any = None


@dataclass(eq=False)
class Simulation(SimulationMetrics):
    """A closed-loop simulation: samples, steps, impacts, outcome and the inputs that made it.

    Attributes:
        t: sample times (N,) [s]; equal consecutive times at impacts and pushes (the states
            just before and just after).
        q, dq: pinned state (N, 5) [rad, rad/s] (torso pitch, stance hip, stance knee, swing
            hip, swing knee), relabelled at each impact.
        u: actuator torques (N, 4) [N·m] (stance hip, stance knee, swing hip, swing knee),
            after saturation, before friction; the held torques for a discrete controller.
        stance_force: stance-foot ground force (N, 2) [N] (x, z).
        stance_free_acceleration: the stance foot's acceleration with its contact removed
            (N, 2) [m/s²] (x, z): a_z < 0 means the foot presses on the ground, a_z > 0 that
            it would lift off on its own.
        stance_leg: physical stance leg per sample ("left"/"right").
        step: index of the step each sample belongs to (N,).
        impact_times, step_periods, step_lengths: per completed step (K,) [s, s, m]; step k
            runs from the previous impact (or t = 0) to ``impact_times[k]``.
        impact_impulses: (F^T, F^N) per impact (K, 2) [N·s]; impact_flags: (normal_ok,
            friction_ok, liftoff_ok) (K, 3); trailing_foot_velocities (K, 2) [m/s];
            pre_impact_states, post_impact_states: (K, 10) [rad, rad/s].
        push_records: the pushes (time, impulse, ground impulse, validity, states).
        contact_episodes: tolerated stance-contact violations (kind "stance_liftoff" or
            "stance_slip", start and end [s], step), see ``contact_grace`` of :func:`simulate`.
        outcome: one of ``OUTCOMES``; failure_time [s] (None when completed);
            failure_detail: what exactly failed.
        inputs: duration, options, controller (name, gains), gait summary, model facts.
        stats: integrator statistics. version: pedexo version.
        gait, model: the Gait and BipedModel (not saved; rebuilt from the file on load).
        trailing_force: a two-domain simulation's trailing-foot ground force (N, 2) [N] (x, z;
            0 in single support), ``None`` otherwise
            (:func:`~pedexo.simulation.double_support.simulate_double_support`).
        stance_ankle_moment: the moment the child's stance ankle carries (N,) [N·m]
            (plantarflexor +, :mod:`pedexo.dynamics.ankle`) as the engine measured it from its
            contact forces (a MuJoCo walk), ``None`` otherwise; :meth:`ankle_moments` gives it
            either way.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    stance_force: np.ndarray
    stance_free_acceleration: np.ndarray
    stance_leg: np.ndarray
    step: np.ndarray
    impact_times: np.ndarray
    step_periods: np.ndarray
    step_lengths: np.ndarray
    impact_impulses: np.ndarray
    impact_flags: np.ndarray
    trailing_foot_velocities: np.ndarray
    pre_impact_states: np.ndarray
    post_impact_states: np.ndarray
    push_records: list = field(default_factory=list)
    contact_episodes: list = field(default_factory=list)
    outcome: str = "completed"
    failure_time: float | None = None
    failure_detail: str = ""
    inputs: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    version: str = ""
    gait: Any = None
    model: Any = None
    trailing_force: np.ndarray | None = None
    stance_ankle_moment: np.ndarray | None = None

    def ankle_moments(self) -> np.ndarray:
        """The moment the child's stance ankle carries at the samples (N,) [N·m]: the engine's
        measurement (:attr:`stance_ankle_moment`), or under the stance force at the rigid
        model's contact point (:func:`pedexo.dynamics.ankle_moments`)."""
        if self.stance_ankle_moment is not None:
            return np.asarray(self.stance_ankle_moment, dtype=float)
        return ankle_moments(self.model, self.q, self.stance_force)

    def _repr_html_(self) -> str:
        """The walk playing in a Jupyter cell (a self-contained player; no server stays)."""
        return viz().notebook_html(self)

    # -- simple accessors ---------------------------------------------------------------
    @property
    def completed(self) -> bool:
        """True when the simulation ran to the end without a failure."""
        return self.outcome == "completed"

    @property
    def duration(self) -> float:
        """Simulated time [s] (up to the failure, if any)."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def step_speeds(self) -> np.ndarray:
        """Average speed per completed step (K,) [m/s]."""
        return self.step_lengths / self.step_periods

    @property
    def impacts(self) -> list[dict[str, Any]]:
        """One dict per impact: time, impulse, flags, validity, trailing-foot velocity."""
        out = []
        for k in range(len(self.impact_times)):
            flags = self.impact_flags[k]
            out.append(
                {
                    "time": float(self.impact_times[k]),
                    "impulse": self.impact_impulses[k].copy(),
                    "normal_ok": bool(flags[0]),
                    "friction_ok": bool(flags[1]),
                    "liftoff_ok": bool(flags[2]),
                    "valid": bool(flags.all()),
                    "trailing_foot_velocity": self.trailing_foot_velocities[k].copy(),
                }
            )
        return out

    def step_rows(self, k: int) -> np.ndarray:
        """Sample indices of step k, from its post-impact to its pre-impact row."""
        return np.flatnonzero(self.step == k)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the columns of ``u`` (and of ``q[:, 1:]``)."""
        return ACTUATED

    # -- playback -------------------------------------------------------------------------
    def world_trajectory(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (M,), q_pin (M, 7)): Pinocchio configurations in the world for playback.

        The stance foot sits at (x_k, 0), x_k accumulating the step lengths; the legs are
        mapped to their physical sides at each step; duplicate impact rows are dropped (the
        post-impact one kept). Columns follow the Pinocchio model's joint order
        ``model.model.names[1:]`` (root_x, root_z, root_pitch, left_hip, left_knee, right_hip,
        right_knee for pedexo's URDF).
        """
        keep = np.ones(len(self.t), dtype=bool)
        keep[:-1] = np.diff(self.t) > 0
        foot_x = np.concatenate([[0.0], np.cumsum(self.step_lengths)])
        return world_configurations(
            self.model, self.t[keep], self.q[keep], self.stance_leg[keep], foot_x[self.step[keep]]
        )

    # -- files ----------------------------------------------------------------------------
    _ARRAYS = (
        "t",
        "q",
        "dq",
        "u",
        "stance_force",
        "stance_free_acceleration",
        "stance_leg",
        "step",
        "impact_times",
        "step_periods",
        "step_lengths",
        "impact_impulses",
        "impact_flags",
        "trailing_foot_velocities",
        "pre_impact_states",
        "post_impact_states",
    )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an NPZ file (arrays + a JSON ``metadata`` entry + the gait and URDF texts),
        through a temporary file in the same folder and a rename."""
        target = Path(path)
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "pedexo_version": self.version,
            "units": UNITS,
            "coordinates": list(COORDINATES),
            "outcome": self.outcome,
            "failure_time": self.failure_time,
            "failure_detail": self.failure_detail,
            "inputs": self.inputs,
            "stats": self.stats,
            "push_records": self.push_records,
            "contact_episodes": self.contact_episodes,
        }
        arrays = {name: np.asarray(getattr(self, name)) for name in self._ARRAYS}
        arrays["metadata"] = np.array(json.dumps(jsonable(meta), allow_nan=False))
        if self.trailing_force is not None:
            arrays["trailing_force"] = np.asarray(self.trailing_force, dtype=float)
        if self.stance_ankle_moment is not None:
            arrays["stance_ankle_moment"] = np.asarray(self.stance_ankle_moment, dtype=float)
        if self.gait is not None:
            arrays["gait_json"] = np.array(json.dumps(jsonable(self.gait.to_dict())))
        if self.model is not None and self.model.urdf is not None:
            arrays["model_urdf"] = np.array(self.model.urdf)
            arrays["model_stance_leg"] = np.array(self.model.stance_leg)
        # numpy's stub types **kwds after its own keyword allow_pickle: bool, so mypy takes
        # any str-keyed dict for a possible allow_pickle; these keys are array names
        write_atomic(
            target,
            lambda stream: np.savez_compressed(stream, **arrays),  # type: ignore[arg-type]
            binary=True,
        )
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Simulation:
        """Read a file written by :meth:`save`, every entry checked (gait and model rebuilt
        from their texts); a bad file is a one-line :class:`InvalidInputError`."""
        source = os.fspath(path)
        contents = _read_npz(source)
        meta = _metadata(contents, source)
        n = len(float_array(contents.get("t"), "t", source, (None,)))
        if "stance_free_acceleration" not in contents:  # format version 1
            contents["stance_free_acceleration"] = np.full((n, 2), np.nan)
        arrays: dict[str, Any] = {}
        k = len(np.asarray(require(contents, "impact_times", source)))
        for name, shape in _SHAPES.items():
            full = tuple(n if d == "N" else k if d == "K" else cast(int, d) for d in shape)
            allow_nan = name in _UNMEASURED
            value = require(contents, name, source)
            arrays[name] = (
                np.asarray(value, dtype=float).reshape(full)
                if allow_nan and np.asarray(value).shape == full
                else float_array(value, name, source, full)
            )
        increasing_times(arrays["t"], "t", source, strict=False)
        bounded(arrays["q"], ANGLE_BOUND, "q", source, "rad")
        bounded(arrays["dq"], RATE_BOUND, "dq", source, "rad/s")
        stance = np.asarray(require(contents, "stance_leg", source))
        if stance.shape != (n,) or not set(stance.tolist()) <= set(LEGS):
            raise BadFileError(source, "stance_leg", f"({n},) of 'left'/'right'")
        step = np.asarray(require(contents, "step", source))
        if step.shape != (n,) or step.dtype.kind not in "iu" or np.any(np.diff(step) < 0):
            raise BadFileError(source, "step", f"({n},) non-decreasing step indices")
        flags = np.asarray(require(contents, "impact_flags", source))
        if flags.shape != (k, 3) or flags.dtype != bool:
            raise BadFileError(source, "impact_flags", f"({k}, 3) booleans")
        gait = None
        if "gait_json" in contents:
            try:
                gait_data = json.loads(str(contents["gait_json"]))
            except json.JSONDecodeError as error:
                raise BadFileError(source, "gait_json", f"JSON ({error.msg})") from None
            if not isinstance(gait_data, dict):
                raise BadFileError(source, "gait_json", "a JSON object")
            gait = Gait.from_dict(gait_data, f"{source} (gait_json)")
        model = None
        if "model_urdf" in contents:
            urdf = str(contents["model_urdf"])
            leg = str(contents.get("model_stance_leg", "left"))
            if leg not in LEGS:
                raise BadFileError(source, "model_stance_leg", "'left' or 'right'")
            if gait is not None and urdf == gait.urdf and leg == gait.model.stance_leg:
                model = gait.model
            else:
                try:
                    model = BipedModel.from_urdf(urdf, stance_leg=leg)
                except (PedexoError, RuntimeError, ValueError) as error:
                    raise BadFileError(source, "model_urdf", f"a pedexo URDF ({error})") from None
        if "trailing_force" in contents:
            arrays["trailing_force"] = float_array(
                contents["trailing_force"], "trailing_force", source, (n, 2)
            )
        if "stance_ankle_moment" in contents:
            arrays["stance_ankle_moment"] = float_array(
                contents["stance_ankle_moment"], "stance_ankle_moment", source, (n,)
            )
        return cls(
            **arrays,
            stance_leg=stance,
            step=step,
            impact_flags=flags,
            push_records=meta.get("push_records", []),
            contact_episodes=meta.get("contact_episodes", []),
            outcome=meta["outcome"],
            failure_time=meta.get("failure_time"),
            failure_detail=str(meta.get("failure_detail", "")),
            inputs=meta.get("inputs", {}),
            stats=meta.get("stats", {}),
            version=str(meta.get("pedexo_version", "")),
            gait=gait,
            model=model,
        )


_SHAPES: dict[str, tuple[int | str, ...]] = {
    "t": ("N",),
    "q": ("N", 5),
    "dq": ("N", 5),
    "u": ("N", 4),
    "stance_force": ("N", 2),
    "stance_free_acceleration": ("N", 2),
    "impact_times": ("K",),
    "step_periods": ("K",),
    "step_lengths": ("K",),
    "impact_impulses": ("K", 2),
    "trailing_foot_velocities": ("K", 2),
    "pre_impact_states": ("K", 10),
    "post_impact_states": ("K", 10),
}


_UNMEASURED = ("stance_free_acceleration", "trailing_foot_velocities")
"""Arrays that are NaN where the engine does not define them (a MuJoCo walk: both)."""


def _read_npz(source: str) -> dict[str, np.ndarray]:
    """The arrays of an NPZ file (no pickled objects), or a one-line error."""
    if not Path(source).is_file():
        raise PedexoError(f"cannot read {source}: no such file")
    try:
        with np.load(source, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise BadFileError(source, "contents", "a pedexo simulation (an NPZ archive)")
            return {k: data[k] for k in data.files}
    except BadFileError:
        raise
    except ValueError as error:
        if "pickle" in str(error):
            raise BadFileError(
                source, "contents", "plain arrays (this file holds pickled objects: refused)"
            ) from None
        raise BadFileError(source, "contents", "a pedexo simulation (an NPZ archive)") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError, UnicodeDecodeError):
        raise BadFileError(
            source, "contents", "a pedexo simulation (an NPZ archive; truncated or corrupt?)"
        ) from None


def _upgrade_version_1(meta: dict[str, Any]) -> None:
    """Version 1 called a stance normal force ≤ 0 ``stance_liftoff``; version 2 calls it
    ``ground_pulls`` (and ``stance_liftoff`` is the free acceleration pointing up)."""
    if meta.get("outcome") == "stance_liftoff":
        meta["outcome"] = "ground_pulls"
    for episode in meta.get("contact_episodes", []):
        if isinstance(episode, dict) and episode.get("kind") == "stance_liftoff":
            episode["kind"] = "ground_pulls"


def _metadata(contents: dict[str, np.ndarray], source: str) -> dict[str, Any]:
    text = require(contents, "metadata", source)
    try:
        meta = json.loads(str(text))
    except json.JSONDecodeError as error:
        raise BadFileError(source, "metadata", f"JSON ({error.msg})") from None
    if not isinstance(meta, dict):
        raise BadFileError(source, "metadata", "a JSON object")
    if check_format(meta, FORMAT, FORMAT_VERSION, source) == 1:
        _upgrade_version_1(meta)
    if meta.get("outcome") not in OUTCOMES:
        raise BadFileError(source, "outcome", f"one of {sorted(OUTCOMES)}")
    for key in ("inputs", "stats"):
        if not isinstance(meta.get(key, {}), dict):
            raise BadFileError(source, key, "a JSON object")
    for key in ("push_records", "contact_episodes"):
        if not isinstance(meta.get(key, []), list):
            raise BadFileError(source, key, "a JSON list")
    failure = meta.get("failure_time")
    if failure is not None:
        meta["failure_time"] = number(failure, "failure_time", source)
    return meta


def build_simulation(
    rec: RunRecord, model: BipedModel, gait: Gait, controller: Any, options: SimOptions
) -> Simulation:
    """The :class:`Simulation` of a run's record, with the inputs that made it."""
    n = len(rec.t)
    x = np.array(rec.x).reshape(n, 10)
    first = LEGS.index(model.stance_leg)
    step = np.array(rec.step, dtype=int)
    stance = np.array([LEGS[(first + k) % 2] for k in step], dtype="<U5")
    impacts = rec.impacts
    t_imp = np.array([i["time"] for i in impacts], dtype=float)
    starts = np.concatenate([[0.0], t_imp[:-1]]) if len(t_imp) else np.zeros(0)
    describe = getattr(controller, "describe", None)
    cinfo = (
        describe()
        if callable(describe)
        else {"name": getattr(controller, "__name__", type(controller).__name__)}
    )
    inputs = {
        "duration": options.duration,
        "options": options.to_dict(),
        "controller": cinfo,
        "gait": {
            "step_period": gait.step_period,
            "step_length": gait.step_length,
            "speed": gait.speed,
            "phase_range": list(gait.phase_range),
            "child": gait.child,
            "fit": gait.fit,
            "version": gait.version,
        },
        "model": {"stance_leg": model.stance_leg, "same_as_gait": model.urdf == gait.urdf},
        "initial_state": rec.x[0].tolist() if n else None,
    }
    return Simulation(
        t=np.array(rec.t, dtype=float),
        q=x[:, :5].copy(),
        dq=x[:, 5:].copy(),
        u=np.asarray(rec.u, dtype=float).reshape(n, 4),
        stance_force=np.asarray(rec.force, dtype=float).reshape(n, 2),
        stance_free_acceleration=np.asarray(rec.free_acceleration, dtype=float).reshape(n, 2),
        stance_leg=stance,
        step=step,
        impact_times=t_imp,
        step_periods=t_imp - starts,
        step_lengths=np.array([i["step_length"] for i in impacts], dtype=float),
        impact_impulses=np.array([i["impulse"] for i in impacts], dtype=float).reshape(-1, 2),
        impact_flags=np.array(
            [[i["normal_ok"], i["friction_ok"], i["liftoff_ok"]] for i in impacts], dtype=bool
        ).reshape(-1, 3),
        trailing_foot_velocities=np.array(
            [i["trailing_foot_velocity"] for i in impacts], dtype=float
        ).reshape(-1, 2),
        pre_impact_states=np.array([i["x_minus"] for i in impacts], float).reshape(-1, 10),
        post_impact_states=np.array([i["x_plus"] for i in impacts], float).reshape(-1, 10),
        push_records=[
            {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in p.items()}
            for p in rec.pushes
        ],
        contact_episodes=[e.to_dict() for e in rec.contact_episodes],
        outcome=rec.outcome,
        failure_time=rec.failure_time,
        failure_detail=rec.detail,
        inputs=inputs,
        stats=rec.stats,
        version=__version__,
        gait=gait,
        model=model,
        stance_ankle_moment=rec.ankle_moment,
    )
