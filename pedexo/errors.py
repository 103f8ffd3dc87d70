"""The exceptions pedexo raises: one base class, subclasses that carry the bad value."""

from __future__ import annotations

import math

__all__ = [
    "InvalidInputError",
    "NumberText",
    "OutOfRangeError",
    "PedexoError",
    "SolverError",
    "Terminated",
    "as_float",
    "raise_terminated",
]


class PedexoError(Exception):
    """Base class of every error pedexo raises on purpose (bad input, failed solve, ...)."""


class InvalidInputError(PedexoError, ValueError):
    """A value that is not of the expected kind (a word where a number belongs, ...).

    Attributes:
        name: what the value is for (e.g. ``"age"``).
        value: the offending value.
    """

    def __init__(self, name: str, value: object, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name} = {_short(value)} is invalid: expected {expected}")


class OutOfRangeError(PedexoError, ValueError):
    """A number outside its allowed range.

    Attributes:
        name: the dimension or parameter (e.g. ``"hip width"``).
        value: the offending value, in ``unit``.
        low, high: the allowed range, in ``unit`` (either may be ``None``: unbounded); closed,
            or open at ``low`` with ``low_open`` (a value that must be positive).
        unit: unit of value and range as printed (e.g. ``"m"``).
    """

    def __init__(
        self,
        name: str,
        value: float,
        low: float | None,
        high: float | None,
        unit: str = "",
        context: str = "",
        *,
        low_open: bool = False,
    ) -> None:
        self.name = name
        self.value = value
        self.low = low
        self.high = high
        self.unit = unit
        self.low_open = low_open
        u = f" {unit}" if unit else ""
        if low is not None and high is not None:
            allowed = f"{'(' if low_open else '['}{low:g}, {high:g}]{u}"
        elif low is not None:
            allowed = f"{'>' if low_open else '>='} {low:g}{u}"
        else:
            allowed = f"<= {high:g}{u}"
        where = f" ({context})" if context else ""
        try:
            shown = _short(value) if isinstance(value, NumberText) else f"{value:g}"
        except (OverflowError, TypeError, ValueError):  # a huge integer, or not a number
            shown = _short(value)
        super().__init__(f"{name} = {shown}{u} is outside the allowed range {allowed}{where}")

    @staticmethod
    def check(
        name: str,
        value: object,
        low: float | None,
        high: float | None,
        unit: str = "",
        context: str = "",
        *,
        tolerance: float = 1e-9,
        low_open: bool = False,
    ) -> float:
        """Return ``value`` if ``low <= value <= high`` (within ``tolerance``; with
        ``low_open``: ``low < value``, exactly), else raise.

        A value that is not an int or a float is converted first (:func:`as_float`; a word or
        a bool is an :class:`InvalidInputError`), so NaN and ±inf reach the range test.
        """
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            value = as_float(name, value, finite=False)
        if (
            value != value
            or (low is not None and not low_open and value < low - tolerance)
            or (low is not None and low_open and not value > low)
            or (high is not None and value > high + tolerance)
        ):
            raise OutOfRangeError(name, value, low, high, unit, context, low_open=low_open)
        return value


def as_float(name: str, value: object, *, finite: bool = True) -> float:
    """``value`` as a float, or an :class:`InvalidInputError` naming ``name`` (not a number,
    a bool, an integer too large for a float, or, with ``finite``, NaN or ±inf; without it
    NaN and ±inf pass, for a range check to name them)."""
    if isinstance(value, bool):
        raise InvalidInputError(name, value, "a number")
    try:  # a NumberText stays one, for the message to echo its text
        number = value if isinstance(value, NumberText) else float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(name, value, "a number") from None
    if finite and not math.isfinite(number):
        raise InvalidInputError(name, value, "a finite number")
    return number


class NumberText(float):
    """A number that is not finite, with the text it was read from (``"1e999"`` is inf to
    Python), so that an error echoes what the user typed; the command line's number parsers
    make one for a value that is not finite, and every other number stays a plain float."""

    text: str

    def __new__(cls, text: str) -> NumberText:
        self = super().__new__(cls, text)
        self.text = text.strip()
        return self

    def __repr__(self) -> str:
        return self.text

    def __reduce__(self) -> tuple[type, tuple[str]]:
        return (NumberText, (self.text,))


def _short(value: object, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters (a huge number or a long text stays one
    readable line)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 12]}...{text[-9:]}"


class SolverError(PedexoError, RuntimeError):
    """A numerical solver (IPOPT, Newton, an integrator) did not reach a solution.

    Attributes:
        status: the solver's own status string.
        details: extra lines for the user (largest constraint violations, ...).
        stats: the solver statistics, when available.
    """

    def __init__(
        self, message: str, status: str = "", details: str = "", stats: dict | None = None
    ):
        self.status = status
        self.details = details
        self.stats = stats or {}
        super().__init__(message)


class Terminated(BaseException):
    """SIGTERM as an exception (raised by the command line's handler in the main thread), so
    that every ``finally`` runs and no temporary file stays; like KeyboardInterrupt, it is not
    a :class:`PedexoError`."""


def raise_terminated(signum: int, frame: object) -> None:
    """A SIGTERM handler that raises :class:`Terminated`."""
    raise Terminated()
