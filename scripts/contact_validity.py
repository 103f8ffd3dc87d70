"""Is the point-foot walk (point mode) physically true? The contact of the point-foot gait and
the default controller per age, in pedexo's rigid model and in MuJoCo.

Per age (6–11 by default): the optimized gait's contact margins (normal force in body weights,
|F_T|/F_N, the stance foot's free normal acceleration, impact impulse, trailing-foot lift-off);
a 5 s rigid walk with every contact check on and no grace (continuous control) and at 1 kHz
zero-order hold (grace: one control period); and a 20 s MuJoCo walk (μ = 0.6, τ = 3 ms) with
its steady step period and length against the rigid 1 kHz walk's.
Run: ``.venv/bin/python scripts/contact_validity.py [ages=6,7,8,9,10,11] [mujoco=20]``.
"""

from __future__ import annotations

import sys

import numpy as np
from _gaits import default_gait

import pedexo


def steady(sim: pedexo.Simulation, last: int = 10) -> tuple[float, float]:
    return float(np.mean(sim.step_periods[-last:])), float(np.mean(sim.step_lengths[-last:]))


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,7,8,9,10,11").split(",")]
    mujoco_time = float(args.get("mujoco", "20"))
    for age in ages:
        gait = default_gait(age)
        m = gait.contact_margins()
        print(
            f"age {age:g}: gait T {gait.step_period:.4f} s, F_N {m['min_normal_force_bw']:.2f}-"
            f"{m['max_normal_force_bw']:.2f} BW, |F_T|/F_N <= {m['max_friction_ratio']:.3f}, "
            f"a_z,free <= {m['max_free_normal_acceleration']:.2f} m/s2, contact-valid "
            f"{gait.contact_valid()}"
        )
        cont = pedexo.simulate(gait.model, gait, duration=5.0)
        zoh = pedexo.simulate(gait.model, gait, duration=5.0, control_rate=1000)
        for label, sim in (("rigid, continuous", cont), ("rigid, 1 kHz", zoh)):
            c = sim.contact_margins()
            print(
                f"  {label:<18} {sim.outcome:<10} {len(sim.step_periods):3d} steps, min F_N "
                f"{c['min_normal_force_bw']:.2f} BW, max |F_T|/F_N {c['max_friction_ratio']:.3f}, "
                f"max a_z,free {c['max_free_normal_acceleration']:.2f} m/s2, "
                f"{len(sim.contact_episodes)} tolerated episodes {sim.failure_detail}"
            )
        if mujoco_time > 0:
            mj = pedexo.simulate(gait.model, gait, duration=mujoco_time, engine="mujoco")
            ref = pedexo.simulate(gait.model, gait, duration=mujoco_time, control_rate=1000)
            (T, L), (Tr, Lr) = steady(mj), steady(ref)
            print(
                f"  MuJoCo {mujoco_time:g} s:       {mj.outcome:<10} "
                f"{len(mj.step_periods):3d} steps, "
                f"T {T:.4f} s ({100 * (T / Tr - 1):+.2f} %), L {L:.4f} m "
                f"({100 * (L / Lr - 1):+.2f} %) vs rigid 1 kHz; {mj.stats['wall_time']:.1f} s wall "
                f"{mj.failure_detail}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
