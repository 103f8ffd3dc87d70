"""Plain-text tables for the command line: link parameters now, results beside the paper later."""

from __future__ import annotations

from collections.abc import Sequence

from .child import Child
from .exoskeleton import FrameFit, combined_links, exoskeleton_components
from .rigid_body import RigidPart

__all__ = ["format_table", "parameter_tables"]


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
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(lines)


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
