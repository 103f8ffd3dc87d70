"""IPOPT's numbers do not depend on the process: a solve that does not converge, where any
rounding difference grows, stops at the same iterate whatever BLAS threads the process was
given (a plain process takes every core, a loky or Dask worker one)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import threadpoolctl

from pedexo.gait.solver import MUMPS_BLAS_THREADS, bounds_reached, pin_blas_threads

# 80 iterations of the 7-year-old's Very Fast device-mode step (which does not converge): with
# CasADi's OpenBLAS left at 2 threads its violations end 0.685 / 0.623, at 1 thread 0.678 / 0.633
SOLVE = """
import pedexo
child = pedexo.Child.from_age(7)
fit = pedexo.fit_exoskeleton(child)
model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
options = pedexo.GaitOptions.device(max_iter=80)
try:
    pedexo.optimize_gait(model, child, "Very Fast", fit=fit, options=options)
except pedexo.SolverError as error:
    print(error)
"""


def _failure(threads: int) -> str:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
    done = subprocess.run(
        [sys.executable, "-c", SOLVE], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert "Maximum_Iterations_Exceeded" in done.stdout, done.stdout
    return done.stdout


def test_a_failed_solve_ends_at_the_same_iterate_whatever_the_process_threads():
    assert _failure(1) == _failure(2)


def test_casadis_blas_is_held_at_one_thread():
    import casadi as ca

    x = ca.MX.sym("x")
    options = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
    ca.nlpsol("probe", "ipopt", {"x": x, "f": (x - 1) ** 2}, options)  # loads the plugin
    pin_blas_threads()
    found = [
        info
        for info in threadpoolctl.threadpool_info()
        if os.path.basename(info["filepath"]).startswith("libcasadi-tp-openblas")
    ]
    assert found and all(info["num_threads"] == MUMPS_BLAS_THREADS for info in found)


def test_bounds_reached_counts_the_inequalities_on_or_past_a_bound():
    inf = np.inf
    g = np.array([0.0, 1.0, 2.0, 5.0, -1.0, 0.0])
    lbg = np.array([0.0, 0.0, 0.0, -inf, 0.0, 0.0])
    ubg = np.array([0.0, 1.0, 3.0, 4.0, inf, 3.0])
    names = ["dynamics[0]@0", "a@0", "a@1", "b", "c@0", "a@2"]
    assert bounds_reached(g, lbg, ubg, names) == [
        ("a (lower)", 1),
        ("a (upper)", 1),
        ("b (upper)", 1),
        ("c (lower)", 1),
    ]
    assert bounds_reached(g, lbg, ubg, names, top=1) == [("a (lower)", 1)]
