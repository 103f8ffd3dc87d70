"""File output shared by every result: safe output paths, atomic writes, JSON-ready values.

Every file pedexo writes goes through :func:`write_atomic`: a temporary file beside the target,
then a rename, so that a reader never sees a half-written file and a failure (or Ctrl-C, or
SIGTERM) leaves neither a partial file nor a temporary one. The target must be a regular file
or a new path (:func:`check_output_path`): a symlink, a FIFO, a device or a directory is
refused, never replaced. New files get mode 0600 less the umask (they describe a child: height,
mass, age), an existing file keeps its mode.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import stat
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

from .errors import InvalidInputError, PedexoError
from .interrupts import deferred_interrupts

__all__ = [
    "MANIFEST",
    "NEW_FILE_MODE",
    "StagedFolder",
    "check_output_folder",
    "check_output_path",
    "files_as_a_set",
    "jsonable",
    "write_atomic",
    "write_text_atomic",
]

MANIFEST = "manifest.json"
"""The file that marks a folder as a complete set of pedexo results (see :class:`StagedFolder`)."""

NEW_FILE_MODE = 0o600
"""Permissions of a new result file before the umask: readable by its owner only."""

_UMASK_LOCK = threading.Lock()


def check_output_path(path: str | os.PathLike[str], what: str = "output") -> Path:
    """``path`` as a :class:`~pathlib.Path` if it may be written: a regular file or a new name
    in an existing, writable folder. Anything else is an :class:`InvalidInputError` or a
    one-line :class:`PedexoError`, before any work is done."""
    text = os.fspath(path)
    if not isinstance(text, str) or text.strip() == "":
        raise InvalidInputError(what, text, "a file name")
    target = Path(text)
    if target.is_symlink():
        raise PedexoError(f"cannot write {target}: it is a symbolic link (give the real file)")
    if target.exists():
        mode = target.stat().st_mode
        if stat.S_ISDIR(mode):
            raise PedexoError(f"cannot write {target}: it is a directory")
        if not stat.S_ISREG(mode):
            raise PedexoError(f"cannot write {target}: it is not a regular file")
        if not os.access(target, os.W_OK):
            raise PedexoError(f"cannot write {target}: permission denied")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise PedexoError(f"cannot write {target}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PedexoError(f"cannot write {target}: {parent} is not writable")
    return target


def check_output_folder(path: str | os.PathLike[str], what: str = "folder") -> Path:
    """``path`` as a :class:`~pathlib.Path` if files may be written into it: an existing,
    writable folder, or a new name whose nearest existing ancestor is a writable folder (it is
    created when the files are written). Anything else is a one-line error, before the work."""
    text = os.fspath(path)
    if not isinstance(text, str) or text.strip() == "":
        raise InvalidInputError(what, text, "a folder name")
    target = Path(text)
    if target.exists():
        if not target.is_dir():
            raise PedexoError(f"cannot write into {target}: it is not a directory")
        if not os.access(target, os.W_OK | os.X_OK):
            raise PedexoError(f"cannot write into {target}: permission denied")
        return target
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if ancestor.is_symlink() and not ancestor.exists():
        raise PedexoError(f"cannot write into {target}: {ancestor} is a broken symbolic link")
    if not ancestor.is_dir():
        raise PedexoError(f"cannot write into {target}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise PedexoError(f"cannot write into {target}: {ancestor} is not writable")
    return target


@contextmanager
def files_as_a_set(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary folder to write files into; at the end of the block they all move into
    ``folder`` (created if new, other files in it left alone), or, on an exception (Ctrl-C,
    SIGTERM), none does and ``folder`` is as it was. The moves run with Ctrl-C and SIGTERM held
    back, so a set is never split."""
    target = check_output_folder(folder)
    new = not target.exists()
    home = target.parent if new else target
    try:
        home.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name or 'files'}.staging-", dir=home))
    except OSError as error:
        raise PedexoError(f"cannot write into {target}: {error.strerror or error}") from None
    try:
        yield staging
        names = sorted(p.name for p in staging.iterdir())
        if not new:
            for name in names:
                final = target / name
                if final.is_symlink() or (final.exists() and not final.is_file()):
                    raise PedexoError(f"cannot write {final}: it is not a regular file")
        with deferred_interrupts():
            try:
                if new:
                    os.rename(staging, target)
                else:
                    for name in names:
                        os.replace(staging / name, target / name)
            except OSError as error:
                raise PedexoError(
                    f"cannot write into {target}: {error.strerror or error}"
                ) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _new_file_mode() -> int:
    with _UMASK_LOCK:
        umask = os.umask(0)
        os.umask(umask)
    return NEW_FILE_MODE & ~umask


def write_atomic(
    path: str | os.PathLike[str], write: Callable[[IO[Any]], object], *, binary: bool = False
) -> Path:
    """Call ``write(stream)`` on a temporary file beside ``path``, then rename it to ``path``.

    A reader never sees a half-written file, and a failure (an exception, KeyboardInterrupt,
    SystemExit) leaves no file behind. The target is checked first (:func:`check_output_path`);
    OS errors become a one-line :class:`PedexoError` naming the path.
    """
    target = check_output_path(path)
    mode = target.stat().st_mode & 0o7777 if target.exists() else _new_file_mode()
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as error:
        raise PedexoError(f"cannot write {target}: {error.strerror or error}") from None
    try:
        text: dict[str, Any] = {} if binary else {"encoding": "utf-8"}
        with os.fdopen(fd, "wb" if binary else "w", **text) as s:
            write(s)
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except OSError as error:
        Path(tmp).unlink(missing_ok=True)
        raise PedexoError(f"cannot write {target}: {error.strerror or error}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_text_atomic(text: str, path: str | os.PathLike[str]) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename (no half-written file)."""
    return write_atomic(path, lambda stream: stream.write(text))


class StagedFolder:
    """A folder of results written completely or not at all.

    Files go into a temporary folder beside ``target``; :meth:`commit` writes the manifest
    (inputs, pedexo version, every file with its size and SHA-256) and puts the folder in
    ``target``'s place, replacing an earlier set of results there. An exception (or Ctrl-C, or
    SIGTERM) inside the ``with`` block removes the temporary folder and leaves ``target`` as it
    was. ``target`` must be new, empty, or a folder of pedexo results (it holds a manifest): a
    folder of other files is never replaced.
    """

    def __init__(self, target: str | os.PathLike[str]):
        self.target = Path(target)
        t = self.target
        if t.is_symlink() or (t.exists() and not t.is_dir()):
            raise PedexoError(f"cannot write results into {t}: it is not a directory")
        if t.is_dir() and any(t.iterdir()) and not (t / MANIFEST).is_file():
            raise PedexoError(
                f"cannot write results into {t}: it holds other files (not pedexo results); "
                "choose a new or empty folder"
            )
        parent = t.parent if str(t.parent) else Path(".")
        try:
            parent.mkdir(parents=True, exist_ok=True)
            staging = tempfile.mkdtemp(prefix=f".{t.name}.staging-", dir=parent)
            self.path = Path(staging).absolute()  # writers may hand back absolute paths
        except OSError as error:
            raise PedexoError(f"cannot create {t}: {error.strerror or error}") from None

    def __enter__(self) -> StagedFolder:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if kind is not None:
            self.abort()

    def abort(self) -> None:
        """Remove the temporary folder."""
        shutil.rmtree(self.path, ignore_errors=True)

    def final(self, staged: Path) -> Path:
        """Where a file of the temporary folder will be after :meth:`commit`."""
        return self.target / Path(staged).absolute().relative_to(self.path)

    def commit(self, inputs: dict[str, Any], version: str) -> Path:
        """Write the manifest and move the folder into place; returns ``target``."""
        files = {}
        for path in sorted(p for p in self.path.rglob("*") if p.is_file()):
            data = path.read_bytes()
            files[str(path.relative_to(self.path))] = {
                "bytes": len(data),
                "sha256": hashlib.sha256(data).hexdigest(),
            }
        manifest = {
            "format": "pedexo-results",
            "format_version": 1,
            "pedexo_version": version,
            "inputs": inputs,
            "files": files,
        }
        write_text_atomic(json.dumps(jsonable(manifest), indent=1) + "\n", self.path / MANIFEST)
        old = None
        try:
            if self.target.exists():
                old = Path(
                    tempfile.mkdtemp(prefix=f".{self.target.name}.old-", dir=self.path.parent)
                )
                os.rename(self.target, old / "results")
            os.rename(self.path, self.target)
        except OSError as error:
            if old is not None and not self.target.exists():
                os.rename(old / "results", self.target)
            self.abort()
            raise PedexoError(f"cannot write {self.target}: {error.strerror or error}") from None
        finally:
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        return self.target


def jsonable(value: Any) -> Any:
    """Plain JSON types (numpy scalars and arrays converted, non-finite floats as strings)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else str(v)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value
