"""The viz stage's import guard: Pinocchio's meshcat visualizer without the viser visualizer's
trimesh (unusable without viser), and trimesh importable afterwards."""

from __future__ import annotations

import importlib.util

import pytest

from ..conftest import fresh_python


@pytest.mark.skipif(importlib.util.find_spec("viser") is not None, reason="viser installed")
def test_the_viz_stage_does_not_load_trimesh_for_an_unusable_viewer():
    code = (
        "import sys, pedexo.viz; assert 'trimesh' not in sys.modules, 'loaded'; "
        "import pinocchio.visualize.viser_visualizer as v; assert not v.import_viser_succeed; "
        "import trimesh; print(trimesh.__name__)"
    )
    assert fresh_python(code) == "trimesh"
