"""An optimized periodic gait: the zero-dynamics manifold as phase-based references (16).

A :class:`Gait` holds one step of the pinned model (rows in time), the manifold h(s) of the
actuated joints over the normalized phase s ∈ [0, 1], the bounds and options that made it and
the solver statistics. It saves to, and loads from, a self-describing JSON file.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import trapezoid
from scipy.interpolate import CubicHermiteSpline

from .._files import jsonable, write_text_atomic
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
    read_json_object,
    require,
)
from ..conventions import COORDINATES, DEFAULT_GROUND_FRICTION, UNITS
from ..dynamics import BipedModel
from ..errors import PedexoError
from .options import GaitOptions

__all__ = ["FORMAT", "FORMAT_VERSION", "Gait"]

FORMAT = "pedexo-gait"
FORMAT_VERSION = 1
_ARRAYS = ("t", "q", "dq", "ddq", "u", "stance_force", "reference")
_CHILD_NUMBERS = ("height", "mass", "age", "thigh_length", "shank_length", "hip_width")
"""The child's numbers a gait file records (each a positive number, or null when unknown)."""

_ARRAY_WIDTHS = {"q": 5, "dq": 5, "ddq": 5, "u": 4, "stance_force": 2, "reference": 4}


@dataclass(eq=False)
class Gait:
    """One step of a periodic gait of the pinned model and its zero-dynamics manifold.

    Attributes:
        t: sample times (n,) [s], 0 at the step's start (just after an impact).
        q, dq, ddq: pinned coordinates (n, 5) [rad], velocities [rad/s], accelerations.
        u: torques of the 4 actuated joints (n, 4) [N·m] (stance hip, stance knee, swing hip,
            swing knee).
        stance_force: ground reaction on the stance foot (n, 2) [N] (x, z).
        reference: the reference angles tracked at the samples (n, 4) [rad].
        impulse: impact impulse at the step's end (F^T, F^N) [N·s].
        trailing_liftoff_velocity: vertical velocity of the trailing foot just after the
            impact [m/s].
        urdf: the URDF of the model the gait was optimized for.
        child, fit: the child and frame settings (as dicts).
        options: optimizer options; bounds: the spatiotemporal bounds used.
        stats: solver statistics (status, iterations, times, objective, constraint violation).
        verification: open-loop check of the collocation solution (max joint error [deg]).
        version: pedexo version that made it.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    stance_force: np.ndarray
    reference: np.ndarray
    impulse: np.ndarray
    trailing_liftoff_velocity: float
    urdf: str
    child: dict[str, Any] = field(default_factory=dict)
    fit: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    bounds: dict[str, Any] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    verification: dict[str, Any] = field(default_factory=dict)
    version: str = ""

    # -- spatiotemporal figures ---------------------------------------------------------
    @property
    def step_period(self) -> float:
        """Duration of the step [s]."""
        return float(self.t[-1] - self.t[0])

    @functools.cached_property
    def _model(self) -> BipedModel:
        return BipedModel.from_urdf(self.urdf)

    @property
    def model(self) -> BipedModel:
        """The :class:`~pedexo.BipedModel` of :attr:`urdf` (built on first use)."""
        return self._model

    @functools.cached_property
    def theta(self) -> np.ndarray:
        """Phase variable θ (hip x relative to the stance foot) at the samples (n,) [m]."""
        return np.array([self.model.phase_variable(q) for q in self.q])

    @property
    def step_length(self) -> float:
        """Swing-foot horizontal position at impact, relative to the stance foot [m]."""
        return float(self.model.swing_foot(self.q[-1])[0])

    @property
    def speed(self) -> float:
        """Average forward speed, step length over step period [m/s]."""
        return self.step_length / self.step_period

    @property
    def phase_range(self) -> tuple[float, float]:
        """(θ_min, θ_max) of equation (16): θ at the step's start and end [m]."""
        return float(self.theta[0]), float(self.theta[-1])

    def phase(self, q: np.ndarray) -> float:
        """Normalized phase s(q) = (θ(q) − θ_min) / (θ_max − θ_min) (16)."""
        low, high = self.phase_range
        return (self.model.phase_variable(q) - low) / (high - low)

    @property
    def s(self) -> np.ndarray:
        """Normalized phase at the samples (n,)."""
        low, high = self.phase_range
        return (self.theta - low) / (high - low)

    # -- the manifold -------------------------------------------------------------------
    @functools.cached_property
    def _spline(self) -> CubicHermiteSpline:
        low, high = self.phase_range
        theta_dot = np.array([self.model.hip(q, dq)[1][0] for q, dq in zip(self.q, self.dq)])
        s_dot = theta_dot / (high - low)
        return CubicHermiteSpline(self.s, self.q[:, 1:], self.dq[:, 1:] / s_dot[:, None])

    def h(self, s: float | np.ndarray) -> np.ndarray:
        """Desired actuated joint angles h(s) (..., 4) [rad] on the manifold (16)."""
        return self._spline(s)

    def dh(self, s: float | np.ndarray) -> np.ndarray:
        """dh/ds (..., 4) [rad]."""
        return self._spline(s, 1)

    def d2h(self, s: float | np.ndarray) -> np.ndarray:
        """d²h/ds² (..., 4) [rad]."""
        return self._spline(s, 2)

    # -- results ------------------------------------------------------------------------
    def rms_to_reference(self) -> np.ndarray:
        """RMS difference of the actuated joints to the reference (4,) [deg]."""
        e = self.q[:, 1:] - self.reference
        return np.degrees(np.sqrt(np.mean(e**2, axis=0)))

    def peak_torques(self) -> np.ndarray:
        """Peak |u| per actuated joint (4,) [N·m]."""
        return np.max(np.abs(self.u), axis=0)

    def rms_torques(self) -> np.ndarray:
        """RMS torque per actuated joint over the step (4,) [N·m]."""
        return np.sqrt(trapezoid(self.u**2, self.t, axis=0) / self.step_period)

    @functools.cached_property
    def free_foot_accelerations(self) -> np.ndarray:
        """The stance foot's acceleration with its contact removed at the samples (n, 2)
        [m/s²] (x, z): a_z < 0, the foot presses on the ground; a_z > 0, it would lift off on
        its own (see :meth:`pedexo.BipedModel.free_foot_acceleration`)."""
        model = self.model
        return np.array(
            [model.free_foot_acceleration(q, dq, u) for q, dq, u in zip(self.q, self.dq, self.u)]
        )

    def contact_margins(self, friction: float | None = None) -> dict[str, float]:
        """The contact at the samples and the impact, against the ground's μ (default the
        gait's ``friction`` option): the smallest and largest normal force [N] and in body
        weights, the friction margin μF_z − |F_x| [N], the largest |F_x|/F_z, the largest free
        normal acceleration of the stance foot [m/s²] (the lift-off margin is its negative),
        and the impulse margins and the trailing foot's lift-off velocity of the impact."""
        default = self.options.get("friction", DEFAULT_GROUND_FRICTION)
        mu = float(default if friction is None else friction)
        fx, fz = self.stance_force[:, 0], self.stance_force[:, 1]
        weight = self.model.total_mass * self.model.g
        it, inn = self.impulse
        return {
            "min_normal_force": float(fz.min()),
            "min_normal_force_bw": float(fz.min() / weight),
            "max_normal_force_bw": float(fz.max() / weight),
            "min_friction_margin": float(np.min(mu * fz - np.abs(fx))),
            "max_friction_ratio": float(np.max(np.abs(fx) / np.maximum(fz, 1e-12))),
            "max_free_normal_acceleration": float(np.max(self.free_foot_accelerations[:, 1])),
            "impulse_normal": float(inn),
            "impulse_friction_margin": float(mu * inn - abs(it)),
            "trailing_liftoff_velocity": float(self.trailing_liftoff_velocity),
        }

    def contact_valid(self) -> bool:
        """True when the stance contact is unambiguous at every sample and the impact is
        valid: the ground pushes, the force is inside the ground's cone, the foot does not want
        to lift off, and the impact pushes inside the cone with the trailing foot lifting."""
        m = self.contact_margins()
        return (
            m["min_normal_force"] > 0
            and m["min_friction_margin"] >= 0
            and m["max_free_normal_acceleration"] < 0
            and m["impulse_normal"] > 0
            and m["impulse_friction_margin"] >= 0
            and m["trailing_liftoff_velocity"] > 0
        )

    def summary(self) -> dict[str, Any]:
        """The gait's figures, JSON-ready: spatiotemporal values and their bounds, tracking,
        torques, contact margins, solver statistics and the open-loop check."""
        return {
            "step_period": self.step_period,
            "step_length": self.step_length,
            "speed": self.speed,
            "bounds": self.bounds,
            "rms_to_reference_deg": self.rms_to_reference().tolist(),
            "peak_torques": self.peak_torques().tolist(),
            "rms_torques": self.rms_torques().tolist(),
            "contact": self.contact_margins(),
            "options": self.options,
            "stats": self.stats,
            "verification": self.verification,
            "child": self.child,
            "fit": self.fit,
            "pedexo_version": self.version,
        }

    def _repr_html_(self) -> str:
        """The gait playing in a Jupyter cell (a self-contained player; no server stays)."""
        return viz().notebook_html(self)

    # -- files --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict with every array, the inputs and the statistics."""
        out: dict[str, Any] = {"format": FORMAT, "format_version": FORMAT_VERSION}
        out["pedexo_version"] = self.version
        out["units"] = UNITS
        out["coordinates"] = list(COORDINATES)
        for name in _ARRAYS:
            out[name] = np.asarray(getattr(self, name)).tolist()
        out["impulse"] = np.asarray(self.impulse).tolist()
        out["trailing_liftoff_velocity"] = self.trailing_liftoff_velocity
        summary = {
            "step_period": self.step_period,
            "step_length": self.step_length,
            "speed": self.speed,
        }
        for key in ("child", "fit", "options", "bounds", "stats", "verification"):
            out[key] = getattr(self, key)
        out["summary"] = summary
        out["urdf"] = self.urdf
        return out

    def save(self, path: str | Path) -> Path:
        """Write the gait as JSON (through a temporary file, then a rename)."""
        text = json.dumps(jsonable(self.to_dict()), indent=1, allow_nan=False)
        return write_text_atomic(text + "\n", path)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "gait") -> Gait:
        """Inverse of :meth:`to_dict`, with every entry checked (one-line errors naming
        ``source``, the entry and what was expected)."""
        check_format(data, FORMAT, FORMAT_VERSION, source)
        t = float_array(require(data, "t", source), "t", source, (None,))
        n = len(t)
        increasing_times(t, "t", source)
        arrays: dict[str, Any] = {"t": t}
        for name, width in _ARRAY_WIDTHS.items():
            arrays[name] = float_array(require(data, name, source), name, source, (n, width))
        bounded(arrays["q"], ANGLE_BOUND, "q", source, "rad")
        bounded(arrays["dq"], RATE_BOUND, "dq", source, "rad/s")
        urdf = require(data, "urdf", source)
        if not isinstance(urdf, str) or "<robot" not in urdf:
            raise BadFileError(source, "urdf", "the URDF text of a pedexo model")
        dicts: dict[str, Any] = {}
        for key in ("child", "fit", "options", "bounds", "stats", "verification"):
            value = data.get(key, {})
            if not isinstance(value, dict):
                raise BadFileError(source, key, "a JSON object")
            dicts[key] = value
        for key, value in dicts["child"].items():
            known = key in _CHILD_NUMBERS and value is not None
            if known and number(value, f"child.{key}", source) <= 0:
                raise BadFileError(source, f"child.{key}", "a positive number")
        try:  # an older file's (or an edited file's) options are checked as new ones are
            GaitOptions.from_dict(dicts["options"]).validated()
        except (PedexoError, TypeError, ValueError) as error:
            raise BadFileError(source, "options", f"valid gait options ({error})") from None
        version = data.get("pedexo_version", "")
        gait = cls(
            **arrays,
            impulse=float_array(require(data, "impulse", source), "impulse", source, (2,)),
            trailing_liftoff_velocity=number(
                require(data, "trailing_liftoff_velocity", source),
                "trailing_liftoff_velocity",
                source,
            ),
            urdf=urdf,
            version=version if isinstance(version, str) else str(version),
            **dicts,
        )
        try:
            low, high = gait.phase_range  # builds the model from the URDF
        except PedexoError as error:
            raise BadFileError(source, "urdf", f"a pedexo URDF ({error})") from None
        except (RuntimeError, ValueError) as error:
            raise BadFileError(source, "urdf", f"a URDF Pinocchio reads ({error})") from None
        if not high > low:
            raise BadFileError(source, "q", "a step whose hip moves forward over the stance foot")
        falls = np.flatnonzero(np.diff(gait.theta) <= 0)
        if falls.size:  # the manifold h(s) needs the phase to rise from sample to sample
            raise BadFileError(
                source,
                f"q[{falls[0] + 1}]",
                "a step whose phase (hip over the stance foot) rises at every sample",
            )
        return gait

    @classmethod
    def load(cls, path: str | Path) -> Gait:
        """Read a gait written by :meth:`save` (every entry checked, see :meth:`from_dict`)."""
        return cls.from_dict(read_json_object(path, "pedexo gait file"), str(path))
