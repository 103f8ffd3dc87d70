"""The options of the HZD gait optimization, one validated dataclass (Section 5)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..conventions import DEFAULT_GROUND_FRICTION
from ..errors import InvalidInputError, OutOfRangeError
from .budget import normative_peaks, normative_torque_weights

__all__ = ["DEFAULT_MODE", "DEVICE_REFERENCE_MASS", "METHODS", "MODES", "MODE_FEET", "GaitOptions"]

METHODS = ("hermite-simpson", "trapezoidal", "radau")
"""The collocation schemes of :mod:`pedexo.gait.collocation`."""

DEVICE_REFERENCE_MASS = 31.6
"""[kg] The 8-year-old of Table 1 (the paper's census means), on whom ρ and the device mode's
torque weights were set: :meth:`GaitOptions.device`'s ``torque_reference_mass``."""

MODES = ("device", "point", "paper")
"""The design modes, each a foot (:data:`MODE_FEET`) and its options
(:meth:`GaitOptions.for_mode`): ``device``, the default of the design commands (``optimize``,
``library``): rocker feet and :meth:`GaitOptions.device`, a child's torques and ground forces;
``point``: point feet and the default :class:`GaitOptions` (the contact-valid point-foot gait);
``paper``: point feet and :meth:`GaitOptions.paper` (the paper's setting)."""

DEFAULT_MODE = "device"
"""The mode of the design commands and of a library option set that names none."""

MODE_FEET = {"device": "rocker", "point": "point", "paper": "point"}
"""The foot of each mode (``BipedModel.from_child(..., foot=MODE_FEET[mode])``)."""


@dataclass(frozen=True)
class GaitOptions:
    """Options of :func:`optimize_gait` (SI units).

    Attributes:
        nodes: number of collocation intervals N.
        method: ``"radau"`` (Legendre–Gauss–Radau, ``degree`` points per interval; default),
            ``"hermite-simpson"`` or ``"trapezoidal"``. The default is Radau because the
            stance knee makes the open-loop swing phase strongly unstable (eigenvalues near
            +20 1/s): only a high-order scheme keeps the open-loop check of the torques within
            0.5 deg at a size IPOPT solves in under a second (Hermite–Simpson needs far more
            than 60 intervals for the same accuracy).
        weights: diagonal of W for stance hip, stance knee, swing hip, swing knee [-].
        torque_regularization: ρ of the torque term ``ρ T Σ_i |u_i|²`` added to (17)
            [rad²/(N·m)²]. Equation (17) alone is ill-posed: with ρ = 0 the optimum has steps
            of about 0.42–0.51 s and torques of thousands of N·m (torques that cancel in the
            nearly singular configurations). ρ trades tracking for torque: at the 8-year-old's
            defaults ρ = 1e-6 / 1e-5 / 1e-4 / 1e-3 give RMS errors to the reference of about
            2 / 3.5 / 5 / 7.5 deg (mean of the 4 joints) at peak torques of about 250 / 110
            / 95 / 85 N·m (``scripts/rho_table.py``).
        torque_weights: w_i of the torque term, ``ρ T Σ_i w_i |u_i|²``, for stance hip,
            stance knee, swing hip, swing knee [-]. Equal weights (the default) spend the
            torque where it is cheapest in N·m, which loads the knees 3–4× their normative
            peaks; :func:`~pedexo.gait.normative.normative_torque_weights` weighs each joint
            by its normative peak moment, so that the optimum spreads the load as a child
            does.
        friction: friction coefficient μ of the ground, for the result's checks; the NLP's
            cones use ``design_friction``.
        design_friction: μ_d of the NLP's friction cones, ``|F_T| ≤ μ_d F_N`` at every
            collocation point and ``|F^T| ≤ μ_d F^N`` for the impact impulse; ``None``: use
            ``friction``. A design value below the ground's μ leaves a margin for the closed
            loop's departures from the optimized forces.
        min_normal_force_fraction: lower bound of the stance-foot normal force as a fraction
            of the body weight, ``F_N ≥ f_N m g`` at every collocation point, τ = 0 (the
            post-impact state) included; the bound used is the larger of this and
            ``min_normal_force``.
        max_normal_force_fraction: upper bound of the stance-foot normal force as a fraction
            of the body weight, ``F_N ≤ f_max m g`` at every collocation point; ``None``: off.
            Without it the optimum ends the step pushing the stance foot into the ground with
            ≈ 3 m g (the stance knee's torque peak): harmless to the rigid impact map, which
            ignores finite forces, but a compliant contact (MuJoCo, a shoe) still carries that
            force while the other foot lands, and the landing then differs from the rigid one.
        max_touchdown_velocity: bounds (v_x, v_z) [m/s] of the swing foot's velocity at the
            impact, |Ė_h| ≤ v_x and −Ė_v ≤ v_z; ``None``: off. A gentler touchdown makes a
            smaller impulse, hence smaller velocity jumps, which a compliant contact spreads
            over milliseconds under finite joint torques.
        min_liftoff_margin: no-lift-off margin c [m/s²]: with the contact removed (the
            extended 7-DoF model, stance foot free), the stance foot's vertical acceleration
            under the same state and torques must point into the ground,
            ``a_z,free = [J_f M_e⁻¹ (B_e u − h_e) + J̇_f q̇_e]_z ≤ −c`` at every collocation
            point (τ = 0 included). On the pinned dynamics ``a_free = −G F`` with the
            Delassus matrix G = J_f M_e⁻¹ J_fᵀ (positive definite), so together with F_N > 0
            the complementarity conditions of a one-sided contact admit sticking only: the
            foot can neither lift off on its own nor be held only by a pulling ground.
            ``None``: off. The constraint is imposed lazily: the NLP is solved without it and
            solved again with it (warm-started) only if the solution violates it.
        clearance: peak swing-foot height of the parabolic lower bound E_v ≥ 4 c τ (1 − τ) [m].
        n_sd: spatiotemporal bounds are mean ± n_sd × SD (Table 5).
        bound_step_period: also bound the step period (else only length and speed).
        torque_limit: |u| bound [N·m]; ``None``: off (as in the paper).
        motor_power: bound of each actuated joint's power |u_i q̇_i| [W] at every collocation
            point (the paper's motor: 144 W, ``MotorBudget.actuator().power``); ``None``: off.
        motor_continuous_torque: bound of each motor's RMS torque over a stride [N·m] (a motor
            is the stance joint one step and the swing joint the next, so its mean square is
            the mean of both joints' over the step; the paper's motor: 5.9 N·m continuous);
            ``None``: off.
        max_moment_ratio: bound of each joint's |u_i| as a multiple of the child's normative
            peak moment there: Schwartz 2008's peak [N·m/kg] of stance hip, stance knee, swing
            hip and swing knee (stance the first half of the leg's cycle) at the reference's
            speed group, times the child's mass (:meth:`joint_torque_bounds`; the lower of it
            and ``torque_limit`` applies). ``None``: off.
        torque_reference_mass: m_ref [kg]: the torque term is scaled by (m_ref / m)², m the
            child's mass (:meth:`torque_scale`), so that it counts torques relative to the
            child's size (torques scale with the mass) and a heavier child trades tracking
            for torque as a child of m_ref does. ``None``: unscaled (the paper's).
        min_normal_force: lower bound of the stance-foot normal force [N].
        min_phase_rate: lower bound of dθ/dt [m/s] (θ strictly increasing).
        min_liftoff_velocity: trailing-foot vertical velocity after impact ≥ this [m/s].
        sole_contact: rocker feet only: the contact rolls on the arc of the sole, heel to toe,
            at every collocation point (the stance shank's pitch within
            :attr:`~pedexo.BipedModel.sole_pitch_range`); off, the foot may also stand on its
            heel's or toe's edge and pivot about it (heel strike, heel rise), as it does in
            every engine (:func:`~pedexo.dynamics.rocker.sole_offset`). No effect on point feet.
        torso_pitch: bounds of the torso pitch [rad].
        max_velocity: bound of every joint rate [rad/s].
        linear_controls: Hermite–Simpson only: midpoint torque = mean of its knots (removes
            the odd-even torque oscillation of free midpoint controls).
        mesh: ``"cosine"`` (knots denser near the impacts) or ``"uniform"``.
        degree: Radau collocation points per interval (1-9).
        max_iter, tol: IPOPT iteration limit and tolerance.
        verbose: print IPOPT's iteration log (iteration, objective, infeasibility).
    """

    nodes: int = 16
    method: str = "radau"
    weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    torque_regularization: float = 1e-4
    torque_weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    friction: float = DEFAULT_GROUND_FRICTION
    design_friction: float | None = 0.4
    min_normal_force_fraction: float = 0.2
    max_normal_force_fraction: float | None = 1.5
    max_touchdown_velocity: tuple[float, float] | None = (0.8, 0.4)
    min_liftoff_margin: float | None = 1.0
    clearance: float = 0.02
    n_sd: float = 2.0
    bound_step_period: bool = True
    torque_limit: float | None = None
    motor_power: float | None = None
    motor_continuous_torque: float | None = None
    max_moment_ratio: float | None = None
    torque_reference_mass: float | None = None
    min_normal_force: float = 0.0
    min_phase_rate: float = 0.05
    min_liftoff_velocity: float = 0.0
    sole_contact: bool = True
    torso_pitch: tuple[float, float] = (-0.35, 0.35)
    max_velocity: float = 15.0
    linear_controls: bool = True
    mesh: str = "cosine"
    degree: int = 5
    max_iter: int = 500
    tol: float = 1e-8
    verbose: bool = False

    def validated(self, defaults: Mapping[str, Any] | None = None) -> GaitOptions:
        """Self, or an error naming the first bad option (every number finite, every bound
        pair ordered, physical bounds positive, flags true or false). ``defaults``: the values
        the user did not choose (default: the dataclass's); when a pair of options disagrees,
        the error names the one changed from them."""
        defaults = _DEFAULTS if defaults is None else {**_DEFAULTS, **defaults}
        if self.method not in METHODS:
            raise InvalidInputError("method", self.method, f"one of {METHODS}")
        if self.mesh not in ("cosine", "uniform"):
            raise InvalidInputError("mesh", self.mesh, "'cosine' or 'uniform'")
        for name in ("bound_step_period", "linear_controls", "verbose", "sole_contact"):
            _check_bool(name, getattr(self, name))
        _check_integer("degree", self.degree, 1, 9)
        _check_integer("nodes", self.nodes, 4, 400)
        _check_numbers("weights", self.weights, 4, 0.0, 1e6, "")
        _check_numbers("torque_weights", self.torque_weights, 4, 0.0, 1e6, "")
        self._check_friction(defaults)
        self._check_normal_force_fractions(defaults)
        if self.max_touchdown_velocity is not None:
            _check_numbers(
                "max_touchdown_velocity", self.max_touchdown_velocity, 2, 0.0, 10.0, "m/s"
            )
        if self.min_liftoff_margin is not None:
            OutOfRangeError.check("min_liftoff_margin", self.min_liftoff_margin, 0.0, 100.0, "m/s2")
        OutOfRangeError.check("clearance", self.clearance, 0.0, 0.2, "m")
        OutOfRangeError.check("n_sd", self.n_sd, 0.0, 6.0, "")
        if self.torque_limit is not None:
            OutOfRangeError.check("torque_limit", self.torque_limit, 0.0, 1e4, "N m", low_open=True)
        if self.motor_power is not None:
            OutOfRangeError.check("motor_power", self.motor_power, 0.0, 1e5, "W", low_open=True)
        if self.motor_continuous_torque is not None:
            OutOfRangeError.check(
                "motor_continuous_torque",
                self.motor_continuous_torque,
                0.0,
                1e4,
                "N m",
                low_open=True,
            )
        if self.max_moment_ratio is not None:
            OutOfRangeError.check(
                "max_moment_ratio", self.max_moment_ratio, 0.0, 100.0, "", low_open=True
            )
        if self.torque_reference_mass is not None:
            OutOfRangeError.check(
                "torque_reference_mass", self.torque_reference_mass, 1.0, 300.0, "kg"
            )
        OutOfRangeError.check("torque_regularization", self.torque_regularization, 0.0, 1.0, "")
        OutOfRangeError.check("min_normal_force", self.min_normal_force, 0.0, 1e4, "N")
        OutOfRangeError.check(
            "min_phase_rate", self.min_phase_rate, 0.0, 10.0, "m/s", low_open=True
        )
        OutOfRangeError.check("min_liftoff_velocity", self.min_liftoff_velocity, 0.0, 5.0, "m/s")
        _check_numbers("torso_pitch", self.torso_pitch, 2, -_HALF_PI, _HALF_PI, "rad", open_=False)
        low, high = self.torso_pitch
        if not low < high:
            raise OutOfRangeError(
                "torso_pitch upper bound",
                high,
                low,
                _HALF_PI,
                "rad",
                f"above the lower bound {low:g} rad",
                low_open=True,
            )
        OutOfRangeError.check(
            "max_velocity", self.max_velocity, 0.0, 1000.0, "rad/s", low_open=True
        )
        _check_integer("max_iter", self.max_iter, 1, 100000)
        OutOfRangeError.check("tol", self.tol, 1e-14, 1.0, "", tolerance=0.0)
        return self

    def joint_torque_bounds(self, mass: float | None, speed: str = "Free") -> np.ndarray:
        """The |u_i| bound of each actuated joint (4,) [N·m] (stance hip, stance knee, swing
        hip, swing knee) of ``torque_limit`` and ``max_moment_ratio`` × the normative peak
        moment at ``speed`` × ``mass`` (the child's [kg]); inf where neither applies."""
        bound = np.full(4, np.inf if self.torque_limit is None else float(self.torque_limit))
        if self.max_moment_ratio is None:
            return bound
        if mass is None:
            raise InvalidInputError("mass", mass, "the child's mass for max_moment_ratio")
        return np.minimum(bound, self.max_moment_ratio * normative_peaks(speed) * mass)

    def torque_scale(self, mass: float | None) -> float:
        """The torque term's factor (m_ref / m)² for a child of ``mass`` [kg]
        (``torque_reference_mass`` m_ref; 1 when it is ``None``)."""
        if self.torque_reference_mass is None:
            return 1.0
        if mass is None:
            raise InvalidInputError("mass", mass, "the child's mass for torque_reference_mass")
        return float((self.torque_reference_mass / mass) ** 2)

    def _check_friction(self, defaults: Mapping[str, Any]) -> None:
        """The ground's μ, and the NLP's μ_d at most μ (the one changed from its default is
        named when they disagree)."""
        OutOfRangeError.check("friction", self.friction, 0.0, 2.0, "", low_open=True)
        design = self.design_friction
        if design is None:
            return
        OutOfRangeError.check("design_friction", design, 0.0, 2.0, "", low_open=True)
        if design > self.friction:
            if design == defaults["design_friction"] and self.friction != defaults["friction"]:
                raise OutOfRangeError(
                    "friction",
                    self.friction,
                    design,
                    2.0,
                    "",
                    f"at least design_friction = {design:g}",
                )
            raise OutOfRangeError(
                "design_friction",
                design,
                0.0,
                self.friction,
                "",
                f"at most friction = {self.friction:g}",
                low_open=True,
            )

    def _check_normal_force_fractions(self, defaults: Mapping[str, Any]) -> None:
        """Both fractions in range and ordered (the one changed from its default is named
        when they are not)."""
        low, high = self.min_normal_force_fraction, self.max_normal_force_fraction
        OutOfRangeError.check("min_normal_force_fraction", low, 0.0, 2.0, "")
        if high is None:
            return
        OutOfRangeError.check("max_normal_force_fraction", high, 0.0, 10.0, "")
        if low > high:
            if (
                high == defaults["max_normal_force_fraction"]
                and low != defaults["min_normal_force_fraction"]
            ):
                raise OutOfRangeError(
                    "min_normal_force_fraction",
                    low,
                    0.0,
                    high,
                    "",
                    f"at most max_normal_force_fraction = {high:g}",
                )
            raise OutOfRangeError(
                "max_normal_force_fraction",
                high,
                low,
                10.0,
                "",
                f"at least min_normal_force_fraction = {low:g}",
            )

    @classmethod
    def paper(cls, **overrides: Any) -> GaitOptions:
        """The paper's setting (paper mode): its contact constraints only, F_N ≥ 0 and the
        friction cone at the ground's μ, without the margins that make the contact
        unambiguous (design friction, normal-force bounds, no lift-off, gentle touchdown)."""
        paper = {
            "design_friction": None,
            "min_normal_force_fraction": 0.0,
            "max_normal_force_fraction": None,
            "max_touchdown_velocity": None,
            "min_liftoff_margin": None,
        }
        return cls.from_overrides(overrides, paper)

    @classmethod
    def device(cls, **overrides: Any) -> GaitOptions:
        """The options of device mode, the default mode (the feet issue; use with rocker feet,
        ``BipedModel.from_child(child, foot="rocker")``): the torque term weighted by the
        normative peak moments (:func:`~pedexo.gait.budget.normative_torque_weights`), the
        stance normal force at most 1.2 m g (m the model's mass, child and exoskeleton), the
        foot free to stand on its heel's or toe's edge (``sole_contact`` off), a no-lift-off
        margin of 2 m/s² (at 1 m/s² the stance rocker of a 6-year-old lifts off in MuJoCo just
        before the touchdown; a larger margin costs stance-hip torque), each
        joint's torque at most 1.45 times the child's normative peak moment
        (``max_moment_ratio``; the feet issue's target is 1.5, and the closed loop's feedback
        adds a little), and the torque term scaled to the child's mass
        (``torque_reference_mass`` = :data:`DEVICE_REFERENCE_MASS`, so that a heavier child
        tracks the reference as closely as the 8-year-old). Ages 6 to 11 on the default rocker
        feet: ``docs/device_mode_results.txt`` (``scripts/rocker_feet.py configs=device``)."""
        device = {
            "sole_contact": False,
            "torque_weights": normative_torque_weights(),
            "max_normal_force_fraction": 1.2,
            "min_liftoff_margin": 2.0,
            "max_moment_ratio": 1.45,
            "torque_reference_mass": DEVICE_REFERENCE_MASS,
        }
        return cls.from_overrides(overrides, device)

    @classmethod
    def for_mode(cls, mode: str, **overrides: Any) -> GaitOptions:
        """The options of a design mode of :data:`MODES` with ``overrides`` applied, validated
        (use with the mode's foot, :data:`MODE_FEET`)."""
        if mode == "device":
            return cls.device(**overrides)
        if mode == "paper":
            return cls.paper(**overrides)
        if mode == "point":
            return cls.from_overrides(overrides)
        raise InvalidInputError("mode", mode, f"one of {', '.join(MODES)}")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GaitOptions:
        """The options stored in a gait file (unknown keys such as ``speed`` are skipped)."""
        names = {f.name for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {
            k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items() if k in names
        }
        return cls(**values)

    @classmethod
    def from_overrides(
        cls, overrides: Mapping[str, Any], base: Mapping[str, Any] | None = None
    ) -> GaitOptions:
        """Defaults, with ``base`` (a mode's values) and then ``overrides`` applied, validated;
        an unknown name is an error, and a pair that disagrees names the override."""
        base = dict(base or {})
        unknown = (set(overrides) | set(base)) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise InvalidInputError("option", sorted(unknown)[0], "a field of GaitOptions")
        return cls(**{**base, **overrides}).validated(base)


_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(GaitOptions)}
_HALF_PI = 0.5 * math.pi


def _check_bool(name: str, value: object) -> None:
    """A flag is True or False (an options file's ``"no"`` is a word, not false)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(name, value, "true or false")


def _check_integer(name: str, value: object, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInputError(name, value, f"an integer in [{low}, {high}]")
    OutOfRangeError.check(name, value, low, high, "")


def _check_numbers(
    name: str, values: object, size: int, low: float, high: float, unit: str, *, open_: bool = True
) -> None:
    """``size`` numbers, each in ``(low, high]`` (``open_``) or ``[low, high]``."""
    if not isinstance(values, (tuple, list, np.ndarray)) or len(values) != size:
        raise InvalidInputError(name, values, f"{size} numbers")
    for i, value in enumerate(values):
        OutOfRangeError.check(f"{name}[{i}]", value, low, high, unit, low_open=open_)
