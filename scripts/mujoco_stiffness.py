"""MuJoCo's walk against the rigid model as the contact stiffens: period per step.

The rigid hybrid model (instantaneous impacts, a pinned stance foot) is the limit of a compliant
contact whose time constant τ goes to 0. This script walks the 8-year-old's point-mode gait (point
feet) and its rocker-foot gait (``foot="rocker"``, no-lift-off margin 6 m/s²) for 5 s in MuJoCo
at τ = 3, 1, 0.5 and 0.3 ms (``SimOptions.contact_time_constant``; physics step 0.1 ms) and
prints the outcome and the first and last step periods beside the rigid model's.

Run: ``.venv/bin/python scripts/mujoco_stiffness.py [duration=5]``.
"""

from __future__ import annotations

import sys

import numpy as np

import pedexo
from pedexo.simulation import simulate

TIME_CONSTANTS = (0.003, 0.001, 0.0005, 0.0003)


def main(duration: float = 5.0) -> None:
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    for foot, options in (("point", {}), ("rocker", {"min_liftoff_margin": 6.0})):
        model = pedexo.BipedModel.from_child(child, fit, foot=foot)
        gait = pedexo.optimize_gait(model, child, fit=fit, **options)
        rigid = simulate(model, gait, duration=duration)
        print(f"{foot}: rigid {rigid.outcome}, period {rigid.step_periods[-1]:.4f} s")
        for tc in TIME_CONSTANTS:
            mj = simulate(model, gait, duration=duration, engine="mujoco", contact_time_constant=tc)
            T = np.asarray(mj.step_periods)
            change = 100 * (T[-1] / rigid.step_periods[-1] - 1) if len(T) else float("nan")
            print(
                f"  tau {1e3 * tc:3.1f} ms: {mj.outcome:15s} {len(T):2d} steps, "
                f"periods {np.round(T[:3], 4)} ... {T[-1] if len(T) else float('nan'):.4f} s "
                f"({change:+.1f} %)"
            )


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:2]))
