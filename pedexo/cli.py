"""The ``pedexo`` command line. User errors print one line on stderr and exit with status 2."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from .errors import PedexoError

EXIT_USER_ERROR = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, without the usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message} (see --help)\n")


def _positive_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


def _add_child_arguments(parser: argparse.ArgumentParser) -> None:
    child = parser.add_argument_group("child (SI units)")
    child.add_argument(
        "--age", type=_positive_float, help="age [yr], 6-11: Table 1 means (default 8)"
    )
    child.add_argument("--height", type=_positive_float, help="measured standing height [m]")
    child.add_argument("--mass", type=_positive_float, help="measured body mass [kg]")
    child.add_argument(
        "--child-thigh-length",
        type=_positive_float,
        metavar="M",
        help="measured hip-to-knee length [m]",
    )
    child.add_argument(
        "--child-shank-length",
        type=_positive_float,
        metavar="M",
        help="measured knee-to-floor length [m]",
    )
    child.add_argument(
        "--child-hip-width", type=_positive_float, metavar="M", help="measured hip width [m]"
    )
    frame = parser.add_argument_group("exoskeleton frame settings (SI units)")
    frame.add_argument(
        "--hip-width",
        type=_positive_float,
        metavar="M",
        help="hip cradle width [m], 0.207-0.270 (default: fitted to the child)",
    )
    frame.add_argument(
        "--thigh-length",
        type=_positive_float,
        metavar="M",
        help="thigh length, hip to knee axis [m], 0.278-0.418 "
        "(default: the hole nearest the child's thigh)",
    )


def _child_and_fit(args: argparse.Namespace):
    from .child import Child
    from .exoskeleton import fit_exoskeleton

    if args.height is not None or args.mass is not None:
        if args.height is None or args.mass is None:
            raise PedexoError("a measured child needs both --height [m] and --mass [kg]")
        child = Child(
            height=args.height,
            mass=args.mass,
            age=args.age,
            thigh_length=args.child_thigh_length,
            shank_length=args.child_shank_length,
            hip_width=args.child_hip_width,
        )
    else:
        child = Child.from_age(8.0 if args.age is None else args.age)
        overrides = (args.child_thigh_length, args.child_shank_length, args.child_hip_width)
        if any(v is not None for v in overrides):
            child = Child(
                height=child.height,
                mass=child.mass,
                age=child.age,
                thigh_length=args.child_thigh_length,
                shank_length=args.child_shank_length,
                hip_width=args.child_hip_width,
            )
    fit = fit_exoskeleton(child, hip_width=args.hip_width, thigh_length=args.thigh_length)
    return child, fit


def _cmd_urdf(args: argparse.Namespace) -> int:
    from .urdf import build_urdf, write_text_atomic

    child, fit = _child_and_fit(args)
    urdf = build_urdf(child, fit, exo=not args.no_exo)
    if args.output in (None, "-"):
        sys.stdout.write(urdf)
    else:
        write_text_atomic(urdf, args.output)
        print(f"wrote {args.output}: {child.describe()}; {fit.describe()}", file=sys.stderr)
    return 0


def _cmd_params(args: argparse.Namespace) -> int:
    from .report import parameter_tables

    child, fit = _child_and_fit(args)
    print(parameter_tables(child, fit))
    return 0


def _check_writable(path: str | None) -> None:
    """Fail before a long computation when the output cannot be written."""
    import os
    from pathlib import Path

    if path in (None, "-"):
        return
    parent = Path(path).resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise PedexoError(f"cannot write {path}: {parent} is not a writable directory")


def _cmd_optimize(args: argparse.Namespace) -> int:
    from .biped import BipedModel
    from .gait_optimization import optimize_gait
    from .report import gait_results_table

    _check_writable(args.output)
    child, fit = _child_and_fit(args)
    model = BipedModel.from_child(child, fit)
    print(f"optimizing one step of {child.describe()}; {fit.describe()}", file=sys.stderr)
    print(f"{'iter':>4s}  {'objective':>12s}  {'infeasibility':>13s}", file=sys.stderr)

    def progress(iteration: int, objective: float, violation: float) -> None:
        print(f"{iteration:4d}  {objective:12.6g}  {violation:13.3e}", file=sys.stderr, flush=True)

    options = {"nodes": args.nodes, "method": args.method, "max_iter": args.max_iter}
    options = {k: v for k, v in options.items() if v is not None}
    gait = optimize_gait(model, child, args.speed, fit=fit, progress=progress, **options)
    print(gait_results_table(gait))
    if args.output not in (None, "-"):
        gait.save(args.output)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``pedexo`` command (all lengths in m, masses in kg, times in s)."""
    from . import __version__

    parser = _Parser(prog="pedexo", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"pedexo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "urdf",
        help="write the fitted child + exoskeleton URDF",
        description="Write the URDF of a child wearing the fitted exoskeleton.",
    )
    _add_child_arguments(p)
    p.add_argument("--no-exo", action="store_true", help="the child alone, without the exoskeleton")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.set_defaults(run=_cmd_urdf)

    p = sub.add_parser(
        "params",
        help="print the link tables (Tables 2, 4, 6) and frame settings",
        description="Print child, exoskeleton and combined link parameters.",
    )
    _add_child_arguments(p)
    p.set_defaults(run=_cmd_params)

    p = sub.add_parser(
        "optimize",
        help="optimize an HZD gait that tracks healthy child gait",
        description="Direct-collocation HZD gait optimization (CasADi/IPOPT); SI units.",
    )
    _add_child_arguments(p)
    p.add_argument(
        "--speed",
        default="Free",
        help="reference speed group: 'Very Slow', Slow, Free (default), Fast, 'Very Fast'",
    )
    p.add_argument("--nodes", type=int, help="collocation intervals N (default 16)")
    p.add_argument(
        "--method",
        choices=("radau", "hermite-simpson", "trapezoidal"),
        help="collocation scheme (default radau)",
    )
    p.add_argument("--max-iter", type=int, help="IPOPT iteration limit (default 500)")
    p.add_argument("-o", "--output", help="gait file to write (JSON)")
    p.set_defaults(run=_cmd_optimize)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pedexo`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except PedexoError as error:
        print(f"pedexo {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print(f"pedexo {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
