"""The exoskeleton motors' budget, and the share of the joint moments the child must supply.

:class:`MotorBudget`: the actuator's limits (``urdf/config/exoskeleton.yaml``, the paper's
Section 2.2: 21.1 N·m peak, 5.9 N·m continuous, a 144 W motor, 1176 deg/s no-load speed), usable
as optimizer constraints (:class:`~pedexo.gait.double_support.DoubleSupportOptions`): |u| ≤ peak,
the cycle RMS of each motor ≤ continuous (a motor is the stance joint one step and the swing
joint the next), |u ω| ≤ power at the output, |ω| ≤ speed.

:func:`assistance_share`: the model's joint torques are what the child's muscles and the motors
produce together. The exoskeleton supplies a fraction α of each, clipped to its limits (peak,
power at the current speed; then scaled per motor until its cycle RMS is within the continuous
rating); the child supplies the rest, reported against the child's normative moments
(:func:`normative_moments`, Schwartz et al. 2008, N·m/kg × body mass; stance = the first half
of the leg's own cycle, swing = the second half).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid

from ..conventions import ACTUATED
from ..fitting import actuator
from .schwartz import schwartz_curve

__all__ = [
    "MotorBudget",
    "assistance_share",
    "normative_moments",
    "normative_peaks",
    "normative_torque_weights",
]

_MOMENTS = {"hip": "Hip Ext/Flexion", "knee": "Knee Ext/Flexion"}


@dataclass(frozen=True)
class MotorBudget:
    """Limits of one exoskeleton motor at the joint (``None``: not imposed).

    Attributes: peak [N·m], continuous (cycle RMS) [N·m], power (|u ω| at the output) [W],
    speed (|ω|) [rad/s].
    """

    peak: float | None = None
    continuous: float | None = None
    power: float | None = None
    speed: float | None = None

    @classmethod
    def actuator(cls) -> MotorBudget:
        """The paper's actuator: 21.1 N·m, 5.9 N·m, 144 W, 20.5 rad/s."""
        a = actuator()
        return cls(a.peak_torque, a.continuous_torque, a.motor_power, a.no_load_speed)


def normative_moments(speed: str = "Free") -> dict[str, dict[str, float]]:
    """Schwartz's normative sagittal moments [N·m/kg]: ``{"stance_hip": {"peak", "rms"}, ...}``
    (stance: cycle [0, 0.5], swing: [0.5, 1]; RMS over that half; the sagittal knee block of
    the file, see :func:`~pedexo.gait.schwartz.schwartz_curve`)."""
    out: dict[str, dict[str, float]] = {}
    for joint, variable in _MOMENTS.items():
        curve = schwartz_curve("joint_moments.csv", variable, speed)
        data = np.column_stack([curve.cycle, curve.mean])
        for half, keep in (("stance", data[:, 0] <= 0.5), ("swing", data[:, 0] >= 0.5)):
            c, m = data[keep, 0], data[keep, 1]
            out[f"{half}_{joint}"] = {
                "peak": float(np.max(np.abs(m))),
                "rms": float(np.sqrt(trapezoid(m**2, c) / (c[-1] - c[0]))),
            }
    return {k: out[k] for k in ACTUATED}


def normative_peaks(speed: str = "Free") -> np.ndarray:
    """The normative peak moments (4,) [N·m/kg] of stance hip, stance knee, swing hip and
    swing knee (:func:`normative_moments`); × the child's mass for N·m."""
    peaks = normative_moments(speed)
    return np.array([peaks[joint]["peak"] for joint in ACTUATED])


def normative_torque_weights(speed: str = "Free") -> tuple[float, float, float, float]:
    """``GaitOptions.torque_weights`` w_i = (1 N·m/kg ÷ p_i)² from the normative peak moments
    p_i [N·m/kg] of stance hip, stance knee, swing hip and swing knee
    (:func:`normative_moments`): the torque term ρ T Σ_i w_i |u_i|² then counts each joint's
    torque in units of its normative peak, so that a joint a child loads lightly (the swing
    knee, 0.26 N·m/kg at free speed) costs as much at its peak as the stance hip at its own
    (0.73 N·m/kg). Free speed: (1.90, 7.44, 2.56, 14.7) [-]."""
    w = (1.0 / normative_peaks(speed) ** 2).tolist()
    return (w[0], w[1], w[2], w[3])


def assistance_share(
    t: np.ndarray,
    u: np.ndarray,
    omega: np.ndarray,
    budget: MotorBudget | None = None,
    fraction: float = 1.0,
) -> dict[str, np.ndarray]:
    """Split the joint torques u (n, 4) of one step (times t (n,), joint rates ω (n, 4)) into
    the exoskeleton's and the child's (see the module). Returns ``exo``, ``child`` (n, 4)
    [N·m], ``exo_power`` (n, 4) [W] and ``exo_cycle_rms`` (2,) per motor (hip, knee) [N·m]."""
    b = budget or MotorBudget.actuator()
    t, u, omega = (np.asarray(v, dtype=float) for v in (t, u, omega))
    exo = fraction * u
    limit = np.full_like(u, np.inf)
    if b.peak is not None:
        limit = np.minimum(limit, b.peak)
    if b.power is not None:
        limit = np.minimum(limit, b.power / np.maximum(np.abs(omega), 1e-9))
    exo = np.clip(exo, -limit, limit)
    period = t[-1] - t[0]
    rms = np.zeros(2)
    if b.continuous is not None:
        for i in (0, 1):  # a motor: stance joint one step, swing joint the next
            ms = (trapezoid(exo[:, i] ** 2, t) + trapezoid(exo[:, i + 2] ** 2, t)) / (2 * period)
            scale = min(1.0, b.continuous / np.sqrt(ms)) if ms > 0 else 1.0
            exo[:, [i, i + 2]] *= scale
    for i in (0, 1):
        rms[i] = np.sqrt(
            (trapezoid(exo[:, i] ** 2, t) + trapezoid(exo[:, i + 2] ** 2, t)) / (2 * period)
        )
    return {"exo": exo, "child": u - exo, "exo_power": exo * omega, "exo_cycle_rms": rms}
