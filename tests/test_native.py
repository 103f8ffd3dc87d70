"""C builds of CasADi functions (:mod:`pedexo.native`): the compiler and cache settings, the
C build against CasADi's virtual machine (the same operations: identical numbers), a broken
cached file, and the fallbacks (no compiler, a cache folder others may write to)."""

from __future__ import annotations

import os

import casadi as ca
import numpy as np
import pytest

from pedexo import native


def _function(name: str = "f") -> ca.Function:
    """A small SX function with the operations the gait pieces use (products, sums,
    divisions, square roots, trigonometry, powers, min/max)."""
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p", 2)
    y = ca.vertcat(
        ca.sin(x[0]) * ca.cos(x[1]) / (1 + x[2] ** 2),
        ca.sqrt(ca.fabs(x[3]) + p[0]) * ca.exp(-p[1] * x[0]),
        ca.fmax(x[0], x[1]) - ca.fmin(x[2], p[0]) + ca.atan2(x[3], p[1]),
        ca.power(ca.fabs(x[1]) + 0.5, p[0]) + ca.tanh(x[2] * x[3]),
    )
    return ca.Function(name, [x, p], [y, ca.jacobian(y, x)])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("PEDEXO_CACHE", str(folder))
    return folder


def test_settings(tmp_path, monkeypatch):
    monkeypatch.delenv("PEDEXO_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert native.cache_dir() == tmp_path / "xdg" / "pedexo"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert native.cache_dir() == tmp_path / "home" / ".cache" / "pedexo"
    monkeypatch.setenv("PEDEXO_CACHE", str(tmp_path / "mine"))
    assert native.cache_dir() == tmp_path / "mine"
    for value in ("", "no-such-compiler-here"):
        monkeypatch.setenv("PEDEXO_CC", value)
        assert native.compiler() is None
        assert native.library_path("f", "key") is None
        assert native.compile_functions([_function()], "f", "key") is None
        assert native.generate_source([_function()], "f", "key") is None


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_the_c_build_equals_the_virtual_machine(cache, monkeypatch):
    f = _function()
    assert native.load_cached([f], "f", "k1") is None  # nothing compiled yet
    (c,) = native.compile_functions([f], "f", "k1") or [None]
    assert c is not None and cache.stat().st_mode & 0o777 == 0o700
    rng = np.random.default_rng(1)
    for _ in range(50):
        args = [rng.normal(size=4), rng.uniform(0.1, 2.0, 2)]
        for a, b in zip(f.call(args), c.call(args), strict=True):
            np.testing.assert_array_equal(a.full(), b.full())
    path = native.library_path("f", "k1")
    assert path is not None and path.exists() and path.parent == cache
    assert native.load_cached([f], "f", "k1") is not None
    assert native.library_path("f", "k2") != path  # another key, another file
    assert native.library_path("f", "k1", "-O2") != path  # other flags, another file
    monkeypatch.setenv("PEDEXO_CC", "")  # disabled: the cached build is not used either
    assert native.load_cached([f], "f", "k1") is None


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_a_broken_cached_file_is_rebuilt(cache):
    f = _function("g")
    path = native.library_path("g", "k")
    assert path is not None
    path.write_bytes(b"not a shared library")
    assert native.load_cached([f], "g", "k") is None
    (c,) = native.compile_functions([f], "g", "k") or [None]
    assert c is not None
    args = [np.arange(4.0), np.array([0.5, 1.5])]
    np.testing.assert_array_equal(f.call(args)[0].full(), c.call(args)[0].full())
    assert [p.name for p in cache.iterdir()] == [path.name]  # no temporary files left


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="not POSIX")
def test_an_open_cache_folder_is_tightened(cache):
    cache.mkdir(mode=0o777)
    cache.chmod(0o777)
    assert native.private_cache() == cache
    assert cache.stat().st_mode & 0o777 == 0o700


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_a_failing_compiler_leaves_the_virtual_machine(cache, tmp_path, monkeypatch):
    broken = tmp_path / "bin" / "broken-cc"
    broken.parent.mkdir()
    broken.write_text("#!/bin/sh\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("PEDEXO_CC", str(broken))
    assert native.compiler() == str(broken)
    assert native.compile_functions([_function()], "f", "k") is None
    assert not list(cache.glob("*.so"))


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_a_background_build_is_claimed_by_one_process(cache):
    """``exclusive``: a second claim fails while the first build runs, and succeeds after it
    (or once the first claim is older than the timeout: its process died)."""
    f = _function("h")
    first = native.generate_source([f], "h", "k", exclusive=True)
    assert first is not None
    assert native.generate_source([f], "h", "k", exclusive=True) is None  # claimed
    assert native.generate_source([f], "h", "k") is not None  # a synchronous build may run
    assert first.run() and native.load_cached([f], "h", "k") is not None
    again = native.generate_source([f], "h", "k", exclusive=True)  # released
    assert again is not None
    lock = first.target.with_name(first.target.name + ".lock")
    old = lock.stat().st_mtime - native.TIMEOUT - 1
    os.utime(lock, (old, old))  # a claim left by a process that died
    taken = native.generate_source([f], "h", "k", exclusive=True)
    assert taken is not None and taken.run() and again.run()
    assert not list(cache.glob("*.lock")) and len(list(cache.glob("h-*.so"))) == 1


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_the_cache_keeps_the_libraries_used_last(cache, monkeypatch):
    """Each build prunes the cache to the KEEP libraries used last; loading one marks it used."""
    monkeypatch.setattr(native, "KEEP", 3)
    cache.mkdir(mode=0o700)
    old = [cache / f"old-{i}.so" for i in range(4)]
    for age, path in enumerate(old):
        path.write_bytes(b"x")
        os.utime(path, (1e9 + age, 1e9 + age))  # old-0 is the oldest
    lock = cache / "old-0.so.lock"
    lock.write_bytes(b"")
    f = _function("h")
    built = native.compile_functions([f], "h", "k")  # keeps itself and old-3, old-2
    assert built is not None
    assert sorted(p.name for p in cache.glob("*.so")) == sorted(
        [native.library_path("h", "k").name, "old-2.so", "old-3.so"]
    )
    assert lock.exists()  # only libraries are pruned
    os.utime(cache / "old-3.so", (1e9, 1e9))
    native.load_cached([f], "h", "k")  # a load refreshes its library's time
    assert native.library_path("h", "k").stat().st_mtime > 1e9 + 10
    assert set(native.prune(cache, keep=1)) == {cache / "old-2.so", cache / "old-3.so"}
    assert [p.name for p in cache.glob("*.so")] == [native.library_path("h", "k").name]
