"""Plain-text tables for the command line: link parameters now, results beside the paper later."""

from __future__ import annotations

from collections.abc import Sequence

from .child import Child
from .exoskeleton import FrameFit, combined_links, exoskeleton_components
from .rigid_body import RigidPart

__all__ = ["format_table", "gait_results_table", "parameter_tables"]


def format_table(header: Sequence[str], rows: Sequence[Sequence[object]], title: str = "") -> str:
    """A fixed-width text table; floats printed with 4 significant digits."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        return "" if value is None else str(value)

    cells = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(header)]
    lines = [title] if title else []
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    lines.append("  ".join("-" * w for w in widths))
    for r in cells:
        first = r[0].ljust(widths[0])
        rest = [c.rjust(w) if _numeric(c) else c.ljust(w) for c, w in zip(r[1:], widths[1:])]
        lines.append("  ".join([first, *rest]).rstrip())
    return "\n".join(lines)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _link_rows(parts: Sequence[RigidPart]) -> list[list[object]]:
    rows = [["Length (m)", *(p.length for p in parts)]]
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


JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee")


def peak_rating_note(peak: float) -> str:
    """Whether a peak torque [N·m] is within the actuator's peak rating (Section 2.2)."""
    from .exoskeleton import actuator

    rating = actuator().peak_torque
    return f"{'within' if peak <= rating else 'EXCEEDS'} actuator peak {rating:g}"


def continuous_rating_note(rms: float) -> str:
    """Whether an RMS torque [N·m] is within the actuator's continuous rating."""
    from .exoskeleton import actuator

    rating = actuator().continuous_torque
    return f"{'within' if rms <= rating else 'EXCEEDS'} continuous {rating:g}"


def gait_results_table(gait) -> str:
    """An optimized gait's figures beside the paper's (Section 6) and the actuator ratings."""
    low, high = gait.bounds["step_period"]
    t5 = gait.bounds.get("table5", {})
    rows: list[list[object]] = [
        [
            "step period (s)",
            gait.step_period,
            0.518,
            f"Table 5: {t5.get('step_period', 0):.3f} ± 2 SD = [{low:.3f}, {high:.3f}]",
        ],
        [
            "step length (m)",
            gait.step_length,
            None,
            "[{:.3f}, {:.3f}]".format(*gait.bounds["step_length"]),
        ],
        ["speed (m/s)", gait.speed, None, "[{:.3f}, {:.3f}]".format(*gait.bounds["speed"])],
    ]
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
    rows += [
        ["min stance normal force (N)", margins["min_normal_force"], None, "> 0"],
        [
            "min friction-cone margin (N)",
            margins["min_friction_margin"],
            None,
            f"mu = {gait.options.get('friction', 0.6)}",
        ],
        ["impact impulse F^N (N s)", margins["impulse_normal"], None, "> 0"],
        ["impulse friction margin (N s)", margins["impulse_friction_margin"], None, ">= 0"],
        ["trailing-foot lift-off (m/s)", margins["trailing_liftoff_velocity"], None, "> 0"],
        ["open-loop check (deg)", gait.verification.get("max_error_deg"), None, "<= 0.5"],
        ["IPOPT iterations", gait.stats.get("iterations"), None, gait.stats.get("status", "")],
        [
            "solve time (s)",
            gait.stats.get("solve_time"),
            None,
            f"build {gait.stats.get('build_time', 0):.2f} s",
        ],
    ]
    return format_table(
        ["quantity", "pedexo", "paper", "bound / note"],
        rows,
        "Optimized gait (paper: Section 6; not reported there: blank)",
    )
