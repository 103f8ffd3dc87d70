"""The index of a gait library (:mod:`pedexo.library`): its cases, the run of one case into its
row and the columns of ``index.csv`` (the population figure: :mod:`pedexo.library_figure`).

A case's checks beyond the optimizer's are optional: the Poincaré analysis of its closed loop
(``stability``) and a walk of its gait in MuJoCo on the same URDF (``mujoco``: the duration),
the independent simulator with compliant, one-sided, frictional contacts. A gait that solves
can still fail there (the 6-year-old's Very Fast step leaves the ground after its first step:
it runs), so a clinic that picks gaits from the index can ask for it.

A case is a small dict (the child's values, the frame settings, the speed group, the resolved
:class:`~pedexo.GaitOptions`, the stability and MuJoCo settings, the pedexo version, and its
names), so that it travels cheaply to any worker; :func:`run_case` turns it into the case's
index row and the text of its gait file, and never raises for a failed case.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import numbers
import os
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._files import jsonable
from ._version import __version__
from .conventions import ACTUATED, DEFAULT_GROUND_FRICTION
from .dynamics import BipedModel
from .errors import InvalidInputError, OutOfRangeError, PedexoError, SolverError
from .fitting import Child, actuator, fit_exoskeleton
from .gait import (
    DEFAULT_MODE,
    MODE_FEET,
    MODES,
    SPEEDS,
    Gait,
    GaitOptions,
    GaitProblem,
    assistance,
    compare_to_normative,
    spatiotemporal,
)
from .gait.schwartz import check_speed
from .report import within_rating
from .simulation import default_controller, poincare_analysis, simulate
from .simulation.stability import STABILITY_TOLERANCES

__all__ = [
    "CENSUS_AGES",
    "CHILD_COLUMNS",
    "COLUMNS",
    "DEFAULT_OPTION_SET",
    "FEET",
    "LIBRARY_MAX_ITER",
    "NAME",
    "QUANTITIES",
    "UNITS",
    "blank_row",
    "case_key",
    "check_children",
    "plan_cases",
    "read_children",
    "resolve_option_set",
    "run_case",
]

CHILD_COLUMNS: dict[str, str] = {
    "id": "name of the child in the case names (letters, digits, _ . -; default row<N>)",
    "height": "standing height [m] (required)",
    "mass": "body mass [kg] (required)",
    "age": "[yr], 6-11 (optional)",
    "thigh_length": "measured hip-to-knee length [m] (optional)",
    "shank_length": "measured knee-to-floor length [m] (optional)",
    "hip_width": "measured hip width [m] (optional)",
    "hip_width_setting": "frame: hip cradle width [m] (optional; default fitted)",
    "thigh_length_setting": "frame: thigh length, hip to knee axis [m] (optional; default fitted)",
}
"""The columns of a CSV of measured children (an empty cell: not given); others are refused."""

CENSUS_AGES = (6.0, 7.0, 8.0, 9.0, 10.0, 11.0)
"""The ages of a library given neither ages nor children [yr]."""


NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*\Z")
"""A child id or option-set name: it becomes part of file names."""

QUANTITIES = ("step_period", "step_length", "speed")
"""The spatiotemporal quantities of a row, each with its Table 5 bounds."""
UNITS = {"step_period": "s", "step_length": "m", "speed": "m/s"}
"""The SI unit of each of :data:`QUANTITIES`."""
_MOTORS = {"hip": (0, 2), "knee": (1, 3)}
_CONTACT = (
    "min_normal_force",
    "min_normal_force_bw",
    "max_normal_force_bw",
    "min_friction_margin",
    "max_friction_ratio",
    "max_free_normal_acceleration",
    "impulse_normal",
    "impulse_friction_margin",
    "trailing_liftoff_velocity",
)


def _columns() -> tuple[tuple[str, str, str], ...]:
    c = [
        ("case", "str", "<child>_<speed>_<option set>"),
        ("status", "str", "ok | failed (solver) | invalid (bad child or frame) | error | pending"),
        ("reason", "str", "why the case is not ok (one line)"),
        ("child", "str", "child id (age<A> for the census child of age A)"),
        ("speed_group", "str", "Schwartz's speed group"),
        ("option_set", "str", "name of the option set"),
        ("source", "str", "census (Table 1 means) | measured"),
        ("age", "float", "[yr] (empty: not given)"),
        ("height", "float", "[m]"),
        ("mass", "float", "[kg]"),
        ("thigh_length", "float", "child's hip to knee [m] (measured or Winter's estimate)"),
        ("shank_length", "float", "child's knee to floor [m]"),
        ("hip_width", "float", "child's hip width [m]"),
        ("leg_length", "float", "hip height L of Table 5 [m]"),
        ("hip_width_setting", "float", "frame's hip cradle width [m]"),
        ("thigh_length_setting", "float", "frame's thigh length [m]"),
        ("thigh_hole", "int", "thigh-tube hole nearest the setting"),
        ("knee_misalignment", "float", "frame's knee axis minus the child's knee [m]"),
        ("solver_status", "str", "IPOPT's return status"),
        ("iterations", "int", "IPOPT iterations (both solves when no-lift-off rows were added)"),
        ("warm_start_from", "str", "the solved case the solve started from (empty: cold)"),
        ("liftoff_resolves", "int", "1 when the no-lift-off rows were added and solved again"),
        ("objective", "float", "objective (17) + torque penalty"),
        ("max_constraint_violation", "float", "largest constraint violation"),
        ("active_constraints", "str", "active inequality families: 'name (side): rows; ...'"),
        ("open_loop_interval_error_deg", "float", "open-loop check per interval [deg]"),
        ("open_loop_passed", "bool", "the open-loop check passed"),
        ("n_sd", "float", "the bounds are Table 5's mean ± n_sd SD"),
    ]
    for q, unit in UNITS.items():
        c += [
            (q, "float", f"the gait's {q.replace('_', ' ')} [{unit}]"),
            (f"{q}_low", "float", f"the child's Table 5 lower bound [{unit}]"),
            (f"{q}_high", "float", f"the child's Table 5 upper bound [{unit}]"),
            (f"{q}_on_bound", "str", "lower | upper | no (within 1e-6, relative)"),
        ]
    c += [(f"rms_to_reference_{j}_deg", "float", "RMS error to the reference") for j in ACTUATED]
    for kind in ("peak", "rms"):
        c += [(f"{kind}_torque_{j}", "float", f"{kind} |u| over a step [N m]") for j in ACTUATED]
    rating = {"peak": "actuator_peak_torque", "rms": "actuator_continuous_torque"}
    for motor in _MOTORS:
        for kind in ("peak", "rms"):
            what = f"{kind} torque of a {motor} motor over a stride (stance + swing) [N m]"
            c.append((f"{kind}_torque_{motor}", "float", what))
            c.append((f"{kind}_torque_{motor}_ratio", "float", f"that / {rating[kind]}"))
    c += [
        ("actuator_peak_torque", "float", "the actuator's peak rating [N m] (21.1)"),
        ("actuator_continuous_torque", "float", "the actuator's continuous rating [N m] (5.9)"),
        ("within_peak_rating", "bool", "every motor's peak torque <= the peak rating"),
        ("within_continuous_rating", "bool", "every motor's RMS torque <= the continuous rating"),
    ]
    what = "peak torque the exoskeleton supplies within its motors (pedexo.assistance) [N m]"
    c += [(f"exo_peak_{j}", "float", what) for j in ACTUATED]
    what = "the child's remaining peak torque / the child's normative peak moment [-]"
    c += [(f"child_share_{j}", "float", what) for j in ACTUATED]
    c.append(("exo_peak_power", "float", "the exoskeleton's peak |u omega| over the joints [W]"))
    what = "peak |u| / Schwartz's normative peak moment x the child's mass, its speed group [-]"
    c += [(f"moment_ratio_{j}", "float", what) for j in ACTUATED]
    what = "the moment the child's stance ankle carries under the rigid foot / its normative peak"
    c.append(("moment_ratio_stance_ankle", "float", what))
    c.append(("vertical_force_child_bw", "float", "peak vertical ground force / the child's m g"))
    c += [(f"contact_{k}", "float", "Gait.contact_margins() (_bw: body weights)") for k in _CONTACT]
    c += [
        ("contact_valid", "bool", "Gait.contact_valid()"),
        ("spectral_radius", "float", "Poincaré spectral radius (stability=True)"),
        ("stable", "bool", "spectral radius < 1"),
        ("stability_step_period", "float", "step period of the Poincaré fixed point [s]"),
        ("stability_reason", "str", "why the Poincaré analysis failed"),
        ("mujoco_outcome", "str", "the MuJoCo walk (mujoco=SECONDS): completed | its failure"),
        ("mujoco_steps", "int", "steps of the MuJoCo walk"),
        ("mujoco_step_period", "float", "mean step period of the MuJoCo walk's last 10 steps [s]"),
        ("mujoco_period_change", "float", "mujoco_step_period / step_period - 1"),
        ("mujoco_reason", "str", "the MuJoCo walk's failure, or why it did not run"),
        ("optimize_time", "float", "wall time to the optimized gait [s]"),
        ("stability_time", "float", "wall time of the Poincaré analysis [s]"),
        ("mujoco_time", "float", "wall time of the MuJoCo walk [s]"),
        ("wall_time", "float", "wall time of the case on its worker [s]"),
        ("pedexo_version", "str", "version of pedexo that ran the case"),
        ("gait_file", "str", "the gait file, relative to the library folder"),
        ("key", "str", "the cache key: SHA-256 of the case's inputs and the pedexo version"),
    ]
    return tuple(c)


COLUMNS: tuple[tuple[str, str, str], ...] = _columns()
"""The columns of ``index.csv`` in order: (name, kind (str, float, int or bool), meaning). SI
units unless the name ends in ``_deg``; an empty cell is a missing value."""


# -- the cases -----------------------------------------------------------------------------------
def _cell(text: object) -> object:
    """A value of a child: None when empty, a float when it reads as one (so that 29 and
    "29.0" are the same input), else as given (a bad value, which its case reports)."""
    if isinstance(text, numbers.Real) and not isinstance(text, bool):
        return float(text)
    if not isinstance(text, str):
        return text
    text = text.strip()
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def read_children(
    children: str | os.PathLike[str] | Sequence[Mapping[str, Any]] | None,
) -> list[dict[str, Any]]:
    """The measured children of a CSV file (:data:`CHILD_COLUMNS`; UTF-8, a header row) or of
    mappings with those names, as dicts with an ``id`` (default ``row<N>``, N counting data
    rows from 1). Empty lines are skipped. An unknown column, a missing ``height`` or ``mass``
    column, a bad or repeated id is an error of the whole file; a bad value is its child's."""
    if children is None:
        return []
    if isinstance(children, (str, os.PathLike)):
        source = os.fspath(children)
        try:
            text = Path(source).read_text(encoding="utf-8-sig")
        except OSError as error:
            raise PedexoError(f"cannot read {source}: {error.strerror or error}") from None
        except UnicodeDecodeError:
            raise InvalidInputError("children", source, "a UTF-8 CSV file") from None
        reader = csv.DictReader(io.StringIO(text))
        reader.fieldnames = header = [(h or "").strip().lower() for h in reader.fieldnames or []]
        records = [dict(r) for r in reader]
    else:
        source = "children"
        records = [dict(r) for r in children]
        header = sorted({str(k) for r in records for k in r})
    unknown = sorted(set(header) - set(CHILD_COLUMNS))
    if unknown or not {"height", "mass"} <= set(header):
        expected = "columns height, mass and optionally " + ", ".join(
            k for k in CHILD_COLUMNS if k not in ("height", "mass")
        )
        raise InvalidInputError(f"{source}: column", unknown[0] if unknown else header, expected)
    rows: list[dict[str, Any]] = []
    seen: set[str] = set()
    for number, record in enumerate(records, start=1):
        if None in record:  # more cells than the header has names
            raise InvalidInputError(f"{source}: row {number}", record[None], "a cell per column")
        values = {k: _cell(record.get(k)) for k in CHILD_COLUMNS if k != "id"}
        ident = str(_cell(record.get("id")) or "")
        if ident == "" and all(v is None for v in values.values()):
            continue  # an empty line
        ident = ident or f"row{number}"
        if not NAME.match(ident) or ident in seen:
            raise InvalidInputError(f"{source}: row {number}: id", ident, "a new name: A-Z 0-9_.-")
        seen.add(ident)
        rows.append({"id": ident, **values})
    return rows


def check_children(
    children: str | os.PathLike[str] | Sequence[Mapping[str, Any]] | None,
    *,
    snap_to_hole: bool = True,
) -> None:
    """Refuse the first measured child of ``children`` (see :func:`read_children`) whose
    values or frame settings are bad, with an error naming the file, the row's id and the
    value, before any work (the command line's rule; :func:`library` itself records such a
    child as an ``invalid`` row)."""
    source = os.fspath(children) if isinstance(children, (str, os.PathLike)) else "children"
    for row in read_children(children):
        values = {k: v for k, v in row.items() if k != "id" and not k.endswith("_setting")}
        try:
            child = Child(**values)
            fit_exoskeleton(
                child,
                row["hip_width_setting"],
                row["thigh_length_setting"],
                snap_to_hole=snap_to_hole,
            )
        except PedexoError as error:
            raise PedexoError(f"{source}: child {row['id']}: {error}") from None


FEET = ("point", "rocker")
"""The feet an option set's ``foot`` may name (default: its mode's, :data:`MODE_FEET`)."""

DEFAULT_OPTION_SET: dict[str, Any] = {"name": DEFAULT_MODE, "mode": DEFAULT_MODE}
"""The option set of a library that names none: device mode (:data:`pedexo.gait.MODES`)."""

LIBRARY_MAX_ITER = 150
"""IPOPT's iteration budget of each solve of a library case whose option set names no
``max_iter`` (one ``pedexo optimize`` keeps GaitOptions' 500). In the library of ages 6-11 x the
five speed groups in device mode, 25 cases solve, in up to 209 iterations over
:meth:`~pedexo.gait.GaitProblem.solve`'s stages (the 8-year-old's Fast step: its pivoting solve
from the endless arc's gait stops at the budget, the one from the reference converges); the 5
that fail (Very Fast, ages 7-11) take 3.7-4.6 s each, and fail at 500 too (the 8-year-old's
after 1032 iterations). On point feet every case needs at most 31 iterations, 38 in paper
mode."""


def resolve_option_set(option_set: Mapping[str, Any]) -> tuple[str, GaitOptions]:
    """The ``foot`` of an option set and its validated :class:`GaitOptions`: its ``mode``
    (one of :data:`MODES`, default ``"device"``) with its other keys but ``name``, ``mode``
    and ``foot`` as overrides, and ``max_iter`` :data:`LIBRARY_MAX_ITER` unless it names one; the
    foot is the mode's unless it names one. An error names the first bad key."""
    mode = option_set.get("mode", DEFAULT_MODE)
    if mode not in MODES:
        raise InvalidInputError("option set mode", mode, f"one of {', '.join(MODES)}")
    foot = option_set.get("foot", MODE_FEET[mode])
    if foot not in FEET:
        raise InvalidInputError("option set foot", foot, f"one of {', '.join(FEET)}")
    overrides = {k: v for k, v in option_set.items() if k not in ("name", "mode", "foot")}
    overrides.setdefault("max_iter", LIBRARY_MAX_ITER)
    return str(foot), GaitOptions.for_mode(mode, **overrides)


def case_key(case: Mapping[str, Any]) -> str:
    """SHA-256 of a case's inputs and the pedexo version (not of its names): the cache key."""
    inputs = {k: case[k] for k in ("child", "frame", "speed", "options", "stability", "version")}
    if case.get("mujoco") is not None:  # (none adds no key: the keys stay those of before)
        inputs["mujoco"] = case["mujoco"]
    text = json.dumps(jsonable(inputs), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def plan_cases(
    ages: Sequence[float] = (),
    children: str | os.PathLike[str] | Sequence[Mapping[str, Any]] | None = None,
    speeds: Sequence[str] = SPEEDS,
    option_sets: Sequence[Mapping[str, Any]] = (),
    *,
    snap_to_hole: bool = True,
    stability: bool = False,
    mujoco: float | None = None,
) -> list[dict[str, Any]]:
    """The cases, in the index's order (children, then speeds, then option sets), each with
    its ``name`` (``<child>_<speed>_<option set>``) and ``key``. Neither ages nor children:
    :data:`CENSUS_AGES`; no option set: :data:`DEFAULT_OPTION_SET`. ``mujoco``: the duration
    [s] of each gait's MuJoCo walk (at μ = :data:`~pedexo.conventions.DEFAULT_GROUND_FRICTION`;
    ``None``: no walk)."""
    walk = None
    if mujoco is not None:
        OutOfRangeError.check("mujoco", mujoco, 0.0, 600.0, "s", low_open=True)
        walk = {"duration": float(mujoco), "ground_friction": DEFAULT_GROUND_FRICTION}
    if not ages and children is None:
        ages = CENSUS_AGES
    speeds = [check_speed(s) for s in speeds]
    people: list[tuple[str, str, dict[str, Any], dict[str, Any]]] = [
        (f"age{a:g}".replace(".", "_"), "census", {"age": float(a)}, {}) for a in ages
    ]
    for row in read_children(children):
        frame = {k: row.pop(f"{k}_setting") for k in ("hip_width", "thigh_length")}
        people.append((row.pop("id"), "measured", row, frame))
    ids: set[str] = set()
    for ident, *_ in people:
        if ident in ids:
            raise InvalidInputError("child id", ident, "one child per id (ages and children)")
        ids.add(ident)
    sets = option_sets or (DEFAULT_OPTION_SET,)
    resolved = []
    for s in sets:
        foot, chosen = resolve_option_set(s)
        options = {k: v for k, v in dataclasses.asdict(chosen).items() if k != "verbose"}
        if foot != "point":  # (point feet add no key: their cache keys stay those of before)
            options["foot"] = foot
        resolved.append(options)
    cases = []
    for ident, source, values, frame in people:
        for speed in speeds:
            for s, options in zip(sets, resolved):
                case = {
                    "name": f"{ident}_{speed.lower().replace(' ', '-')}_{s['name']}",
                    "child_id": ident,
                    "option_set": s["name"],
                    "source": source,
                    "child": values,
                    "frame": {
                        "hip_width": None,
                        "thigh_length": None,
                        **frame,
                        "snap_to_hole": bool(snap_to_hole),
                    },
                    "speed": speed,
                    "options": options,
                    "stability": dict(STABILITY_TOLERANCES) if stability else None,
                    "mujoco": walk,
                    "version": __version__,
                }
                case["key"] = case_key(case)
                cases.append(case)
    return cases


# -- one case ------------------------------------------------------------------------------------
def blank_row(
    case: Mapping[str, Any], status: str = "pending", reason: str | None = None
) -> dict[str, Any]:
    """A case's row with its inputs only (every other column None)."""
    row: dict[str, Any] = {name: None for name, _, _ in COLUMNS}
    row.update(
        case=case["name"],
        status=status,
        reason=reason,
        child=case["child_id"],
        speed_group=case["speed"],
        option_set=case["option_set"],
        source=case["source"],
        n_sd=case["options"]["n_sd"],
        actuator_peak_torque=actuator().peak_torque,
        actuator_continuous_torque=actuator().continuous_torque,
        pedexo_version=__version__,
        key=case["key"],
    )
    frame = {f"{k}_setting": v for k, v in case["frame"].items()}
    for column, value in (*case["child"].items(), *frame.items()):
        if column in row and isinstance(value, float) and math.isfinite(value):
            row[column] = value
    return row


def _on_bound(value: float, low: float, high: float) -> str:
    for side, bound in (("lower", low), ("upper", high)):
        if abs(value - bound) <= 1e-6 * max(1.0, abs(bound)):
            return side
    return "no"


def _gait_columns(row: dict[str, Any], gait: Gait) -> None:
    stats, check = gait.stats, gait.verification
    row.update(
        solver_status=stats["status"],
        iterations=int(stats["iterations"]),
        liftoff_resolves=int(stats["liftoff_resolves"]),
        objective=float(stats["objective"]),
        max_constraint_violation=float(stats["max_constraint_violation"]),
        active_constraints="; ".join(f"{k}: {v}" for k, v in stats["active_constraints"].items()),
        open_loop_interval_error_deg=float(check["max_interval_error_deg"]),
        open_loop_passed=bool(check.get("passed", False)),
    )
    for q in QUANTITIES:
        value = float(getattr(gait, q))
        low, high = (float(b) for b in gait.bounds[q])
        row.update({q: value, f"{q}_on_bound": _on_bound(value, low, high)})
    for j, rms in zip(ACTUATED, gait.rms_to_reference()):
        row[f"rms_to_reference_{j}_deg"] = float(rms)
    peak, rms = gait.peak_torques(), gait.rms_torques()
    for i, j in enumerate(ACTUATED):
        row[f"peak_torque_{j}"], row[f"rms_torque_{j}"] = float(peak[i]), float(rms[i])
    act = actuator()
    for motor, (a, b) in _MOTORS.items():  # a motor is the stance joint one step, swing the next
        row[f"peak_torque_{motor}"] = float(max(peak[a], peak[b]))
        row[f"rms_torque_{motor}"] = float(math.sqrt((rms[a] ** 2 + rms[b] ** 2) / 2))
        row[f"peak_torque_{motor}_ratio"] = row[f"peak_torque_{motor}"] / act.peak_torque
        row[f"rms_torque_{motor}_ratio"] = row[f"rms_torque_{motor}"] / act.continuous_torque
    row["within_peak_rating"] = all(
        within_rating(row[f"peak_torque_{m}"], act.peak_torque) for m in _MOTORS
    )
    row["within_continuous_rating"] = all(
        within_rating(row[f"rms_torque_{m}"], act.continuous_torque) for m in _MOTORS
    )
    share = assistance(gait)
    for i, j in enumerate(ACTUATED):
        row[f"exo_peak_{j}"] = float(share.exo_peak[i])
        row[f"child_share_{j}"] = float(share.child_ratio[i])
    row["exo_peak_power"] = float(np.max(share.exo_power_peak))
    normative = compare_to_normative(gait)
    for j in (*ACTUATED, "stance_ankle"):
        row[f"moment_ratio_{j}"] = normative.row("moment", j.replace("_", " ")).peak_ratio
    vertical = normative.row("grf", "vertical")
    row["vertical_force_child_bw"] = vertical.gait_peak / normative.weight
    row.update({f"contact_{k}": float(v) for k, v in gait.contact_margins().items()})
    row["contact_valid"] = bool(gait.contact_valid())


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def _mujoco_columns(
    row: dict[str, Any], model: BipedModel, gait: Gait, walk: Mapping[str, Any]
) -> None:
    """The MuJoCo walk's columns of a solved case (the default controller, ``walk``: the
    duration and μ); a walk that cannot run (no MuJoCo) is a reason, not a failed case."""
    clock = time.perf_counter()
    try:
        sim = simulate(model, gait, engine="mujoco", **walk)
    except ImportError as error:
        row["mujoco_reason"] = f"{_one_line(error)}: pip install 'pedexo[mujoco]'"
        return
    except PedexoError as error:
        row["mujoco_reason"] = _one_line(error)
        return
    finally:
        row["mujoco_time"] = time.perf_counter() - clock
    periods = np.asarray(sim.step_periods, dtype=float)
    row.update(mujoco_outcome=sim.outcome, mujoco_steps=len(periods))
    row["mujoco_reason"] = sim.failure_detail or None
    if len(periods):
        period = float(np.mean(periods[-10:]))
        row.update(mujoco_step_period=period, mujoco_period_change=period / gait.step_period - 1)


def run_case(case: Mapping[str, Any], start: tuple[str, Gait] | None = None) -> dict[str, Any]:
    """Run one case of :func:`plan_cases` wherever it is sent: ``{"row": its index row,
    "gait": the text of its gait file (:meth:`Gait.save`'s bytes) or None}``. A solver failure
    (``failed``), a bad child or frame setting (``invalid``) or an unexpected exception
    (``error``) is a row with its reason; it is never raised.

    ``start``: (name, gait) of a solved neighbour to warm-start from
    (:meth:`~pedexo.gait.GaitProblem.solve`'s ``initial``; the same gait as a cold start, to
    the solver's tolerance); ``None``: cold, from the reference gait."""
    started = time.perf_counter()
    row = blank_row(case)
    text = None
    try:
        values, frame = case["child"], case["frame"]
        child = Child.from_age(values["age"]) if case["source"] == "census" else Child(**values)
        fit = fit_exoskeleton(
            child, frame["hip_width"], frame["thigh_length"], snap_to_hole=frame["snap_to_hole"]
        )
        row.update({k: getattr(child, k) for k in ("age", "height", "mass", "leg_length")})
        row.update({k: getattr(child, k) for k in ("thigh_length", "shank_length", "hip_width")})
        row.update(hip_width_setting=fit.hip_width, thigh_length_setting=fit.thigh_length)
        row.update(thigh_hole=fit.thigh_hole, knee_misalignment=fit.knee_misalignment)
        options = GaitOptions.from_dict(case["options"]).validated()
        targets = spatiotemporal(child.leg_length, case["speed"])
        for q, (low, high) in targets.bounds(options.n_sd).items():
            row.update({f"{q}_low": low, f"{q}_high": high})
        model = BipedModel.from_child(child, fit, foot=case["options"].get("foot", "point"))
        initial = start[1] if start is not None else None
        gait = GaitProblem(options).solve(model, child, case["speed"], initial, fit=fit)
        row["optimize_time"] = time.perf_counter() - started
        if start is not None and gait.stats["warm_start"]:
            row["warm_start_from"] = start[0]
        _gait_columns(row, gait)
        if case["stability"] is not None:
            clock = time.perf_counter()
            try:
                result = poincare_analysis(
                    model, gait, default_controller(gait), **case["stability"]
                )
                row.update(spectral_radius=result.spectral_radius, stable=result.stable)
                row["stability_step_period"] = result.step_period
            except PedexoError as error:  # no fixed point is a result of the case
                row["stability_reason"] = _one_line(error)
            row["stability_time"] = time.perf_counter() - clock
        if case.get("mujoco") is not None:
            _mujoco_columns(row, model, gait, case["mujoco"])
        # Gait.save's bytes; the file is written by the process that collects the rows.
        text = json.dumps(jsonable(gait.to_dict()), indent=1, allow_nan=False) + "\n"
        row.update(status="ok", gait_file=f"gaits/{case['name']}.json")
    except SolverError as error:
        row.update(status="failed", reason=_one_line(error), solver_status=error.status or None)
        row["iterations"] = error.stats.get("iterations")
    except PedexoError as error:
        row.update(status="invalid", reason=_one_line(error))
    except Exception as error:  # reported in the row; not cached, so a resume runs it again
        row.update(status="error", reason=f"{type(error).__name__}: {_one_line(error)}")
    row["wall_time"] = time.perf_counter() - started
    return {"row": row, "gait": text}
