"""Benchmarks of pedexo beside its peers: prints the median time of each case.

Run from the repository: ``.venv/bin/python scripts/bench.py [sections...]`` (sections:
urdf, dynamics, casadi, optimize, simulate, stability, rocker, reproduce; default all). Each
pedexo case is measured in the same run as its peer where one exists: raw Pinocchio calls for
the dynamics, MuJoCo on the same URDF for the closed loop, Drake's DirectCollocation when
``pydrake`` is installed. The issues' speed targets are printed beside the medians; nothing
here asserts.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import pedexo
from pedexo.dynamics import BipedCasadi, PinnedDynamics, point_contacts

Case = tuple[str, Callable[[], object], str]


def median_time(
    fn: Callable[[], object], *, min_time: float = 0.2, max_runs: int = 100000
) -> float:
    """Median wall time of one call [s], over batches sized to take ~1 ms each."""
    fn()
    start = time.perf_counter()
    fn()
    once = max(time.perf_counter() - start, 1e-7)
    batch = max(1, int(1e-3 / once))
    samples: list[float] = []
    spent = 0.0
    while (spent < min_time or len(samples) < 5) and len(samples) * batch < max_runs:
        start = time.perf_counter()
        for _ in range(batch):
            fn()
        elapsed = time.perf_counter() - start
        samples.append(elapsed / batch)
        spent += elapsed
    return statistics.median(samples)


def _child8():
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    return child, fit, pedexo.BipedModel.from_child(child, fit)


def urdf_cases() -> list[Case]:
    child, fit, _ = _child8()
    return [("urdf: build_urdf (8-year-old)", lambda: pedexo.build_urdf(child, fit), "<= 50 ms")]


def _state():
    q = np.array([0.05, -0.3, 0.2, 0.25, 0.4])
    dq = np.array([0.1, 1.0, -0.5, -2.0, 1.5])
    return q, dq, np.array([1.0, -2.0, 3.0, 0.5, -1.0]), np.array([5.0, -3.0, 2.0, 1.0])


def dynamics_cases() -> list[Case]:
    """BipedModel's calls beside raw Pinocchio: the single call on the extended model (the
    floor), and the same pinned result computed from raw calls on the extended model
    (crba/Coriolis + the stance-foot Jacobian + the J_φ projection, as a user would)."""
    _, _, model = _child8()
    q, dq, _, u = _state()
    dyn = PinnedDynamics(model)
    m, d = model.model, model.model.createData()
    qe, dqe = model.extended_state(q, dq)
    qp, vp = np.zeros(7), np.zeros(7)
    qp[model.pin_index], vp[model.pin_index] = qe, dqe
    tau = np.zeros(7)
    tau[model.pin_index[3:]] = u
    foot = model.stance_foot_frame
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    cols = model.pin_index[2:]
    contact = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D, m, m.frames[foot].parentJoint, m.frames[foot].placement, lwa
    )
    contacts = pin.StdVec_RigidConstraintModel()
    contacts.append(contact)
    contact_datas = pin.StdVec_RigidConstraintData()
    contact_datas.append(contact.createData())
    pin.initConstraintDynamics(m, d, contacts, contact_datas)
    prox = pin.ProximalSettings(1e-12, 1e-12, 1)

    def projected_M():
        Me = pin.crba(m, d, qp)
        J = pin.computeFrameJacobian(m, d, qp, foot, lwa)
        Jphi = np.vstack([-J[0:3:2][:, cols], np.eye(5)])
        return Jphi.T @ Me[np.ix_(model.pin_index, model.pin_index)] @ Jphi

    def pinned_step():
        dyn.set_state(q, dq)
        return dyn.acceleration(u)

    rooted = model.rooted  # the pinned model as a Pinocchio chain from the stance foot
    th, dth = rooted.T @ q, rooted.T @ dq
    mimic_data = rooted.pinned_model.createData()
    landing, landing_datas = point_contacts(m, d, [model.swing_foot_frame])
    free_data = rooted.free_model.createData()
    free_q, free_v = np.r_[0.0, 0.0, th], np.r_[0.0, 0.0, dth]
    swing = rooted.free_model.getFrameId("swing_foot")
    free_landing, free_datas = point_contacts(rooted.free_model, free_data, [swing])

    def raw_post_impact_velocity():
        """The least a pinned state needs: extend q̇ (the stance foot's Jacobian), then the
        impulse dynamics; no impulse, trailing foot, relabelling or checks."""
        J = pin.computeFrameJacobian(m, d, qp, foot, lwa)
        vp[0:2] = -J[0:3:2][:, cols] @ dq
        return pin.impulseDynamics(m, d, qp, vp, landing, landing_datas, 0.0, prox)

    def raw_impact():
        """What the impact's result takes from raw calls on the extended model: the post-impact
        velocity as above, the impulse and the trailing foot's velocity."""
        v = raw_post_impact_velocity()
        force = landing_datas[0].contact_force.linear
        return v, force, pin.getFrameJacobian(m, d, foot, lwa)[0:3:2] @ v

    return [
        ("dynamics: M(q)", lambda: model.M(q), "<= 2x peer"),
        ("  peer: pin.crba (extended 7 x 7)", lambda: pin.crba(m, d, qp), ""),
        (
            "  peer: pin.crba (stance-rooted chain: M in theta = T q)",
            lambda: pin.crba(rooted.model, rooted.data, th),
            "",
        ),
        (
            "  peer: pin.crba (stance-rooted mimic chain: M in q, WORLD)",
            lambda: pin.crba(rooted.pinned_model, mimic_data, q, pin.Convention.WORLD),
            "",
        ),
        ("  peer: the same pinned M from raw calls (projection)", projected_M, ""),
        ("dynamics: C(q, dq)", lambda: model.C(q, dq), "<= 2x peer"),
        ("  peer: pin.computeCoriolisMatrix", lambda: pin.computeCoriolisMatrix(m, d, qp, vp), ""),
        (
            "  peer: pin.computeCoriolisMatrix (stance-rooted chain)",
            lambda: pin.computeCoriolisMatrix(rooted.model, rooted.data, th, dth),
            "",
        ),
        ("dynamics: G(q)", lambda: model.G(q), "<= 10 us"),
        (
            "dynamics: forward_dynamics (BipedModel)",
            lambda: model.forward_dynamics(q, dq, u),
            "<= 2x peer",
        ),
        (
            "  peer: pin.constraintDynamics (stance foot pinned)",
            lambda: pin.constraintDynamics(m, d, qp, vp, tau, contacts, contact_datas, prox),
            "",
        ),
        ("dynamics: PinnedDynamics set_state + acceleration", pinned_step, "<= 2x peer"),
        ("  peer: pin.aba (extended, no contact)", lambda: pin.aba(m, d, qp, vp, tau), ""),
        ("dynamics: impact", lambda: model.impact(q, dq), "<= 2x peer"),
        ("dynamics: reset_map (x+ only)", lambda: model.reset_map(q, dq), "<= 2x peer"),
        (
            "  peer: pin.impulseDynamics (extended model, landing foot)",
            lambda: pin.impulseDynamics(m, d, qp, vp, landing, landing_datas, 0.0, prox),
            "",
        ),
        (
            "  peer: pin.impulseDynamics (free chain rooted at the stance foot)",
            lambda: pin.impulseDynamics(
                rooted.free_model, free_data, free_q, free_v, free_landing, free_datas, 0.0, prox
            ),
            "",
        ),
        (
            "  peer: the same impact from raw calls (Jacobian, impulse, trailing foot)",
            raw_impact,
            "",
        ),
        (
            "  peer: Jacobian + pin.impulseDynamics (post-impact velocity only)",
            raw_post_impact_velocity,
            "",
        ),
        ("dynamics: free_foot_acceleration", lambda: model.free_foot_acceleration(q, dq, u), ""),
        ("dynamics: swing_foot", lambda: model.swing_foot(q), ""),
    ]


def casadi_cases() -> list[Case]:
    import casadi as ca

    sym = BipedCasadi(_child8()[2])
    q, dq, ddq, u = _state()
    cases: list[Case] = []
    for name, args in [
        ("inverse_dynamics", (q, dq, ddq)),
        ("forward_dynamics", (q, dq, u)),
        ("stance_force", (q, dq, ddq)),
        ("free_foot_acceleration", (q, dq, u)),
        ("impact", (q, dq)),
    ]:
        fn = sym.functions[name]
        cases.append((f"casadi: {name}", lambda fn=fn, args=args: fn(*args), ""))
        inputs = [ca.SX.sym(f"x{i}", fn.size1_in(i)) for i in range(fn.n_in())]
        x = ca.vertcat(*inputs)
        jac = ca.Function(
            f"jacobian_{name}", inputs, [ca.jacobian(ca.vertcat(*fn.call(inputs)), x)]
        )
        cases.append((f"casadi: jacobian of {name}", lambda jac=jac, args=args: jac(*args), ""))
    return cases


def optimization_cases() -> list[Case]:
    """optimize_gait cold (fresh process cache: build + solve + check), a new child on the
    reused build (cold start), and a library case (warm start from a solved neighbour), each
    with the NLP's per-point pieces in C (cached build, :mod:`pedexo.native`) and in CasADi's
    virtual machine (``PEDEXO_CC=``: no compiler, e.g. the first run on a machine), beside the
    direct build of the same NLP (numbers baked in, CasADi's own derivatives: the
    pre-issue-12 path) measured in the same run."""
    from pedexo.gait import GaitProblem
    from pedexo.gait.optimization import direct_solution
    from pedexo.gait.problem import clear_problem_cache
    from pedexo.gait.verification import verify_open_loop

    child, fit, model = _child8()
    child9 = pedexo.Child.from_age(9)
    fit9 = pedexo.fit_exoskeleton(child9)
    model9 = pedexo.BipedModel.from_child(child9, fit9)
    compiled = _compile_gait_pieces(model)
    print(f"optimize: C build of the NLP pieces cached: {compiled}")
    kinds = ("cold", "reused", "warm", "cold vm", "warm vm", "peer")
    runs: dict[str, list[dict[str, float]]] = {kind: [] for kind in kinds}

    def timed(kind: str, fn: Callable[[], pedexo.Gait]) -> pedexo.Gait:
        start = time.perf_counter()
        gait = fn()
        runs[kind].append({**gait.stats, "end_to_end": time.perf_counter() - start})
        return gait

    for _ in range(5):
        for suffix, wrap in (("", lambda fn: fn), (" vm", _without_compiler)):
            clear_problem_cache()
            gait = timed("cold" + suffix, wrap(lambda: pedexo.optimize_gait(model, child, fit=fit)))
            if not suffix:
                timed("reused", lambda: GaitProblem().solve(model9, child9, fit=fit9))
            timed(
                "warm" + suffix,
                wrap(lambda g=gait: GaitProblem().solve(model9, child9, initial=g, fit=fit9)),
            )
        start = time.perf_counter()
        _, _, stats = direct_solution(
            model, child, options=pedexo.GaitOptions(min_liftoff_margin=None)
        )
        stats["end_to_end"] = time.perf_counter() - start
        stats["iterations"] = stats["iter_count"]
        runs["peer"].append(stats)
    for run in runs.values():
        for r in run:
            r["per_iteration"] = r["solve_time"] / max(1, r["iterations"])
    check = median_time(lambda: verify_open_loop(gait, model, gait_options(gait)), min_time=0.5)

    def med(kind: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[kind])

    backends = {
        kind: sorted({str(r.get("nlp_backend", "-")) for r in runs[kind]}) for kind in kinds
    }
    rows = [
        (
            "optimize: optimize_gait cold (build + solve + check)",
            med("cold", "end_to_end"),
            "<= 0.8 s",
        ),
        ("  NLP build (C pieces loaded from the cache)", med("cold", "build_time"), ""),
        ("  IPOPT solve", med("cold", "solve_time"), ""),
        ("  per IPOPT iteration", med("cold", "per_iteration"), ""),
        ("  open-loop check (verify_open_loop)", check, ""),
        ("  CasADi's virtual machine (no C compiler)", med("cold vm", "end_to_end"), ""),
        ("    NLP build", med("cold vm", "build_time"), ""),
        ("    IPOPT solve", med("cold vm", "solve_time"), ""),
        ("    per IPOPT iteration", med("cold vm", "per_iteration"), ""),
        ("optimize: new child, reused build, cold start", med("reused", "end_to_end"), ""),
        (
            "optimize: library case (reused build, warm start)",
            med("warm", "end_to_end"),
            "<= 0.3 s",
        ),
        ("  IPOPT solve (warm)", med("warm", "solve_time"), ""),
        ("  CasADi's virtual machine (no C compiler)", med("warm vm", "end_to_end"), ""),
        ("    IPOPT solve (warm)", med("warm vm", "solve_time"), ""),
        ("  peer: direct build (numbers baked in, CasADi AD)", med("peer", "end_to_end"), ""),
        ("    build", med("peer", "build_time"), ""),
        ("    IPOPT solve", med("peer", "solve_time"), ""),
        ("    per IPOPT iteration", med("peer", "per_iteration"), ""),
    ]
    for label, value, target in rows:
        print(f"{label:60s} {_format(value):>11s}  {target}")
    for kind in kinds:
        label = f"  iterations {kind} (NLP pieces: {', '.join(backends[kind])})"
        print(f"{label:60s} {med(kind, 'iterations'):>11.0f}")
    ratio = med("peer", "per_iteration") / med("cold", "per_iteration")
    print(f"{'  per-iteration speed-up over the direct build':60s} {ratio:>10.2f}x")
    ratio = med("cold vm", "per_iteration") / med("cold", "per_iteration")
    print(f"{'  per-iteration speed-up of the C pieces over the VM':60s} {ratio:>10.2f}x")
    try:
        import pydrake  # noqa: F401
    except ImportError:
        print(f"{'  peer: Drake DirectCollocation':60s} {'(pydrake not installed)':>11s}")
    return []


def _compile_gait_pieces(model: pedexo.BipedModel) -> bool:
    """Compile (or find cached) the C build of the default options' NLP pieces, both passes,
    before anything is timed; False when there is no compiler."""
    import dataclasses

    from pedexo import native
    from pedexo.gait.problem import built_problem

    done = True
    options = pedexo.GaitOptions()
    for opts in (dataclasses.replace(options, min_liftoff_margin=None), options):
        built, _ = built_problem(opts, model)
        done &= native.compile_functions(built.pieces(), "gait", built.key) is not None
    return done


def gait_options(gait: pedexo.Gait) -> pedexo.GaitOptions:
    """The options a gait was optimized with."""
    return pedexo.GaitOptions.from_dict(gait.options)


def _without_compiler(fn: Callable[[], object]) -> Callable[[], object]:
    """``fn`` with ``PEDEXO_CC`` empty: the compiled loop and a gait NLP built inside ``fn``
    stay in CasADi's virtual machine."""

    def run() -> object:
        before = os.environ.get("PEDEXO_CC")
        os.environ["PEDEXO_CC"] = ""
        try:
            return fn()
        finally:
            if before is None:
                del os.environ["PEDEXO_CC"]
            else:
                os.environ["PEDEXO_CC"] = before

    return run


def simulation_cases() -> list[Case]:
    child, fit, model = _child8()
    gait = pedexo.optimize_gait(model, child, fit=fit)
    law = pedexo.FeedforwardPD(gait)
    for label, kw in (("continuous", {}), ("1 kHz zero-order hold", {"control_rate": 1000})):
        sim = pedexo.simulate(model, gait, law, **kw)
        if sim.stats["loop"] == "casadi-vm":  # compile now, not inside a timed run
            for _ in range(6):
                sim = pedexo.simulate(model, gait, law, **kw)
        st = sim.stats
        print(
            f"simulate: 5 s {label}: {st['loop']} loop, {st['steps']} steps, "
            f"{st['rejected']} rejected, {st['evaluations']} right-hand sides, {sim.outcome}"
        )
    cases: list[Case] = [
        (
            "simulate: 5 s rigid, default controller, checks on",
            lambda: pedexo.simulate(model, gait, law),
            "<= 50 ms (issue 12)",
        ),
        (
            "  10 s (linear in the duration: 2x the 5 s)",
            lambda: pedexo.simulate(model, gait, law, duration=10.0),
            "",
        ),
        (
            "  CasADi's virtual machine (no C compiler)",
            _without_compiler(lambda: pedexo.simulate(model, gait, law)),
            "",
        ),
        (
            "  the Python loop on Pinocchio (compiled=False, reference)",
            lambda: pedexo.simulate(model, gait, law, compiled=False),
            "",
        ),
        (
            "simulate: 5 s rigid, 1 kHz zero-order hold",
            lambda: pedexo.simulate(model, gait, law, control_rate=1000),
            "<= 100 ms (issue 12)",
        ),
        (
            "  10 s (linear in the duration: 2x the 5 s)",
            lambda: pedexo.simulate(model, gait, law, control_rate=1000, duration=10.0),
            "",
        ),
        (
            "  CasADi's virtual machine (no C compiler)",
            _without_compiler(lambda: pedexo.simulate(model, gait, law, control_rate=1000)),
            "",
        ),
        (
            "  the Python loop on Pinocchio (compiled=False, reference)",
            lambda: pedexo.simulate(model, gait, law, control_rate=1000, compiled=False),
            "",
        ),
    ]
    try:
        import mujoco
    except ImportError:
        print("simulate: MuJoCo peers skipped (pip install pedexo[mujoco])")
        return cases
    from pedexo.simulation.mujoco_engine import ContactParameters, MujocoWalker

    walker = MujocoWalker(model, ContactParameters())
    x0 = np.concatenate([gait.q[0], gait.dq[0]])

    def raw_mujoco():
        """The peer: MuJoCo's own loop, 5 s at 0.1 ms with the same controller at 1 kHz."""
        walker.set_pinned_state(x0[:5], x0[5:], "left")
        m, d = walker.m, walker.d
        dofs = np.concatenate([walker.order["left"][1][3:5], walker.order["right"][1][3:5]])
        for _ in range(5000):
            q, dq = walker.pinned_state("left")  # (no leg switching: a timing peer only)
            d.qfrc_applied[dofs] = law(q, dq)
            mujoco.mj_step(m, d, 10)

    cases += [
        (
            "simulate: 5 s in MuJoCo (pedexo's engine, events, records)",
            lambda: pedexo.simulate(model, gait, law, engine="mujoco"),
            "",
        ),
        ("  peer: raw MuJoCo loop, 5 s, controller at 1 kHz", raw_mujoco, ""),
    ]
    return cases


def stability_cases() -> list[Case]:
    """Poincaré analysis of the 8-year-old's point-foot gait (point mode): exact sensitivities
    (the default)
    beside finite differences of the map (``method="fd"``, the peer), in the same run."""
    child, fit, model = _child8()
    gait = pedexo.optimize_gait(model, child, fit=fit)
    runs: dict[str, list[float]] = {"exact": [], "fd": []}
    results = {}
    for method, repeats in (("exact", 5), ("fd", 3)):
        for _ in range(repeats):
            start = time.perf_counter()
            results[method] = pedexo.poincare_analysis(model, gait, method=method)
            runs[method].append(time.perf_counter() - start)
    exact, fd = results["exact"], results["fd"]
    t_exact, t_fd = statistics.median(runs["exact"]), statistics.median(runs["fd"])
    print(
        f"{'stability: poincare_analysis, exact sensitivities (5 runs)':60s} "
        f"{_format(t_exact):>11s}  <= 1 s (issue 12); {exact.map_evaluations} maps, "
        f"{exact.sensitivity['jacobian_evaluations']} Jacobians"
    )
    print(
        f"{'  peer: method=fd, central differences (3 runs)':60s} {_format(t_fd):>11s}  "
        f"{fd.map_evaluations} maps; time fd / exact {t_fd / t_exact:.2f}"
    )
    print(
        f"{'  spectral radius exact / fd':60s} {exact.spectral_radius:11.6f}  "
        f"{fd.spectral_radius:.6f} (difference {exact.spectral_radius - fd.spectral_radius:+.1e}); "
        f"fixed points within {np.max(np.abs(exact.fixed_point - fd.fixed_point)):.1e}"
    )
    return []


def rocker_cases() -> list[Case]:
    """optimize_gait end to end with rocker feet (``--foot rocker``, issue 11's device target
    < 2 s), the 8-year-old at free speed, with the default options and with the device-mode
    mode's (``GaitOptions.device()``): the first solve in this process (the NLP built)
    and again on the reused build, 3 runs each; and the 5 s closed loop on rocker feet."""
    from pedexo.gait.problem import clear_problem_cache

    child, fit, _ = _child8()
    model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
    for label, options in (
        ("rocker feet", pedexo.GaitOptions()),
        ("device mode", pedexo.GaitOptions.device()),
    ):
        runs: dict[str, list[float]] = {"first": [], "reused": []}
        for _ in range(3):
            clear_problem_cache()
            for kind in ("first", "reused"):
                start = time.perf_counter()
                gait = pedexo.optimize_gait(model, child, fit=fit, options=options)
                runs[kind].append(time.perf_counter() - start)
        name = f"optimize: {label}, end to end (build + solve + check)"
        print(
            f"{name:60s} {_format(statistics.median(runs['first'])):>11s}  < 2 s (issue 11); "
            f"{gait.stats['iterations']} iterations"
        )
        print(f"{'  on the reused build':60s} {_format(statistics.median(runs['reused'])):>11s}")
    walk = pedexo.simulate(model, gait, duration=5.0)
    loop = f"{walk.stats['loop']} loop, {walk.outcome}"
    return [
        (
            f"simulate: 5 s, device mode on rocker feet ({loop})",
            lambda: pedexo.simulate(model, gait, duration=5.0),
            "",
        ),
        (
            "  the Python loop (compiled=False, reference)",
            lambda: pedexo.simulate(model, gait, duration=5.0, compiled=False),
            "",
        ),
    ]


def reproduce_cases() -> list[Case]:
    """``pedexo reproduce`` as a user runs it (a fresh process, default age 8, results in a
    temporary folder), 3 runs; the stages' shares from the last run's summary."""
    import json
    import subprocess
    import tempfile
    from pathlib import Path

    from pedexo.library_engines import cpus

    runs: list[float] = []
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(3):
            start = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "pedexo", "reproduce", "-q", "--out", folder + "/r"],
                check=True,
                stdout=subprocess.DEVNULL,  # the table
            )
            runs.append(time.perf_counter() - start)
        timings = json.loads((Path(folder) / "r" / "summary8.json").read_text())["timings"]
    stages = ", ".join(f"{k} {v:.2f} s" for k, v in timings.items())
    print(
        f"{'reproduce: pedexo reproduce, end to end (3 runs)':60s} "
        f"{_format(statistics.median(runs)):>11s}  <= 10 s (issue 12); "
        f"{cpus()} cores; last run: {stages}"
    )
    return []


SECTIONS: dict[str, Callable[[], list[Case]]] = {
    "urdf": urdf_cases,
    "dynamics": dynamics_cases,
    "casadi": casadi_cases,
    "optimize": optimization_cases,
    "simulate": simulation_cases,
    "stability": stability_cases,
    "rocker": rocker_cases,
    "reproduce": reproduce_cases,
}


def _format(seconds: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:8.2f} {unit}"
    return f"{seconds / 1e-9:8.1f} ns"


def main(argv: list[str]) -> int:
    wanted = argv or list(SECTIONS)
    np.random.seed(0)
    print(f"{'case':60s} {'median':>11s}  target")
    for name, make_cases in SECTIONS.items():
        if not any(name.startswith(w) or w.startswith(name) for w in wanted):
            continue
        for label, fn, target in make_cases():
            print(f"{label:60s} {_format(median_time(fn)):>11s}  {target}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
