"""The ``pedexo`` command line.

Exit status: 0 success; 1 a computation that failed (solver failure, failed walk, no stable
cycle); 2 usage error or bad input; 130 interrupted (SIGINT, Ctrl-C); 143 terminated (SIGTERM).
Every nonzero status comes with one line on stderr and no partial output file. Results go to
stdout (a table, or JSON with ``--json``); progress and messages go to stderr (``-q``: none).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

from ._files import (
    check_output_folder,
    check_output_path,
    files_as_a_set,
    jsonable,
    write_text_atomic,
)
from ._lazy import viz
from ._version import __version__
from .cli_common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USER_ERROR,
    Output,
    Parser,
    with_json,
    with_options_file,
)
from .cli_library import add_library_command
from .cli_normative import (
    add_assistance_arguments,
    add_normative_command,
    add_normative_outputs,
    assistance_of,
    check_assistance_arguments,
    check_normative_outputs,
    write_normative,
)
from .cli_options import (
    add_dataclass_flags,
    add_mode_argument,
    mode_options,
    number,
    options_from,
    read_options_file,
)
from .comparison import simulation_table
from .dynamics import BipedModel
from .errors import InvalidInputError, PedexoError, SolverError, Terminated, raise_terminated
from .export import FORMATS, OPENSIM_MODELS, export, export_format
from .fitting import Child, FrameFit, build_urdf, combined_links, fit_exoskeleton
from .gait import MODE_FEET, Gait, GaitOptions, optimize_gait, reference_gait
from .report import gait_results_table, parameter_tables, stability_table
from .reproduce import reproduce
from .simulation import (
    IOFL,
    FeedforwardPD,
    PhasePD,
    SimOptions,
    Simulation,
    poincare_analysis,
    simulate,
)

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_USER_ERROR",
    "build_parser",
    "main",
]

CONTROLLERS: dict[str, Callable[[Gait], Any]] = {
    "ff-pd": FeedforwardPD,
    "pd": PhasePD,
    "iofl": IOFL,
}
"""The controllers ``--controller`` names, each built from the gait."""

_STABILITY_SKIP = ("duration", "control_rate", "push", "sample_time", "max_steps")


# -- the child and the frame ---------------------------------------------------------------
def _add_child_arguments(parser: argparse.ArgumentParser) -> None:
    child = parser.add_argument_group("child (SI units)")
    child.add_argument("--age", type=number, help="age [yr], 6-11: Table 1 means (default 8)")
    child.add_argument("--height", type=number, help="measured standing height [m]")
    child.add_argument("--mass", type=number, help="measured body mass [kg]")
    for name, what in (
        ("thigh-length", "hip-to-knee length"),
        ("shank-length", "knee-to-floor length"),
        ("hip-width", "hip width"),
    ):
        child.add_argument(f"--child-{name}", type=number, metavar="M", help=f"measured {what} [m]")
    frame = parser.add_argument_group("exoskeleton frame settings (SI units)")
    frame.add_argument(
        "--hip-width",
        type=number,
        metavar="M",
        help="hip cradle width [m], 0.207-0.270 (default: fitted to the child)",
    )
    frame.add_argument(
        "--thigh-length",
        type=number,
        metavar="M",
        help="thigh length, hip to knee axis [m], 0.278-0.418 "
        "(default: the hole nearest the child's thigh)",
    )


def _child_and_fit(args: argparse.Namespace) -> tuple[Child, FrameFit]:
    measured = {
        "thigh_length": args.child_thigh_length,
        "shank_length": args.child_shank_length,
        "hip_width": args.child_hip_width,
    }
    if args.height is not None or args.mass is not None:
        if args.height is None or args.mass is None:
            raise PedexoError("a measured child needs both --height [m] and --mass [kg]")
        child = Child(height=args.height, mass=args.mass, age=args.age, **measured)
    else:
        child = Child.from_age(8.0 if args.age is None else args.age)
        if any(v is not None for v in measured.values()):
            child = Child(height=child.height, mass=child.mass, age=child.age, **measured)
    fit = fit_exoskeleton(child, hip_width=args.hip_width, thigh_length=args.thigh_length)
    return child, fit


def _output_path(path: str | None, *, text: bool, suffix: str) -> str | None:
    """The ``-o`` target checked before any work: ``None`` (none), ``"-"`` (stdout, text
    outputs only) or a writable regular file or new path whose name ends in ``suffix`` (the
    format written: a gait is JSON, a simulation NPZ)."""
    if path is None:
        return None
    if path == "-":
        if not text:
            raise InvalidInputError("-o", "-", "a file name (this output is binary)")
        return path
    check_output_path(path, "-o")
    _check_suffix(path, suffix, "-o")
    return path


def _check_suffix(path: str, suffix: str, what: str) -> None:
    """Refuse a file name whose suffix contradicts the format written (``g.npz`` for JSON)."""
    if Path(path).suffix.lower() != suffix:
        raise InvalidInputError(what, path, f"a file name ending in {suffix} (the format written)")


def _add_foot_arguments(p: argparse.ArgumentParser, with_mode: bool = False) -> None:
    p.add_argument(
        "--foot",
        choices=("point", "rocker"),
        default=None if with_mode else "point",
        help=(
            "point: the paper's point feet; rocker: circular-arc feet that roll (default: the "
            "mode's foot, rocker in device mode)"
            if with_mode
            else "point: the paper's point feet (default); rocker: circular-arc feet that roll"
        ),
    )
    p.add_argument(
        "--rocker-radius",
        type=float,
        metavar="R",
        help="rocker foot radius [m] (default 0.18 x height; only with --foot rocker)",
    )
    p.add_argument(
        "--rocker-offset",
        type=float,
        metavar="D",
        help="the rocker arc's centre in front of the shank axis [m] (default 0.1 foot "
        "lengths; only with --foot rocker)",
    )


# -- the commands ------------------------------------------------------------------------------
def _cmd_urdf(args: argparse.Namespace) -> int:
    out = Output(args)
    target = _output_path(args.output, text=True, suffix=".urdf")
    if out.json and target in (None, "-"):
        raise PedexoError("--json needs -o FILE (without it the URDF goes to standard output)")
    child, fit = _child_and_fit(args)
    urdf = build_urdf(
        child,
        fit,
        exo=not args.no_exo,
        base=args.base,
        transmissions=args.transmissions,
        ros2_control=args.ros2_control,
        foot=args.foot,
        rocker_radius=args.rocker_radius,
        rocker_offset=args.rocker_offset,
    )
    if target in (None, "-"):
        sys.stdout.write(urdf)
    else:
        write_text_atomic(urdf, target)
        out.say(f"wrote {target}: {child.describe()}; {fit.describe()}")
        if out.json:
            _print_written(target, "urdf", child=child.to_dict(), fit=vars(fit))
    return 0


def _print_written(path: str | os.PathLike[str], format: str, **details: Any) -> None:
    """``--json`` of a command that writes a file: the file, its format and size, and
    ``details``, as one JSON object on stdout."""
    data = {"path": str(path), "format": format, "bytes": Path(path).stat().st_size, **details}
    print(json.dumps(jsonable(data), indent=1, allow_nan=False), flush=True)


def _cmd_params(args: argparse.Namespace) -> int:
    out = Output(args)
    child, fit = _child_and_fit(args)
    links = {k: vars(v) for k, v in combined_links(child, fit).items()}
    data = {"child": child.to_dict(), "fit": vars(fit), "combined_links": links}
    out.result(parameter_tables(child, fit), data)
    return 0


def _cmd_optimize(args: argparse.Namespace) -> int:
    out = Output(args)
    target = _output_path(args.output, text=True, suffix=".json")
    check_normative_outputs(args)
    check_assistance_arguments(args)
    file_values = read_options_file(args.options, "gait") if args.options else {}
    options = options_from(args, GaitOptions, file_values)
    if args.verbose:
        options["verbose"] = True
    # bad options fail before the work
    chosen = GaitOptions.for_mode(args.mode, **options)
    reference_gait(args.speed)  # an unknown speed group too
    child, fit = _child_and_fit(args)
    foot = args.foot or MODE_FEET[args.mode]
    model = BipedModel.from_child(
        child, fit, foot=foot, rocker_radius=args.rocker_radius, rocker_offset=args.rocker_offset
    )
    out.say(f"optimizing one step of {child.describe()}; {fit.describe()}")
    out.say(f"{'iter':>4s}  {'objective':>12s}  {'infeasibility':>13s}")

    def progress(iteration: int, objective: float, violation: float) -> None:
        out.say(f"{iteration:4d}  {objective:12.6g}  {violation:13.3e}")

    gait = optimize_gait(model, child, args.speed, fit=fit, progress=progress, options=chosen)
    share = assistance_of(gait, args)
    if target == "-":
        sys.stdout.write(json.dumps(jsonable(gait.to_dict()), indent=1, allow_nan=False) + "\n")
        out.say(gait_results_table(gait, share))
        write_normative(gait, args, out)
        return 0
    summary = gait.summary() | ({"assistance": share.to_dict()} if share is not None else {})
    out.result(gait_results_table(gait, share), summary)
    if target is not None:
        gait.save(target)
        out.say(f"wrote {target}")
    write_normative(gait, args, out)
    return 0


def _load_result(path: str) -> Gait | Simulation:
    """A Gait (.json) or a Simulation (.npz) file."""
    if Path(path).suffix.lower() == ".npz":
        return Simulation.load(path)
    return Gait.load(path)


def _sim_options(args: argparse.Namespace, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    file_values = read_options_file(args.options, "simulation") if args.options else {}
    options = options_from(args, SimOptions, file_values)
    for name in skip:
        options.pop(name, None)
    return options


def _cmd_simulate(args: argparse.Namespace) -> int:
    out = Output(args)
    target = _output_path(args.output, text=False, suffix=".npz")
    if args.plots is not None:
        check_output_folder(args.plots, "--plots")
    options = _sim_options(args)
    SimOptions().replace(**options).validated()  # bad options fail before the work
    gait = Gait.load(args.gait)
    sim = simulate(gait.model, gait, CONTROLLERS[args.controller](gait), **options)
    out.result(simulation_table(sim), sim.metrics())
    if target is not None:
        sim.save(target)
        out.say(f"wrote {target}")
    if args.plots is not None:
        with files_as_a_set(args.plots) as staging:  # all the figures or none
            names = [p.name for p in viz().save_all_plots(sim, gait, staging).values()]
        for name in names:
            out.say(f"wrote {Path(args.plots) / name}")
    if not sim.completed:
        print(
            f"pedexo simulate: walk failed at {sim.failure_time:.3f} s: {sim.failure_detail}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return 0


def _cmd_stability(args: argparse.Namespace) -> int:
    out = Output(args)
    options = _sim_options(args, _STABILITY_SKIP)
    gait = Gait.load(args.gait)
    result = poincare_analysis(
        gait.model, gait, CONTROLLERS[args.controller](gait), progress=out.say, **options
    )
    out.result(stability_table(result), result.to_dict())
    if not result.stable:
        print(
            f"pedexo stability: no stable cycle: spectral radius {result.spectral_radius:.4f} >= 1",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return 0


def _cmd_play(args: argparse.Namespace) -> int:
    out = Output(args)
    if args.html is not None:
        check_output_path(args.html, "--html")
    result = _load_result(args.result)
    options = {"ghost": args.ghost, "footprints": not args.no_footprints}
    if args.html is not None:
        path = viz().export_html(result, args.html, **options)
        out.say(f"wrote {path}")
        if out.json:
            _print_written(path, "html", source=args.result)
        return 0
    with viz().play(result, **options) as viewer:
        if out.json:
            print(json.dumps({"url": viewer.url, "source": args.result}), flush=True)
        out.say(f"open {viewer.url} in a browser; press Ctrl+C to stop the server")
        while True:  # until Ctrl-C (exit 130) or SIGTERM (143); the server stops on the way out
            time.sleep(1.0)


def _cmd_export(args: argparse.Namespace) -> int:
    out = Output(args)
    check_output_path(args.output, "-o")
    export_format(args.output, args.format)  # an unknown or contradicting suffix: before the work
    result = _load_result(args.result)
    path = export(
        result, args.output, args.format, steps=args.steps, opensim_model=args.opensim_model
    )
    out.say(f"wrote {path}")
    if out.json:
        kind = export_format(args.output, args.format)
        extra = {"opensim_model": args.opensim_model} if kind == "mot" else {}
        _print_written(path, kind, source=args.result, steps=args.steps, **extra)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    out = Output(args)
    result = reproduce(args.age, args.out, progress=out.say, point_feet=args.point_feet)
    out.result(result.table, result.summary)
    out.say(f"results in {result.out}/ ({sum(result.timings.values()):.1f} s)")
    return 0


# -- the parser ------------------------------------------------------------------------------
def _common() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", help="no progress or messages")
    common.add_argument("-v", "--verbose", action="store_true", help="more detail (solver logs)")
    return common


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``pedexo`` command (all lengths in m, masses in kg, times in s)."""
    parser = Parser(prog="pedexo", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"pedexo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    # typeshed wants parents of the subparsers' parser_class; any ArgumentParser works
    common = cast("list[Parser]", [_common()])

    p = sub.add_parser(
        "urdf",
        parents=common,
        help="write the fitted child + exoskeleton URDF",
        description="Write the URDF of a child wearing the fitted exoskeleton.",
    )
    _add_child_arguments(p)
    p.add_argument("--no-exo", action="store_true", help="the child alone, without the exoskeleton")
    p.add_argument(
        "--base",
        choices=("floating", "fixed"),
        default="floating",
        help="floating: base_link is the root (default); fixed: a world link holds it",
    )
    p.add_argument(
        "--transmissions", action="store_true", help="a <transmission> per actuated joint"
    )
    p.add_argument(
        "--ros2-control", action="store_true", help="a <ros2_control> system for the 4 joints"
    )
    _add_foot_arguments(p)
    p.add_argument("-o", "--output", help="output file (default or '-': standard output)")
    p.add_argument(
        "--json", action="store_true", help="print what was written as JSON (needs -o FILE)"
    )
    p.set_defaults(run=_cmd_urdf)

    p = sub.add_parser(
        "params",
        parents=common,
        help="print the link tables (Tables 2, 4, 6) and frame settings",
        description="Print child, exoskeleton and combined link parameters.",
    )
    _add_child_arguments(p)
    with_json(p)
    p.set_defaults(run=_cmd_params)

    p = sub.add_parser(
        "optimize",
        parents=common,
        help="optimize an HZD gait that tracks healthy child gait",
        description="Direct-collocation HZD gait optimization (CasADi/IPOPT); SI units.",
    )
    _add_child_arguments(p)
    p.add_argument(
        "--speed",
        default="Free",
        help="reference speed group: 'Very Slow', Slow, Free (default), Fast, 'Very Fast'",
    )
    add_mode_argument(p)
    _add_foot_arguments(p, with_mode=True)
    add_dataclass_flags(
        p,
        GaitOptions,
        "gait options (GaitOptions; a flag given overrides the mode's value)",
        skip=("verbose",),
        modes=mode_options(),
    )
    with_options_file(p)
    with_json(p)
    p.add_argument("-o", "--output", help="gait file to write (JSON; '-': standard output)")
    add_normative_outputs(p)
    add_assistance_arguments(p)
    p.set_defaults(run=_cmd_optimize)

    p = sub.add_parser(
        "simulate",
        parents=common,
        help="closed-loop hybrid simulation of an optimized gait",
        description="Simulate the exoskeleton walking an optimized gait (5 s by default).",
    )
    p.add_argument("gait", help="gait file from 'pedexo optimize' (JSON)")
    p.add_argument(
        "--controller",
        choices=sorted(CONTROLLERS),
        default="ff-pd",
        help="ff-pd (default): the optimized torques fed forward by phase + the PD law; pd: "
        "the paper's phase-based PD law (18) alone; iofl: input-output linearization",
    )
    add_dataclass_flags(p, SimOptions, "simulation options (SimOptions)")
    p.add_argument(
        "--no-contact-check",
        dest="check_stance_force",
        action="store_false",
        default=argparse.SUPPRESS,
        help="the same as --no-check-stance-force (the paper's simulation, which does not look)",
    )
    with_options_file(p)
    with_json(p)
    p.add_argument("-o", "--output", help="simulation file to write (NPZ)")
    p.add_argument("--plots", metavar="DIR", help="write the PNG figures into DIR")
    p.set_defaults(run=_cmd_simulate)

    p = sub.add_parser(
        "stability",
        parents=common,
        help="Poincaré fixed point and eigenvalues of the closed loop",
        description="Poincaré return map on the impact surface: fixed point, eigenvalues.",
    )
    p.add_argument("gait", help="gait file from 'pedexo optimize' (JSON)")
    p.add_argument(
        "--controller",
        choices=sorted(CONTROLLERS),
        default="ff-pd",
        help="as for simulate (default ff-pd)",
    )
    add_dataclass_flags(p, SimOptions, "simulation options (SimOptions)", skip=_STABILITY_SKIP)
    with_options_file(p)
    with_json(p)
    p.set_defaults(run=_cmd_stability)

    p = sub.add_parser(
        "play",
        parents=common,
        help="watch a gait or simulation in the browser (meshcat)",
        description="Play a gait (.json) or simulation (.npz): live on 127.0.0.1, or --html.",
    )
    p.add_argument("result", help="gait (.json) or simulation (.npz) file")
    p.add_argument("--html", metavar="FILE", help="write a self-contained page instead")
    p.add_argument("--ghost", action="store_true", help="overlay the normative reference gait")
    p.add_argument("--no-footprints", action="store_true", help="do not mark the footprints")
    p.add_argument(
        "--json", action="store_true", help="print the page written (or the live URL) as JSON"
    )
    p.set_defaults(run=_cmd_play)

    p = sub.add_parser(
        "export",
        parents=common,
        help="export a gait or simulation for OpenSim (.mot), pandas (.csv) or MATLAB (.mat)",
        description="Write the walk of a gait (.json) or simulation (.npz) file: OpenSim "
        "coordinates in degrees (.mot), or SI columns (.csv, .mat), physical legs.",
    )
    p.add_argument("result", help="gait (.json) or simulation (.npz) file")
    p.add_argument("-o", "--output", required=True, help="file to write (.mot, .csv or .mat)")
    p.add_argument("--format", choices=FORMATS, help="default: from the output's suffix")
    p.add_argument(
        "--steps", type=int, help="steps of a gait to write, alternating legs (default 4)"
    )
    p.add_argument(
        "--opensim-model",
        choices=OPENSIM_MODELS,
        default="gait2392",
        help="sign convention of knee_angle in the .mot (default gait2392: flexion negative)",
    )
    p.add_argument("--json", action="store_true", help="print the file written as JSON")
    p.set_defaults(run=_cmd_export)

    add_library_command(sub, common)
    add_normative_command(sub, common)

    p = sub.add_parser(
        "reproduce",
        parents=common,
        help="the whole pipeline on built-in defaults, beside the paper's numbers",
        description="URDF, optimization, 5 s simulation, stability, plots, playback page.",
    )
    p.add_argument("--age", type=number, default=8.0, help="[yr], 6-11 (default 8)")
    p.add_argument("--out", default="results", help="output directory (default results/)")
    p.add_argument(
        "--point-feet",
        action="store_true",
        help="also the contact-valid gait on the paper's point feet (point mode's "
        "GaitOptions()) as a third column",
    )
    with_json(p)
    p.set_defaults(run=_cmd_reproduce)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pedexo`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    previous = None
    with contextlib.suppress(ValueError):  # not the main thread: leave SIGTERM alone
        previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        return run(args)
    except SolverError as error:
        print(f"pedexo {args.command}: failed: {error}", file=sys.stderr)
        return EXIT_FAILED
    except PedexoError as error:
        print(f"pedexo {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print(f"pedexo {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print(f"pedexo {args.command}: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`)
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
