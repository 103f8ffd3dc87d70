"""Plain-text tables for the command line: link parameters now, results beside the paper later."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._tables import format_table
from .conventions import ACTUATED_LABELS as JOINTS
from .fitting import (
    Child,
    FrameFit,
    RigidPart,
    actuator,
    combined_links,
    exoskeleton_components,
)
from .gait import Assistance, Gait, assistance_if_known
from .paper import PAPER

__all__ = [
    "JOINTS",
    "RATING_TOLERANCE",
    "assistance_rows",
    "continuous_rating_note",
    "format_table",
    "gait_results_table",
    "is_paper_child",
    "parameter_tables",
    "peak_rating_note",
    "stability_table",
    "within_rating",
]


def _link_rows(parts: Sequence[RigidPart]) -> list[list[object]]:
    rows: list[list[object]] = [["Length (m)", *(p.length for p in parts)]]
    rows.append(["Mass (kg)", *(p.mass for p in parts)])
    rows.append(["CoM (m)", *(p.com for p in parts)])
    rows.append(["Inertia (kg m^2)", *(p.inertia for p in parts)])
    return rows


def parameter_tables(child: Child, fit: FrameFit) -> str:
    """Child segments (like Table 2), exoskeleton parts (Table 4), combined links (Table 6)."""
    child_parts = [child.hat, child.thigh, child.shank]
    exo = exoskeleton_components(fit.thigh_length)
    combined = combined_links(child, fit)
    note = "CoM from the hip (HAT/upper body, thigh) or the knee (shank); inertia about the CoM."
    blocks = [
        child.describe(),
        format_table(["", "HAT", "Thigh", "Shank"], _link_rows(child_parts), "Child segments"),
        format_table(
            ["", "Hip cradle", "Thigh", "Shank"],
            _link_rows(list(exo.values()))[1:],
            "Exoskeleton components",
        ),
        format_table(
            ["", "Upper body", "Thigh", "Shank"],
            _link_rows(list(combined.values())),
            "Child + exoskeleton links",
        ),
        note,
        "Frame settings: " + fit.describe(),
        f"  hip clearance {1000 * fit.hip_clearance:.1f} mm, shank margin "
        f"{1000 * fit.shank_margin:.1f} mm",
    ]
    return "\n\n".join(blocks)


RATING_TOLERANCE = 1e-6
"""Relative margin of a torque over its rating that still counts as within it: a gait whose
torque is bounded at the rating (``torque_limit``) meets the bound to IPOPT's tolerance only."""


def peak_rating_note(peak: float) -> str:
    """Whether a peak torque [N·m] is within the actuator's peak rating (Section 2.2)."""
    rating = actuator().peak_torque
    if not math.isfinite(peak):
        return ""
    return f"{'within' if within_rating(peak, rating) else 'EXCEEDS'} actuator peak {rating:g}"


def continuous_rating_note(rms: float) -> str:
    """Whether an RMS torque [N·m] is within the actuator's continuous rating."""
    rating = actuator().continuous_torque
    if not math.isfinite(rms):
        return ""
    return f"{'within' if within_rating(rms, rating) else 'EXCEEDS'} continuous {rating:g}"


def within_rating(value: float, rating: float) -> bool:
    """A torque [N·m] within its rating, to :data:`RATING_TOLERANCE`."""
    return value <= rating * (1.0 + RATING_TOLERANCE)


def is_paper_child(child: dict[str, Any]) -> bool:
    """True for the paper's child: the average 8-year-old of Table 1."""
    return child.get("age") == 8 and bool(child.get("from_census", False))


def gait_results_table(gait: Gait, share: Assistance | None = None) -> str:
    """An optimized gait's figures beside the child's Table 5 bounds and the actuator ratings
    (and the paper's Section 6, for the paper's 8-year-old), with the exoskeleton's and the
    child's shares of its torques (``share``; default :func:`~pedexo.gait.assistance` of the
    gait, when it records the child's mass)."""
    t5 = gait.bounds.get("table5", {})
    n_sd = gait.options.get("n_sd", 2.0)
    paper_period = PAPER["optimized_period"] if is_paper_child(gait.child) else None
    rows: list[list[object]] = []
    for label, key, value, paper in (
        ("step period (s)", "step_period", gait.step_period, paper_period),
        ("step length (m)", "step_length", gait.step_length, None),
        ("speed (m/s)", "speed", gait.speed, None),
    ):
        low, high = gait.bounds[key]
        mean = t5.get(key)
        where = _bound_note(value, low, high)
        table5 = f"Table 5: {mean:.3f} ± {n_sd:g} SD = [{low:.3f}, {high:.3f}]" if mean else ""
        rows.append([label, value, paper, f"{table5}{where}"])
    rms = gait.rms_to_reference()
    peak = gait.peak_torques()
    rms_u = gait.rms_torques()
    for i, name in enumerate(JOINTS):
        rows.append([f"RMS to reference, {name} (deg)", float(rms[i]), None, ""])
    for i, name in enumerate(JOINTS):
        rows.append([f"peak torque, {name} (N m)", float(peak[i]), None, peak_rating_note(peak[i])])
    for i, name in enumerate(JOINTS):
        rows.append(
            [f"RMS torque, {name} (N m)", float(rms_u[i]), None, continuous_rating_note(rms_u[i])]
        )
    margins = gait.contact_margins()
    o = gait.options
    mu = o.get("friction", 0.6)
    design = o.get("design_friction") or mu
    rows += [
        [
            "stance normal force, min / max (body weights)",
            f"{margins['min_normal_force_bw']:.3f} / {margins['max_normal_force_bw']:.3f}",
            None,
            f"bounds {o.get('min_normal_force_fraction', 0):g} / "
            f"{o.get('max_normal_force_fraction') or 'none'}",
        ],
        [
            "max |F_x| / F_z",
            margins["max_friction_ratio"],
            None,
            f"design mu {design:g} (ground mu {mu:g})",
        ],
        [
            "max free normal acceleration, stance foot (m/s^2)",
            margins["max_free_normal_acceleration"],
            None,
            f"<= -{o.get('min_liftoff_margin') or 0:g}: the foot does not want to lift off",
        ],
        ["impact impulse F^N (N s)", margins["impulse_normal"], None, "> 0"],
        ["impulse friction margin (N s)", margins["impulse_friction_margin"], None, ">= 0"],
        ["trailing-foot lift-off (m/s)", margins["trailing_liftoff_velocity"], None, "> 0"],
        ["contact-valid", "yes" if gait.contact_valid() else "NO", None, "every criterion above"],
        [
            "open-loop check per interval (deg)",
            gait.verification.get("max_interval_error_deg"),
            None,
            f"<= {gait.verification.get('tolerance_deg', 1e-3):g}: the collocation's own error",
        ],
        [
            "open loop over the whole step (deg)",
            gait.verification.get("max_error_deg"),
            None,
            "the same error grown by the unstable open-loop swing (not judged)",
        ],
        [
            "torque penalty rho (rad^2/(N m)^2)",
            gait.options.get("torque_regularization"),
            None,
            "objective (17) + rho T sum |u|^2",
        ],
        ["IPOPT iterations", gait.stats.get("iterations"), None, gait.stats.get("status", "")],
        [
            "solve time (s)",
            gait.stats.get("solve_time"),
            None,
            f"build {gait.stats.get('build_time', 0):.2f} s",
        ],
    ]
    share = assistance_if_known(gait) if share is None else share
    if share is not None:
        rows += assistance_rows(share)
    active = gait.stats.get("active_constraints", {})
    if active:
        rows.append(
            [
                "active constraints",
                len(active),
                None,
                "; ".join(f"{k} x{n}" for k, n in active.items()),
            ]
        )
    return format_table(
        ["quantity", "pedexo", "paper", "bound / note"],
        rows,
        f"Optimized gait (paper: Section 6{', 8-year-old' if paper_period else ''}; blank: not "
        "reported)",
    )


def assistance_rows(share: Assistance) -> list[list[object]]:
    """The rows (quantity, value, paper, note) of the exoskeleton's and the child's shares of
    a gait's torques, per joint."""
    b = share.budget
    asked = f"{share.fraction:g} of each torque" if share.fraction < 1 else "each torque"
    rows: list[list[object]] = []
    for i, name in enumerate(JOINTS):
        power = f"; power {share.exo_power_peak[i]:.0f} W" + (
            f" (motor {b.power:g})" if b.power is not None else ""
        )
        rows.append(
            [
                f"exoskeleton supplies, {name}: peak (N m)",
                float(share.exo_peak[i]),
                None,
                f"{asked} within the motor: of {share.torque_peak[i]:.3g}{power}",
            ]
        )
    for i, name in enumerate(JOINTS):
        note = f"{share.child_peak[i]:.3g} N m of the normative {share.normative_peak[i]:.3g}"
        note += _capacity_note(share.shortfall[i], share.child_capacity)
        rows.append(
            [f"child supplies, {name}: peak / normative", float(share.child_ratio[i]), None, note]
        )
    note = f"{share.ankle_peak:.3g} N m of the normative {share.ankle_normative_peak:.3g}"
    note += "; the rigid foot's ankle, no exoskeleton motor"
    note += _capacity_note(share.ankle_shortfall, share.child_capacity)
    rows.append(["child supplies, stance ankle: peak / normative", share.ankle_ratio, None, note])
    rms = share.exo_cycle_rms
    continuous = f"continuous {b.continuous:g}" if b.continuous is not None else ""
    rows.append(
        [
            "exoskeleton cycle RMS, hip / knee motor (N m)",
            f"{rms[0]:.3g} / {rms[1]:.3g}",
            None,
            continuous,
        ]
    )
    speed = share.joint_speed_peak
    limit = f"no-load {b.speed:.3g} rad/s" if b.speed is not None else ""
    rows.append(
        [
            "peak joint speed (rad/s)",
            float(np.max(speed)),
            None,
            f"{'within' if share.within_speed else 'EXCEEDS'} {limit}".strip(),
        ]
    )
    return rows


def _capacity_note(short: float, capacity: float | None) -> str:
    """ "; SHORT by … N m of the capacity c" or "; within the capacity c" (nothing unset)."""
    if capacity is None:
        return ""
    if short > 0:
        return f"; SHORT by {short:.3g} N m of the capacity {capacity:g}"
    return f"; within the capacity {capacity:g}"


def _bound_note(value: float, low: float, high: float) -> str:
    """ " (at the lower bound)", " (at the upper bound)" or "" for a value and its range."""
    tol = 1e-6 * max(1.0, abs(low), abs(high))
    if value <= low + tol:
        return " (at the lower bound)"
    if value >= high - tol:
        return " (at the upper bound)"
    return ""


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
