"""Tracking error against the PD gains: why the paper's gains give errors ten times smaller than
the paper's.

Under the PD law (18) alone the torque the motion needs, u*, can only come from the error: u ≈ P
e, so e ≈ u*/P. With the feedforward (u = u*(s) + PD) the error no longer carries the torque.
For the point-foot gait (point mode; age 8 by default): the RMS error to the manifold per joint
[deg] of the rigid closed loop (5 s; contact checks off for the PD law alone, which makes the
ground pull) beside the prediction RMS(u*)/P, for P = the paper's × {1, 0.3, 0.1}, D = 15, with
and without the feedforward; and the steady step period.
Run: ``.venv/bin/python scripts/gain_tracking.py [age=8]``.
"""

from __future__ import annotations

import sys

import numpy as np
from _gaits import default_gait

import pedexo
from pedexo.paper import PAPER_P


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    gait = default_gait(float(args.get("age", "8")))
    u_rms = gait.rms_torques()
    print(f"RMS u* of the gait [N m]: {np.round(u_rms, 1)}")
    print(
        f"{'P':>5} {'law':>6} {'outcome':>14} {'T [s]':>7} {'RMS e [deg]':>30} {'u*/P [deg]':>30}"
    )
    for scale in (1.0, 0.3, 0.1):
        P = np.asarray(PAPER_P) * scale
        for label, law in (
            ("PD", pedexo.PhasePD(gait, P=P)),
            ("FF+PD", pedexo.FeedforwardPD(gait, P=P)),
        ):
            sim = pedexo.simulate(
                gait.model, gait, law, duration=5.0, check_stance_force=label != "PD"
            )
            rms = sim.rms_errors()["deg"] if sim.completed else np.full(4, np.nan)
            period = sim.steady_state_period() if sim.completed else np.nan
            print(
                f"{scale:5.1f} {label:>6} {sim.outcome:>14} {period:7.4f} "
                f"{np.array2string(rms, precision=3):>30} "
                f"{np.array2string(np.degrees(u_rms / P), precision=3):>30}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
