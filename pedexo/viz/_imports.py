"""An import guard of the viz stage: Pinocchio's meshcat visualizer without the viser one's
trimesh."""

from __future__ import annotations

import contextlib
import importlib.util
import sys
from collections.abc import Iterator

__all__ = ["without_unusable_trimesh"]


@contextlib.contextmanager
def without_unusable_trimesh() -> Iterator[None]:
    """Keep trimesh out of the imports inside the block when viser is not installed.

    ``pinocchio.visualize`` imports its viser visualizer, which imports trimesh (0.7 s) and
    then viser; without viser that visualizer is unusable and trimesh is loaded for nothing.
    ``sys.modules["trimesh"] = None`` makes ``import trimesh`` fail as if it were absent;
    the entry is removed afterwards, so that trimesh stays importable for everyone else.
    """
    hide = "trimesh" not in sys.modules and importlib.util.find_spec("viser") is None
    if hide:
        sys.modules["trimesh"] = None  # type: ignore[assignment]
    try:
        yield
    finally:
        if hide:
            del sys.modules["trimesh"]
