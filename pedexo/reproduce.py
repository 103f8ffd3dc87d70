"""``pedexo reproduce``: the whole pipeline on built-in defaults, beside the paper's numbers.

Fitted URDF → Pinocchio model → HZD gait optimization → 5 s closed-loop simulation → Poincaré
stability → MuJoCo → plots → playback page, in the modes side by side:

* **paper mode**, the paper's setting: its optimization constraints (F_N ≥ 0, the friction
  cone) and its phase-based PD law (18) with its gains, simulated as in the paper (which does not
  look at the contact) — and then with every contact check on, to say honestly whether that walk
  is physically possible;
* **pedexo's default, device mode**: the child's URDF with rocker feet, the contact-valid
  optimization with a child's torques and ground forces (``GaitOptions.device()``) and the
  optimized torques fed forward (:class:`~pedexo.simulation.FeedforwardPD`), with every contact
  check on, and the same walk in MuJoCo as an independent compliant-contact check;
* optionally (``point_feet``) the contact-valid gait on the paper's point feet, the same way.

One table puts the paper's values (Tables 2, 5 and 6, Section 6) beside each mode.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ._files import StagedFolder, jsonable, write_text_atomic
from ._lazy import viz
from ._version import __version__
from .comparison import ModeResult, comparison_table
from .dynamics import BipedModel
from .fitting import Child, build_urdf, fit_exoskeleton
from .gait import Gait, compare_to_normative, spatiotemporal
from .library_engines import cpus
from .paper import PAPER
from .reproduce_modes import (
    DEVICE_MUJOCO_DURATION,
    InlineRunner,
    Runner,
    WorkerRunner,
    default_law,
    default_mode,
    mujoco_walk,
    paper_mode,
    point_mode,
    save_plots,
)
from .simulation import PoincareResult, Simulation

__all__ = ["PAPER", "ModeResult", "ReproduceResult", "reproduce"]


@dataclass
class ReproduceResult:
    """What :func:`reproduce` made: file paths, the modes, the comparison table."""

    out: Path
    files: dict[str, Path] = field(default_factory=dict)
    paper: ModeResult | None = None
    default: ModeResult | None = None
    point: ModeResult | None = None
    table: str = ""
    summary: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def gait(self) -> Gait | None:
        """pedexo's default gait."""
        return self.default.gait if self.default is not None else None

    @property
    def simulation(self) -> Simulation | None:
        """pedexo's default walk."""
        return self.default.simulation if self.default is not None else None

    @property
    def stability(self) -> PoincareResult | None:
        """The Poincaré analysis of pedexo's default walk."""
        return self.default.stability if self.default is not None else None


def reproduce(
    age: float = 8,
    out: str | Path = "results",
    *,
    progress: Callable[[str], None] = print,
    html: bool = True,
    plots: bool = True,
    stability: bool = True,
    mujoco: bool = True,
    parallel: bool | None = None,
    point_feet: bool = False,
) -> ReproduceResult:
    """Run the whole pipeline for the average child of ``age`` in paper mode and in pedexo's
    default, device mode; write every result.

    The exoskeleton is set as in the paper's Tables 4 and 6 (thigh length = the child's thigh
    length); the nearest hole of the real frame is reported beside it. ``mujoco``: also walk
    pedexo's default in MuJoCo (skipped, with a note, when MuJoCo is not installed).
    ``parallel``: compute paper mode and the default's MuJoCo walk (with ``point_feet``: paper
    mode, the point-foot mode and the default's plots) in a second process while this one
    computes the default (``None``: when this process may use two or more cores); the results
    are the same either way, paper mode's progress lines then come at the end.
    ``point_feet``: also the contact-valid gait on the paper's point feet (the default
    ``GaitOptions``) as a third column, computed after paper mode (its files carry ``_point``).

    Files in ``out``: ``child<age>.urdf`` (rocker feet: the default's) and
    ``child<age>_point.urdf`` (the paper's point feet: paper mode's); ``gait<age>.json``,
    ``sim<age>.npz`` (pedexo's default), ``gait<age>_paper.json``, ``sim<age>_paper.npz`` (paper
    mode); ``stability<age>.json`` (both); ``normative<age>.csv``, ``normative<age>_paper.csv``
    (the joint moments, powers and ground force against Schwartz 2008); ``mujoco<age>.npz``,
    ``mujoco<age>_paper.npz``; ``plots/*.png`` and ``playback<age>.html`` (pedexo's default);
    ``summary<age>.json`` and
    ``manifest.json`` (inputs, version, every file's size and SHA-256). They are written as a
    complete set or not at all: into a temporary folder beside ``out``, moved into place at the
    end (replacing an earlier set of results; a folder of other files is refused).
    """
    child = Child.from_age(age)  # bad input fails before anything is written
    with StagedFolder(out) as stage:
        if parallel is None:
            parallel = cpus() >= 2
        modes = {
            "stability": stability,
            "mujoco": mujoco,
            "parallel": parallel,
            "point_feet": point_feet,
        }
        result = _run(child, age, stage.path, progress, html, plots, modes)
        stage.commit({"age": age, "speed": "Free", "frame": "paper's configuration"}, __version__)
    result.out = stage.target
    result.files = {k: stage.final(v) for k, v in result.files.items()}
    return result


def _run(
    child: Child,
    age: float,
    folder: Path,
    progress: Callable[[str], None],
    html: bool,
    plots: bool,
    modes: dict[str, bool],
) -> ReproduceResult:
    """The pipeline, writing into ``folder`` (the staging folder of :func:`reproduce`);
    ``modes``: the ``stability``, ``mujoco``, ``parallel`` and ``point_feet`` flags of
    :func:`reproduce`."""
    result = ReproduceResult(out=folder)
    tag = f"{age:g}".replace(".", "_")
    clock = time.perf_counter()

    def done(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        result.timings[name] = now - clock
        clock = now

    fit = fit_exoskeleton(child, snap_to_hole=False)
    progress(
        f"[1/6] child and frame: {child.describe()}; {fit.describe()} "
        f"(nearest hole {fit_exoskeleton(child).describe()})"
    )
    models = {}
    for name, foot, suffix in (("default", "rocker", ""), ("point", "point", "_point")):
        urdf = build_urdf(child, fit, foot=foot)
        path = folder / f"child{tag}{suffix}.urdf"
        result.files[f"urdf{suffix}"] = write_text_atomic(urdf, path)
        models[name] = BipedModel.from_urdf(urdf)
    done("urdf")

    with WorkerRunner() if modes["parallel"] else contextlib.nullcontext(InlineRunner()) as run:
        _modes(result, models, child, fit, progress, folder, tag, html, plots, modes, run)
    done("modes, plots and page")
    progress("[6/6] comparison with the paper")
    paper, default = result.paper, result.default
    assert paper is not None and default is not None  # _modes sets both
    targets = spatiotemporal(child.leg_length, "Free")
    result.table = comparison_table(child, fit, targets, paper, default, result.point)
    result.summary = {
        "pedexo_version": __version__,
        "inputs": {"age": age, "speed": "Free", "frame": "paper's configuration"},
        "paper_mode": paper.summary(),
        "default": default.summary(),
        **({"point_feet": result.point.summary()} if result.point is not None else {}),
        "timings": result.timings,
        "files": {k: str(v.relative_to(folder)) for k, v in result.files.items()},
    }
    result.files["summary"] = write_text_atomic(
        json.dumps(jsonable(result.summary), indent=1), folder / f"summary{tag}.json"
    )
    done("table")
    return result


PAPER_HEADER = "[2/6] paper mode: the paper's constraints and PD law (18), as in the paper"
DEFAULT_HEADER = (
    "[3/6] pedexo's default, device mode: rocker feet, GaitOptions.device(), feedforward + PD, "
    "checks on"
)
POINT_HEADER = "      point feet: the contact-valid gait, feedforward + PD:"


def _modes(
    result: ReproduceResult,
    models: dict[str, BipedModel],
    child: Child,
    fit: Any,
    progress: Callable[[str], None],
    folder: Path,
    tag: str,
    html: bool,
    plots: bool,
    modes: dict[str, bool],
    run: Runner,
) -> None:
    """The modes, their files, the plots and the playback page of the default (``models``:
    the ``default``'s, with rocker feet, and the ``point``-foot one of paper mode; see
    :mod:`pedexo.reproduce_modes` for which pieces run where)."""
    stability, mujoco = modes["stability"], modes["mujoco"]
    elsewhere = " (in a second process; its results follow the playback page)"
    progress(PAPER_HEADER + (elsewhere if run.parallel else ""))
    paper_job = run.submit(paper_mode, models["point"], child, fit, stability, mujoco)
    if not run.parallel:
        result.paper = paper_job.collect(progress)
    point_job = None
    if modes["point_feet"]:
        point_job = run.submit(point_mode, models["point"], child, fit, stability, mujoco)
        if not run.parallel:
            progress(POINT_HEADER)
            result.point = point_job.collect(progress)
    progress(DEFAULT_HEADER)
    model = models["default"]
    default = default_mode(model, child, fit, progress, stability)
    sim, gait = default.simulation, default.gait
    result.files["gait"] = gait.save(folder / f"gait{tag}.json")
    result.files["simulation"] = sim.save(folder / f"sim{tag}.npz")
    # the second process takes the default's MuJoCo walk after paper mode, and this process
    # draws the plots; with the point-foot mode to compute there too, it takes the plots
    # instead and this process the walk (the two processes take about as long either way)
    here = InlineRunner()
    walk_elsewhere = run.parallel and not modes["point_feet"]
    walk_job = None
    walk = (mujoco_walk, model, gait, default_law(gait), DEVICE_MUJOCO_DURATION)
    if mujoco and walk_elsewhere:
        walk_job = run.submit(*walk)
    plots_job = None
    if plots:
        plotter = here if walk_elsewhere else run
        progress("[4/6] plots" + (" (in the second process)" if plotter.parallel else ""))
        plots_job = plotter.submit(save_plots, sim, gait, folder / "plots")
    if html:
        progress("[5/6] playback page")
        result.files["html"] = viz().export_html(sim, folder / f"playback{tag}.html", ghost=True)
    if mujoco:
        if walk_job is None:
            walk_job = here.submit(*walk)
        else:
            progress("      MuJoCo (in the second process):")
        default = replace(default, mujoco=walk_job.collect(progress))
    result.default = default
    if run.parallel:
        progress("      paper mode:")
        result.paper = paper_job.collect(progress)
        if point_job is not None:
            progress(POINT_HEADER)
            result.point = point_job.collect(progress)
    if plots_job is not None:
        for name, path in plots_job.collect(progress).items():
            result.files[f"plot:{name}"] = path
    _mode_files(result, folder, tag)


def _mode_files(result: ReproduceResult, folder: Path, tag: str) -> None:
    """The files of every mode but the default's gait and walk (written before the plots)."""
    paper, default, point = result.paper, result.default, result.point
    assert paper is not None and default is not None
    # (name, file suffix, mode): the default's files carry no suffix
    modes = [("paper", "_paper", paper), ("default", "", default)]
    if point is not None:
        modes.append(("point", "_point", point))
    for _, suffix, mode in modes:
        if mode is not default:
            result.files[f"gait{suffix}"] = mode.gait.save(folder / f"gait{tag}{suffix}.json")
            path = folder / f"sim{tag}{suffix}.npz"
            result.files[f"sim{suffix}"] = mode.simulation.save(path)
        if mode.mujoco is not None:
            path = folder / f"mujoco{tag}{suffix}.npz"
            result.files[f"mujoco{suffix}"] = mode.mujoco.save(path)
    stabilities = {
        name: mode.stability.to_dict() for name, _, mode in modes if mode.stability is not None
    }
    if stabilities:
        text = json.dumps(jsonable(stabilities), indent=1)
        result.files["stability"] = write_text_atomic(text, folder / f"stability{tag}.json")
    for _, suffix, mode in modes:
        path = folder / f"normative{tag}{suffix}.csv"
        result.files[f"normative{suffix}"] = compare_to_normative(mode.gait).save(path)
