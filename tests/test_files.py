"""Result files: atomic writes, permissions, refused targets, staged result folders, signals."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pedexo._files import MANIFEST, StagedFolder, check_output_path, write_text_atomic
from pedexo.errors import PedexoError


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_new_files_are_private_and_respect_the_umask(tmp_path):
    previous = os.umask(0o022)
    try:
        write_text_atomic("a", tmp_path / "a.txt")
        os.umask(0o077)
        write_text_atomic("b", tmp_path / "b.txt")
    finally:
        os.umask(previous)
    assert _mode(tmp_path / "a.txt") == 0o600 and _mode(tmp_path / "b.txt") == 0o600
    (tmp_path / "shared.txt").write_text("old")
    os.chmod(tmp_path / "shared.txt", 0o644)
    write_text_atomic("new", tmp_path / "shared.txt")  # an existing file keeps its mode
    assert _mode(tmp_path / "shared.txt") == 0o644
    assert (tmp_path / "shared.txt").read_text() == "new"


def test_refused_targets_are_left_alone(tmp_path):
    target = tmp_path / "real.txt"
    target.write_text("keep")
    os.symlink(target, tmp_path / "link.txt")
    os.mkfifo(tmp_path / "fifo")
    for bad in ("link.txt", "fifo", "."):
        with pytest.raises(PedexoError):
            write_text_atomic("x", tmp_path / bad)
    assert target.read_text() == "keep" and (tmp_path / "link.txt").is_symlink()
    assert stat.S_ISFIFO((tmp_path / "fifo").lstat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "link.txt", "real.txt"]
    with pytest.raises(PedexoError):
        check_output_path("/dev/null")


def test_a_failed_write_leaves_no_file(tmp_path):
    def explode(stream):
        stream.write("half")
        raise KeyboardInterrupt

    from pedexo._files import write_atomic

    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "x.txt", explode)
    assert list(tmp_path.iterdir()) == []


def test_staged_folder_is_all_or_nothing(tmp_path):
    out = tmp_path / "results"
    with StagedFolder(out) as stage:
        write_text_atomic("one", stage.path / "a.txt")
        stage.commit({"run": 1}, "test")
    assert (out / "a.txt").read_text() == "one" and (out / MANIFEST).is_file()
    with pytest.raises(RuntimeError), StagedFolder(out) as stage:  # an interrupted second run
        write_text_atomic("two", stage.path / "a.txt")
        raise RuntimeError("interrupted")
    assert (out / "a.txt").read_text() == "one"  # the old complete set is untouched
    with StagedFolder(out) as stage:  # a complete second run replaces the first
        write_text_atomic("three", stage.path / "b.txt")
        stage.commit({"run": 3}, "test")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt", MANIFEST]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no staging left
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(PedexoError, match="other files"):
        StagedFolder(tmp_path / "mine")


def test_staged_folder_relative_to_the_working_directory(tmp_path, monkeypatch):
    """``pedexo reproduce`` writes into ``results/`` of the working directory: files named by
    relative or absolute paths both land there (the playback page's writer returns absolute)."""
    monkeypatch.chdir(tmp_path)
    with StagedFolder("results") as stage:
        relative = write_text_atomic("r", stage.path / "r.txt")
        absolute = write_text_atomic("a", (stage.path / "a.txt").absolute())
        finals = [stage.final(relative), stage.final(absolute)]
        stage.commit({}, "test")
    assert [p.read_text() for p in finals] == ["r", "a"]
    assert finals[1].resolve() == (tmp_path / "results" / "a.txt").resolve()


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_signals_during_the_optimization_exit_cleanly(tmp_path, sig, code, word):
    """Ctrl-C or SIGTERM while IPOPT runs: one line, exit 130/143, no file, no temporary."""
    process = subprocess.Popen(
        [sys.executable, "-m", "pedexo", "optimize", "--nodes", "40", "-o", "gait.json"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
        # a shell's background job inherits SIGINT ignored (POSIX), and pedexo rightly keeps
        # an ignored SIGINT ignored: give the child the disposition of an interactive run
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    seen = ""
    while "   1  " not in seen and time.monotonic() < deadline:  # IPOPT's first iteration
        seen += process.stderr.readline()
    process.send_signal(sig)
    rest = process.communicate(timeout=60)[1]
    assert process.returncode == code, seen + rest
    lines = [line for line in rest.splitlines() if line.startswith("pedexo")]
    assert lines == [f"pedexo optimize: {word}"], rest
    assert list(tmp_path.iterdir()) == []
