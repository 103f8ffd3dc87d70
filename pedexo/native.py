"""C builds of CasADi functions: generated, compiled once per machine, cached by content key.

CasADi's virtual machine evaluates a function instruction by instruction; the same function
generated as C and compiled runs the same operations in the same order, 3-13 times faster (the
gait NLP's per-point Hessian: 6.5 → 0.5 ms for 81 points; the simulator's batch of
Dormand–Prince steps: 4-6 times). With FMA contraction and fast math off (:data:`FLAGS`) the C
build's arithmetic is the virtual machine's, bit for bit, so switching between the two never
changes a result. Both users go through this module: the gait NLP's per-point pieces
(:mod:`pedexo.gait.problem`) and the simulator's compiled loop
(:mod:`pedexo.simulation.compiled_loop`).

* **Compiler** (:func:`compiler`): ``$PEDEXO_CC`` (set but empty: none, the virtual machine
  only, cached builds included), else ``$CC``, else ``cc`` on the path.
* **Cache** (:func:`cache_dir`): ``$PEDEXO_CACHE``, else ``$XDG_CACHE_HOME/pedexo``, else
  ``~/.cache/pedexo``; created with mode 0700 (made 0700 if it is this user's and more open).
  A folder of another user, or one that others may write to, is not used (shared libraries
  from it would run as this user's code): the virtual machine stays.
* **Files**: one shared library per build, ``<prefix>-<hash>.so``; the hash covers the
  caller's key (the graphs' content and source), CasADi's version, the compiler and the flags.
  A library is compiled in a temporary folder beside it and renamed into place, so parallel
  processes see all or nothing; a file that does not load is rebuilt once. A background build
  (:func:`generate_source` with ``exclusive=True``) claims its library with a lock file, so
  that parallel workers compile it once. The cache keeps the :data:`KEEP` libraries used last
  (:func:`prune`, after each build; a load marks a library used): every change of the code or
  of a gait makes new ones, and nothing else would remove the old.

Every failure (no compiler, a compiler error, an unreadable file) returns ``None``: the caller
keeps the virtual machine, which computes the same numbers.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import stat
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

__all__ = [
    "FLAGS",
    "KEEP",
    "TIMEOUT",
    "PendingBuild",
    "cache_dir",
    "compile_functions",
    "compiler",
    "generate_source",
    "library_path",
    "load_cached",
    "private_cache",
    "prune",
]

FLAGS = ("-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
"""Compiler flags besides the optimization level: no FMA contraction, no fast math (the
virtual machine's arithmetic, bit for bit)."""

TIMEOUT = 300.0
"""Longest a compilation may take [s]."""

KEEP = 64
"""Shared libraries the cache keeps (the ones used last; about 0.2 MB each)."""


def compiler() -> str | None:
    """The C compiler's path: ``$PEDEXO_CC`` (empty: none), else ``$CC``, else ``cc`` on the
    path; ``None`` when there is none (the virtual machine only)."""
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


def private_cache() -> Path | None:
    """:func:`cache_dir`, created with mode 0700 (or tightened to 0700 when it is this user's);
    ``None`` when it cannot be made, or belongs to another user, or stays writable by others."""
    folder = cache_dir()
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = folder.lstat()
        getuid = getattr(os, "getuid", None)  # not POSIX: no owners to check
        if not stat.S_ISDIR(info.st_mode) or (getuid is not None and info.st_uid != getuid()):
            return None
        if stat.S_IMODE(info.st_mode) != 0o700:
            folder.chmod(0o700)
    except OSError:
        return None
    return folder


def library_path(prefix: str, key: str, optimization: str = "-O1") -> Path | None:
    """The shared library of ``key`` built with this module's compiler and flags (it may not
    exist yet); ``None`` when there is no compiler or no private cache."""
    cc = compiler()
    folder = private_cache() if cc is not None else None
    if cc is None or folder is None:
        return None
    text = "|".join((key, str(ca.CasadiMeta.version()), cc, optimization, *FLAGS))
    return folder / f"{prefix}-{hashlib.sha256(text.encode()).hexdigest()[:32]}.so"


def load_cached(
    functions: list[ca.Function], prefix: str, key: str, optimization: str = "-O1"
) -> list[ca.Function] | None:
    """The C builds of ``functions`` (by name, as ``casadi.external``) if already cached;
    ``None`` otherwise (nothing is compiled)."""
    path = library_path(prefix, key, optimization)
    if path is None or not path.exists():
        return None
    return _load(functions, path)


class PendingBuild:
    """A library's C source, generated; :meth:`run` compiles it into the cache. :meth:`run`
    touches no CasADi object, so it may run in a background thread while CasADi works in
    another (load the result afterwards with :func:`load_cached`)."""

    def __init__(
        self,
        functions: list[ca.Function],
        prefix: str,
        target: Path,
        compiler: list[str],
        claim: Path | None = None,
    ):
        self.target = target
        self._claim = claim
        self._folder = tempfile.TemporaryDirectory(dir=target.parent)
        tmp = Path(self._folder.name)
        gen = ca.CodeGenerator(f"{prefix}.c", {"with_header": False})
        for fn in functions:
            gen.add(fn)
        gen.generate(str(tmp) + os.sep)
        self._built = tmp / f"{prefix}.so"
        source = str(tmp / f"{prefix}.c")
        self._command = [*compiler, *FLAGS, source, "-o", str(self._built), "-lm"]

    def run(self) -> bool:
        """Compile and rename into place; False on a compiler error (seconds: ≈ 3 for the
        gait NLP's pieces)."""
        try:
            subprocess.run(self._command, check=True, capture_output=True, timeout=TIMEOUT)
            os.replace(self._built, self.target)  # atomic: parallel runs see all or nothing
            prune(self.target.parent)
            return True
        except (OSError, subprocess.SubprocessError):
            return False
        finally:
            self._folder.cleanup()
            if self._claim is not None:
                self._claim.unlink(missing_ok=True)


def _claim(target: Path) -> Path | None:
    """Claim the build of ``target`` for this process (a lock file beside it); ``None`` when
    another process holds a claim younger than :data:`TIMEOUT`."""
    lock = target.with_name(target.name + ".lock")
    for _ in range(2):
        try:
            os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
            return lock
        except FileExistsError:
            try:
                if time.time() - lock.stat().st_mtime < TIMEOUT:
                    return None
                lock.unlink()  # a claim left by a process that died: take it over
            except FileNotFoundError:
                pass  # released meanwhile: try again
    return None


def generate_source(
    functions: list[ca.Function],
    prefix: str,
    key: str,
    optimization: str = "-O1",
    *,
    exclusive: bool = False,
) -> PendingBuild | None:
    """The C source of ``functions``' library (in ms), to compile with
    :meth:`PendingBuild.run`; ``None`` when there is no compiler or no private cache, or when
    the code generator fails. ``exclusive``: also ``None`` while another process compiles the
    same library (parallel workers compile it once; the others load it when it appears)."""
    target = library_path(prefix, key, optimization)
    cc = compiler()
    if target is None or cc is None:
        return None
    claim = _claim(target) if exclusive else None
    if exclusive and claim is None:
        return None
    try:
        return PendingBuild(functions, prefix, target, [cc, optimization], claim)
    except (OSError, RuntimeError):
        if claim is not None:
            claim.unlink(missing_ok=True)
        return None


def compile_functions(
    functions: list[ca.Function], prefix: str, key: str, optimization: str = "-O1"
) -> list[ca.Function] | None:
    """``functions`` generated as C into one shared library, compiled unless cached (see the
    module) and loaded back as ``casadi.external``; ``None`` when there is no working
    compiler (the caller keeps the virtual machine).

    Args:
        functions: CasADi functions (distinct names; SX or MX, code-generatable).
        prefix: the library's file-name prefix (``gait``, ``loop``).
        key: a hash of everything the functions are built from (their source included).
        optimization: the compiler's optimization flag (-O1 compiles faster than -O2 and runs
            as fast on straight-line code).
    """
    cached = load_cached(functions, prefix, key, optimization)
    if cached is not None:
        return cached
    pending = generate_source(functions, prefix, key, optimization)
    if pending is None or not pending.run():
        return None
    return _load(functions, pending.target)


def _load(functions: list[ca.Function], path: Path) -> list[ca.Function] | None:
    """The functions of a built library by name, or ``None`` when it does not load."""
    try:
        loaded = [ca.external(fn.name(), str(path)) for fn in functions]
    except RuntimeError:
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # used now: kept by prune()
    return loaded


def prune(folder: Path, keep: int | None = None) -> list[Path]:
    """Remove all but the ``keep`` (default :data:`KEEP`) shared libraries of ``folder`` used
    last (by modification time, which a load refreshes); returns the removed paths. A process
    that has one of them loaded keeps it (the file goes when it is closed); one about to load
    it finds it gone and rebuilds it."""
    libraries = []
    for path in folder.glob("*.so"):
        with contextlib.suppress(OSError):
            libraries.append((path.stat().st_mtime, path))
    libraries.sort(reverse=True)
    removed = []
    for _, path in libraries[KEEP if keep is None else keep :]:
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(path)
    return removed
