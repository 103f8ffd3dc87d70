"""The child: gross anthropometrics (Table 1) and five body segments (Winter, Table 2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

from ..errors import OutOfRangeError, as_float
from .config import child_config
from .rigid_body import RigidPart

__all__ = ["Child", "knee_to_ankle_ratio"]

_Range = tuple[float, float]  # (low, high) of the config's ranges


def _census_at(age: float, key: str) -> float:
    """Table 1 interpolated linearly in age between its rows (6, 8 and 11 years).

    The same formula, in the same order of operations, is evaluated by the xacro macros, so
    that the Python tables and the URDF agree to the last bit.
    """
    census = child_config()["census"]
    ages, values = census["ages"], census[key]
    i = 0 if age <= ages[1] else 1
    weight = (age - ages[i]) / (ages[i + 1] - ages[i])
    return values[i] + (values[i + 1] - values[i]) * weight


def knee_to_ankle_ratio() -> float:
    """Knee to ankle (lateral malleolus) over knee to floor [-]: Winter's heights
    (``knee_to_ankle_fraction`` / the shank's ``length_fraction``, 0.246 / 0.285 H)."""
    cfg = child_config()
    return cfg["knee_to_ankle_fraction"] / cfg["segments"]["shank"]["length_fraction"]


@dataclass(frozen=True)
class Child:
    """A child, from measurements or from the census means of Table 1 (:meth:`from_age`).

    Args:
        height: standing height [m].
        mass: body mass [kg].
        age: [yr], optional for a measured child; must lie in the target range 6-11.
        thigh_length: measured hip-to-knee length [m]; default 0.245 × height (Winter).
        shank_length: measured knee-to-floor length [m]; default 0.285 × height (Winter).
        hip_width: measured hip width [m]; default 0.172 × height (Table 3 ranges).

    Segment parameters (:attr:`hat`, :attr:`thigh`, :attr:`shank`) follow Winter's
    body-segment fractions of ``urdf/config/child.yaml``; for the 8-year-old they reproduce
    Table 2 of the paper.
    """

    height: float
    mass: float
    age: float | None = None
    thigh_length: float | None = None
    shank_length: float | None = None
    hip_width: float | None = None
    from_census: bool = field(default=False, repr=False)
    measured: tuple[str, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        cfg = child_config()
        limits = cfg["measured_limits"]
        set_ = object.__setattr__
        set_(self, "height", as_float("height", self.height, finite=False))
        set_(self, "mass", as_float("mass", self.mass, finite=False))
        OutOfRangeError.check("height", self.height, *cast(_Range, limits["height"]), "m")
        OutOfRangeError.check("mass", self.mass, *cast(_Range, limits["mass"]), "kg")
        if self.age is not None:
            set_(self, "age", as_float("age", self.age, finite=False))
            OutOfRangeError.check("age", self.age, *cast(_Range, cfg["age_range"]), "yr")
        fractions = cfg["segments"]
        estimates = {
            "thigh_length": fractions["thigh"]["length_fraction"] * self.height,
            "shank_length": fractions["shank"]["length_fraction"] * self.height,
            "hip_width": cfg["hip_width_fraction"] * self.height,
        }
        measured = []
        for name, estimate in estimates.items():
            value = getattr(self, name)
            if value is None:
                set_(self, name, estimate)
                continue
            what = "child's " + name.replace("_", " ")  # not the frame's setting of that name
            value = as_float(what, value, finite=False)
            # A measurement may differ from the proportional estimate, not be absurd.
            OutOfRangeError.check(
                what,
                value,
                0.5 * estimate,
                1.5 * estimate,
                "m",
                f"50-150 % of the estimate for a {self.height:g} m tall child",
            )
            set_(self, name, value)
            measured.append(name)
        set_(self, "measured", tuple(measured))

    @classmethod
    def from_age(cls, age: float) -> Child:
        """The average child of ``age`` [yr] in 6-11: Table 1 means, linear in age between rows."""
        age = as_float("age", age, finite=False)  # NaN and ±inf: the range check names them
        OutOfRangeError.check("age", age, *cast(_Range, child_config()["age_range"]), "yr")
        return cls(
            height=_census_at(age, "height"),
            mass=_census_at(age, "mass"),
            age=age,
            from_census=True,
        )

    def _segment(self, name: str, length: float) -> RigidPart:
        f = child_config()["segments"][name]
        mass = f["mass_fraction"] * self.mass
        return RigidPart(
            name=name,
            mass=mass,
            com=f["com_fraction"] * length,
            inertia=mass * (f["gyration_fraction"] * length) ** 2,
            length=length,
        )

    @property
    def hat(self) -> RigidPart:
        """Head, arms and trunk; CoM above the hip [m]."""
        length = child_config()["segments"]["hat"]["length_fraction"] * self.height
        return self._segment("hat", length)

    @property
    def thigh(self) -> RigidPart:
        """One thigh; CoM below the hip [m]."""
        return self._segment("thigh", cast(float, self.thigh_length))

    @property
    def shank(self) -> RigidPart:
        """One shank with its foot; CoM below the knee [m]."""
        return self._segment("shank", cast(float, self.shank_length))

    @property
    def leg_length(self) -> float:
        """Hip height when standing, thigh + shank length [m] (L of equations (1)-(3))."""
        return cast(float, self.thigh_length) + cast(float, self.shank_length)

    @property
    def knee_to_ankle(self) -> float:
        """Knee to ankle (lateral malleolus) length [m], the length the exoskeleton shank spans."""
        return knee_to_ankle_ratio() * cast(float, self.shank_length)

    def to_dict(self) -> dict[str, object]:
        """The child's defining values, JSON-ready (stored in result files)."""
        return {
            "height": self.height,
            "mass": self.mass,
            "age": self.age,
            "thigh_length": self.thigh_length,
            "shank_length": self.shank_length,
            "hip_width": self.hip_width,
            "from_census": self.from_census,
            "measured": list(self.measured),
        }

    def describe(self) -> str:
        """One line for humans, e.g. ``8-year-old child, 1.321 m, 31.6 kg (Table 1 means)``."""
        who = f"{self.age:g}-year-old child" if self.age is not None else "child"
        src = "Table 1 means" if self.from_census else "measured"
        return f"{who}, {self.height:.3f} m, {self.mass:.1f} kg ({src})"
