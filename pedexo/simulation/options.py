"""The options of the closed-loop simulation, one validated dataclass (Section 6)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..conventions import DEFAULT_GROUND_FRICTION
from ..errors import InvalidInputError, OutOfRangeError, as_float

__all__ = ["DEFAULT_CONTROL_RATE", "ENGINES", "SOLVE_IVP_METHODS", "SimOptions", "as_sim_options"]

ENGINES = ("pedexo", "mujoco")
"""The simulators ``engine`` may name."""

SOLVE_IVP_METHODS = ("BDF", "DOP853", "LSODA", "RK23", "RK45", "Radau")
"""The :func:`scipy.integrate.solve_ivp` methods that ``integrator`` may name."""

DEFAULT_CONTROL_RATE = 1000.0
"""Rate of the discrete controller when ``control_rate=True`` [Hz]."""


@dataclass(frozen=True)
class SimOptions:
    """Options of :func:`pedexo.simulate` (SI units); :meth:`validated` checks them once.

    Attributes:
        duration: simulated time [s].
        control_rate: ``None``: continuous controller; a rate [Hz] (``True``: 1000 Hz): the
            controller samples the state at that rate and its torques are held in between
            (zero-order hold). At an impact the held torques follow the physical motors
            (they are relabelled with the legs) until the next tick.
        saturate: clip the torques at the actuator's peak torque (21.1 N·m).
        friction: subtract the actuator friction of Section 2.2
            (:func:`pedexo.fitting.actuator_friction`) at each actuated joint; ``u`` then stays
            the motor-side torque.
        reflected_inertia: add the actuator's reflected inertia (1.45e-3 kg·m²) to the
            diagonal of the inertia matrix at the actuated joints (armature), in the swing
            phase, the impacts and the pushes.
        push: ``(time [s], impulse [N·s])``: an instantaneous horizontal impulse at the hip
            joint centre (on the HAT/pelvis); see ``Simulation.push_records``.
        ground_friction: friction coefficient μ of the contact checks
            (:data:`pedexo.conventions.DEFAULT_GROUND_FRICTION`).
        fall_pitch: |torso pitch| bound of a fall [rad]; fall_height: hip-height bound as a
            fraction of the leg length (hip height with straight legs).
        scuff_tolerance: how far the swing foot may dip below the ground before it passes the
            stance foot [m].
        min_phase_rate: dθ/dt must stay above this [m/s] (0: strictly increasing phase).
        check_stance_force: check that the stance foot pushes on the ground (F_z > 0) inside
            the friction cone (|F_x| <= μ F_z) during the swing phase (``False``: the paper's
            simulation, which does not look).
        contact_grace: violations of those contact conditions shorter than this [s] are
            recorded (``Simulation.contact_episodes``) but tolerated; a violation that lasts
            longer is a failure (``ground_pulls`` / ``stance_slip`` / ``stance_liftoff``).
            ``None`` (default): 0 for a continuous controller (fail at once), one control
            period for a sampled one (just after an impact the motors hold the previous
            step's torques until the next tick, which no sampled controller can avoid).
        sample_time: spacing of the rows [s] (the control period when discrete).
        integrator: ``"dopri5"`` (own Dormand–Prince 5(4) loop) or a solve_ivp method name
            (``"DOP853"``, ``"RK45"``, ``"Radau"``, ``"LSODA"``, ...).
        rtol, atol: integrator tolerances; max_step: largest step [s]. The defaults (1e-4,
            1e-6) keep the step periods within ~1e-4 s and the RMS tracking errors within
            1e-3 deg of a DOP853 run at 1e-11 (measured on the 8-year-old's gait, 5 s) at
            ≥ 20× real time; tighten them when the state itself must be accurate.
        compiled: run the ``"dopri5"`` loop compiled (:mod:`pedexo.simulation.compiled_loop`:
            the same algorithm, events and contact checks on CasADi graphs of the dynamics and
            the controller) when the controller is a :class:`~pedexo.PhasePD` or
            :class:`~pedexo.FeedforwardPD` and the feet are points; ``False``, or any other
            case: the Python loop on Pinocchio (the reference).
        max_steps: stop (as completed) after this many impacts.
        engine: ``"pedexo"`` (the rigid hybrid model: pinned stance foot, impact map (12)) or
            ``"mujoco"`` (MuJoCo on the same URDF: one-sided, frictional, compliant foot
            contacts; :mod:`pedexo.simulation.mujoco_engine`, the ``pedexo[mujoco]`` extra).
            MuJoCo runs the controller sampled at ``control_rate`` (1 kHz when not given) and
            needs no integrator options; a push is not supported there.
        contact_time_constant: MuJoCo's contact time constant τ (``solref``) [s]: 3 ms, a
            firm shoe sole (see :mod:`pedexo.simulation.mujoco_engine`).
    """

    duration: float = 5.0
    control_rate: float | bool | None = None
    saturate: bool = False
    friction: bool = False
    reflected_inertia: bool = False
    push: tuple[float, float] | None = None
    ground_friction: float = DEFAULT_GROUND_FRICTION
    fall_pitch: float = 1.0
    fall_height: float = 0.6
    scuff_tolerance: float = 0.005
    min_phase_rate: float = 0.0
    check_stance_force: bool = True
    contact_grace: float | None = None
    sample_time: float = 1e-3
    integrator: str = "dopri5"
    rtol: float = 1e-4
    atol: float = 1e-6
    max_step: float = 0.01
    compiled: bool = True
    max_steps: int | None = None
    engine: str = "pedexo"
    contact_time_constant: float = 0.003

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every option's name."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **overrides: Any) -> SimOptions:
        """A copy with ``overrides`` applied; an unknown name is an :class:`InvalidInputError`."""
        unknown = set(overrides) - set(self.names())
        if unknown:
            raise InvalidInputError("option", sorted(unknown)[0], "a field of SimOptions")
        return dataclasses.replace(self, **overrides)

    def validated(self) -> SimOptions:
        """The options with every value checked and normalized (``control_rate=True`` → 1000
        Hz, ``False`` → ``None``; the sample time of a discrete controller is its period)."""
        duration = OutOfRangeError.check("duration", self.duration, 0.0, 3600.0, "s")
        rate = self.control_rate
        if rate is True:
            rate = DEFAULT_CONTROL_RATE
        if rate is False:
            rate = None
        sample_time: object = self.sample_time
        if rate is not None:
            rate = OutOfRangeError.check("control_rate", rate, 1.0, 1e6, "Hz")
            sample_time = 1.0 / rate
        sample_time = OutOfRangeError.check("sample_time", sample_time, 1e-5, 1.0, "s")
        OutOfRangeError.check(
            "ground_friction",
            self.ground_friction,
            0.0,
            10.0,
            "",
        )
        grace = self.contact_grace
        if grace is None:
            grace = 1.0 / rate if rate is not None else 0.0
        OutOfRangeError.check("contact_grace", grace, 0.0, 10.0, "s")
        for name in ("saturate", "friction", "reflected_inertia", "check_stance_force", "compiled"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise InvalidInputError(name, getattr(self, name), "true or false")
        push = self.push
        if push is not None:
            if not isinstance(push, (tuple, list)) or len(push) != 2:
                raise InvalidInputError("push", push, "(time [s], impulse [N s])")
            push = (
                float(OutOfRangeError.check("push time", push[0], 0.0, duration, "s", "the run")),
                float(OutOfRangeError.check("push impulse", push[1], -1000.0, 1000.0, "N s")),
            )
        OutOfRangeError.check("fall_pitch", self.fall_pitch, 0.0, math.pi, "rad", low_open=True)
        OutOfRangeError.check("fall_height", self.fall_height, 0.0, 1.0, "")
        OutOfRangeError.check("scuff_tolerance", self.scuff_tolerance, 0.0, 1.0, "m")
        OutOfRangeError.check("min_phase_rate", self.min_phase_rate, -10.0, 10.0, "m/s")
        if self.integrator != "dopri5" and self.integrator not in SOLVE_IVP_METHODS:
            raise InvalidInputError(
                "integrator", self.integrator, f"'dopri5' or one of {sorted(SOLVE_IVP_METHODS)}"
            )
        # a zero step never ends the run (a microsecond takes minutes per simulated second)
        OutOfRangeError.check("rtol", self.rtol, 0.0, 1.0, "", low_open=True)
        OutOfRangeError.check("atol", self.atol, 0.0, 1.0, "", low_open=True)
        # at most the duration; the default's 10 ms always passes (a step past the end is cut)
        longest = max(duration, _DEFAULT_MAX_STEP)
        where = "at most the duration" if longest == duration else ""
        OutOfRangeError.check("max_step", self.max_step, 1e-6, longest, "s", where, tolerance=0.0)
        if self.max_steps is not None:
            if isinstance(self.max_steps, bool) or not isinstance(
                self.max_steps, (int, np.integer)
            ):
                raise InvalidInputError("max_steps", self.max_steps, "an integer >= 1")
            OutOfRangeError.check("max_steps", self.max_steps, 1, None, "")
        if self.engine not in ENGINES:
            raise InvalidInputError("engine", self.engine, f"one of {ENGINES}")
        tau = OutOfRangeError.check(
            "contact_time_constant", self.contact_time_constant, 2e-4, 0.1, "s"
        )
        return SimOptions(
            duration=duration,
            control_rate=rate,
            saturate=bool(self.saturate),
            friction=bool(self.friction),
            reflected_inertia=bool(self.reflected_inertia),
            push=push,
            ground_friction=as_float("ground_friction", self.ground_friction),
            fall_pitch=as_float("fall_pitch", self.fall_pitch),
            fall_height=as_float("fall_height", self.fall_height),
            scuff_tolerance=as_float("scuff_tolerance", self.scuff_tolerance),
            min_phase_rate=as_float("min_phase_rate", self.min_phase_rate),
            check_stance_force=bool(self.check_stance_force),
            contact_grace=as_float("contact_grace", grace),
            sample_time=as_float("sample_time", sample_time),
            integrator=self.integrator,
            rtol=as_float("rtol", self.rtol),
            atol=as_float("atol", self.atol),
            max_step=as_float("max_step", self.max_step),
            compiled=bool(self.compiled),
            max_steps=self.max_steps,
            engine=self.engine,
            contact_time_constant=tau,
        )

    @property
    def discrete(self) -> bool:
        """True for a sampled (zero-order-hold) controller."""
        return self.control_rate is not None and self.control_rate is not False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready values (the ``options`` of a simulation file)."""
        out = dataclasses.asdict(self)
        out["push"] = list(self.push) if self.push is not None else None
        return out


_DEFAULT_MAX_STEP: float = SimOptions.max_step


def as_sim_options(options: SimOptions | Mapping[str, Any] | None) -> SimOptions:
    """``options`` as a :class:`SimOptions`: itself, the defaults with a dict's fields
    replaced, or the defaults (``None``); not yet validated.

    Raises:
        InvalidInputError: neither a SimOptions, a dict nor None.
    """
    if options is None:
        return SimOptions()
    if isinstance(options, SimOptions):
        return options
    if isinstance(options, Mapping):
        return SimOptions().replace(**dict(options))
    raise InvalidInputError("options", options, "a SimOptions or a dict of its fields")
