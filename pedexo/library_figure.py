"""The population figure of a gait library (:mod:`pedexo.library`, ``library.png``): its gaits'
step period, length and speed against age per speed group over Table 5's bands (a cross over a
gait whose MuJoCo walk failed, when the library walked them), the motors' torques over the
actuator's ratings, and the Poincaré spectral radius when the library has it.
matplotlib loads in :func:`plot_library`, in the process that draws."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._files import write_atomic
from .fitting import Child, actuator
from .gait import SPEEDS, spatiotemporal
from .library_index import QUANTITIES, UNITS

__all__ = ["plot_library"]


def _bands(speed: str, n_sd: float = 2.0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Ages 6-11 and, per quantity, (mean, low, high) of the census child's Table 5 values."""
    ages = np.linspace(6.0, 11.0, 26)
    out: dict[str, list] = {q: [] for q in QUANTITIES}
    for age in ages:
        t = spatiotemporal(Child.from_age(float(age)).leg_length, speed)
        for q in QUANTITIES:
            mean, sd = getattr(t, q), getattr(t, f"{q}_sd")
            out[q].append((mean, mean - n_sd * sd, mean + n_sd * sd))
    return ages, {q: np.array(v) for q, v in out.items()}


def plot_library(rows: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> Path:
    """The population figure (PNG): step period, step length and speed against age per speed
    group over the census child's Table 5 bands (mean ± 2 SD, dashed: the mean; a measured
    child is an open marker with its own bounds as a bar; a cross: its MuJoCo walk failed), the
    motors' peak and RMS torques over the actuator's ratings, and the Poincaré spectral radius
    when the library has it. Cases without a gait or an age are counted in the title."""
    # matplotlib loads here, in the process that draws, not in every worker that runs cases.
    from matplotlib.figure import Figure

    good = [r for r in rows if r.get("status") == "ok" and r.get("age") is not None]
    speeds = [s for s in SPEEDS if any(r.get("speed_group") == s for r in rows)]
    sets = list(dict.fromkeys(r["option_set"] for r in good))
    colour = {s: f"C{i}" for i, s in enumerate(SPEEDS)}
    marker = dict(zip(sets, "osD^v<>p*h" * len(sets)))
    groups: dict[tuple[str, str, bool], list[Mapping[str, Any]]] = {}
    for r in good:  # one line per group: a figure of thousands of children stays fast
        groups.setdefault((r["speed_group"], r["option_set"], r["source"] == "census"), []).append(
            r
        )
    fell = [r for r in good if r.get("mujoco_outcome") not in (None, "completed")]
    fig = Figure(figsize=(15, 8.5), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True).ravel()
    bands = {speed: _bands(speed) for speed in speeds}  # every quantity's, once per group
    for ax, q in zip(axes, QUANTITIES):
        for speed in speeds:
            ages, band = bands[speed][0], bands[speed][1][q]
            c = colour[speed]
            ax.fill_between(ages, band[:, 1], band[:, 2], color=c, alpha=0.12, lw=0)
            ax.plot(ages, band[:, 0], color=c, lw=0.8, ls="--")
        for (speed, name, census), group in groups.items():
            c, age = colour[speed], [r["age"] for r in group]
            ax.plot(age, [r[q] for r in group], marker[name], color=c, mfc=c if census else "none")
            if not census:  # a measured child's own bounds
                low, high = [r[f"{q}_low"] for r in group], [r[f"{q}_high"] for r in group]
                ax.vlines(age, low, high, color=c, lw=0.6)
        if fell:
            ax.plot([r["age"] for r in fell], [r[q] for r in fell], "x", color="k", ms=9)
        label = q.replace("_", " ")
        ax.set(ylabel=f"{label} ({UNITS[q]})", title=f"{label} against Table 5 ± 2 SD")
    act = actuator()
    ratings = {"peak": (act.peak_torque, "-"), "rms": (act.continuous_torque, "--")}
    for ax, kind in zip(axes[3:5], ratings):
        for (speed, _, _), group in groups.items():
            age, c = [r["age"] for r in group], colour[speed]
            ax.plot(age, [r[f"{kind}_torque_hip"] for r in group], "o", color=c)
            ax.plot(age, [r[f"{kind}_torque_knee"] for r in group], "s", color=c, mfc="none")
        for name, (level, style) in ratings.items():
            rating = "continuous" if name == "rms" else "peak"
            ax.axhline(level, color="r", ls=style, lw=1.0, label=f"{rating} rating {level:g} N m")
        ax.set(ylabel="torque (N m)", ylim=(0, None), title=f"{kind} motor torque over a stride")
        ax.legend(fontsize=7, loc="upper left", title="filled: hip, open: knee", title_fontsize=7)
    radius = [r for r in good if r.get("spectral_radius") is not None]
    for speed in speeds:
        mine = [r for r in radius if r["speed_group"] == speed]
        spectral = [r["spectral_radius"] for r in mine]
        axes[5].plot([r["age"] for r in mine], spectral, "o", color=colour[speed])
    if radius:
        axes[5].axhline(1.0, color="r", lw=1.0)
        axes[5].set(ylabel="spectral radius", title="Poincaré spectral radius (stable < 1)")
    else:
        axes[5].set_axis_off()
    for ax in axes[3:]:
        ax.set_xlabel("age (yr)")
        ax.tick_params(labelbottom=True)
    handles = [axes[0].plot([], [], "o", color=colour[s], label=s)[0] for s in speeds]
    if len(sets) > 1:
        handles += [axes[0].plot([], [], marker[n], color="0.4", label=n)[0] for n in sets]
    if fell:
        handles.append(axes[0].plot([], [], "x", color="k", label="failed in MuJoCo")[0])
    where = {"loc": "center"} if not radius else {"loc": "outside lower center", "ncols": 8}
    (axes[5] if not radius else fig).legend(handles=handles, title="speed group", **where)
    left = len(rows) - len(good)
    note = f" ({left} not shown: no gait or no age)" if left else ""
    fig.suptitle(f"gait library: {len(good)} of {len(rows)} cases{note}")
    try:
        return write_atomic(
            path, lambda s: fig.savefig(s, format="png", dpi=100, bbox_inches="tight"), binary=True
        )
    finally:
        fig.clear()
