"""The moment the child's ankle carries under pedexo's rigid feet, against Schwartz 2008.

pedexo's foot is rigid on the shank (the rocker stands for the ankle and foot). For each age this
prints the device-mode gait's stance-ankle row of :func:`pedexo.compare_to_normative` (the
moment a massless foot on an ankle would need, :func:`pedexo.dynamics.ankle_moments`): its peak
and where it is, the normative peak × mass, the ratio, the RMS difference and the time within
±1 SD; then the push-off the rigid foot does not do: Schwartz's positive ankle work over the
stance window and over the whole push-off (to foot off), × mass. With ``two_domain=1`` it adds
the two-domain gait's (``pedexo.gait.double_support``, the leading foot's over the step).
The output is ``docs/ankle_results.txt``.

Run: ``.venv/bin/python scripts/ankle_moments.py [ages=6,7,8,9,10,11] [speed=Free]
[two_domain=0]``.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.integrate import trapezoid

import pedexo
from pedexo.gait import spatiotemporal
from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait
from pedexo.gait.schwartz import schwartz_curve


def push_off_work(child: pedexo.Child, speed: str, end: float) -> float:
    """Schwartz's positive ankle work over the cycle [0, end], × the child's mass, over the
    child's stride time at ``speed`` (two of Table 5's step periods) [J]."""
    curve = schwartz_curve("joint_powers.csv", "Ankle", speed)
    cycle = np.linspace(0.0, end, 2001)
    power = np.interp(cycle, curve.cycle, curve.mean) * child.mass
    stride = 2.0 * spatiotemporal(child.leg_length, speed).step_period
    return float(trapezoid(np.maximum(power, 0.0), cycle)) * stride


def report(label: str, gait: pedexo.Gait) -> None:
    comparison = pedexo.compare_to_normative(gait)
    row = comparison.row("moment", "stance ankle")
    trace = comparison.traces["moment:stance ankle"]
    mass = comparison.mass
    where = 100 * trace.cycle[np.argmax(trace.gait)]
    print(
        f"{label}: peak {row.gait_peak:.1f} N m at {where:.0f} % "
        f"of the cycle (normative {row.normative_peak:.1f} N m = "
        f"{row.normative_peak / mass:.2f} N m/kg x {mass:.1f} kg; ratio {row.peak_ratio:.2f}); "
        f"least {trace.gait.min():.1f} N m (normative {trace.mean.min():.1f}); "
        f"RMS diff {row.rms_difference:.3f} N m/kg; within 1 SD {100 * row.inside_sd:.0f} %"
    )


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,7,8,9,10,11").split(",")]
    speed = args.get("speed", "Free")
    two_domain = args.get("two_domain", "0") == "1"
    for age in ages:
        child = pedexo.Child.from_age(age)
        fit = pedexo.fit_exoskeleton(child)
        model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
        options = pedexo.GaitOptions.device()
        gait = pedexo.optimize_gait(model, child, fit=fit, options=options, speed=speed)
        report(f"age {age:g} device {speed}", gait)
        stance, whole = (push_off_work(child, speed, end) for end in (0.5, 0.65))
        print(
            f"  Schwartz's positive ankle work x mass per stride: {stance:.1f} J by 50 % of the "
            f"cycle, {whole:.1f} J by 65 %; the rigid foot's: 0 J"
        )
        if two_domain:
            ds = DoubleSupportOptions(gait=pedexo.GaitOptions.device(sole_contact=True))
            multi = optimize_multidomain_gait(model, child, fit=fit, options=ds)
            report(f"age {age:g} two-domain {speed}", multi.gait)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
