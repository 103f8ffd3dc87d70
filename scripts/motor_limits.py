"""Which children can the exoskeleton drive alone? Device mode within every limit of the actuator.

Per age (census children 6-11, Free speed): the device-mode gait (rocker feet,
``GaitOptions.device()``) optimized with the actuator's limits as constraints, each joint's
|u| <= 21.1 N m (``torque_limit``), each joint's power |u q_dot| <= 144 W (``motor_power``)
and each motor's RMS over a stride <= 5.9 N m (``motor_continuous_torque``), beside the same
gait without them. Printed per age: the solver's status and iterations, the peak torques, the
peak powers, the motors' stride RMS, the joint angles' RMS to Schwartz 2008, the peak moment
over the normative peak, contact validity, the child's share of the unconstrained gait
(``pedexo.assistance``: what remains once the exoskeleton supplies what its motors can), and
the constrained gait's 5 s rigid walk and 12 s MuJoCo walk (mu 0.6) with the default
controller.

Run: ``.venv/bin/python scripts/motor_limits.py [ages=6,7,8,9,10,11]`` (about 10 s per age);
the output is ``docs/motor_limits.txt``.
"""

from __future__ import annotations

import sys

import numpy as np

import pedexo

LIMITS = {"torque_limit": 21.1, "motor_power": 144.0, "motor_continuous_torque": 5.9}
JOINTS = ("stance hip", "stance knee", "swing hip", "swing knee")


def _fmt(values: np.ndarray, digits: int = 1) -> str:
    return "/".join(f"{v:.{digits}f}" for v in values)


def _figures(gait: pedexo.Gait) -> str:
    power = np.max(np.abs(gait.u * gait.dq[:, 1:5]), axis=0)
    rms = gait.rms_torques()
    motors = np.sqrt((rms[:2] ** 2 + rms[2:] ** 2) / 2)
    comparison = pedexo.compare_to_normative(gait)
    ratios = np.array([comparison.row("moment", j).peak_ratio for j in JOINTS])
    angles = np.asarray(gait.summary()["rms_to_reference_deg"])
    return (
        f"peaks {_fmt(gait.peak_torques())} N m, power {_fmt(power, 0)} W, motor RMS hip/knee "
        f"{_fmt(motors, 2)} N m, angles RMS {_fmt(angles)} deg, moments {_fmt(ratios, 2)} x "
        f"normative, contact-valid {gait.contact_valid()}"
    )


def one_age(age: float) -> list[str]:
    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit, foot="rocker")
    free = pedexo.optimize_gait(model, child, fit=fit, options=pedexo.GaitOptions.device())
    share = pedexo.assistance(free)
    lines = [
        f"age {age:g}, device mode: {_figures(free)}",
        f"  the child's share of it: {_fmt(share.child_peak)} N m = {_fmt(share.child_ratio, 2)} "
        "x its normative peaks",
    ]
    options = pedexo.GaitOptions.device(**LIMITS)
    try:
        bound = pedexo.optimize_gait(model, child, fit=fit, options=options)
    except pedexo.SolverError as error:
        return [*lines, f"  within the actuator: FAILED {error}"]
    law = pedexo.FeedforwardPD(bound)
    rigid = pedexo.simulate(model, bound, law, duration=5.0)
    mujoco = pedexo.simulate(model, bound, law, duration=12.0, engine="mujoco")
    walk = mujoco.outcome + (f" at {mujoco.failure_time:.2f} s" if not mujoco.completed else "")
    active = ", ".join(k for k in bound.stats["active_constraints"] if "motor" in k or "u[" in k)
    return [
        *lines,
        f"  within the actuator ({bound.stats['iterations']} iterations; active: {active}): "
        f"{_figures(bound)}",
        f"    child's share {_fmt(pedexo.assistance(bound).child_peak, 2)} N m; rigid 5 s "
        f"{rigid.outcome} ({len(rigid.step_periods)} steps); MuJoCo 12 s {walk} "
        f"({len(mujoco.step_periods)} steps)",
    ]


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    ages = [float(a) for a in args.get("ages", "6,7,8,9,10,11").split(",")]
    print(
        f"# scripts/motor_limits.py ages={','.join(f'{a:g}' for a in ages)}: device mode, Free "
        "speed, with the actuator's limits as constraints (21.1 N m, 144 W, 5.9 N m RMS per "
        "motor over a stride) beside it without them; torques, powers, angles and moment "
        "ratios per joint: stance hip/stance knee/swing hip/swing knee"
    )
    for age in ages:
        for line in one_age(age):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
