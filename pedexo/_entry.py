"""The ``pedexo`` console script's entry point, light to import.

Ctrl-C or SIGTERM at any moment, even while the heavy libraries load, ends with one line on
stderr and exit status 130 or 143 (:mod:`pedexo.cli` handles them once it is loaded).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence

from .errors import Terminated, raise_terminated
from .interrupts import deferred_interrupts

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Load the command line and run it; returns the exit status."""
    try:
        signal.signal(signal.SIGTERM, raise_terminated)
        with deferred_interrupts():  # a library may swallow an exception raised as it loads
            from .cli import main as run  # the heavy imports happen here
    except KeyboardInterrupt:
        print("pedexo: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("pedexo: terminated", file=sys.stderr)
        return 143
    return run(argv)
