"""The folder of a gait library: its lock, its per-case records and the index's value kinds.

A library folder holds ``library.json`` (:data:`MARKER`, written when a run ends), the index,
``gaits/<case>.json`` and ``cases/<case>.json`` (a finished case's inputs, key, row and the
SHA-256 of its gait file: the cache that makes a run resumable). :class:`LibraryFolder` opens
it for one run (new, empty, or a library; refused otherwise), holds an exclusive lock while the
run lasts (``.lock``, removed at the end), finds the cases already done and stores new ones.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ._files import jsonable, write_text_atomic
from ._loading import read_json_object
from ._version import __version__
from .errors import PedexoError
from .library_index import COLUMNS

try:
    import fcntl
except ImportError:  # not POSIX: a library folder is not locked
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "CACHED",
    "FORMAT",
    "KINDS",
    "MARKER",
    "LibraryFolder",
    "Result",
    "format_value",
    "is_skeleton",
    "parse_value",
    "typed_value",
]

FORMAT = "pedexo-library"
"""The ``format`` of ``library.json``."""
MARKER = "library.json"
"""The file that marks a folder as a pedexo gait library (and lets it be resumed)."""
CACHED = ("ok", "failed", "invalid")
"""The statuses of a finished case, kept across runs (``error``: run again)."""
KINDS = {name: kind for name, kind, _ in COLUMNS}
"""The kind of each index column (``float``, ``int``, ``bool``, ``str``)."""
Result = dict[str, Any]
"""What a case's run returns: its ``row`` and its ``gait`` file's text (or None)."""


class LibraryFolder:
    """The library folder: new, empty or a library (:data:`MARKER`); locked while in use."""

    def __init__(self, target: str | os.PathLike[str]):
        self.path = t = Path(target)
        if t.is_symlink() or (t.exists() and not t.is_dir()):
            raise PedexoError(f"cannot write a library into {t}: it is not a directory")
        if t.is_dir() and not is_skeleton(t):
            marker = t / MARKER
            if not marker.is_file() or read_json_object(marker, MARKER).get("format") != FORMAT:
                raise PedexoError(
                    f"cannot write a library into {t}: it holds other files (not a pedexo "
                    "library); choose a new or empty folder"
                )
        try:
            for folder in (t, t / "gaits", t / "cases"):
                folder.mkdir(mode=0o700, parents=True, exist_ok=True)
            fd = os.open(t / ".lock", os.O_WRONLY | os.O_CREAT, 0o600)
            self._lock = os.fdopen(fd, "w")  # held until close()
        except OSError as error:
            raise PedexoError(f"cannot write a library into {t}: {error.strerror}") from None
        if fcntl is None:  # not POSIX: no lock
            return
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            # the run that held it may have removed it between our open and flock
            if os.fstat(self._lock.fileno()).st_ino != os.stat(t / ".lock").st_ino:
                raise OSError("the lock file was replaced")
        except OSError:
            self._lock.close()
            raise PedexoError(f"{t} is in use by another pedexo library run") from None

    def close(self) -> None:
        """Remove the lock file and release the lock (a finished or interrupted library
        keeps no ``.lock``)."""
        with contextlib.suppress(OSError):
            (self.path / ".lock").unlink()
        self._lock.close()

    def cached(self, case: Mapping[str, Any], retry_failed: bool) -> dict[str, Any] | None:
        """The row of a finished case with this case's key, or None (run it)."""
        try:
            record = json.loads((self.path / "cases" / f"{case['name']}.json").read_bytes())
            row = record["row"]
            if record["key"] != case["key"] or row["status"] not in CACHED:
                return None
            if retry_failed and row["status"] != "ok":
                return None
            if row["status"] == "ok":
                data = (self.path / row["gait_file"]).read_bytes()
                if hashlib.sha256(data).hexdigest() != record["gait_sha256"]:
                    return None
            return {name: typed_value(name, row.get(name)) for name in KINDS}
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return None

    def gait_text(self, name: str) -> str | None:
        """The text of a case's gait file (``None``: none, or unreadable)."""
        try:
            return (self.path / "gaits" / f"{name}.json").read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return None

    def store(self, case: Mapping[str, Any], result: Result) -> dict[str, Any]:
        """Write a finished case's gait file (or remove a stale one) and its record; returns
        its row."""
        row = dict(result["row"])
        if row["pedexo_version"] != __version__:
            row.update(
                status="error",
                reason=f"the worker runs pedexo {row['pedexo_version']}, not {__version__}",
                gait_file=None,
            )
        gait = self.path / "gaits" / f"{case['name']}.json"
        digest = None
        if row["status"] == "ok":
            write_text_atomic(result["gait"], gait)
            digest = hashlib.sha256(result["gait"].encode("utf-8")).hexdigest()
        else:
            gait.unlink(missing_ok=True)
        if row["status"] in CACHED:
            record = {"format": "pedexo-library-case", "format_version": 1, "key": case["key"]}
            record.update(inputs=case, row=row, gait_sha256=digest)
            text = json.dumps(jsonable(record), indent=1, allow_nan=False) + "\n"
            write_text_atomic(text, self.path / "cases" / f"{case['name']}.json")
        return row


def is_skeleton(folder: Path) -> bool:
    """True when ``folder`` holds nothing, or only the empty skeleton of a library whose
    first run stopped before its marker was written."""
    for entry in folder.iterdir():
        if entry.name not in (".lock", "gaits", "cases"):
            return False
        if entry.is_dir() and (entry.is_symlink() or any(entry.iterdir())):
            return False
    return True


def typed_value(name: str, value: object) -> object:
    """A value of a case record (JSON: a non-finite float as text) as its column's kind."""
    return parse_value(name, value) if isinstance(value, str) and KINDS[name] == "float" else value


def parse_value(name: str, text: str) -> object:
    if text == "":
        return None
    kind = KINDS[name]
    if kind == "float":
        return float(text)
    if kind == "int":
        return int(float(text))
    if kind == "bool":
        return text == "True"
    return text


def format_value(value: object) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value)
