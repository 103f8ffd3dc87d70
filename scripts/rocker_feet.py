"""Point feet vs rocker feet: torques, ground forces, tracking, contact and the MuJoCo walk.

Per age (6, 8, 11 by default) and per configuration:

* ``point``: point mode's gait (point feet, contact-valid, instantaneous double support);
* ``rocker``: rocker feet (``foot="rocker"``: radius 0.18 H, the arc's centre 0.1 foot lengths in
  front of the shank axis, ``urdf/config/child.yaml``), default options with a
  no-lift-off margin of 6 m/s² (at the default 1 m/s² the stance rocker lifts off in MuJoCo
  just before the touchdown);
* ``rocker-gentle``: the same with |u| ≤ 30 N·m and a gentler touchdown (|v_x| ≤ 0.5,
  −v_z ≤ 0.25 m/s), which brings the MuJoCo period back to the rigid one;
* ``device``: rocker feet with the torque term weighted by the normative peak moments
  (``torque_weights=normative_torque_weights()``) and scaled to the child's mass, F_N ≤ 1.2 m g
  (the model's weight, child and exoskeleton), a no-lift-off margin of 2 m/s² and each torque
  within 1.45× the child's normative peak (``GaitOptions.device()``):
  the device mode (the default) of the feet issue.

Printed: optimization time; peak and RMS torques and peak / normative peak (Schwartz, stance =
first half of the cycle, swing = second half); the rigid gait's normal-force range and impact
impulse; MuJoCo's peak vertical stance-foot force (1 kHz force-plate mean) overall and outside
the 20 ms after each landing; joint-angle RMS to the reference; step length, period and speed
against Table 5 ± 2 SD; contact margins; the MuJoCo walk (μ 0.6, τ 3 ms, 12 s): outcome, steps,
steady period and step length (E_h at the pre-impact states) against the gait's; and the
assistance share (exoskeleton up to 21.1 N·m / 144 W / 5.9 N·m cycle RMS, child the rest).

With ``basins=1``, also the device mode solved cold and warm-started from the next
younger age's cold solution (one :class:`~pedexo.gait.problem.GaitProblem`, the same build):
objective, peak moment / normative peak, angle RMS and iterations of both.

``speed`` (default Free): the Schwartz speed group of every gait (its Table 5 bounds, reference
curves and normative peaks). Where a rocker stands on its heel's or toe's edge rather than on
its arc (:func:`pedexo.simulation.sole.sole_contact_mode`) is printed per gait and for MuJoCo.

Run: ``.venv/bin/python scripts/rocker_feet.py [ages=6,8,11] [configs=point,rocker,...]
[speed=Free] [mujoco=12] [basins=1]``.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

import pedexo
from pedexo.gait.budget import MotorBudget, assistance_share, normative_peaks
from pedexo.simulation.sole import HEEL, TOE, sole_contact_mode

CONFIGS = {
    "point": ("point", {}),
    "rocker": ("rocker", {"min_liftoff_margin": 6.0}),
    "rocker-gentle": (
        "rocker",
        {"min_liftoff_margin": 6.0, "torque_limit": 30.0, "max_touchdown_velocity": (0.5, 0.25)},
    ),
    "device": ("rocker", dataclasses.asdict(pedexo.GaitOptions.device())),
}


def fmt(values, spec=".1f") -> str:
    return "/".join(format(float(v), spec) for v in values)


def edges(model: pedexo.BipedModel, q: np.ndarray) -> str:
    """How many samples of the stance foot stand on its heel's and its toe's edge."""
    mode = sole_contact_mode(model, q)
    return f"heel edge {int(np.sum(mode == HEEL))}, toe edge {int(np.sum(mode == TOE))} of {len(q)}"


def measure(age: float, config: str, mujoco_time: float, speed: str = "Free") -> dict:
    foot, options = CONFIGS[config]
    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit, foot=foot)
    weight = model.total_mass * model.g
    started = time.perf_counter()
    gait = pedexo.optimize_gait(model, child, speed, fit=fit, **options)
    wall = time.perf_counter() - started
    normative = normative_peaks(speed) * child.mass
    peak, rms = gait.peak_torques(), gait.rms_torques()
    margins = gait.contact_margins()
    b = gait.bounds
    out = {
        "age": age,
        "config": config,
        "speed": speed,
        "edges": edges(model, gait.q),
        "R": model.foot_radius,
        "opt_time": wall,
        "build_solve": gait.stats["build_time"] + gait.stats["solve_time"],
        "peak": peak,
        "rms": rms,
        "ratio": peak / normative,
        "normative": normative,
        "fn_range": (margins["min_normal_force_bw"], margins["max_normal_force_bw"]),
        "impulse": gait.impulse,
        "angles_rms": gait.rms_to_reference(),
        "L": (gait.step_length, b["step_length"]),
        "T": (gait.step_period, b["step_period"]),
        "v": (gait.speed, b["speed"]),
        "friction_ratio": margins["max_friction_ratio"],
        "a_free": margins["max_free_normal_acceleration"],
        "valid": gait.contact_valid(),
        "open_loop_deg": gait.verification["max_interval_error_deg"],
        "active": gait.stats["active_constraints"],
    }
    omega = gait.dq[:, 1:5]
    share = assistance_share(gait.t, gait.u, omega, MotorBudget.actuator())
    out["exo_peak"] = np.max(np.abs(share["exo"]), axis=0)
    out["exo_rms"] = share["exo_cycle_rms"]
    out["exo_power"] = np.max(np.abs(share["exo_power"]), axis=0)
    out["child_peak_ratio"] = np.max(np.abs(share["child"]), axis=0) / normative
    if mujoco_time > 0:
        mj = pedexo.simulate(model, gait, duration=mujoco_time, engine="mujoco")
        fz = mj.stance_force[:, 1] / weight
        quiet = np.ones(len(mj.t), bool)
        for t_imp in mj.impact_times:
            quiet &= ~((mj.t >= t_imp) & (mj.t < t_imp + 0.02))
        n = len(mj.step_periods)
        lengths = [model.swing_foot(x[:5])[0] for x in mj.pre_impact_states]
        out.update(
            mj_outcome=f"{mj.outcome} {mj.failure_detail}".strip(),
            mj_steps=n,
            mj_T=float(np.mean(mj.step_periods[-10:])) if n else float("nan"),
            mj_L=float(np.mean(lengths[-10:])) if lengths else float("nan"),
            mj_peak_fz=float(fz.max()),
            mj_peak_fz_quiet=float(fz[quiet].max()) if quiet.any() else float("nan"),
            mj_edges=edges(model, mj.q),
        )
    return out


def report(r: dict) -> None:
    print(
        f"age {r['age']:g} {r['config']:<13} {r['speed']} R {r['R']:.3f} m: optimization "
        f"{r['opt_time']:.2f} s (build+solve {r['build_solve']:.2f} s), open loop "
        f"{r['open_loop_deg']:.1e} deg; stance samples on the {r['edges']}"
    )
    print(
        f"  peak torque {fmt(r['peak'])} N m (normative {fmt(r['normative'])}; ratio "
        f"{fmt(r['ratio'], '.2f')}), RMS {fmt(r['rms'])} N m"
    )
    print(
        f"  rigid F_N {r['fn_range'][0]:.2f}-{r['fn_range'][1]:.2f} BW, impulse "
        f"{fmt(r['impulse'], '.2f')} N s; |F_T|/F_N <= {r['friction_ratio']:.3f}, a_z,free <= "
        f"{r['a_free']:.2f} m/s2, contact-valid {r['valid']}"
    )
    print(f"  angles RMS to reference {fmt(r['angles_rms'], '.2f')} deg")
    for key, unit in (("L", "m"), ("T", "s"), ("v", "m/s")):
        value, (lo, hi) = r[key]
        print(f"  {key} {value:.4f} {unit} in [{lo:.4f}, {hi:.4f}]", end="")
    print()
    print(
        f"  assistance: exo peak {fmt(r['exo_peak'])} N m, cycle RMS hip/knee "
        f"{fmt(r['exo_rms'], '.2f')} N m, power {fmt(r['exo_power'], '.0f')} W; child peak / "
        f"normative {fmt(r['child_peak_ratio'], '.2f')}"
    )
    if "mj_steps" in r:
        print(
            f"  MuJoCo: {r['mj_outcome']}, {r['mj_steps']} steps, T {r['mj_T']:.4f} s "
            f"({100 * (r['mj_T'] / r['T'][0] - 1):+.2f} %), L {r['mj_L']:.4f} m "
            f"({100 * (r['mj_L'] / r['L'][0] - 1):+.2f} %), peak vertical stance force "
            f"{r['mj_peak_fz']:.2f} BW, outside landings {r['mj_peak_fz_quiet']:.2f} BW; "
            f"samples on the {r['mj_edges']}"
        )
    print(f"  active: {r['active']}", flush=True)


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,8,11").split(",")]
    configs = [c for c in args.get("configs", ",".join(CONFIGS)).split(",") if c]
    mujoco_time = float(args.get("mujoco", "12"))
    speed = args.get("speed", "Free")
    for age in ages:
        for config in configs:
            try:
                report(measure(age, config, mujoco_time, speed))
            except pedexo.PedexoError as error:
                print(f"age {age:g} {config}: FAILED {error}", flush=True)
    if args.get("basins") == "1":
        basins(ages)
    return 0


def basins(ages: list[float]) -> None:
    """The device mode cold and warm-started from the next younger age's cold gait."""
    print(
        "# cold start vs warm start from the next younger age's device gait (GaitProblem, the "
        "same build): objective, peak moment / normative, angles RMS (deg), iterations"
    )
    problem = pedexo.GaitProblem(pedexo.GaitOptions.device())
    previous = None
    for age in sorted(ages):
        child = pedexo.Child.from_age(age)
        model = pedexo.BipedModel.from_child(child, pedexo.fit_exoskeleton(child), foot="rocker")
        normative = normative_peaks() * child.mass
        runs = [("cold", None)] + ([("warm", previous)] if previous is not None else [])
        for kind, initial in runs:
            gait = problem.solve(model, child, initial=initial)  # Free speed
            if kind == "cold":
                cold = gait
            print(
                f"{age:g} {kind}: obj {gait.stats['objective']:.5f} "
                f"mom {np.round(gait.peak_torques() / normative, 2)} "
                f"rms {np.round(gait.rms_to_reference(), 1)} it {gait.stats['iterations']}",
                flush=True,
            )
        previous = cold


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
