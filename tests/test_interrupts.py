"""Ctrl-C held back while a library that swallows exceptions loads (pedexo.interrupts)."""

from __future__ import annotations

import os
import signal
import time

import pytest

from pedexo.errors import Terminated, raise_terminated
from pedexo.interrupts import deferred_interrupts


def _library_that_swallows(signum: int) -> None:
    """An import that catches everything around its optional parts (as trimesh does)."""
    try:
        os.kill(os.getpid(), signum)
        time.sleep(0.05)  # the Python-level handler runs here
    except BaseException:  # the behaviour under test
        pass


def test_without_the_guard_the_library_swallows_ctrl_c():
    _library_that_swallows(signal.SIGINT)  # nothing escapes: the interrupt is lost


@pytest.mark.parametrize(
    ("signum", "error"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)]
)
def test_a_signal_during_the_block_is_raised_after_it(signum, error):
    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        done = []
        with pytest.raises(error), deferred_interrupts():
            _library_that_swallows(signum)
            done.append(True)  # the block runs to its end first
        assert done == [True]
        assert signal.getsignal(signal.SIGTERM) is raise_terminated  # handlers restored
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_an_ignored_signal_stays_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferred_interrupts():
            _library_that_swallows(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
