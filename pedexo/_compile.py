"""C builds of CasADi functions, compiled once per machine and cached by content key.

CasADi's virtual machine evaluates an SX function instruction by instruction; the same
function generated as C and compiled runs the same operations in the same order 3-13× faster
(the gait NLP's per-point Hessian: 6.5 → 0.5 ms for 81 points). With FMA contraction and fast
math off the C build's arithmetic is the virtual machine's, bit for bit, so switching between
the two never changes a result.

The compiler is ``$PEDEXO_CC`` (empty: none, stay in the virtual machine), else ``$CC``, else
``cc`` on the path; builds are kept in :func:`cache_dir`, one shared library per key, written
atomically so that parallel processes see all or nothing. The simulation's compiled loop
(:mod:`pedexo.simulation.compiled_loop`) follows the same conventions.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

__all__ = ["cache_dir", "compile_functions", "compiler", "library_path"]

FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
"""Compiler flags: no FMA contraction, no fast math (the virtual machine's arithmetic);
-O1 runs as fast as -O2 on these straight-line functions and compiles in 3 s instead of 4.5."""


def compiler() -> str | None:
    """The C compiler: ``$PEDEXO_CC`` (empty: none), else ``$CC``, else ``cc`` on the path;
    ``None`` when there is none."""
    name = os.environ.get("PEDEXO_CC")
    if name is None:
        name = os.environ.get("CC") or "cc"
    if not name:
        return None
    return shutil.which(name)


def cache_dir() -> Path:
    """Where builds are kept: ``$PEDEXO_CACHE``, else ``$XDG_CACHE_HOME/pedexo``, else
    ``~/.cache/pedexo``."""
    root = os.environ.get("PEDEXO_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "pedexo"


def library_path(prefix: str, key: str) -> Path:
    """The cached shared library ``<prefix>-<key>.so``."""
    return cache_dir() / f"{prefix}-{key[:32]}.so"


def load(functions: list[ca.Function], path: Path) -> list[ca.Function]:
    """The functions of a built library (by name), as ``casadi.external``."""
    return [ca.external(fn.name(), str(path)) for fn in functions]


def compile_functions(
    functions: list[ca.Function], prefix: str, key: str
) -> list[ca.Function] | None:
    """``functions`` generated as C, compiled into one shared library (cached as
    :func:`library_path`) and loaded back; ``None`` when no compiler works (the caller keeps
    the virtual machine, which computes the same numbers)."""
    cc = compiler()
    target = library_path(prefix, key)
    try:
        if not target.exists():
            if cc is None:
                return None
            target.parent.mkdir(mode=0o700, parents=True, exist_ok=True)  # our code only
            with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
                gen = ca.CodeGenerator(f"{prefix}.c", {"with_header": False})
                for fn in functions:
                    gen.add(fn)
                gen.generate(tmp + os.sep)
                built = Path(tmp) / f"{prefix}.so"
                subprocess.run(
                    [cc, *FLAGS, str(Path(tmp) / f"{prefix}.c"), "-o", str(built), "-lm"],
                    check=True,
                    capture_output=True,
                    timeout=300,
                )
                os.replace(built, target)  # atomic: parallel runs see all or nothing
        return load(functions, target)
    except (OSError, subprocess.SubprocessError, RuntimeError):
        return None
