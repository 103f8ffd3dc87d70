"""A gait's joint moments, powers and ground forces against children's normative gait.

:class:`NormativeOptions` → :func:`compare_to_normative` → :class:`NormativeComparison` (a table,
CSV or JSON, a figure): the hip and knee moments and powers, the moment the child's stance ankle
carries under the rigid foot, and the ground force of one optimized step beside the mean ± SD
of Schwartz et al. 2008 (:mod:`~pedexo.gait.schwartz`), scaled to the child's body mass m:
moments [N·m/kg] × m, powers [W/kg] × m, ground forces [body weights] × m g.

Time
    One step of the pinned model, τ = (t − t₀) / T ∈ [0, 1], is half a gait cycle of each leg
    (the model's double support is instantaneous)::

        stance leg:  c = c₀ + τ / 2          window [c₀, c₀ + 0.5]
        swing leg:   c = c₀ + 0.5 + τ / 2    window [c₀ + 0.5, c₀ + 1]   (mod 1)

    with c₀ = :attr:`NormativeOptions.cycle_start`, 0 by default: the step starts at the stance
    leg's foot contact, stance is the first half of the leg's own cycle and swing the second
    (the convention of :func:`~pedexo.gait.budget.normative_moments`). The angle reference the
    optimizer tracks puts the step's start in the middle of the real initial double support,
    c₀ = ``reference_gait(speed).window_start`` (0.05 at Free speed): pass that to align with it.

Signs
    pedexo's joint torques are about +y: hip extension and knee flexion positive (Figure 4 of
    the paper, :mod:`pedexo.conventions`). Schwartz's moments are internal (net muscle) moments,
    extensor-positive at both joints (checked on the data, see its README), so::

        pedexo hip moment   = + Schwartz "Hip Ext/Flexion"
        pedexo knee moment  = − Schwartz "Knee Ext/Flexion"
        pedexo ankle moment = + Schwartz "Ankle Dorsi/Plantarflexion" (plantarflexor +)

    A power is the torque times its joint's rate, u ω [W], the same in either convention
    (generation positive), as Schwartz's ``Hip``, ``Knee`` and ``Ankle`` powers. The ground force
    is the ground's force on the stance foot, x forward and z up (:attr:`Gait.stance_force`), as
    Schwartz's ``Anterior/Posterior`` and ``Vertical`` forces on the ipsilateral foot.

Ground forces over the leg's cycle
    The model's leg carries the stance force over its stance window and nothing over its
    swing window; the normative force includes the real double supports (the loading ramp
    after foot contact, the push-off until foot off at about 60 %), so the ground-force rows
    run over the whole cycle. The impact's impulse (a Dirac at the swing foot's contact) is
    not a curve; it is reported beside, and the mean force over a step with it included is
    the model's weight, m_model g (the momentum balance of a periodic step).

The ankle
    The model has no ankle joint: its foot is rigid on the shank. The stance ankle's row is the
    moment the child's ankle would carry to hold a foot against the ground force at the model's
    contact point (:func:`pedexo.dynamics.ankle_moments`, a massless foot), over the stance
    window; its power is 0, since a rigid foot holds the ankle's angle (a child's ankle
    generates its push-off there).

Table rows: moments and powers of the stance hip, stance knee, swing hip, swing knee and stance
ankle (each over its window), ground force vertical and horizontal (whole cycle): peak ratio =
max |gait| / max |normative mean| over the window; RMS difference of gait / m and the normative mean
[N·m/kg, W/kg; body weights for the forces]; the fraction of the window within mean ± 1 SD.
The normative curves are the 2 % samples joined by straight lines, evaluated at the gait's own
samples (no resampling of the gait); window means are trapezoids over those samples.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import trapezoid

from .._files import jsonable, write_text_atomic
from .._lazy import viz
from .._tables import format_table
from .._version import __version__
from ..dynamics import ankle_moments
from ..errors import InvalidInputError, OutOfRangeError, as_float
from .gait import Gait
from .schwartz import check_speed, schwartz_curve

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "NormativeComparison",
    "NormativeOptions",
    "NormativeRow",
    "NormativeTrace",
    "compare_to_normative",
]

FORMAT = "pedexo-normative-comparison"
FORMAT_VERSION = 2
"""2: the stance ankle's moment and power rows (``docs/formats.md``)."""

_SOURCES: dict[str, tuple[str, str, float]] = {
    # curve key: (table, Schwartz variable, sign into pedexo's convention)
    "moment:hip": ("joint_moments.csv", "Hip Ext/Flexion", 1.0),
    "moment:knee": ("joint_moments.csv", "Knee Ext/Flexion", -1.0),
    "power:hip": ("joint_powers.csv", "Hip", 1.0),
    "power:knee": ("joint_powers.csv", "Knee", 1.0),
    "moment:ankle": ("joint_moments.csv", "Ankle Dorsi/Plantarflexion", 1.0),
    "power:ankle": ("joint_powers.csv", "Ankle", 1.0),
    "grf:vertical": ("ground_reaction_forces.csv", "Vertical", 1.0),
    "grf:horizontal": ("ground_reaction_forces.csv", "Anterior/Posterior", 1.0),
}
_UNITS = {"moment": ("N·m", "N·m/kg"), "power": ("W", "W/kg"), "grf": ("N", "BW")}
_JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee", "stance ankle")
"""The joints of the moment and power rows: the four actuated ones, then the child's ankle."""
_SWING_GRID = 201
"""Points of the ground-force rows' swing window, where the model's leg carries nothing."""


@dataclass(frozen=True)
class NormativeOptions:
    """What the gait is compared with.

    Attributes:
        speed: Schwartz's speed group; ``None``: the gait's own (``gait.options["speed"]``).
        mass: the body mass the normative values are scaled to [kg]; ``None``: the child's,
            as recorded in the gait (``gait.child["mass"]``).
        cycle_start: c₀, the stance leg's gait-cycle fraction at the step's start, in
            [0, 0.25] [-] (see the module: 0, or ``reference_gait(speed).window_start``).
    """

    speed: str | None = None
    mass: float | None = None
    cycle_start: float = 0.0

    def validated(self) -> NormativeOptions:
        """A copy with the speed group canonical and every value checked (one-line
        :class:`~pedexo.errors.InvalidInputError` / :class:`~pedexo.errors.OutOfRangeError`)."""
        speed = None if self.speed is None else check_speed(self.speed)
        mass = self.mass
        if mass is not None:
            mass = as_float("mass", mass)
            if not mass > 0:
                raise InvalidInputError("mass", self.mass, "a positive body mass [kg]")
        start = OutOfRangeError.check("cycle_start", self.cycle_start, 0.0, 0.25, tolerance=0)
        return replace(self, speed=speed, mass=mass, cycle_start=float(start))


@dataclass(frozen=True)
class NormativeRow:
    """One row of the comparison.

    Attributes:
        quantity: ``"moment"``, ``"power"`` or ``"grf"``.
        name: the joint (``"stance hip"``, ...) or the force's axis (``"vertical"``,
            ``"horizontal"``).
        window: the gait-cycle window compared (start, end) [-].
        unit: unit of the peaks (``"N·m"``, ``"W"``, ``"N"``).
        gait_peak: the gait's largest |value| over the step [unit].
        normative_peak: the normative mean's largest |value| over the window, scaled [unit].
        peak_ratio: gait_peak / normative_peak [-].
        rms_difference: RMS over the window of gait / m − normative mean [rms_unit].
        rms_unit: ``"N·m/kg"``, ``"W/kg"`` or ``"BW"`` (body weights, m g).
        inside_sd: fraction of the window where the gait is within mean ± 1 SD [-].
    """

    quantity: str
    name: str
    window: tuple[float, float]
    unit: str
    gait_peak: float
    normative_peak: float
    peak_ratio: float
    rms_difference: float
    rms_unit: str
    inside_sd: float


@dataclass(frozen=True, eq=False)
class NormativeTrace:
    """The gait and the scaled normative curve of one row at the gait's samples.

    Attributes:
        cycle: the samples' gait-cycle fractions (n,) [-] (may exceed 1: mod 1).
        gait: the gait's values (n,) [N·m, W or N].
        mean, sd: the normative mean and SD there, scaled and in pedexo's signs (n,).
    """

    cycle: NDArray[np.float64]
    gait: NDArray[np.float64]
    mean: NDArray[np.float64]
    sd: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class NormativeComparison:
    """A gait against the normative kinetics (see the module for the conventions).

    Attributes:
        speed: the speed group compared with.
        mass: the scaling body mass m [kg]; ``weight`` = m g [N].
        model_mass: the model's total mass, child and exoskeleton [kg].
        cycle_start: c₀ [-].
        step_period: T [s].
        rows: the table, moments and powers per joint, then the two ground-force axes.
        traces: per row (key ``"moment:stance hip"``, ...), the curves at the gait's samples.
        normative_cycle: per curve (``"moment:hip"``, ``"moment:knee"``, ``"power:hip"``,
            ``"power:knee"``, ``"moment:ankle"``, ``"power:ankle"``, ``"grf:vertical"``,
            ``"grf:horizontal"``), the 51 samples over
            the cycle (3, 51): cycle [-], scaled mean and SD [N·m, W, N], pedexo's signs.
        impact_impulse: the impact's impulse on the new stance foot (x, z) [N·s].
        mean_ground_force: the mean ground force over one step, impact included (x, z) [BW].
        child: the child of the gait (as recorded in its file).
    """

    speed: str
    mass: float
    weight: float
    model_mass: float
    cycle_start: float
    step_period: float
    rows: tuple[NormativeRow, ...]
    traces: dict[str, NormativeTrace]
    normative_cycle: dict[str, NDArray[np.float64]]
    impact_impulse: NDArray[np.float64]
    mean_ground_force: NDArray[np.float64]
    child: dict[str, Any]

    def row(self, quantity: str, name: str) -> NormativeRow:
        """The row of ``quantity`` (``"moment"``, ``"power"``, ``"grf"``) and ``name``."""
        for r in self.rows:
            if r.quantity == quantity and r.name == name:
                return r
        names = ", ".join(f"{r.quantity}:{r.name}" for r in self.rows)
        raise InvalidInputError("row", f"{quantity}:{name}", f"one of {names}")

    def table(self) -> str:
        """The comparison as a text table, with the conventions in its title and notes."""
        header = ["quantity", "joint / axis", "gait peak", "normative peak", "unit", "ratio"]
        header += ["RMS diff", "per", "in ±1 SD"]
        rows: list[list[object]] = []
        for r in self.rows:
            rows.append([r.quantity, r.name, r.gait_peak, r.normative_peak, r.unit])
            rows[-1] += [r.peak_ratio, r.rms_difference, r.rms_unit, f"{100 * r.inside_sd:.0f} %"]
        title = (
            f"Joint moments, powers and ground force against Schwartz et al. 2008 "
            f"({self.speed}), normative x {self.mass:.4g} kg (BW = {self.weight:.4g} N)"
        )
        fx, fz = self.mean_ground_force
        vertical = self.row("grf", "vertical")
        notes = [
            f"vertical ground force peak {vertical.gait_peak / self.weight:.3g} BW "
            f"(normative {vertical.normative_peak / self.weight:.3g} BW)",
            f"step: stance leg {100 * self.cycle_start:g}-{100 * self.cycle_start + 50:g} % of "
            f"its cycle, swing leg the next 50 %; knee moment = -Schwartz's (flexion +)",
            "stance ankle: the moment the child's ankle carries under the rigid foot "
            "(plantarflexor +, a massless foot); its power is 0, the rigid foot holds its angle",
            f"impact impulse ({self.impact_impulse[0]:.3g}, {self.impact_impulse[1]:.3g}) N·s; "
            f"mean ground force over a step with it: vertical {fz:.4g} BW, horizontal "
            f"{fx:.2g} BW (the model weighs {self.model_mass:.4g} kg with the exoskeleton)",
        ]
        return format_table(header, rows, title) + "\n" + "\n".join(notes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the format, the inputs, the rows, the curves and the impact."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "pedexo_version": __version__,
            "speed": self.speed,
            "mass": self.mass,
            "weight": self.weight,
            "model_mass": self.model_mass,
            "cycle_start": self.cycle_start,
            "step_period": self.step_period,
            "rows": [{f.name: getattr(r, f.name) for f in fields(NormativeRow)} for r in self.rows],
            "traces": {
                k: {f.name: getattr(v, f.name) for f in fields(NormativeTrace)}
                for k, v in self.traces.items()
            },
            "normative_cycle": {
                k: {"cycle": v[0], "mean": v[1], "sd": v[2]}
                for k, v in self.normative_cycle.items()
            },
            "impact_impulse": self.impact_impulse,
            "mean_ground_force_bw": self.mean_ground_force,
            "child": self.child,
            "units": "peaks in N·m, W, N; RMS differences in N·m/kg, W/kg, body weights",
        }

    def to_csv(self) -> str:
        """The rows as CSV text, one row per line, with the inputs and the format version in
        the last columns (``pandas.read_csv`` reads it without options)."""
        stream = io.StringIO()
        writer = csv.writer(stream, lineterminator="\n")
        names = [f.name for f in fields(NormativeRow) if f.name != "window"]
        extra = ["speed", "mass", "cycle_start", "format", "format_version", "pedexo_version"]
        writer.writerow(["quantity", "name", "window_start", "window_end", *names[2:], *extra])
        for r in self.rows:
            values = [getattr(r, n) for n in names[2:]]
            inputs = [self.speed, self.mass, self.cycle_start, FORMAT, FORMAT_VERSION, __version__]
            writer.writerow([r.quantity, r.name, *r.window, *values, *inputs])
        return stream.getvalue()

    def save(self, path: str | Path) -> Path:
        """Write the comparison: ``.csv`` the rows (:meth:`to_csv`), ``.json`` everything
        (:meth:`to_dict`); through a temporary file and a rename."""
        suffix = Path(path).suffix.lower()
        if suffix == ".csv":
            return write_text_atomic(self.to_csv(), path)
        if suffix == ".json":
            text = json.dumps(jsonable(self.to_dict()), indent=1, allow_nan=False)
            return write_text_atomic(text + "\n", path)
        raise InvalidInputError("path", str(path), "a file name ending in .csv or .json")

    def plot(self, path: str | Path) -> Path:
        """The figure (:func:`pedexo.viz.plots.plot_normative`) as PNG; returns the path."""
        written: Path = viz().plot_normative(self, path)
        return written


def compare_to_normative(
    gait: Gait, options: NormativeOptions | None = None, **overrides: Any
) -> NormativeComparison:
    """Compare one step of ``gait`` with the normative kinetics (see the module).

    Args:
        gait: an optimized gait (:class:`~pedexo.Gait`).
        options: :class:`NormativeOptions`; ``overrides`` replace its fields by name.

    Raises:
        InvalidInputError, OutOfRangeError: a bad option, or no body mass to scale to.
    """
    known = {f.name for f in fields(NormativeOptions)}
    for name in overrides:
        if name not in known:
            raise InvalidInputError("option", name, "one of " + ", ".join(sorted(known)))
    opts = replace(options or NormativeOptions(), **overrides).validated()
    speed = check_speed(opts.speed or gait.options.get("speed", "Free"))
    mass = opts.mass if opts.mass is not None else gait.child.get("mass")
    if mass is None:
        raise InvalidInputError("mass", None, "a body mass [kg]: the gait records no child's")
    mass = as_float("gait child mass", mass)
    model = gait.model
    weight = mass * model.g
    c0 = opts.cycle_start
    tau = (gait.t - gait.t[0]) / gait.step_period
    normative = {key: _scaled(key, speed, mass, weight) for key in _SOURCES}
    ankle = ankle_moments(model, gait.q, gait.stance_force)[:, None]
    moment = np.hstack([gait.u, ankle])
    power = np.hstack([gait.u * gait.dq[:, 1:], np.zeros_like(ankle)])  # the rigid ankle's is 0
    rows: list[NormativeRow] = []
    traces: dict[str, NormativeTrace] = {}
    for quantity, values in (("moment", moment), ("power", power)):
        for i, name in enumerate(_JOINTS):
            start = c0 + (0.5 if name.startswith("swing") else 0.0)
            curve = normative[f"{quantity}:{name.split()[1]}"]
            trace = _trace(curve, start + 0.5 * tau, values[:, i])
            traces[f"{quantity}:{name}"] = trace
            rows.append(_joint_row(quantity, name, (start, start + 0.5), trace, curve, mass, tau))
    for i, name in ((1, "vertical"), (0, "horizontal")):
        curve = normative[f"grf:{name}"]
        trace = _trace(curve, c0 + 0.5 * tau, gait.stance_force[:, i])
        traces[f"grf:{name}"] = trace
        rows.append(_force_row(name, c0, trace, curve, weight, tau))
    impulse = np.array(gait.impulse, dtype=float)
    mean = (trapezoid(gait.stance_force, gait.t, axis=0) + impulse) / gait.step_period / weight
    return NormativeComparison(
        speed=speed,
        mass=mass,
        weight=weight,
        model_mass=float(model.total_mass),
        cycle_start=c0,
        step_period=gait.step_period,
        rows=tuple(rows),
        traces=traces,
        normative_cycle=normative,
        impact_impulse=impulse,
        mean_ground_force=mean,
        child=dict(gait.child),
    )


def _scaled(key: str, speed: str, mass: float, weight: float) -> NDArray[np.float64]:
    """(cycle, mean, sd) (3, 51) of a normative curve, scaled and in pedexo's signs."""
    table, variable, sign = _SOURCES[key]
    curve = schwartz_curve(table, variable, speed)
    scale = weight if key.startswith("grf") else mass
    return np.array([curve.cycle, sign * scale * curve.mean, scale * curve.sd])


def _at(curve: NDArray[np.float64], row: int, cycle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row ``row`` of a normative curve at ``cycle`` (straight lines between the samples;
    beyond 1 the cycle wraps)."""
    c = np.asarray(cycle, dtype=float)
    return np.interp(np.where(c > 1.0, c - 1.0, c), curve[0], curve[row])


def _trace(
    curve: NDArray[np.float64], cycle: NDArray[np.float64], values: NDArray[np.float64]
) -> NormativeTrace:
    arrays = [np.array(cycle), np.array(values, dtype=float), _at(curve, 1, cycle)]
    arrays.append(_at(curve, 2, cycle))
    for a in arrays:
        a.setflags(write=False)
    return NormativeTrace(*arrays)


def _window_peak(curve: NDArray[np.float64], start: float, end: float) -> float:
    """The largest |mean| over [start, end]: the samples inside and the window's ends (exact for
    the straight lines between samples; the sample at cycle 0 stands for 0, not for 1)."""
    c = np.concatenate([curve[0], curve[0][1:] + 1.0])
    m = np.concatenate([curve[1], curve[1][1:]])
    inside = (c >= start - 1e-12) & (c <= end + 1e-12)
    ends = _at(curve, 1, np.array([start, end]))
    return float(np.max(np.abs(np.concatenate([m[inside], ends]))))


def _mean(values: NDArray[np.float64], tau: NDArray[np.float64]) -> float:
    """The mean over the step of values at the samples (a trapezoid over τ ∈ [0, 1])."""
    return float(trapezoid(values, tau))


def _joint_row(
    quantity: str,
    name: str,
    window: tuple[float, float],
    trace: NormativeTrace,
    curve: NDArray[np.float64],
    mass: float,
    tau: NDArray[np.float64],
) -> NormativeRow:
    gait_peak = float(np.max(np.abs(trace.gait)))
    normative_peak = _window_peak(curve, *window)
    error = (trace.gait - trace.mean) / mass
    inside = (np.abs(trace.gait - trace.mean) <= trace.sd).astype(float)
    unit, per = _UNITS[quantity]
    return NormativeRow(
        quantity=quantity,
        name=name,
        window=window,
        unit=unit,
        gait_peak=gait_peak,
        normative_peak=normative_peak,
        peak_ratio=gait_peak / normative_peak,
        rms_difference=float(np.sqrt(_mean(error**2, tau))),
        rms_unit=per,
        inside_sd=_mean(inside, tau),
    )


def _force_row(
    name: str,
    c0: float,
    trace: NormativeTrace,
    curve: NDArray[np.float64],
    weight: float,
    tau: NDArray[np.float64],
) -> NormativeRow:
    """A ground-force row over the leg's whole cycle: the stance force over the stance window,
    nothing over the swing window (see the module)."""
    gait_peak = float(np.max(np.abs(trace.gait)))
    normative_peak = _window_peak(curve, c0, c0 + 1.0)
    swing = np.linspace(c0 + 0.5, c0 + 1.0, _SWING_GRID)
    s_tau = np.linspace(0.0, 1.0, _SWING_GRID)
    swing_mean, swing_sd = _at(curve, 1, swing), _at(curve, 2, swing)
    squares = 0.5 * _mean(((trace.gait - trace.mean) / weight) ** 2, tau)
    squares += 0.5 * _mean((swing_mean / weight) ** 2, s_tau)
    inside = 0.5 * _mean((np.abs(trace.gait - trace.mean) <= trace.sd).astype(float), tau)
    inside += 0.5 * _mean((np.abs(swing_mean) <= swing_sd).astype(float), s_tau)
    return NormativeRow(
        quantity="grf",
        name=name,
        window=(c0, c0 + 1.0),
        unit="N",
        gait_peak=gait_peak,
        normative_peak=normative_peak,
        peak_ratio=gait_peak / normative_peak,
        rms_difference=float(np.sqrt(squares)),
        rms_unit="BW",
        inside_sd=inside,
    )
