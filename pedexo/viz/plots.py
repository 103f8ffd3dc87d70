"""Figures of the paper and beyond (matplotlib, PNG): reference gait, joint angles, cycles,
phase portraits, torques, and the kinetics against the normative ones. Every function returns
the written path.

The figures use matplotlib's object-oriented API (``Figure``), not pyplot: nothing here
selects or changes the user's backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .._files import write_atomic
from ..conventions import ACTUATED_LABELS as JOINTS
from ..fitting import actuator
from ..gait import Gait, NormativeComparison, ReferenceGait, compare_to_normative, reference_gait
from ..simulation import Simulation

__all__ = [
    "plot_cycle_comparison",
    "plot_joint_angles",
    "plot_normative",
    "plot_phase_portraits",
    "plot_reference_gait",
    "plot_torques",
    "save_all_plots",
]


def _figure(rows: int, cols: int, figsize: tuple[float, float], **kwargs: Any):
    """A matplotlib figure and its axes, without pyplot: no backend is chosen or changed (the
    figures are rendered to PNG by the Agg canvas, headless, and a notebook's backend stays)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **kwargs)


def _save(fig, path: str | Path) -> Path:
    fig.tight_layout()
    try:
        return write_atomic(
            path,
            lambda stream: fig.savefig(stream, format="png", dpi=110),
            binary=True,
        )
    finally:
        fig.clear()


def plot_reference_gait(reference: ReferenceGait, path: str | Path) -> Path:
    """Figure 5: the time-normalized reference of one step, mean ± SD, double support shaded.

    Left: hip and knee over the whole gait cycle (model convention: hip extension and knee
    flexion positive) with the stance and swing windows of the model's step; right: the four
    reference curves of one step.
    """
    cycle = reference.cycle()
    fig, (left, right) = _figure(1, 2, figsize=(11, 4))
    for a, b in cycle.double_support:
        left.axvspan(100 * a, 100 * b, color="0.9", zorder=0)
    for name, mean, sd in (("hip", cycle.hip, cycle.hip_sd), ("knee", cycle.knee, cycle.knee_sd)):
        x = 100 * cycle.cycle
        (line,) = left.plot(x, np.degrees(mean), label=name)
        left.fill_between(
            x, np.degrees(mean - sd), np.degrees(mean + sd), alpha=0.2, color=line.get_color()
        )
    for window in (cycle.stance_window, cycle.swing_window):  # the model step's windows
        left.axvline(100 * window[0], ls=":", color="k", lw=0.8)
    left.set(
        xlabel="gait cycle (%)",
        ylabel="angle (deg)",
        title=f"Schwartz et al. 2008, {reference.speed_group} (double support shaded)",
    )
    left.legend()
    tau = np.linspace(0, 1, 201)
    mean, sd = reference.evaluate(tau), reference.evaluate_sd(tau)
    for i, name in enumerate(JOINTS):
        (line,) = right.plot(100 * tau, np.degrees(mean[:, i]), label=name)
        right.fill_between(
            100 * tau,
            np.degrees(mean[:, i] - sd[:, i]),
            np.degrees(mean[:, i] + sd[:, i]),
            alpha=0.15,
            color=line.get_color(),
        )
    right.set(xlabel="step (%)", ylabel="angle (deg)", title="reference of one model step")
    right.legend(fontsize=8)
    return _save(fig, path)


def plot_joint_angles(sim: Simulation, path: str | Path) -> Path:
    """Figure 6: joint angles of the closed-loop simulation over time, impacts marked."""
    fig, axes = _figure(5, 1, figsize=(10, 9), sharex=True)
    names = ("torso pitch", *JOINTS)
    for i, ax in enumerate(axes):
        ax.plot(sim.t, np.degrees(sim.q[:, i]), lw=1.2)
        for t_imp in sim.impact_times:
            ax.axvline(t_imp, color="0.85", lw=0.6, zorder=0)
        ax.set_ylabel(f"{names[i]}\n(deg)", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"closed-loop simulation ({sim.outcome}); grey lines: impacts")
    return _save(fig, path)


def plot_cycle_comparison(sim: Simulation, gait: Gait, path: str | Path) -> Path:
    """Figure 7: the steady-state step against the optimized trajectory, normalized time."""
    tau_sim, q_sim = sim.steady_state_step()
    tau_opt = gait.t / gait.step_period
    fig, axes = _figure(1, 4, figsize=(13, 3.4))
    for i, ax in enumerate(axes):
        ax.plot(100 * tau_opt, np.degrees(gait.q[:, i + 1]), "--", label="optimized")
        ax.plot(100 * tau_sim, np.degrees(q_sim[:, i + 1]), label="simulated, steady state")
        ax.plot(
            100 * tau_opt, np.degrees(gait.reference[:, i]), ":", color="0.5", label="reference"
        )
        ax.set(title=JOINTS[i], xlabel="step (%)")
    axes[0].set_ylabel("angle (deg)")
    axes[0].legend(fontsize=7)
    return _save(fig, path)


def plot_phase_portraits(sim: Simulation, path: str | Path) -> Path:
    """Joint angle against joint rate: transients spiral onto the limit cycle."""
    fig, axes = _figure(1, 5, figsize=(16, 3.4))
    names = ("torso pitch", *JOINTS)
    n = len(sim.t)
    for i, ax in enumerate(axes):
        ax.plot(np.degrees(sim.q[:, i]), np.degrees(sim.dq[:, i]), lw=0.4, color="0.7")
        last = slice(int(0.6 * n), n)
        ax.plot(np.degrees(sim.q[last, i]), np.degrees(sim.dq[last, i]), lw=1.0)
        ax.set(title=names[i], xlabel="angle (deg)")
    axes[0].set_ylabel("rate (deg/s)")
    fig.suptitle("phase portraits (grey: whole run; colour: last 40 %, the limit cycle)")
    return _save(fig, path)


def plot_torques(sim: Simulation, path: str | Path) -> Path:
    """Joint torques with the actuator's peak (21.1 N·m) and continuous (5.9 N·m) ratings."""
    act = actuator()
    fig, axes = _figure(4, 1, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(sim.t, sim.u[:, i], lw=1.0)
        for level, style in ((act.peak_torque, "-"), (act.continuous_torque, "--")):
            ax.axhline(level, color="r", ls=style, lw=0.8)
            ax.axhline(-level, color="r", ls=style, lw=0.8)
        ax.set_ylabel(f"{JOINTS[i]}\n(N m)", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("torques; red: actuator peak (solid) and continuous (dashed) ratings")
    return _save(fig, path)


def plot_normative(comparison: NormativeComparison, path: str | Path) -> Path:
    """The gait's hip and knee moments and powers, its stance ankle's moment and power (under
    the rigid foot, :func:`pedexo.dynamics.ankle_moments`; the power is 0) and its ground force
    over one leg's gait cycle, against the normative mean ± SD scaled to the child's mass (grey
    band).

    The leg is the stance leg over the first half of the step's window and the swing leg over
    the second (the model's step is half a cycle of each, see :mod:`pedexo.gait.normative`);
    the ground force is zero over the swing half, and the impact's impulse is noted. Each
    panel's title gives the peak ratio (gait / normative) of its rows.
    """
    c0 = comparison.cycle_start
    grid = np.linspace(c0, c0 + 1.0, 301)
    panels = (
        ("moment", "hip", "hip moment (N m)"),
        ("moment", "knee", "knee moment (N m)"),
        ("power", "hip", "hip power (W)"),
        ("power", "knee", "knee power (W)"),
        ("moment", "ankle", "ankle moment (N m)"),
        ("power", "ankle", "ankle power (W)"),
        ("grf", "vertical", "vertical ground force (N)"),
        ("grf", "horizontal", "horizontal ground force (N)"),
    )
    fig, axes = _figure(4, 2, figsize=(11, 12.5), sharex=True)
    for ax, (quantity, name, label) in zip(axes.flat, panels):
        curve = comparison.normative_cycle[f"{quantity}:{name}"]
        wrapped = np.where(grid > 1.0, grid - 1.0, grid)
        mean, sd = (np.interp(wrapped, curve[0], curve[k]) for k in (1, 2))
        ax.fill_between(100 * grid, mean - sd, mean + sd, color="0.85", label="normative ± SD")
        ax.plot(100 * grid, mean, color="0.4", lw=1.0, label="normative mean")
        if quantity == "grf":
            trace = comparison.traces[f"grf:{name}"]
            ax.plot(100 * trace.cycle, trace.gait, color="C0", label="gait, stance")
            ax.plot([100 * (c0 + 0.5), 100 * (c0 + 1.0)], [0.0, 0.0], color="C1", label="swing")
            ratios = [comparison.row("grf", name).peak_ratio]
        else:
            ratios = []
            roles = (("stance", "C0"),) if name == "ankle" else (("stance", "C0"), ("swing", "C1"))
            for role, colour in roles:
                trace = comparison.traces[f"{quantity}:{role} {name}"]
                ax.plot(100 * trace.cycle, trace.gait, color=colour, label=f"gait, {role}")
                ratios.append(comparison.row(quantity, f"{role} {name}").peak_ratio)
        ax.axvline(100 * (c0 + 0.5), ls=":", color="k", lw=0.8)
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_ylabel(label, fontsize=9)
        shown = " / ".join(f"{r:.2g}" for r in ratios)
        ax.set_title(f"peak ratio {shown}", fontsize=9)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("gait cycle of the leg (%)")
    ix, iz = comparison.impact_impulse
    fig.suptitle(
        f"gait vs Schwartz et al. 2008 ({comparison.speed}), normative x {comparison.mass:.3g} kg;"
        f" impact impulse ({ix:.2g}, {iz:.2g}) N s at the leg's contact",
        fontsize=10,
    )
    return _save(fig, path)


def save_all_plots(sim: Simulation, gait: Gait, directory: str | Path) -> dict[str, Path]:
    """Every figure into ``directory`` (created): name → path."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    speed = gait.options.get("speed", "Free")
    return {
        "reference_gait": plot_reference_gait(reference_gait(speed), out / "reference_gait.png"),
        "joint_angles": plot_joint_angles(sim, out / "joint_angles.png"),
        "cycle_comparison": plot_cycle_comparison(sim, gait, out / "cycle_comparison.png"),
        "phase_portraits": plot_phase_portraits(sim, out / "phase_portraits.png"),
        "torques": plot_torques(sim, out / "torques.png"),
        "normative": plot_normative(compare_to_normative(gait), out / "normative.png"),
    }
