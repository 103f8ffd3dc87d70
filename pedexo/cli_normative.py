"""The ``pedexo normative`` subcommand and the ``--normative-out``/``--normative-plot`` flags of
``pedexo optimize``: a gait's joint moments, powers and ground force against the normative
ones of Schwartz et al. 2008, scaled to the child's mass (:func:`pedexo.gait.compare_to_normative`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ._files import check_output_path
from .cli_common import Output, number, with_json
from .cli_options import number as finite_or_text
from .cli_options import optional_number
from .errors import InvalidInputError
from .gait import (
    Assistance,
    Gait,
    NormativeComparison,
    NormativeOptions,
    assistance_if_known,
    compare_to_normative,
)
from .gait.budget import check_share_inputs

__all__ = [
    "add_assistance_arguments",
    "add_normative_command",
    "add_normative_outputs",
    "assistance_of",
    "check_assistance_arguments",
    "check_normative_outputs",
    "write_normative",
]

_TABLE_SUFFIXES = (".csv", ".json")


def _check_table_path(path: str, flag: str) -> None:
    if Path(path).suffix.lower() not in _TABLE_SUFFIXES:
        raise InvalidInputError(flag, path, "a file name ending in .csv (the table) or .json")
    check_output_path(path, flag)


def _check_plot_path(path: str, flag: str) -> None:
    if Path(path).suffix.lower() != ".png":
        raise InvalidInputError(flag, path, "a file name ending in .png")
    check_output_path(path, flag)


def check_normative_outputs(args: argparse.Namespace) -> None:
    """Refuse bad ``--normative-out``/``--normative-plot`` targets before any work."""
    if args.normative_out is not None:
        _check_table_path(args.normative_out, "--normative-out")
    if args.normative_plot is not None:
        _check_plot_path(args.normative_plot, "--normative-plot")


def write_normative(gait: Gait, args: argparse.Namespace, out: Output) -> None:
    """Write the comparison of a just-optimized gait where ``pedexo optimize`` was told to."""
    if args.normative_out is None and args.normative_plot is None:
        return
    comparison = compare_to_normative(gait)
    _write(comparison, args.normative_out, args.normative_plot, out)


def _write(
    comparison: NormativeComparison, table: str | None, plot: str | None, out: Output
) -> None:
    if table is not None:
        out.say(f"wrote {comparison.save(table)}")
    if plot is not None:
        out.say(f"wrote {comparison.plot(plot)}")


def add_normative_outputs(parser: argparse.ArgumentParser) -> None:
    """The ``pedexo optimize`` flags that write the new gait's normative comparison."""
    group = parser.add_argument_group("normative comparison of the optimized gait")
    group.add_argument(
        "--normative-out",
        metavar="FILE",
        help="write its table against Schwartz 2008 (.csv; .json with the curves)",
    )
    group.add_argument("--normative-plot", metavar="PNG", help="write its figure (.png)")


def add_assistance_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of the exoskeleton's and the child's shares (:func:`pedexo.gait.assistance`)."""
    group = parser.add_argument_group("the exoskeleton's and the child's shares of the torques")
    group.add_argument(
        "--assist-fraction",
        type=finite_or_text,
        default=1.0,
        metavar="F",
        help="the share of each joint torque the exoskeleton supplies, within its motors, 0-1 "
        "(default 1: all it can); the child supplies the rest",
    )
    group.add_argument(
        "--child-capacity",
        type=optional_number,
        default=None,
        metavar="C|none",
        help="the fraction of the child's normative peak moment the child can supply at each "
        "joint, 0-10 (set by the clinician); the report names the shortfall beyond it (default "
        "none)",
    )


def assistance_of(gait: Gait, args: argparse.Namespace) -> Assistance | None:
    """The shares of ``gait``'s torques under the flags of :func:`add_assistance_arguments`
    (None when the gait records no child's mass)."""
    return assistance_if_known(
        gait, fraction=args.assist_fraction, child_capacity=args.child_capacity
    )


def check_assistance_arguments(args: argparse.Namespace) -> None:
    """Refuse a bad ``--assist-fraction`` or ``--child-capacity`` before any work."""
    flags = ("--assist-fraction", "--child-capacity")
    check_share_inputs(args.assist_fraction, args.child_capacity, flags)


def _cmd_normative(args: argparse.Namespace) -> int:
    out = Output(args)
    if args.output is not None:
        _check_table_path(args.output, "-o")
    if args.plot is not None:
        _check_plot_path(args.plot, "--plot")
    options = NormativeOptions(
        speed=args.speed, mass=args.mass, cycle_start=args.cycle_start
    ).validated()  # bad options fail before the gait is read
    comparison = compare_to_normative(Gait.load(args.gait), options)
    out.result(comparison.table(), comparison.to_dict())
    _write(comparison, args.output, args.plot, out)
    return 0


def add_normative_command(sub: Any, common: list[Any]) -> None:
    """Add ``pedexo normative`` to the subparsers ``sub`` (``common``: the shared parents)."""
    p = sub.add_parser(
        "normative",
        parents=common,
        help="a gait's joint moments, powers and ground force against Schwartz 2008",
        description="Compare the hip and knee moments and powers and the ground force of a "
        "gait with the normative mean +- SD of Schwartz et al. 2008, scaled to the child's "
        "mass: peak ratio and RMS difference per joint (N m/kg, W/kg, body weights).",
    )
    p.add_argument("gait", help="gait file from 'pedexo optimize' (JSON)")
    p.add_argument("--speed", help="normative speed group (default: the gait's own)")
    p.add_argument(
        "--mass",
        type=number,
        metavar="KG",
        help="scale to this body mass [kg] (default: the child's)",
    )
    p.add_argument(
        "--cycle-start",
        type=number,
        default=0.0,
        metavar="C",
        help="gait-cycle fraction of the stance leg at the step's start, 0-0.25 (default 0: "
        "stance = first half of the cycle; 0.05 aligns with the angle reference at Free speed)",
    )
    p.add_argument("-o", "--output", metavar="FILE", help="write the table (.csv) or all (.json)")
    p.add_argument("--plot", metavar="PNG", help="write the figure (.png)")
    with_json(p)
    p.set_defaults(run=_cmd_normative)
