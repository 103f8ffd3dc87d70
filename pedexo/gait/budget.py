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
of the leg's own cycle, swing = the second half). :func:`assistance` applies it to a
:class:`~pedexo.gait.Gait` and reports, per joint, what the exoskeleton supplies and what remains
for the child against the child's normative moment (:class:`Assistance`), with the shortfall
when the clinician has set how much the child can contribute (``child_capacity``). The child's
stance ankle is the child's alone (the exoskeleton drives no ankle): its peak moment under the
rigid foot (:func:`pedexo.dynamics.ankle_moments`) is reported against Schwartz's stance peak
(plantarflexor), with its own shortfall.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from scipy.integrate import trapezoid

from ..conventions import ACTUATED
from ..dynamics import ankle_moments
from ..errors import InvalidInputError, OutOfRangeError
from ..fitting import actuator
from .schwartz import check_speed, schwartz_curve

if TYPE_CHECKING:
    from .gait import Gait

__all__ = [
    "Assistance",
    "MotorBudget",
    "assistance",
    "assistance_if_known",
    "assistance_share",
    "check_share_inputs",
    "motor_mean_squares",
    "normative_ankle_peak",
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
        for half, figures in _half_cycles(variable, speed).items():
            out[f"{half}_{joint}"] = figures
    return {k: out[k] for k in ACTUATED}


def _half_cycles(variable: str, speed: str) -> dict[str, dict[str, float]]:
    """``{"stance": {"peak", "rms"}, "swing": ...}`` [N·m/kg] of one of Schwartz's moments over
    the cycle's halves [0, 0.5] and [0.5, 1]."""
    curve = schwartz_curve("joint_moments.csv", variable, speed)
    data = np.column_stack([curve.cycle, curve.mean])
    out = {}
    for half, keep in (("stance", data[:, 0] <= 0.5), ("swing", data[:, 0] >= 0.5)):
        c, m = data[keep, 0], data[keep, 1]
        out[half] = {
            "peak": float(np.max(np.abs(m))),
            "rms": float(np.sqrt(trapezoid(m**2, c) / (c[-1] - c[0]))),
        }
    return out


def normative_peaks(speed: str = "Free") -> np.ndarray:
    """The normative peak moments (4,) [N·m/kg] of stance hip, stance knee, swing hip and
    swing knee (:func:`normative_moments`); × the child's mass for N·m."""
    peaks = normative_moments(speed)
    return np.array([peaks[joint]["peak"] for joint in ACTUATED])


def normative_ankle_peak(speed: str = "Free") -> float:
    """Schwartz's normative peak ankle moment over stance, cycle [0, 0.5] [N·m/kg] (the
    plantarflexor push-off peak, 1.23 N·m/kg at 48 % of the cycle at free speed)."""
    return _half_cycles("Ankle Dorsi/Plantarflexion", speed)["stance"]["peak"]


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

    def cycle_rms(i: int) -> float:  # a motor: stance joint one step, swing joint the next
        squares = trapezoid(exo[:, i] ** 2, t) + trapezoid(exo[:, i + 2] ** 2, t)
        return float(np.sqrt(squares / (2 * period)))

    if b.continuous is not None:
        for i in (0, 1):
            motor = cycle_rms(i)
            if motor > b.continuous:
                exo[:, [i, i + 2]] *= b.continuous / motor
    rms = np.array([cycle_rms(i) for i in (0, 1)])
    return {"exo": exo, "child": u - exo, "exo_power": exo * omega, "exo_cycle_rms": rms}


@dataclass(frozen=True)
class Assistance:
    """How one step's joint torques split between the exoskeleton and the child
    (:func:`assistance`); every (4,) array is per joint: stance hip, stance knee, swing hip,
    swing knee.

    Attributes:
        fraction: the share α of each torque the exoskeleton is asked for [-].
        child_capacity: the fraction of the child's normative peak moment the child can
            supply at each joint (set by the clinician; ``None``: not set) [-].
        budget: the motors' limits.
        speed: the Schwartz speed group of the normative moments; mass: the child's [kg].
        torque_peak: peak |u| of the gait [N·m].
        exo_peak: peak |u_exo| [N·m]; exo_power_peak: peak |u_exo ω| [W].
        exo_cycle_rms: each motor's RMS over the cycle (hip, knee) (2,) [N·m].
        child_peak: peak |u − u_exo|, the child's share [N·m].
        normative_peak: the child's normative peak moments, N·m/kg × mass [N·m].
        joint_speed_peak: peak |ω| [rad/s], against the motors' no-load speed.
        ankle_peak: peak |moment| of the child's stance ankle under the rigid foot, all the
            child's [N·m]; ankle_normative_peak: its normative stance peak × mass [N·m].
    """

    fraction: float
    child_capacity: float | None
    budget: MotorBudget
    speed: str
    mass: float
    torque_peak: np.ndarray
    exo_peak: np.ndarray
    exo_power_peak: np.ndarray
    exo_cycle_rms: np.ndarray
    child_peak: np.ndarray
    normative_peak: np.ndarray
    joint_speed_peak: np.ndarray
    ankle_peak: float
    ankle_normative_peak: float

    @property
    def ankle_ratio(self) -> float:
        """The child's stance-ankle peak over its normative peak [-]."""
        return self.ankle_peak / self.ankle_normative_peak

    @property
    def ankle_shortfall(self) -> float:
        """What the child's ankle would have to carry beyond ``child_capacity`` × its
        normative peak [N·m] (0 when no capacity is set)."""
        if self.child_capacity is None:
            return 0.0
        return max(self.ankle_peak - self.child_capacity * self.ankle_normative_peak, 0.0)

    @property
    def child_ratio(self) -> np.ndarray:
        """The child's peak share over the child's normative peak moment (4,) [-]."""
        return self.child_peak / self.normative_peak

    @property
    def shortfall(self) -> np.ndarray:
        """What the child would have to supply beyond ``child_capacity`` × the normative peak
        (4,) [N·m]: the torque neither can give (zeros when no capacity is set)."""
        if self.child_capacity is None:
            return np.zeros(4)
        return np.maximum(self.child_peak - self.child_capacity * self.normative_peak, 0.0)

    @property
    def within_speed(self) -> bool:
        """Every joint's peak rate within the motors' no-load speed."""
        limit = self.budget.speed
        return limit is None or bool(np.all(self.joint_speed_peak <= limit))

    @property
    def met(self) -> bool:
        """The exoskeleton and the child together supply the gait's torques: no shortfall (the
        child's ankle's included) and every joint within the motors' speed (the exoskeleton's
        share is within its torque, power and continuous limits by construction)."""
        return self.within_speed and not np.any(self.shortfall > 0) and self.ankle_shortfall == 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready figures (SI units)."""
        arrays = (
            "torque_peak",
            "exo_peak",
            "exo_power_peak",
            "exo_cycle_rms",
            "child_peak",
            "normative_peak",
            "joint_speed_peak",
        )
        return {
            "fraction": self.fraction,
            "child_capacity": self.child_capacity,
            "budget": vars(self.budget),
            "speed": self.speed,
            "mass": self.mass,
            **{name: getattr(self, name).tolist() for name in arrays},
            "child_ratio": self.child_ratio.tolist(),
            "shortfall": self.shortfall.tolist(),
            "ankle_peak": self.ankle_peak,
            "ankle_normative_peak": self.ankle_normative_peak,
            "ankle_ratio": self.ankle_ratio,
            "ankle_shortfall": self.ankle_shortfall,
            "within_speed": self.within_speed,
            "met": self.met,
        }


def assistance(
    gait: Gait,
    *,
    fraction: float = 1.0,
    child_capacity: float | None = None,
    budget: MotorBudget | None = None,
) -> Assistance:
    """The exoskeleton's and the child's shares of ``gait``'s joint torques
    (:func:`assistance_share`: the exoskeleton supplies ``fraction`` of each torque within the
    motors' ``budget``, default :meth:`MotorBudget.actuator`; the child the rest), against the
    child's normative peak moments at the gait's speed group, with the shortfall beyond
    ``child_capacity`` × those peaks when it is set.

    Raises:
        OutOfRangeError: ``fraction`` outside [0, 1] or ``child_capacity`` outside [0, 10].
        InvalidInputError: the gait records no child's mass.
    """
    check_share_inputs(fraction, child_capacity)
    mass = gait.child.get("mass")
    if mass is None:
        raise InvalidInputError("mass", None, "a child's mass: the gait records none")
    speed = check_speed(gait.options.get("speed", "Free"))
    b = budget or MotorBudget.actuator()
    omega = np.asarray(gait.dq, dtype=float)[:, 1:5]
    share = assistance_share(gait.t, gait.u, omega, b, fraction)
    return Assistance(
        fraction=float(fraction),
        child_capacity=None if child_capacity is None else float(child_capacity),
        budget=b,
        speed=speed,
        mass=float(mass),
        torque_peak=np.max(np.abs(gait.u), axis=0),
        exo_peak=np.max(np.abs(share["exo"]), axis=0),
        exo_power_peak=np.max(np.abs(share["exo_power"]), axis=0),
        exo_cycle_rms=share["exo_cycle_rms"],
        child_peak=np.max(np.abs(share["child"]), axis=0),
        normative_peak=normative_peaks(speed) * float(mass),
        joint_speed_peak=np.max(np.abs(omega), axis=0),
        ankle_peak=float(np.max(np.abs(ankle_moments(gait.model, gait.q, gait.stance_force)))),
        ankle_normative_peak=normative_ankle_peak(speed) * float(mass),
    )


def assistance_if_known(
    gait: Gait,
    *,
    fraction: float = 1.0,
    child_capacity: float | None = None,
    budget: MotorBudget | None = None,
) -> Assistance | None:
    """:func:`assistance` of a gait that records its child's mass; ``None`` for one that does
    not (a gait of a bare URDF: no child, no normative moments to share against). The reports
    and the commands show the shares when they can."""
    if gait.child.get("mass") is None:
        return None
    return assistance(gait, fraction=fraction, child_capacity=child_capacity, budget=budget)


def check_share_inputs(
    fraction: float,
    child_capacity: float | None,
    names: tuple[str, str] = ("fraction", "child_capacity"),
) -> None:
    """Refuse an assistance ``fraction`` outside [0, 1] or a ``child_capacity`` outside [0, 10]
    (:func:`assistance`), each error naming the value by ``names`` (a command's flags)."""
    OutOfRangeError.check(names[0], fraction, 0.0, 1.0, "")
    if child_capacity is not None:
        OutOfRangeError.check(names[1], child_capacity, 0.0, 10.0, "")


def motor_mean_squares(u: Any, tau: np.ndarray) -> Any:
    """The NLP rows (2,) of each motor's mean-square torque over a stride [N²·m²] (hip, knee)
    of a step's torques ``u`` (4 × P, CasADi) at the normalized points ``tau`` (P,): the
    trapezoid over the points, as :meth:`~pedexo.gait.Gait.rms_torques` computes it, of the
    stance and the swing joint of each motor, averaged (a motor is one joint one step and the
    other the next; ``GaitOptions.motor_continuous_torque`` bounds their square roots)."""
    tau = np.asarray(tau, dtype=float)
    step = np.diff(tau) / 2.0
    weights = np.zeros(len(tau))
    weights[:-1] += step
    weights[1:] += step
    W = ca.DM(weights / (tau[-1] - tau[0])).T
    square = u**2
    return ca.vertcat(*(ca.mtimes(W, (square[i, :] + square[i + 2, :]).T) / 2 for i in (0, 1)))
