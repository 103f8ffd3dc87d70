"""Checks that every result-file loader applies: structure, types, shapes, finiteness, time
order and format version. A bad file is one :class:`~pedexo.errors.InvalidInputError` line that
names the file, the entry and what was expected."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidInputError, PedexoError

__all__ = [
    "ANGLE_BOUND",
    "RATE_BOUND",
    "BadFileError",
    "bounded",
    "check_format",
    "float_array",
    "increasing_times",
    "number",
    "read_json_object",
    "require",
]


class BadFileError(InvalidInputError):
    """A result file that is not what its loader expects."""

    def __init__(self, source: str, entry: str, expected: str) -> None:
        self.name = entry
        self.value = source
        self.expected = expected
        PedexoError.__init__(self, f"{source}: {entry}: expected {expected}")


def read_json_object(path: str | os.PathLike[str], what: str) -> dict[str, Any]:
    """The JSON object in ``path`` (UTF-8), or a one-line error."""
    source = os.fspath(path)
    try:
        raw = Path(source).read_bytes()
    except OSError as error:
        raise PedexoError(f"cannot read {source}: {error.strerror or error}") from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise BadFileError(source, "contents", f"a {what} (UTF-8 JSON text)") from None
    except json.JSONDecodeError as error:
        raise BadFileError(source, "contents", f"a {what} (JSON: {error.msg})") from None
    except RecursionError:
        raise BadFileError(source, "contents", f"a {what} (JSON nested too deeply)") from None
    if not isinstance(data, dict):
        raise BadFileError(source, "contents", f"a {what} (a JSON object)")
    return data


def check_format(data: Mapping[str, Any], fmt: str, version: int, source: str) -> int:
    """The file's format version, checked against ``fmt`` and the newest known ``version``."""
    if data.get("format") != fmt:
        raise BadFileError(source, "format", f"{fmt!r}, found {data.get('format')!r}")
    found = data.get("format_version", 1)
    if isinstance(found, bool) or not isinstance(found, int) or not 1 <= found <= version:
        raise BadFileError(
            source, "format_version", f"1 to {version} (this pedexo), found {found!r}"
        )
    return found


def require(data: Mapping[str, Any], key: str, source: str) -> Any:
    """``data[key]``, or an error naming the missing entry."""
    if key not in data:
        raise BadFileError(source, key, "an entry of that name (missing)")
    return data[key]


def float_array(value: Any, entry: str, source: str, shape: Sequence[int | None]) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (``None``: any length)."""
    expected = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise BadFileError(source, entry, f"a {expected} array of numbers") from None
    if array.ndim != len(shape) or any(
        s is not None and a != s for a, s in zip(array.shape, shape)
    ):
        raise BadFileError(source, entry, f"a {expected} array, found shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise BadFileError(source, entry, "finite numbers (found NaN or infinity)")
    return array


ANGLE_BOUND = 4 * math.pi
"""|q| of a joint or pitch angle in a result file [rad]: no joint turns twice in one step."""
RATE_BOUND = 1e3
"""|dq| in a result file [rad/s], far above any walk's (a corrupt entry is caught, not used)."""


def bounded(array: np.ndarray, bound: float, entry: str, source: str, unit: str) -> np.ndarray:
    """``array`` if every element's magnitude is at most ``bound``, else an error naming the
    first bad element (``q[3][1]``)."""
    bad = np.argwhere(np.abs(array) > bound)
    if bad.size:
        where = "".join(f"[{i}]" for i in bad[0])
        value = array[tuple(bad[0])]
        raise BadFileError(
            source, f"{entry}{where}", f"|value| <= {bound:g} {unit} (found {value:g})"
        )
    return array


def number(value: Any, entry: str, source: str) -> float:
    """``value`` as a finite float."""
    if isinstance(value, bool):
        raise BadFileError(source, entry, "a number")
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError):
        raise BadFileError(source, entry, "a number") from None
    if not math.isfinite(out):
        raise BadFileError(source, entry, "a finite number")
    return out


def increasing_times(t: np.ndarray, entry: str, source: str, *, strict: bool = True) -> None:
    """``t`` rises (strictly, or never falls with ``strict=False``) and has two samples."""
    if t.size < 2:
        raise BadFileError(source, entry, "at least two samples")
    steps = np.diff(t)
    if (strict and np.any(steps <= 0)) or (not strict and np.any(steps < 0)):
        order = "strictly increasing" if strict else "non-decreasing"
        raise BadFileError(source, entry, f"{order} times")
