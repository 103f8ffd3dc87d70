"""How the gait optimization scales with the number of collocation intervals N (issue 12).

The issue measured ``optimize_gait`` growing as N^1.05 overall but N^1.66 between 32 and 64
intervals. This script takes the time apart, for the parametric NLP that ``optimize_gait`` now
solves and (``--direct``) for the direct build (the pre-issue-12 path, ``direct_solution``):

* per N of ``--nodes``: IPOPT iterations (cold start) and the solve's CPU time per iteration
  (process time: the machine is shared, wall time is not a measurement), split into the
  derivative evaluations (Hessian of the Lagrangian, constraint Jacobian) and IPOPT's own work
  (MUMPS and the barrier updates: the rest); the KKT matrix at the solution, its size,
  nonzeros and the fill-in of its LU factors (SciPy's SuperLU, COLAMD ordering, a stand-in for
  MUMPS' ordering) as factor nonzeros per KKT nonzero; the NLP build and the open-loop check;
* per N of ``--scan``, for the cosine and the uniform mesh: the iterations, how many of them
  took a short step (α < 0.5) and how many needed an inertia correction; and on the cosine
  mesh, the iterations when started from the 16-interval gait (mesh continuation through
  ``GaitProblem.solve(..., initial=)``).

Exponents are log-log slopes between consecutive N. Usage::

    .venv/bin/python scripts/nlp_scaling.py [--nodes 8 16 32 64 128] [--direct]
        [--scan 32 72 4]

Finding (8-year-old, Radau degree 5, December 2026, CPU times on the shared 2-core machine):

* One iteration costs O(N). The KKT matrix's nonzeros grow as N^1.00 and the LU fill per
  nonzero stays at 11-17 from N = 8 to 128: MUMPS' factorization shows no fill-in growth. The
  Hessian and the Jacobian per evaluation grow as N^1.0, IPOPT's own work as N^1.1-1.4, the
  whole iteration as N^1.1 (15.6 ms at 16, 36 at 32, 79 at 64, 166 at 128; the direct build
  41, 88, 171, 373 ms).
* The iteration count has no trend but fluctuates with N: cosine mesh 28 at N = 32, 43 at 64
  (13 short steps, one inertia correction), but 33 at 60, 30 at 68 and 72, 32 at 128; the
  uniform mesh has its own outlier (39 at 48). Neither the mesh nor the linear solver is the
  cause: it is the path of IPOPT on a nonconvex NLP.
* The direct build (the pre-issue-12 NLP) also built in superlinear time, N^1.6-1.8 (1.2 s at
  32, 3.8 s at 64, 12.8 s at 128: CasADi's derivative generation for the whole MX graph). The
  parametric build is O(N) (0.35, 0.73, 1.47 s).

So the issue's N^1.66 between 32 and 64 was N = 64 being an unlucky size for IPOPT, (43 / 28)
× 2 = 2^1.62, on top of the superlinear build. The build is fixed (it is now linear and built
once); the iteration fluctuation is not a defect, and a fine mesh started from a coarse
solution (``initial=`` a 16-interval gait) takes 17-25 iterations at N = 32-128 instead of
28-43, to the same gait.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import pedexo
from pedexo.gait import GaitOptions, GaitProblem
from pedexo.gait.optimization import direct_solution
from pedexo.gait.problem import built_problem
from pedexo.gait.verification import verify_open_loop


def kkt_fill(hess: ca.DM, jac: ca.DM) -> tuple[int, int, float]:
    """(KKT dimension, KKT nonzeros, LU nonzeros per KKT nonzero) of [H + I, Jᵀ; J, −I]."""
    H = sp.csc_matrix(_scipy(hess))
    H = H + sp.triu(H, 1).T + sp.identity(H.shape[0])
    J = sp.csc_matrix(_scipy(jac))
    K = sp.bmat([[H, J.T], [J, -sp.identity(J.shape[0])]], format="csc")
    lu = spla.splu(K, permc_spec="COLAMD", options={"SymmetricMode": True})
    return K.shape[0], K.nnz, (lu.L.nnz + lu.U.nnz) / K.nnz


def _scipy(m: ca.DM) -> sp.csc_matrix:
    sparsity = m.sparsity()
    return sp.csc_matrix(
        (np.asarray(m.nonzeros()), sparsity.row(), sparsity.colind()), shape=m.shape
    )


def parametric_case(model, child, options: GaitOptions, repeats: int) -> dict[str, float]:
    """Build, cold solves (median CPU time of ``repeats``), per-iteration split, KKT fill,
    check."""
    started = time.process_time()
    built, _ = built_problem(options, model)
    build = time.process_time() - started
    gait = GaitProblem(options).solve(model, child)
    tr = built.transcription
    table5 = {k: tuple(gait.bounds[k]) for k in ("speed", "step_length", "step_period")}
    bounds = tr.bounds(model, table5, options)
    reference = pedexo.reference_gait("Free")
    p = tr.parameters(built.sym, model, reference, table5)
    runs = []
    for _ in range(repeats):
        x0 = tr.initial_guess(reference, table5, bounds)
        started = time.process_time()
        tr.solver(x0=x0, p=p, lbx=bounds.lbx, ubx=bounds.ubx, lbg=bounds.lbg, ubg=bounds.ubg)
        runs.append((time.process_time() - started, tr.solver.stats()))
    runs.sort(key=lambda r: r[0])
    solve, stats = runs[len(runs) // 2]
    row = _split(stats, solve)
    x = np.concatenate([[gait.step_period], np.hstack([gait.q, gait.dq, gait.ddq, gait.u]).ravel()])
    lam = np.ones(tr.ng)
    hess = tr.solver.get_function("nlp_hess_l")(x, p, 1.0, lam)
    jac = tr.solver.get_function("nlp_jac_g")(x, p)[1]
    n, nnz, fill = kkt_fill(hess, jac)
    t0 = time.process_time()
    verify_open_loop(gait, model, options)
    check = time.process_time() - t0
    return {**row, "build": build, "kkt": n, "nnz": nnz, "fill": fill, "check": check}


def direct_case(model, child, options: GaitOptions) -> dict[str, float]:
    _, _, stats = direct_solution(model, child, options=options)
    return {**_split(stats, stats["solve_time_cpu"]), "build": stats["build_time_cpu"]}


def _split(stats: dict, solve: float) -> dict[str, float]:
    it = max(1, int(stats["iter_count"]))
    evals = sum(v for k, v in stats.items() if k.startswith("t_proc_nlp"))
    return {
        "iterations": it,
        "solve": solve,
        "per_iteration": solve / it,
        "hessian": stats["t_proc_nlp_hess_l"] / max(1, stats["n_call_nlp_hess_l"]),
        "jacobian": stats["t_proc_nlp_jac_g"] / max(1, stats["n_call_nlp_jac_g"]),
        "ipopt": max(0.0, solve - evals) / it,
        "success": float(bool(stats["success"])),
    }


def slopes(nodes: list[int], values: list[float]) -> list[str]:
    out = [""]
    for (a, va), (b, vb) in zip(zip(nodes, values), zip(nodes[1:], values[1:])):
        out.append(f"{np.log(vb / va) / np.log(b / a):.2f}" if va > 0 and vb > 0 else "")
    return out


def scan(model, child, mesh: str, nodes: list[int]) -> list[str]:
    """ "N: iterations (short steps, inertia corrections)" for each N."""
    out = []
    for n in nodes:
        options = GaitOptions(min_liftoff_margin=None, nodes=n, mesh=mesh)
        gait = GaitProblem(options).solve(model, child)
        history = built_problem(options, model)[0].transcription.solver.stats()["iterations"]
        short = int(np.sum(np.asarray(history["alpha_pr"]) < 0.5))
        corrected = int(np.sum(np.asarray(history["regularization_size"]) > 0))
        out.append(f"{n}: {gait.stats['iterations']} ({short}, {corrected})")
    return out


def continuation(model, child, coarse, nodes: list[int]) -> list[str]:
    """ "N: iterations" of each N started from the gait ``coarse`` (another mesh)."""
    out = []
    for n in nodes:
        gait = GaitProblem(min_liftoff_margin=None, nodes=n).solve(model, child, initial=coarse)
        out.append(f"{n}: {gait.stats['iterations']}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="+", default=[8, 16, 32, 64, 128])
    parser.add_argument("--direct", action="store_true", help="also the direct build (slow)")
    parser.add_argument(
        "--scan", type=int, nargs=3, default=[32, 72, 4], metavar=("FROM", "TO", "STEP")
    )
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    child = pedexo.Child.from_age(8)
    model = pedexo.BipedModel.from_child(child, pedexo.fit_exoskeleton(child))
    rows = []
    for n in args.nodes:
        options = GaitOptions(min_liftoff_margin=None, nodes=n)
        row = parametric_case(model, child, options, args.repeats)
        if args.direct:
            row.update({f"direct_{k}": v for k, v in direct_case(model, child, options).items()})
        rows.append(row)
    columns = [
        ("iterations", 1), ("solve", 1e3), ("per_iteration", 1e3), ("hessian", 1e3),
        ("jacobian", 1e3), ("ipopt", 1e3), ("build", 1e3), ("check", 1e3), ("kkt", 1),
        ("nnz", 1), ("fill", 1),
    ]  # fmt: skip
    if args.direct:
        columns += [
            ("direct_iterations", 1), ("direct_solve", 1e3), ("direct_per_iteration", 1e3),
            ("direct_hessian", 1e3), ("direct_ipopt", 1e3), ("direct_build", 1e3),
        ]  # fmt: skip
    print(
        "cosine mesh, CPU times [ms]; parametric NLP (optimize_gait's), direct_: the direct build"
    )
    print(f"{'N':>4s} " + " ".join(f"{name[:13]:>13s}" for name, _ in columns))
    for n, row in zip(args.nodes, rows):
        print(f"{n:4d} " + " ".join(f"{row[name] * s:13.3g}" for name, s in columns))
    print("log-log slopes between consecutive N:")
    for name, _ in columns:
        values = slopes(args.nodes, [r[name] for r in rows])
        print(f"  {name:22s} " + " ".join(f"{v:>6s}" for v in values))
    nodes = list(range(args.scan[0], args.scan[1] + 1, args.scan[2]))
    print("\niterations per N (short steps α < 0.5, inertia corrections):")
    for mesh in ("cosine", "uniform"):
        print(f"  {mesh:8s} " + "  ".join(scan(model, child, mesh, nodes)), flush=True)
    coarse = GaitProblem(GaitOptions(min_liftoff_margin=None, nodes=16)).solve(model, child)
    print(
        "  cosine, started from the 16-interval gait: "
        + "  ".join(continuation(model, child, coarse, nodes))
    )


if __name__ == "__main__":
    main()
