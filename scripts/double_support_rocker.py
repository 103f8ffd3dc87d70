"""The two-domain gait (finite double support after each heel strike) on rocker feet, under
the device-mode options: optimized, walked closed loop on the rigid model in both domains,
and walked in MuJoCo on the same URDF, with its two-domain controller
(:class:`pedexo.simulation.two_domain_control.TwoDomainController`; the rigid walk also with
:class:`~pedexo.simulation.FeedforwardPD` alone, the single-domain default, for comparison).

For each age it prints the optimizer's step (period, double-support share, peak moments over
the normative peaks × mass, angle RMS to the reference, peak vertical force of each foot in
body weights, the heel strike's impulses), the rigid two-domain closed loop
(:func:`pedexo.simulation.double_support.simulate_double_support`: outcome, steps, each
step's double-support time and the trailing foot's normal force at its lift-off slips), and
MuJoCo's walk (outcome, steps, how long the trailing foot stays down after each touchdown).
The output is ``docs/double_support_results.txt``.
With ``stability=1`` it adds the return map's eigenvalues
(:func:`pedexo.simulation.double_support_stability.double_support_stability`, finite
differences: minutes).
The contacts roll on the arcs of their soles (``sole_contact``: the trailing foot rolls onto its
toe and leaves from it); with ``pivot=1`` the optimizer may let them pivot about a heel or toe
(device mode's default for the single-domain step: the trailing heel rises in double support).
Run: ``.venv/bin/python scripts/double_support_rocker.py [ages=8] [duration=5] [stability=0]
[pivot=0]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import pedexo
from pedexo.gait.budget import normative_peaks
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
from pedexo.simulation.double_support import simulate_double_support
from pedexo.simulation.double_support_stability import double_support_stability
from pedexo.simulation.two_domain_control import TwoDomainController


def main(ages: list[float], duration: float, stability: bool, pivot: bool = False) -> None:
    for age in ages:
        child = pedexo.Child.from_age(age)
        fit = pedexo.fit_exoskeleton(child)
        model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
        weight = model.total_mass * model.g
        started = time.perf_counter()
        device = pedexo.GaitOptions.device(sole_contact=not pivot)
        options = DoubleSupportOptions(gait=device)
        g = optimize_multidomain_gait(model, child, fit=fit, options=options)
        solve = time.perf_counter() - started
        ratios = g.gait.peak_torques() / (np.asarray(normative_peaks("Free")) * child.mass)
        print(f"age {age:g}: optimized in {solve:.1f} s, {g.stats['iterations']} iterations")
        print(
            f"  step {g.step_period:.3f} s, double support {g.T_ds:.3f} s "
            f"(share {g.ds_share:.3f}), length {g.gait.step_length:.3f} m"
        )
        print(f"  peak moment / normative peak: {np.round(ratios, 2).tolist()}")
        print(f"  angle RMS to the reference [deg]: {np.round(g.gait.rms_to_reference(), 1)}")
        peak_t = g.gait.t[np.argmax(np.abs(g.gait.u), axis=0)] / g.step_period
        print(f"  where each peak is [step fraction]: {np.round(peak_t, 2).tolist()}")
        print(
            f"  peak vertical force: leading {g.gait.stance_force[:, 1].max() / weight:.2f}, "
            f"trailing {g.trailing_force[:, 1].max() / weight:.2f} BW; heel-strike impulses "
            f"leading {np.round(g.impulse_leading, 2).tolist()}, trailing "
            f"{np.round(g.impulse_trailing, 3).tolist()} N s"
        )
        print(f"  active: {g.stats['active_constraints']}")
        plain = simulate_double_support(model, g.gait, duration=duration, rtol=1e-8, atol=1e-10)
        print(
            f"  rigid closed loop, FeedforwardPD alone: {plain.outcome} after "
            f"{len(plain.step_periods)} steps"
            + (
                f" at {plain.failure_time:.3f} s: {plain.failure_detail}"
                if not plain.completed
                else ""
            )
        )
        started = time.perf_counter()
        sim = simulate_double_support(model, g, duration=duration, rtol=1e-8, atol=1e-10)
        ds = sim.stats["double_support"]
        print(
            f"  rigid closed loop, TwoDomainController ({time.perf_counter() - started:.1f} s): "
            f"{sim.outcome} after {len(sim.step_periods)} steps"
            + (f" at {sim.failure_time:.3f} s: {sim.failure_detail}" if not sim.completed else "")
        )
        print(
            f"    step periods {np.round(sim.step_periods, 4).tolist()} s (designed "
            f"{g.step_period:.5f} s, double support {g.T_ds:.5f} s)"
        )
        print(f"    double-support times {np.round(ds['durations'], 4).tolist()} s")
        slips = [round(s["normal_force"], 2) for s in ds["liftoff_slips"]]
        print(f"    trailing normal force where it reached the cone's edge {slips} N")
        print(f"    peak vertical force of both feet {ds['max_vertical_force_bw']:.2f} BW")
        print(
            f"    peak |u| {np.round(np.abs(sim.u).max(axis=0), 1).tolist()} N m (optimized "
            f"{np.round(np.abs(g.gait.u).max(axis=0), 1).tolist()})"
        )
        if stability:
            started = time.perf_counter()
            try:
                r = double_support_stability(model, g, integrator="DOP853")
                print(
                    f"  return map ({time.perf_counter() - started:.0f} s, finite differences): "
                    f"spectral radius {r.spectral_radius:.3f}, |eigenvalues| "
                    f"{np.round(np.abs(r.eigenvalues[:4]), 3).tolist()}, residual "
                    f"{r.residual:.1e}, double support {r.double_support_time:.4f} s"
                )
            except pedexo.PedexoError as error:
                print(f"  return map: {error}")
        controller = TwoDomainController(g, model)
        mj = pedexo.simulate(
            model, g.gait, controller, engine="mujoco", duration=12.0, ground_friction=0.6
        )
        times = np.array(mj.stats["trailing_contact_times"], dtype=float)
        print(
            f"  MuJoCo, TwoDomainController: {mj.outcome} after {len(mj.step_periods)} steps"
            + (f" ({mj.failure_detail})" if not mj.completed else "")
        )
        print(f"    trailing foot on the ground after each touchdown {np.round(times, 4)} s")
        if len(mj.step_periods):
            print(
                f"    step periods: mean {np.mean(mj.step_periods):.3f} s (designed "
                f"{g.step_period:.3f} s), last {np.round(mj.step_periods[-3:], 3).tolist()} s"
            )
        print(f"    peak |u| {np.round(np.abs(mj.u).max(axis=0), 1).tolist()} N m")
        print(flush=True)


if __name__ == "__main__":
    args = dict(a.split("=", 1) for a in sys.argv[1:])
    main(
        [float(a) for a in args.get("ages", "8").split(",")],
        float(args.get("duration", "5")),
        args.get("stability", "0") == "1",
        args.get("pivot", "0") == "1",
    )
