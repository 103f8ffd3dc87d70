"""Every module imports on its own: no import circle, no dependence on import order.

One fresh interpreter imports each module of the package in turn, with every ``pedexo`` module
removed from ``sys.modules`` before each import, so that each import starts from nothing of
pedexo's (as in a fresh interpreter) while the third-party libraries stay loaded (fast).
"""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import pedexo

from .conftest import fresh_python

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import importlib, json, sys, traceback
failures = {}
for name in json.loads(sys.argv[1]):
    for loaded in [m for m in sys.modules if m == "pedexo" or m.startswith("pedexo.")]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except BaseException:
        failures[name] = traceback.format_exc(limit=3)
print(json.dumps(failures))
"""


def _modules() -> list[str]:
    names = ["pedexo"]
    for info in pkgutil.walk_packages(pedexo.__path__, "pedexo."):
        if info.name != "pedexo.__main__":
            names.append(info.name)
    return names


def test_every_module_imports_on_its_own():
    modules = _modules()
    assert "pedexo.simulation.hybrid" in modules and "pedexo.viz.playback" in modules
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(modules)],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    failures = json.loads(out.stdout.strip().splitlines()[-1])
    assert failures == {}, "\n".join(f"{k}:\n{v}" for k, v in failures.items())


def test_import_pedexo_does_not_load_the_viz_stage():
    code = (
        "import sys, pedexo; "
        "print(any(m.startswith(('matplotlib', 'meshcat', 'mujoco', 'pedexo.viz')) "
        "for m in sys.modules))"
    )
    assert fresh_python(code) == "False"


def test_public_api_resolves():
    """Every name of ``pedexo.__all__`` exists (its order is ruff's RUF022, in the lint test)."""
    for name in pedexo.__all__:
        assert getattr(pedexo, name) is not None, name
