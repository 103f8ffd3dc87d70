"""The Poincaré fixed point of the point-foot gait (point mode) and the default controller for
every age 6–11.

Per age: the fixed point's step period beside the gait's, the spectral radius, Newton
iterations and warm-up length, the analysis's wall time, and the transient of a 30 s
simulation from the gait's start: the steps until |T_k − T*| stays below 1 ms and 0.1 ms.
Run: ``.venv/bin/python scripts/poincare_ages.py [ages=6,6.5,...,11] [controller=ff-pd|pd]``
(``pd``: the paper's law alone, contact checks off as in the paper).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _gaits import default_gait

import pedexo


def transient(periods: np.ndarray, period: float, tol: float) -> int:
    bad = np.flatnonzero(np.abs(periods - period) >= tol)
    return int(bad[-1] + 1) if len(bad) else 0


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,6.5,7,7.5,8,8.5,9,9.5,10,10.5,11").split(",")]
    paper = args.get("controller", "ff-pd") == "pd"
    columns = ("age", 4), ("T gait", 7), ("T*", 7), ("radius", 7), ("newton", 6), ("t [s]", 6)
    print(" ".join(f"{h:>{w}}" for h, w in (*columns, ("1 ms", 5), ("0.1 ms", 6))))
    for age in ages:
        gait = default_gait(age)
        law = pedexo.PhasePD(gait) if paper else pedexo.FeedforwardPD(gait)
        checks = {"check_stance_force": False} if paper else {}
        start = time.perf_counter()
        try:
            result = pedexo.poincare_analysis(gait.model, gait, law, **checks)
        except pedexo.SolverError as error:
            print(f"{age:4g} failed: {error}")
            continue
        wall = time.perf_counter() - start
        sim = pedexo.simulate(gait.model, gait, law, duration=30.0, rtol=1e-9, atol=1e-11, **checks)
        T = sim.step_periods
        print(
            f"{age:4g} {gait.step_period:7.4f} {result.step_period:7.4f} "
            f"{result.spectral_radius:7.4f} "
            f"{result.iterations:6d} {wall:6.1f} {transient(T, result.step_period, 1e-3):5d} "
            f"{transient(T, result.step_period, 1e-4):6d}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
