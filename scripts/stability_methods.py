"""Poincaré analysis with exact sensitivities beside finite differences, for every age 6–11.

Per age (the point-foot gait of point mode and the default controller, or the paper's law alone
on the paper-mode gait with ``mode=paper``): the spectral radius of both methods and their
difference, the largest difference between the fixed points, both wall times and their ratio,
and the map evaluations of each. Both run with the same defaults (rtol 1e-9); the exact method's
eigenvalues are within ≈ 3e-6 of converged ones, the finite differences' within ≈ 4e-4.
Run: ``.venv/bin/python scripts/stability_methods.py [ages=6,7,8,9,10,11] [mode=default|paper]``
(slow: ≈ 10 s per age for the finite differences).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _gaits import default_gait

import pedexo

PAPER_MODE = {
    "design_friction": None,
    "min_normal_force_fraction": 0.0,
    "max_normal_force_fraction": None,
    "max_touchdown_velocity": None,
    "min_liftoff_margin": None,
}
"""The overrides of ``GaitOptions.paper()`` (as keywords: the gait cache keys on them)."""


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,7,8,9,10,11").split(",")]
    paper = args.get("mode", "default") == "paper"
    print(
        f"{'age':>4} {'radius exact':>12} {'radius fd':>10} {'diff':>9} {'|dx*|':>8} "
        f"{'t exact':>8} {'t fd':>7} {'ratio':>6} {'maps':>9}"
    )
    for age in ages:
        gait = default_gait(age, **PAPER_MODE) if paper else default_gait(age)
        law = pedexo.PhasePD(gait) if paper else pedexo.FeedforwardPD(gait)
        checks = {"check_stance_force": False} if paper else {}
        results, walls = {}, {}
        for method in ("exact", "fd"):
            start = time.perf_counter()
            try:
                results[method] = pedexo.poincare_analysis(
                    gait.model, gait, law, method=method, **checks
                )
            except pedexo.SolverError as error:
                results[method] = error
            walls[method] = time.perf_counter() - start
        exact, fd = results["exact"], results["fd"]
        if isinstance(exact, Exception) or isinstance(fd, Exception):
            print(
                f"{age:4g} exact: {exact if isinstance(exact, Exception) else 'ok'}; fd: "
                f"{fd if isinstance(fd, Exception) else 'ok'}"
            )
            continue
        print(
            f"{age:4g} {exact.spectral_radius:12.6f} {fd.spectral_radius:10.6f} "
            f"{exact.spectral_radius - fd.spectral_radius:+9.1e} "
            f"{np.max(np.abs(exact.fixed_point - fd.fixed_point)):8.1e} "
            f"{walls['exact']:8.2f} {walls['fd']:7.2f} {walls['fd'] / walls['exact']:6.1f} "
            f"{exact.map_evaluations:>3d} / {fd.map_evaluations:<3d}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
