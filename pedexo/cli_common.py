"""What every ``pedexo`` subcommand shares: exit codes, the one-line-error parser, where
results and messages go, number parsing, and the ``--json``/``--options`` flags."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from ._files import jsonable

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_USER_ERROR",
    "Output",
    "Parser",
    "number",
    "with_json",
    "with_options_file",
]

EXIT_FAILED = 1
"""A computation that failed: solver failure, failed walk, no stable cycle."""
EXIT_USER_ERROR = 2
"""A usage error or bad input."""
EXIT_INTERRUPTED = 130
"""Interrupted by SIGINT (Ctrl-C): 128 + 2."""
EXIT_TERMINATED = 143
"""Terminated by SIGTERM: 128 + 15."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, without the usage block, and name the
    subcommand (``pedexo urdf: error: ...``) even for the arguments argparse leaves to the
    top-level parser (unrecognized arguments)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message} (see --help)\n")

    def parse_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> argparse.Namespace:
        known, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(known, "command", None)
            prog = f"{self.prog} {command}" if isinstance(command, str) else self.prog
            message = f"unrecognized arguments: {' '.join(extras)}"
            self.exit(EXIT_USER_ERROR, f"{prog}: error: {message} (see --help)\n")
        return known


class Output:
    """Where the command's words go: results to stdout, messages to stderr unless quiet."""

    def __init__(self, args: argparse.Namespace):
        self.quiet = bool(getattr(args, "quiet", False))
        self.json = bool(getattr(args, "json", False))

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, file=sys.stderr, flush=True)

    def result(self, table: str, data: dict[str, Any]) -> None:
        if self.json:
            print(json.dumps(jsonable(data), indent=1, allow_nan=False))
        else:
            print(table)


def number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


def with_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the results as JSON")


def with_options_file(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--options", metavar="FILE", help="options from a TOML or YAML file (flags win)"
    )
