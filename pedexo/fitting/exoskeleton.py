"""The adjustable exoskeleton: actuator data, frame components (Table 4) and fitting (Table 3)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import cast

import numpy as np

from ..errors import InvalidInputError, OutOfRangeError, as_float
from .child import Child
from .config import exoskeleton_config
from .rigid_body import RigidPart, combine

__all__ = [
    "Actuator",
    "FrameFit",
    "actuator",
    "actuator_friction",
    "actuator_friction_slope",
    "check_fit",
    "combined_links",
    "exoskeleton_components",
    "fit_exoskeleton",
    "thigh_subassembly",
]


@dataclass(frozen=True)
class Actuator:
    """The joint actuator of Section 2.2, identical at hips and knees (SI units).

    Attributes:
        mass [kg], gear_ratio [-], motor_power [W], peak_torque [N·m], continuous_torque [N·m],
        no_load_speed [rad/s], operating_speed [rad/s], viscous_friction [N·m·s/rad],
        coulomb_friction [N·m], static_friction [N·m], reflected_inertia [kg·m²].
    """

    mass: float
    gear_ratio: float
    motor_power: float
    peak_torque: float
    continuous_torque: float
    no_load_speed: float
    operating_speed: float
    viscous_friction: float
    coulomb_friction: float
    static_friction: float
    reflected_inertia: float


@functools.cache
def actuator() -> Actuator:
    """The actuator data of ``urdf/config/exoskeleton.yaml`` (the paper's Section 2.2)."""
    data = exoskeleton_config()["actuator"]
    return Actuator(**{f.name: float(data[f.name]) for f in fields(Actuator)})


def actuator_friction(
    omega: np.ndarray | float,
    *,
    viscous: float | None = None,
    coulomb: float | None = None,
    static: float | None = None,
    smoothing: float = 0.05,
    stribeck: float = 0.1,
) -> np.ndarray:
    """Friction torque of the actuator at joint speed ω [N·m], resisting the motion.

    ``τ_f = b ω + (τ_C + (τ_S − τ_C) exp(−(ω/ω_S)²)) tanh(ω/ω_ε)``: viscous b = 0.0188
    N·m·s/rad and Coulomb τ_C = 0.212 N·m of the paper; static friction τ_S = 0.403 N·m enters
    simply as a Stribeck bump (ω_S = ``stribeck`` [rad/s]) on the Coulomb level. The sign is
    smoothed by tanh over ω_ε = ``smoothing`` [rad/s] so that the integrator sees a smooth
    right-hand side: near rest the friction acts as a steep damper (slope τ_S/ω_ε) rather than
    holding the joint exactly still (no stick phase is modelled).
    """
    a = actuator()
    b = a.viscous_friction if viscous is None else viscous
    tc = a.coulomb_friction if coulomb is None else coulomb
    ts = a.static_friction if static is None else static
    w = np.asarray(omega, dtype=float)
    level = tc + (ts - tc) * np.exp(-((w / stribeck) ** 2))
    return b * w + level * np.tanh(w / smoothing)


def actuator_friction_slope(
    omega: np.ndarray | float,
    *,
    viscous: float | None = None,
    coulomb: float | None = None,
    static: float | None = None,
    smoothing: float = 0.05,
    stribeck: float = 0.1,
) -> np.ndarray:
    """dτ_f/dω [N·m·s/rad] of :func:`actuator_friction` (same arguments), elementwise:
    ``b + L′(ω) tanh(ω/ω_ε) + L(ω) (1 − tanh²(ω/ω_ε))/ω_ε`` with L the Stribeck level."""
    a = actuator()
    b = a.viscous_friction if viscous is None else viscous
    tc = a.coulomb_friction if coulomb is None else coulomb
    ts = a.static_friction if static is None else static
    w = np.asarray(omega, dtype=float)
    bump = (ts - tc) * np.exp(-((w / stribeck) ** 2))
    th = np.tanh(w / smoothing)
    return b - 2.0 * w / stribeck**2 * bump * th + (tc + bump) * (1.0 - th * th) / smoothing


def _part(name: str, data: dict) -> RigidPart:
    return RigidPart(name, float(data["mass"]), float(data["com"]), float(data["inertia"]))


def thigh_subassembly(thigh_length: float) -> RigidPart:
    """The thigh subassembly locked at ``thigh_length`` [m] (hip axis to knee axis).

    A fixed part and a sliding knee drive whose CoM sits ``offset`` above the knee axis,
    combined with equations (5)-(7). Fitted to the three thigh columns of Table 4.
    """
    cfg = exoskeleton_config()
    fixed = _part("thigh fixed part", cfg["thigh_fixed_part"])
    s = cfg["thigh_sliding_part"]
    sliding = RigidPart(
        "thigh knee drive", float(s["mass"]), thigh_length - float(s["offset"]), float(s["inertia"])
    )
    return combine("exoskeleton thigh", fixed, sliding)


def exoskeleton_components(thigh_length: float) -> dict[str, RigidPart]:
    """Hip cradle, thigh and shank subassemblies (Table 4) for a thigh-length setting [m]."""
    cfg = exoskeleton_config()
    return {
        "hip_cradle": _part("exoskeleton hip cradle", cfg["hip_cradle"]),
        "thigh": thigh_subassembly(thigh_length),
        "shank": _part("exoskeleton shank", cfg["shank"]),
    }


@dataclass(frozen=True)
class FrameFit:
    """Frame settings for one child and how well they fit.

    Attributes:
        hip_width: hip cradle width setting [m].
        thigh_length: thigh subassembly length, hip axis to knee axis [m].
        thigh_hole: index of the thigh-tube hole (0 = shortest, 27.8 cm) nearest the setting.
        on_hole: whether the setting is exactly a hole position.
        knee_misalignment: exoskeleton knee axis minus the child's knee along the thigh [m]
            (positive: the exoskeleton axis is below the child's knee).
        hip_clearance: hip width setting minus the child's hip width [m] (>= 0).
        shank_margin: child's knee-to-ankle length minus the exoskeleton shank's minimum [m].
    """

    hip_width: float
    thigh_length: float
    thigh_hole: int
    on_hole: bool
    knee_misalignment: float
    hip_clearance: float
    shank_margin: float

    def describe(self) -> str:
        """The settings as a clinician reads them."""
        hole = "" if self.on_hole else " (between holes)"
        return (
            f"hip width {100 * self.hip_width:.1f} cm, thigh length "
            f"{100 * self.thigh_length:.1f} cm = hole {self.thigh_hole}{hole}; knee axis "
            f"misalignment {1000 * self.knee_misalignment:+.1f} mm"
        )


def _hole(length: float) -> tuple[int, float]:
    adj = exoskeleton_config()["adjustability"]
    low, pitch = adj["thigh_length"][0], adj["thigh_hole_pitch"]
    index = round((length - low) / pitch)
    return index, low + index * pitch


def fit_exoskeleton(
    child: Child,
    hip_width: float | None = None,
    thigh_length: float | None = None,
    *,
    snap_to_hole: bool = True,
) -> FrameFit:
    """Choose the frame settings for ``child`` within Table 3's adjustability ranges.

    Args:
        child: the child to fit.
        hip_width: explicit hip cradle width [m]; default: the child's hip width, raised to
            the frame's minimum of 20.7 cm (the cradle may be wider than the child, not
            narrower).
        thigh_length: explicit thigh length [m]; default: the thigh-tube hole nearest the
            child's thigh length (holes every 1 cm from 27.8 to 41.8 cm).
        snap_to_hole: with ``False`` the default thigh length is the child's own thigh
            length, the configuration of the paper's Tables 4 and 6.

    Raises:
        OutOfRangeError: a setting or the child is outside an adjustability range.
    """
    adj = exoskeleton_config()["adjustability"]
    w_low, w_high = adj["hip_width"]
    l_low, l_high = adj["thigh_length"]
    # set by Child.__post_init__ (the proportional estimate when not measured)
    child_width = cast(float, child.hip_width)
    child_thigh = cast(float, child.thigh_length)
    if hip_width is None:
        OutOfRangeError.check(
            "child hip width", child_width, None, w_high, "m", "the frame's widest setting"
        )
        hip_width = max(child_width, w_low)
    else:
        hip_width = as_float("hip width", hip_width, finite=False)
        OutOfRangeError.check("hip width", hip_width, w_low, w_high, "m", "frame adjustability")
        OutOfRangeError.check(
            "hip width", hip_width, child_width, None, "m", "at least the child's hip width"
        )
    if thigh_length is None:
        OutOfRangeError.check(
            "child thigh length", child_thigh, l_low, l_high, "m", "frame adjustability"
        )
        thigh_length = _hole(child_thigh)[1] if snap_to_hole else child_thigh
    else:
        thigh_length = as_float("thigh length", thigh_length, finite=False)
        OutOfRangeError.check(
            "thigh length", thigh_length, l_low, l_high, "m", "frame adjustability"
        )
    OutOfRangeError.check(
        "child knee-to-ankle length",
        child.knee_to_ankle,
        adj["shank_length_min"],
        None,
        "m",
        "the exoskeleton shank's minimum",
    )
    hole, hole_length = _hole(thigh_length)
    return FrameFit(
        hip_width=hip_width,
        thigh_length=thigh_length,
        thigh_hole=hole,
        on_hole=abs(hole_length - thigh_length) < 1e-9,
        knee_misalignment=thigh_length - child_thigh,
        hip_clearance=hip_width - child_width,
        shank_margin=child.knee_to_ankle - adj["shank_length_min"],
    )


def combined_links(child: Child, fit: FrameFit | None) -> dict[str, RigidPart]:
    """Child plus exoskeleton link properties (Table 6); the child alone with ``fit=None``.

    Keys ``upper_body``, ``thigh``, ``shank``; CoM from the hip (upper body, thigh) or the knee
    (shank) [m], inertia about the combined CoM [kg·m²].
    """
    hat, thigh, shank = child.hat, child.thigh, child.shank
    if fit is None:
        return {"upper_body": hat, "thigh": thigh, "shank": shank}
    exo = exoskeleton_components(fit.thigh_length)
    return {
        "upper_body": combine("upper body", hat, exo["hip_cradle"]),
        "thigh": combine("thigh", thigh, exo["thigh"]),
        "shank": combine("shank", shank, exo["shank"]),
    }


def check_fit(child: Child, fit: FrameFit) -> FrameFit:
    """``fit`` if it is a valid setting of the frame for ``child``: finite, inside Table 3's
    ranges, and with the fit figures (hole, misalignment, clearance, margin) of this child.

    Raises:
        InvalidInputError: not a FrameFit, or made for another child (or edited by hand).
        OutOfRangeError: a setting outside the frame's adjustability.
    """
    if not isinstance(fit, FrameFit):
        raise InvalidInputError("fit", type(fit).__name__, "a FrameFit from fit_exoskeleton()")
    for f in fields(FrameFit):
        value = getattr(fit, f.name)
        if not isinstance(value, bool):
            as_float(f"fit.{f.name}", value)
    expected = fit_exoskeleton(child, hip_width=fit.hip_width, thigh_length=fit.thigh_length)
    for f in fields(FrameFit):
        mine, theirs = getattr(expected, f.name), getattr(fit, f.name)
        if isinstance(mine, float) and abs(mine - theirs) <= 1e-9:
            continue
        if mine != theirs:
            raise InvalidInputError(
                f"fit.{f.name}", theirs, f"{mine!r} for {child.describe()} (a fit made for it)"
            )
    return fit
