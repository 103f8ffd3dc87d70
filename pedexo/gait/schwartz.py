"""The normative gait of typically developing children: Schwartz, Rozumalski & Trost,
*The effect of walking speed on the gait of typically developing children*, J. Biomech.
41(8):1639–1650, 2008 (the paper's reference [15]).

The tables ship with the package (``pedexo/data/schwartz2008``, with their README) and are read
with :mod:`importlib.resources`, so they also load from a non-editable install.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError

__all__ = ["SPEEDS", "SchwartzCurve", "check_speed", "read_schwartz_csv", "schwartz_curve"]

TABLES: tuple[str, ...] = (
    "joint_angles.csv",
    "joint_moments.csv",
    "joint_powers.csv",
    "ground_reaction_forces.csv",
)
"""The tables of curves over the gait cycle (columns variable, gait_cycle, speed, mean, sd)."""

SPEEDS: tuple[str, ...] = ("Very Slow", "Slow", "Free", "Fast", "Very Fast")
"""The walking-speed groups of Schwartz et al. (2008), slowest first."""


def check_speed(speed: object) -> str:
    """The canonical speed-group name of ``speed`` (case, ``_`` and ``-`` ignored)."""
    if isinstance(speed, str):
        key = " ".join(speed.replace("_", " ").replace("-", " ").split()).lower()
        for group in SPEEDS:
            if group.lower() == key:
                return group
    raise InvalidInputError("speed", speed, "one of " + ", ".join(repr(s) for s in SPEEDS))


def read_schwartz_csv(name: str) -> list[dict[str, str]]:
    """The rows of ``pedexo/data/schwartz2008/<name>`` as dicts of strings."""
    text = files("pedexo.data").joinpath("schwartz2008", name).read_text(encoding="utf-8")
    return list(csv.DictReader(io.StringIO(text)))


@dataclass(frozen=True, eq=False)
class SchwartzCurve:
    """One normative curve over the gait cycle, as the spreadsheet gives it.

    Attributes:
        table: the file it comes from (one of :data:`TABLES`).
        variable: the spreadsheet's variable name (e.g. ``"Hip Ext/Flexion"``).
        speed: the speed group (one of :data:`SPEEDS`).
        cycle: gait-cycle fractions, 0 = ipsilateral foot contact, (51,) [-].
        mean, sd: mean and standard deviation at ``cycle`` (51,), in the table's units (deg,
            N·m/kg, W/kg or body weights, see the README of the data).
    """

    table: str
    variable: str
    speed: str
    cycle: NDArray[np.float64]
    mean: NDArray[np.float64]
    sd: NDArray[np.float64]


def schwartz_curve(table: str, variable: str, speed: str = "Free") -> SchwartzCurve:
    """The curve ``variable`` of ``table`` for speed group ``speed`` (cached; read-only arrays).

    ``joint_moments.csv`` holds two blocks named ``Knee Ext/Flexion`` (lines 512–766 and
    767–1021 of the file): the first is the sagittal knee moment (its product with the knee's
    extension rate follows ``joint_powers.csv``'s knee power, correlation 0.99), the second has
    the shape of the frontal-plane knee moment (correlation 0.28). The first block of each
    (variable, speed group, cycle) is used, so every curve has one sample per cycle fraction.

    The SD is the magnitude of the file's ``sd``: in ``ground_reaction_forces.csv`` the
    ``Vertical`` rows' ``sd`` is negative throughout (the spreadsheet's "+1 SD" curve of the
    vertical force lies below its mean); every other row's is ≥ 0.

    Raises:
        InvalidInputError: an unknown table, variable or speed group.
    """
    if table not in TABLES:
        raise InvalidInputError("table", table, "one of " + ", ".join(TABLES))
    return _curve(table, variable, check_speed(speed))


@lru_cache(maxsize=64)
def _curve(table: str, variable: str, speed: str) -> SchwartzCurve:
    samples: dict[float, tuple[float, float]] = {}
    variables: set[str] = set()
    for row in read_schwartz_csv(table):
        variables.add(row["variable"])
        if row["variable"] == variable and row["speed"] == speed:
            samples.setdefault(float(row["gait_cycle"]), (float(row["mean"]), float(row["sd"])))
    if not samples:
        raise InvalidInputError("variable", variable, f"one of {sorted(variables)} ({table})")
    cycle = np.array(sorted(samples))
    values = np.array([samples[c] for c in cycle])
    arrays = [cycle, values[:, 0], np.abs(values[:, 1])]
    for a in arrays:
        a.setflags(write=False)
    return SchwartzCurve(table, variable, speed, *arrays)
