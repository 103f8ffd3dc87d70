"""Ctrl-C and SIGTERM held back while a library loads or a solver runs, then honoured.

Some libraries catch every exception around their optional imports (trimesh, which meshcat's
Pinocchio viewer loads, wraps them in ``except BaseException``): a Ctrl-C or SIGTERM that
arrives while they load would be swallowed, and the command would carry on as if nothing had
happened. Inside :func:`deferred_interrupts` the two signals are only noted; at the end of the
block the first one noted gets the handler it would have had (``KeyboardInterrupt``, or the
command line's :class:`~pedexo.errors.Terminated`).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["deferred_interrupts"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_interrupts(note: Callable[[int], None] | None = None) -> Iterator[None]:
    """Note SIGINT and SIGTERM inside the block instead of raising; raise after it.

    Only Python-level handlers are replaced: an ignored signal stays ignored (a background
    job's SIGINT), and off the main thread (where handlers cannot be set) nothing changes.
    ``note``: also called with each signal as it arrives (e.g. to ask a solver to stop).
    """
    noted: list[int] = []
    previous: dict[int, Any] = {}

    def hold(signum: int, frame: object) -> None:
        noted.append(signum)
        if note is not None:
            note(signum)

    try:
        for signum in _SIGNALS:
            handler = signal.getsignal(signum)
            if callable(handler):
                signal.signal(signum, hold)  # raises off the main thread: nothing to restore
                previous[signum] = handler
    except ValueError:
        pass
    try:
        yield
    finally:
        for held, handler in previous.items():
            signal.signal(held, handler)
    if noted and noted[0] in previous:
        previous[noted[0]](noted[0], None)
