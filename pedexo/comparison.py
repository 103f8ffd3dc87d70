"""pedexo's results beside the paper's: the rows of Section 6 and Tables 2, 5 and 6, for one walk
(``pedexo simulate``) or for the modes of ``pedexo reproduce``.

A walk's figures (:func:`walk_figures`) are the honest ones: the steady state is the Poincaré
fixed point when the analysis ran (the end of a 5 s run is mid-transient), the transient is the
number of steps until the step period stays within 1 ms of it, and the contact margins and the
contact verdict (the ground pushes, inside the cone, the foot does not want to lift off) sit
beside the paper's numbers.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .conventions import ACTUATED_LABELS as JOINTS
from .fitting import Child, FrameFit, combined_links
from .gait import (
    Gait,
    MotorBudget,
    NormativeComparison,
    Spatiotemporal,
    assistance_if_known,
    compare_to_normative,
)
from .paper import PAPER
from .report import continuous_rating_note, format_table, is_paper_child, peak_rating_note
from .simulation import PoincareResult, Simulation

__all__ = ["ModeResult", "comparison_table", "simulation_table", "walk_figures"]

TRANSIENT_TOLERANCE = 1e-3
"""|T_k − T*| below which a step counts as settled [s]."""


@dataclass
class ModeResult:
    """One mode of ``pedexo reproduce``: its gait, its walk (as the table reports it), the same
    walk with every contact check on, its Poincaré analysis and its MuJoCo walk (or None)."""

    name: str
    gait: Gait
    simulation: Simulation
    checked: Simulation
    stability: PoincareResult | None
    mujoco: Simulation | None

    @functools.cached_property
    def figures(self) -> dict[str, Any]:
        """The walk's figures (:func:`walk_figures`), computed once for the summary and the
        table."""
        return walk_figures(self.simulation, self.stability, self.checked, self.mujoco)

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures of the mode."""
        return {
            "name": self.name,
            "gait": self.gait.summary(),
            "figures": self.figures,
            "simulation": self.simulation.metrics(),
            "stability": self.stability.to_dict() if self.stability is not None else None,
            "mujoco": self.mujoco.metrics() if self.mujoco is not None else None,
        }


def walk_figures(
    sim: Simulation,
    stability: PoincareResult | None = None,
    checked: Simulation | None = None,
    mujoco: Simulation | None = None,
) -> dict[str, Any]:
    """The figures of a walk that the tables print (JSON-ready).

    ``checked``: the same walk with every contact check on (default ``sim``); its outcome is the
    contact verdict. ``mujoco``: the same controller in MuJoCo, compared with ``sim``.
    """
    checked = sim if checked is None else checked
    metrics = sim.metrics()
    steady = stability.step_period if stability is not None else metrics["steady_state_period"]
    periods = sim.step_periods
    settled = np.abs(periods - steady) < TRANSIENT_TOLERANCE
    transient: int | str = f"not within {sim.duration:.0f} s"
    if len(periods) and settled[-1]:
        bad = np.flatnonzero(~settled)
        transient = int(bad[-1] + 1) if bad.size else 0
    contact = sim.contact_margins()
    valid = checked.completed and sim.impact_flags.all()
    gait = sim.gait
    share = assistance_if_known(gait)
    out: dict[str, Any] = {
        "optimized_period": gait.step_period,
        "optimized_length": gait.step_length,
        "optimized_speed": gait.speed,
        "at_bounds": _at_bounds(gait),
        "steady_period": steady,
        "steady_source": "Poincaré fixed point" if stability is not None else "last 3 steps",
        "transient_steps": transient,
        "outcome": sim.outcome,
        "steps": len(periods),
        "checked_outcome": checked.outcome,
        "checked_failure": (
            f"{checked.failure_time:.3f} s: {checked.failure_detail}"
            if not checked.completed
            else ""
        ),
        "contact_valid": bool(valid),
        "contact": contact,
        "rms_reference": metrics.get("rms_reference", {}).get("deg"),
        "rms_optimized": metrics.get("rms_optimized", {}).get("deg"),
        "torques": sim.torque_summary(),
        "ankle_peak": float(np.max(sim.ankle_moments())) if len(sim.t) else math.nan,
        "spectral_radius": stability.spectral_radius if stability is not None else None,
        "stable": stability.stable if stability is not None else None,
        "normative": _normative_figures(compare_to_normative(gait)),
        "assistance": share.to_dict() if share is not None else None,
    }
    if mujoco is not None:
        last = min(10, len(mujoco.step_periods), len(periods))
        out["mujoco"] = {
            "outcome": mujoco.outcome,
            "failure_time": mujoco.failure_time,
            "steps": len(mujoco.step_periods),
            "duration": mujoco.duration,
            "period": float(np.mean(mujoco.step_periods[-last:])) if last else math.nan,
            "length": float(np.mean(mujoco.step_lengths[-last:])) if last else math.nan,
            "rigid_period": float(np.mean(periods[-last:])) if last else math.nan,
            "rigid_length": float(np.mean(sim.step_lengths[-last:])) if last else math.nan,
            "ankle_peak": float(np.max(mujoco.ankle_moments())) if len(mujoco.t) else math.nan,
        }
    return out


def _normative_figures(comparison: NormativeComparison) -> dict[str, Any]:
    """Peak moment ratios per joint (and of the child's stance ankle under the rigid foot) and
    the vertical ground force peak [BW] against Schwartz 2008 (issue 11's targets: ≤ 1.5× per
    joint, ≤ 1.4 BW)."""
    vertical = comparison.row("grf", "vertical")
    return {
        "moment_ratio": [comparison.row("moment", joint).peak_ratio for joint in JOINTS],
        "ankle_moment_ratio": comparison.row("moment", "stance ankle").peak_ratio,
        "vertical_force_bw": vertical.gait_peak / comparison.weight,
        "normative_vertical_force_bw": vertical.normative_peak / comparison.weight,
    }


def _at_bounds(gait: Gait) -> str:
    """Which of step period, length and speed sit on a bound of Table 5 ± n SD."""
    out = []
    for key, value in (
        ("step_period", gait.step_period),
        ("step_length", gait.step_length),
        ("speed", gait.speed),
    ):
        low, high = gait.bounds[key]
        tol = 1e-6 * max(1.0, abs(low), abs(high))
        if value <= low + tol or value >= high - tol:
            side = "lower" if value <= low + tol else "upper"
            out.append(f"{key.replace('_', ' ')} at its {side} bound")
    return ", ".join(out)


def _bounds_note(notes: Sequence[str], names: Sequence[str]) -> str:
    """The modes' bound notes, each with the modes it is true of when they differ."""
    distinct = sorted({n for n in notes if n})
    if len(names) != len(notes) or len(set(notes)) < 2:
        return "; ".join(distinct)
    return "; ".join(
        f"{text} ({', '.join(m for m, n in zip(names, notes) if n == text)})" for text in distinct
    )


def _diff(value: float | None, paper: float | None) -> str:
    if paper is None or value is None or not np.isfinite(value):
        return ""
    return f"{100 * (value - paper) / paper:+.1f} %"


def _rating_note(note: Callable[[float], str], values: list[float], names: Sequence[str]) -> str:
    """``note`` of the largest value; with several modes on both sides of the rating, which
    of them exceed it."""
    verdicts = [note(v).startswith("EXCEEDS") for v in values]
    text = note(max(values))
    if len(values) < 2 or all(verdicts) or not any(verdicts):
        return text
    return f"{text}: {', '.join(n for n, over in zip(names, verdicts) if over)}"


def _section6_rows(
    modes: Sequence[dict[str, Any]], paper: bool, names: Sequence[str] = ()
) -> list[list[object]]:
    """Rows of the walks beside Section 6; one value column per mode's figures (``names``:
    the modes', for the notes)."""

    def row(label: str, key: Any, paper_value: Any = None, note: str = "") -> list[object]:
        values = [key(f) if callable(key) else f.get(key) for f in modes]
        return [label, paper_value if paper else None, *values, note]

    bounds = _bounds_note([f["at_bounds"] for f in modes], names)
    rows = [
        row("optimized step period (s)", "optimized_period", PAPER["optimized_period"]),
        row("optimized step length (m)", "optimized_length", None, bounds),
        row("optimized speed (m/s)", "optimized_speed"),
        row(
            "steady-state step period (s)",
            "steady_period",
            PAPER["simulated_period"],
            "Poincaré fixed point (else the last 3 steps)",
        ),
        row(
            "steps until within 1 ms of it",
            "transient_steps",
            PAPER["transient_steps"],
            f"in the {modes[0]['steps']}-step walk" if modes else "",
        ),
        row("outcome as simulated", lambda f: f"{f['outcome']} ({f['steps']} steps)"),
        row(
            "with every contact check on",
            lambda f: f["checked_outcome"],
            None,
            "; ".join(f["checked_failure"] for f in modes if f["checked_failure"]),
        ),
        row("contact-valid", lambda f: "yes" if f["contact_valid"] else "NO"),
        row(
            "min stance normal force (body weights)",
            lambda f: f["contact"].get("min_normal_force_bw"),
        ),
        row(
            "max |F_T| / F_N",
            lambda f: f["contact"].get("max_friction_ratio"),
            None,
            "ground mu 0.6",
        ),
        row(
            "max free normal acceleration, stance foot (m/s^2)",
            lambda f: f["contact"].get("max_free_normal_acceleration"),
            None,
            "> 0: the foot would lift off",
        ),
    ]
    for key, label in (("rms_reference", "vs phase reference"), ("rms_optimized", "vs optimized")):
        for i, joint in enumerate(JOINTS):
            rows.append(
                row(
                    f"RMS error {label}, {joint} (deg)",
                    lambda f, key=key, i=i: None if f[key] is None else float(f[key][i]),
                    PAPER[f"{key}_deg"][i],
                )
            )
    rows.append(row("Poincaré spectral radius", "spectral_radius", None, "< 1: stable"))
    for i, joint in enumerate(JOINTS):
        peak = [float(f["torques"]["peak"][i]) for f in modes]
        rows.append(
            row(
                f"peak torque, {joint} (N m)",
                lambda f, i=i: float(f["torques"]["peak"][i]),
                None,
                _rating_note(peak_rating_note, peak, names),
            )
        )
    for i, joint in enumerate(JOINTS):
        rms = [float(f["torques"]["rms"][i]) for f in modes]
        rows.append(
            row(
                f"RMS torque, {joint} (N m)",
                lambda f, i=i: float(f["torques"]["rms"][i]),
                None,
                _rating_note(continuous_rating_note, rms, names),
            )
        )
    for i, joint in enumerate(JOINTS):
        rows.append(
            row(
                f"peak moment / normative, {joint}",
                lambda f, i=i: f["normative"]["moment_ratio"][i],
                None,
                "Schwartz 2008 Free x child mass; the feet issue's target <= 1.5",
            )
        )
    rows.append(
        row(
            "peak plantarflexor moment, the child's stance ankle in the walk (N m)",
            "ankle_peak",
            None,
            "the rigid foot's; Simulation.ankle_moments()",
        )
    )
    rows.append(
        row(
            "peak moment / normative, the child's stance ankle",
            lambda f: f["normative"]["ankle_moment_ratio"],
            None,
            "under the rigid foot (pedexo.dynamics.ankle_moments); its power is 0",
        )
    )
    normative_bw = modes[0]["normative"]["normative_vertical_force_bw"] if modes else math.nan
    rows.append(
        row(
            "peak vertical ground force (child body weights)",
            lambda f: f["normative"]["vertical_force_bw"],
            None,
            f"normative {normative_bw:.2f}; the feet issue's target <= 1.4",
        )
    )
    rows += _assistance_rows(row)
    if any("mujoco" in f for f in modes):
        rows.append(
            row(
                "MuJoCo walk (same controller, mu 0.6)",
                lambda f: _mujoco_outcome(f.get("mujoco")),
                None,
                "compliant one-sided contact, tau 3 ms",
            )
        )
        rows.append(
            row(
                "MuJoCo step period / rigid",
                lambda f: _ratio(f, "period"),
                None,
                "steady state, last 10 steps",
            )
        )
        rows.append(row("MuJoCo step length / rigid", lambda f: _ratio(f, "length")))
        rows.append(
            row(
                "MuJoCo peak plantarflexor moment, the child's stance ankle (N m)",
                lambda f: f["mujoco"]["ankle_peak"] if f.get("mujoco") else None,
                None,
                "from MuJoCo's contact wrench about the ankle; landings included",
            )
        )
    return rows


def _assistance_rows(row: Callable[..., list[object]]) -> list[list[object]]:
    """What the exoskeleton supplies per joint within its motors and what the child must
    (:func:`pedexo.gait.assistance`, each mode's gait)."""

    def share(key: str, i: int) -> Callable[[dict[str, Any]], Any]:
        return lambda f: f["assistance"][key][i] if f.get("assistance") else None

    motor = MotorBudget.actuator()
    limits = f"{motor.peak:g} N m, {motor.power:g} W, {motor.continuous:g} N m RMS"

    rows = [
        row(
            f"exoskeleton supplies, {joint}: peak (N m)",
            share("exo_peak", i),
            None,
            f"of the optimized gait's torque, within the motor ({limits})",
        )
        for i, joint in enumerate(JOINTS)
    ]
    rows += [
        row(
            f"child supplies, {joint}: peak / normative",
            share("child_ratio", i),
            None,
            "the rest of the optimized gait's torque, over the child's normative peak moment",
        )
        for i, joint in enumerate(JOINTS)
    ]
    return rows


def _mujoco_outcome(m: dict[str, Any] | None) -> str | None:
    if m is None:
        return None
    if m["outcome"] != "completed":
        return f"{m['outcome']} at {m['failure_time']:.2f} s"
    return f"completed ({m['steps']} steps)"


def _ratio(figures: dict[str, Any], what: str) -> str | None:
    m = figures.get("mujoco")
    if m is None or m["outcome"] != "completed":
        return None
    return f"{100 * (m[what] / m[f'rigid_{what}'] - 1):+.2f} %"


def simulation_table(sim: Simulation, stability: PoincareResult | None = None) -> str:
    """The figures of one walk (``pedexo simulate``) beside the paper's Section 6 numbers."""
    rows = _section6_rows([walk_figures(sim, stability)], is_paper_child(sim.gait.child))
    return format_table(
        ["quantity", "paper", "pedexo", "note"],
        rows,
        "closed-loop simulation (paper: Section 6, 8-year-old)",
    )


def _segments_rows(label: str, paper: dict, ours: dict, width: int) -> list[list[object]]:
    rows = []
    for name, values in paper.items():
        part = ours[name]
        for quantity, p, v in zip(
            ("length (m)", "mass (kg)", "CoM (m)", "inertia (kg m^2)"),
            values,
            (part.length, part.mass, part.com, part.inertia),
        ):
            rows.append([f"{label} {name} {quantity}", p, *[float(v)] * width, _diff(v, p)])
    return rows


def comparison_table(
    child: Child,
    fit_paper: FrameFit,
    targets: Spatiotemporal,
    paper_mode: ModeResult,
    default: ModeResult,
    point: ModeResult | None = None,
) -> str:
    """One table: the paper's numbers beside pedexo's paper mode, pedexo's default (device
    mode) and, when given, the contact-valid point-foot gait (blank paper cell: not
    reported)."""
    modes = [paper_mode, default] + ([point] if point is not None else [])
    width = len(modes)
    rows: list[list[object]] = []
    is8 = is_paper_child(child.to_dict())
    if is8:
        ours2 = {"HAT": child.hat, "Thigh": child.thigh, "Shank": child.shank}
        rows += _segments_rows("Table 2", PAPER["table2"], ours2, width)
    t5 = PAPER["table5"].get(child.age) if child.from_census else None
    for i, (name, mean, sd) in enumerate(
        (
            ("speed (m/s)", targets.speed, targets.speed_sd),
            ("step length (m)", targets.step_length, targets.step_length_sd),
            ("step period (s)", targets.step_period, targets.step_period_sd),
        )
    ):
        paper = t5[i] if t5 else (None, None)
        rows.append([f"Table 5 {name}", paper[0], *[mean] * width, _diff(mean, paper[0])])
        rows.append([f"Table 5 {name} SD", paper[1], *[sd] * width, _diff(sd, paper[1])])
    if is8:
        links = combined_links(child, fit_paper)
        ours6 = {
            "Upper body": links["upper_body"],
            "Thigh": links["thigh"],
            "Shank": links["shank"],
        }
        rows += _segments_rows("Table 6", PAPER["table6"], ours6, width)
        note = "  (Table 6 thigh mass 4.60 contradicts Tables 2 + 4 = 4.404 kg)"
        rows.append([note, None, *[None] * width, ""])
    names = ["paper mode", "default", "point feet"][: len(modes)]
    rows += _section6_rows([mode.figures for mode in modes], is8, names)
    point_note = (
        "; pedexo point feet: the contact-valid gait on the paper's point feet, feedforward + PD"
        if point is not None
        else ""
    )
    return format_table(
        ["quantity", "paper", "pedexo paper mode", "pedexo default (device)"]
        + (["pedexo point feet"] if point is not None else [])
        + ["note"],
        rows,
        f"pedexo reproduce: {child.describe()}\n"
        "paper mode: the paper's point feet, constraints and PD law (18), simulated without "
        "contact checks as in the paper; pedexo default, device mode: rocker feet, a child's "
        "torques and ground forces (GaitOptions.device()), feedforward + PD, every check on"
        + point_note,
    )
