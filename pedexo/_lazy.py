"""The heavy optional stages, loaded on first use: the one place each is imported lazily.

``import pedexo`` stays light: the viz stage (meshcat's server and scenes, matplotlib) and the
MuJoCo engine load only when something asks for them.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .interrupts import deferred_interrupts

__all__ = ["mujoco_engine", "viz"]


def viz() -> ModuleType:
    """:mod:`pedexo.viz` (meshcat, matplotlib); a Ctrl-C while it loads is honoured after."""
    with deferred_interrupts():
        return importlib.import_module("pedexo.viz")


def mujoco_engine() -> ModuleType:
    """:mod:`pedexo.simulation.mujoco_engine` (MuJoCo, the ``pedexo[mujoco]`` extra)."""
    with deferred_interrupts():
        return importlib.import_module("pedexo.simulation.mujoco_engine")
