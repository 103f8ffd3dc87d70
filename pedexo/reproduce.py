"""``pedexo reproduce``: the whole pipeline on built-in defaults, beside the paper's numbers.

Fitted URDF → Pinocchio model → HZD gait optimization → 5 s closed-loop simulation with the
phase-based PD law → Poincaré stability → plots → playback page, and one table of the paper's
values (Tables 2, 5 and 6, Section 6) next to pedexo's.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .report import JOINTS, continuous_rating_note, format_table, peak_rating_note

__all__ = ["PAPER", "ReproduceResult", "reproduce"]

#: Numbers of the paper (8-year-old unless noted).
PAPER: dict[str, Any] = {
    "table2": {  # (length [m], mass [kg], CoM [m], inertia [kg m^2])
        "HAT": (0.621, 21.42, 0.389, 2.0318),
        "Thigh": (0.324, 3.16, 0.140, 0.0345),
        "Shank": (0.377, 1.93, 0.228, 0.0473),
    },
    "table5": {  # age -> (speed, sd [m/s]), (step length, sd [m]), (period, sd [s])
        6: ((1.067, 0.064), (0.478, 0.028), (0.449, 0.030)),
        8: ((1.125, 0.068), (0.532, 0.031), (0.473, 0.031)),
        11: ((1.196, 0.072), (0.601, 0.035), (0.503, 0.033)),
    },
    "table6": {
        "Upper body": (0.621, 22.20, 0.379, 2.0973),
        "Thigh": (0.324, 4.60, 0.148, 0.0511),
        "Shank": (0.377, 2.07, 0.221, 0.0492),
    },
    "optimized_period": 0.518,
    "simulated_period": 0.538,
    "transient_steps": 3,
    "rms_reference_deg": (1.42, 1.07, 1.10, 0.77),
    "rms_optimized_deg": (1.30, 2.35, 1.05, 2.95),
}


@dataclass
class ReproduceResult:
    """What :func:`reproduce` made: file paths, the objects, the comparison table."""

    out: Path
    files: dict[str, Path] = field(default_factory=dict)
    gait: Any = None
    simulation: Any = None
    stability: Any = None
    table: str = ""
    timings: dict[str, float] = field(default_factory=dict)


def _segments_rows(label: str, paper: dict, ours: dict) -> list[list[object]]:
    rows = []
    for name, values in paper.items():
        part = ours[name]
        for quantity, p, v in zip(
            ("length (m)", "mass (kg)", "CoM (m)", "inertia (kg m^2)"),
            values,
            (part.length, part.mass, part.com, part.inertia),
        ):
            rows.append([f"{label} {name} {quantity}", p, float(v), _diff(v, p)])
    return rows


def _diff(value: float, paper: float | None) -> str:
    if paper is None or value is None or not np.isfinite(value):
        return ""
    return f"{100 * (value - paper) / paper:+.1f} %"


def section6_rows(gait, sim, stability, *, paper: bool = True) -> list[list[object]]:
    """Rows of the optimized and simulated gait beside Section 6 (``paper``: 8-year-old)."""

    rows: list[list[object]] = []
    p8 = paper
    rows.append(
        [
            "optimized step period (s)",
            PAPER["optimized_period"] if p8 else None,
            gait.step_period,
            _diff(gait.step_period, PAPER["optimized_period"] if p8 else None),
        ]
    )
    metrics = sim.metrics()
    rows.append(
        [
            "simulated steady-state step period (s)",
            PAPER["simulated_period"] if p8 else None,
            metrics["steady_state_period"],
            _diff(metrics["steady_state_period"], PAPER["simulated_period"] if p8 else None),
        ]
    )
    rows.append(
        [
            "steps until transients decay (1 ms)",
            PAPER["transient_steps"] if p8 else None,
            metrics["transient_steps"],
            "",
        ]
    )
    rows.append(["simulation outcome", None, sim.outcome, f"{metrics['steps']} steps"])
    for key, label in (
        ("rms_reference", "vs phase reference"),
        ("rms_optimized", "vs optimized trajectory"),
    ):
        if key in metrics:
            values = PAPER[f"{key}_deg"]
            for i, joint in enumerate(JOINTS):
                value = float(metrics[key]["deg"][i])
                rows.append(
                    [f"RMS error {label}, {joint} (deg)", values[i] if p8 else None, value, ""]
                )
    if stability is not None:
        top = ", ".join(f"{abs(e):.3f}" for e in stability.eigenvalues[:3])
        rows.append(
            [
                "Poincaré spectral radius",
                None,
                stability.spectral_radius,
                "stable" if stability.stable else "UNSTABLE",
            ]
        )
        rows.append(["Poincaré |eigenvalues| (largest 3)", None, top, ""])
    torques = sim.torque_summary()
    for i, joint in enumerate(JOINTS):
        peak, rms = float(torques["peak"][i]), float(torques["rms"][i])
        rows.append([f"peak torque, {joint} (N m)", None, peak, peak_rating_note(peak)])
        rows.append(
            [f"RMS torque (steady state), {joint} (N m)", None, rms, continuous_rating_note(rms)]
        )
    contact = metrics.get("contact", {})
    for key, label in (
        ("min_normal_force", "min stance normal force (N)"),
        ("max_friction_ratio", "max |F_x| / F_z"),
        ("min_impulse_normal", "min impact impulse F^N (N s)"),
    ):
        if key in contact:
            rows.append([label, None, float(contact[key]), ""])
    return rows


def simulation_table(sim, stability=None) -> str:
    """The metrics of ``pedexo simulate`` beside the paper's Section 6 numbers."""
    child = sim.gait.child if sim.gait is not None else {}
    is8 = child.get("age") == 8 and child.get("from_census", False)
    rows = section6_rows(sim.gait, sim, stability, paper=is8)
    return format_table(
        ["quantity", "paper", "pedexo", "difference / note"],
        rows,
        "closed-loop simulation (paper: Section 6, 8-year-old)",
    )


def stability_table(result) -> str:
    """Poincaré fixed point summary and every eigenvalue."""
    rows: list[list[object]] = [
        ["spectral radius", result.spectral_radius, "stable" if result.stable else "UNSTABLE"],
        ["step period of the fixed point (s)", result.step_period, ""],
        ["step length of the fixed point (m)", result.step_length, ""],
        ["Newton iterations", result.iterations, f"residual {result.residual:.2e}"],
    ]
    for i, e in enumerate(result.eigenvalues):
        rows.append([f"eigenvalue {i + 1}", f"{e.real:+.4f} {e.imag:+.4f}j", f"|.| = {abs(e):.4f}"])
    return format_table(["quantity", "value", "note"], rows, "Poincaré return map on S")


def comparison_table(child, fit_paper, targets, gait, sim, stability) -> str:
    """One table: the paper's numbers beside pedexo's (blank paper cell: not reported)."""
    from .exoskeleton import combined_links

    rows: list[list[object]] = []
    is8 = child.age == 8 and child.from_census
    if is8:
        ours2 = {"HAT": child.hat, "Thigh": child.thigh, "Shank": child.shank}
        rows += _segments_rows("Table 2", PAPER["table2"], ours2)
    t5 = PAPER["table5"].get(child.age) if child.from_census else None
    for i, (name, mean, sd) in enumerate(
        (
            ("speed (m/s)", targets.speed, targets.speed_sd),
            ("step length (m)", targets.step_length, targets.step_length_sd),
            ("step period (s)", targets.step_period, targets.step_period_sd),
        )
    ):
        paper = t5[i] if t5 else (None, None)
        rows.append([f"Table 5 {name}", paper[0], mean, _diff(mean, paper[0])])
        rows.append([f"Table 5 {name} SD", paper[1], sd, _diff(sd, paper[1])])
    if is8:
        links = combined_links(child, fit_paper)
        ours6 = {
            "Upper body": links["upper_body"],
            "Thigh": links["thigh"],
            "Shank": links["shank"],
        }
        rows += _segments_rows("Table 6", PAPER["table6"], ours6)
        rows.append(
            ["  (Table 6 thigh mass 4.60 contradicts Tables 2 + 4 = 4.404 kg)", None, None, ""]
        )
    rows += section6_rows(gait, sim, stability, paper=is8)
    return format_table(
        ["quantity", "paper", "pedexo", "difference / note"],
        rows,
        f"pedexo reproduce: {child.describe()}",
    )


def reproduce(
    age: float = 8,
    out: str | Path = "results",
    *,
    progress: Callable[[str], None] = print,
    html: bool = True,
    plots: bool = True,
    stability: bool = True,
) -> ReproduceResult:
    """Run the whole pipeline for the average child of ``age`` and write every result.

    The exoskeleton is set as in the paper's Tables 4 and 6 (thigh length = the child's thigh
    length); the nearest hole of the real frame is reported beside it.

    Files in ``out``: ``child<age>.urdf``, ``gait<age>.json``, ``sim<age>.npz``,
    ``stability<age>.json``, ``plots/*.png``, ``playback<age>.html``, ``summary<age>.json``.
    """
    from . import __version__
    from .biped import BipedModel
    from .child import Child
    from .exoskeleton import fit_exoskeleton
    from .gait_optimization import optimize_gait
    from .simulation import simulate
    from .spatiotemporal import spatiotemporal
    from .urdf import build_urdf, write_text_atomic

    child = Child.from_age(age)  # bad input fails before anything is written
    result = ReproduceResult(out=Path(out))
    try:
        result.out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        from .errors import PedexoError

        raise PedexoError(f"cannot create {out}: {error.strerror or error}") from None
    tag = f"{age:g}".replace(".", "_")
    clock = time.perf_counter()

    def step(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        result.timings[name] = now - clock
        clock = now

    fit = fit_exoskeleton(child, snap_to_hole=False)
    progress(
        f"[1/7] child and frame: {child.describe()}; {fit.describe()} "
        f"(nearest hole {fit_exoskeleton(child).describe()})"
    )
    urdf = build_urdf(child, fit)
    result.files["urdf"] = write_text_atomic(urdf, result.out / f"child{tag}.urdf")
    model = BipedModel.from_urdf(urdf)
    step("urdf")
    progress("[2/7] gait optimization (CasADi/IPOPT)")
    gait = optimize_gait(model, child, fit=fit)
    result.gait = gait
    result.files["gait"] = gait.save(result.out / f"gait{tag}.json")
    progress(
        f"      {gait.stats['iterations']} iterations, step period {gait.step_period:.3f} s,"
        f" open-loop check {gait.verification['max_error_deg']:.2f} deg"
    )
    step("optimize")
    progress("[3/7] closed-loop simulation, 5 s, phase-based PD (paper's gains)")
    # The paper's simulation has no ground friction limit: the stance-foot checks are off and
    # the friction the walk needs is reported instead (falls, scuffing and invalid impacts
    # still end the run).
    sim = simulate(model, gait, duration=5.0, check_stance_force=False)
    result.simulation = sim
    result.files["simulation"] = sim.save(result.out / f"sim{tag}.npz")
    progress(f"      {sim.outcome}: {len(sim.step_periods)} steps")
    step("simulate")
    if stability:
        progress("[4/7] Poincaré map: fixed point and eigenvalues")
        from .stability import poincare_analysis

        try:
            result.stability = poincare_analysis(model, gait)
        except Exception as error:  # a failed Newton search is a result, not a crash
            progress(f"      Poincaré analysis failed: {error}")
        if result.stability is not None:
            path = result.out / f"stability{tag}.json"
            text = json.dumps(result.stability.to_dict(), indent=1)
            result.files["stability"] = write_text_atomic(text, path)
        step("stability")
    if plots:
        progress("[5/7] plots")
        from .plots import save_all_plots

        for name, path in save_all_plots(sim, gait, result.out / "plots").items():
            result.files[f"plot:{name}"] = path
        step("plots")
    if html:
        progress("[6/7] playback page")
        from .playback import export_html

        result.files["html"] = export_html(sim, result.out / f"playback{tag}.html", ghost=True)
        step("html")
    progress("[7/7] comparison with the paper")
    targets = spatiotemporal(child.leg_length, "Free")
    result.table = comparison_table(child, fit, targets, gait, sim, result.stability)
    summary = {
        "pedexo_version": __version__,
        "inputs": {"age": age, "speed": "Free", "frame": "paper's configuration"},
        "gait": {
            "step_period": gait.step_period,
            "step_length": gait.step_length,
            "stats": gait.stats,
            "verification": gait.verification,
        },
        "simulation": sim.metrics(),
        "stability": result.stability.to_dict() if result.stability is not None else None,
        "timings": result.timings,
        "files": {k: str(v) for k, v in result.files.items()},
    }
    from .gait import _jsonable

    result.files["summary"] = write_text_atomic(
        json.dumps(_jsonable(summary), indent=1), result.out / f"summary{tag}.json"
    )
    step("table")
    return result
