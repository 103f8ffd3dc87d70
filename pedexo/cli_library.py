"""The ``pedexo library`` subcommand: the gaits of a population of children
(:func:`pedexo.library`)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .cli_common import EXIT_FAILED, Output, number, with_json, with_options_file
from .cli_options import (
    add_dataclass_flags,
    add_mode_argument,
    mode_options,
    options_from,
    read_options_file,
)
from .errors import InvalidInputError
from .gait import SPEEDS, GaitOptions
from .library import library
from .library_index import LIBRARY_MAX_ITER, check_children

__all__ = ["add_library_command"]


def _option_sets(args: argparse.Namespace) -> tuple[dict[str, Any], ...]:
    """The option sets: each table of ``--option-sets`` over ``--mode``, the common GaitOptions
    flags and ``--options`` (a set's own values win), or one set, named after the mode, of the
    mode and the common options."""
    base = options_from(
        args, GaitOptions, read_options_file(args.options, "gait") if args.options else {}
    )
    if args.option_sets:
        data = read_options_file(args.option_sets, "option_sets").get("option_sets")
        if not isinstance(data, list) or not all(isinstance(s, dict) for s in data):
            raise InvalidInputError(
                "--option-sets", args.option_sets, "a file with a list 'option_sets' of tables"
            )
        return tuple({"mode": args.mode, **base, **s} for s in data)
    return ({"name": args.mode, "mode": args.mode, **base},)


def _cmd_library(args: argparse.Namespace) -> int:
    out = Output(args)
    if args.children is not None:  # a bad child is bad input: refused before any file
        check_children(args.children, snap_to_hole=args.snap_to_hole)
    result = library(
        args.out,
        ages=tuple(args.ages or ()),
        children=args.children,
        speeds=SPEEDS if args.speeds in (None, ["all"]) else tuple(args.speeds),
        option_sets=_option_sets(args),
        snap_to_hole=args.snap_to_hole,
        stability=args.stability,
        mujoco=args.mujoco,
        workers=args.workers,
        scheduler=args.scheduler,
        retry_failed=args.retry_failed,
        figure=not args.no_figure,
        quiet=out.quiet,
    )
    out.result(result.table(), result.summary())
    bad = len(result.rows) - result.counts.get("ok", 0)
    if bad:
        counts = ", ".join(f"{n} {s}" for s, n in result.counts.items() if s != "ok")
        print(
            f"pedexo library: {bad} of {len(result.rows)} cases not ok ({counts}; "
            f"see {result.folder / 'index.csv'})",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return 0


def add_library_command(sub: Any, common: list[Any]) -> None:
    """Add ``pedexo library`` to the subparsers ``sub`` (``common``: the shared parents)."""
    p = sub.add_parser(
        "library",
        parents=common,
        help="optimize the gaits of a population of children (a gait library)",
        description="Gaits for children x speed groups x option sets into a folder: gaits/, "
        "index.csv, library.png; resumable (cases already done are reused). Each case gets at "
        f"most {LIBRARY_MAX_ITER} IPOPT iterations unless --max-iter or its option set says "
        "otherwise.",
    )
    p.add_argument("out", help="library folder: new, empty, or a library to resume or extend")
    p.add_argument(
        "--ages", type=number, nargs="+", metavar="YR", help="census children (default 6-11)"
    )
    p.add_argument(
        "--children",
        metavar="CSV",
        help="measured children: columns height, mass [, id, age, thigh_length, shank_length, "
        "hip_width, hip_width_setting, thigh_length_setting] (SI units)",
    )
    p.add_argument(
        "--speeds", nargs="+", metavar="GROUP", help="speed groups, or all (the default: all five)"
    )
    p.add_argument(
        "--option-sets",
        metavar="FILE",
        help="TOML/YAML file with a list 'option_sets' of tables: name, mode (device, point or "
        "paper), foot (point or rocker; default the mode's) and GaitOptions fields",
    )
    add_mode_argument(
        p,
        "the mode of the option sets that name none (device, the default: rocker feet and "
        "GaitOptions.device(); point: point feet, point mode's GaitOptions(); paper: point feet, "
        "GaitOptions.paper())",
    )
    p.add_argument("--stability", action="store_true", help="Poincaré analysis of each gait too")
    p.add_argument(
        "--mujoco",
        type=float,
        metavar="SECONDS",
        help="walk each gait in MuJoCo for SECONDS too (the mujoco_ columns of index.csv)",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local processes (default all CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask scheduler instead")
    p.add_argument("--retry-failed", action="store_true", help="run failed cases again")
    p.add_argument("--no-figure", action="store_true", help="do not write library.png")
    p.add_argument(
        "--no-snap-to-hole",
        dest="snap_to_hole",
        action="store_false",
        help="fitted thigh length = the child's (the paper's Tables 4, 6), not the nearest hole",
    )
    add_dataclass_flags(
        p,
        GaitOptions,
        "gait options of every set (GaitOptions; a flag given overrides the mode's value)",
        skip=("verbose",),
        modes=mode_options(),
        shown={"max_iter": LIBRARY_MAX_ITER},
    )
    with_options_file(p)
    with_json(p)
    p.set_defaults(run=_cmd_library)
