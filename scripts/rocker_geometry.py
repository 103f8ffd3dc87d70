"""The rocker foot's geometry swept for the device mode: radius × forward offset of the arc.

Per age and per (radius [fraction of the height], offset [fraction of the foot length, 0.152 H,
forward of the shank axis]): the device-mode gait (``GaitOptions.device()``) on rocker feet of
that geometry (``build_urdf(..., foot="rocker", rocker_radius=, rocker_offset=)``), with its
peak moment / normative peak (Schwartz 2008, free speed, × the child's mass) for stance hip,
stance knee, swing hip and swing knee, the peak vertical ground force in child body weights,
the joint-angle RMS to the reference, contact validity, step length and period, the objective,
and (``mujoco=12``) the MuJoCo walk on the same URDF (μ 0.6): outcome, steps and the steady
period against the rigid one. ``urdf/config/child.yaml`` (rocker) takes its defaults from this
sweep: ``docs/rocker_geometry.txt``.

Run: ``.venv/bin/python scripts/rocker_geometry.py [ages=6,8,11] [radii=0.159,0.2,0.22]
[offsets=0,0.1,0.15,0.2] [mujoco=0]``.
"""

from __future__ import annotations

import sys

import numpy as np

import pedexo
from pedexo.gait.budget import normative_peaks

FOOT_LENGTH = 0.152  # of the height (urdf/config/child.yaml, rocker)


def measure(age: float, radius: float, offset: float, mujoco_time: float) -> str:
    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    R, d = radius * child.height, offset * FOOT_LENGTH * child.height
    model = pedexo.BipedModel.from_child(
        child, fit, foot="rocker", rocker_radius=R, rocker_offset=d
    )
    head = f"age {age:g} R {radius:.3f} H ({R:.3f} m) offset {offset:.3f} fl ({d * 100:.1f} cm):"
    try:
        gait = pedexo.optimize_gait(model, child, fit=fit, options=pedexo.GaitOptions.device())
    except pedexo.PedexoError as error:
        return f"{head} FAILED {error}"
    normative = normative_peaks() * child.mass
    comparison = pedexo.compare_to_normative(gait)
    vertical = comparison.row("grf", "vertical").gait_peak / comparison.weight
    ratios = "/".join(f"{r:.2f}" for r in gait.peak_torques() / normative)
    angles = "/".join(f"{a:.1f}" for a in gait.rms_to_reference())
    line = (
        f"{head} moments {ratios}, vertical {vertical:.2f} BW, angles RMS {angles} deg, "
        f"contact-valid {gait.contact_valid()}, L {gait.step_length:.3f} m, "
        f"T {gait.step_period:.3f} s, objective {gait.stats['objective']:.3f}"
    )
    if mujoco_time > 0:
        mj = pedexo.simulate(model, gait, duration=mujoco_time, engine="mujoco")
        n = len(mj.step_periods)
        period = np.mean(mj.step_periods[-10:]) / gait.step_period - 1 if n else float("nan")
        line += f"; MuJoCo {mj.outcome}, {n} steps, period {100 * period:+.1f} %"
    return line


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,8,11").split(",")]
    radii = [float(r) for r in args.get("radii", "0.159,0.2,0.22").split(",")]
    offsets = [float(o) for o in args.get("offsets", "0,0.1,0.15,0.2").split(",")]
    mujoco_time = float(args.get("mujoco", "0"))
    for age in ages:
        for radius in radii:
            for offset in offsets:
                print(measure(age, radius, offset, mujoco_time), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
