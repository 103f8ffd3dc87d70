"""``pedexo reproduce``: the whole pipeline on built-in defaults, beside the paper's numbers.

Fitted URDF → Pinocchio model → HZD gait optimization → 5 s closed-loop simulation → Poincaré
stability → MuJoCo → plots → playback page, in two modes side by side:

* **paper mode**, the paper's setting: its optimization constraints (F_N ≥ 0, the friction
  cone) and its phase-based PD law (18) with its gains, simulated as in the paper (which does not
  look at the contact) — and then with every contact check on, to say honestly whether that walk
  is physically possible;
* **pedexo's default** (device mode): the contact-valid optimization and the optimized torques
  fed forward (:class:`~pedexo.simulation.FeedforwardPD`), with every contact check on, and
  the same walk in MuJoCo as an independent compliant-contact check.

One table puts the paper's values (Tables 2, 5 and 6, Section 6) beside both.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._files import StagedFolder, jsonable, write_text_atomic
from ._version import __version__
from .comparison import ModeResult, comparison_table
from .dynamics import BipedModel
from .errors import PedexoError
from .fitting import Child, build_urdf, fit_exoskeleton
from .gait import Gait, GaitOptions, compare_to_normative, optimize_gait, spatiotemporal
from .paper import PAPER
from .simulation import (
    FeedforwardPD,
    PhasePD,
    PoincareResult,
    Simulation,
    poincare_analysis,
    simulate,
)
from .viz import export_html, save_all_plots

__all__ = ["PAPER", "ModeResult", "ReproduceResult", "reproduce"]

DURATION = 5.0
"""Simulated time of each closed-loop walk [s] (the paper's Figure 6)."""
MUJOCO_DURATION = 10.0
"""Simulated time of the MuJoCo walk [s]."""
STABILITY: dict[str, Any] = {"rtol": 1e-8, "atol": 1e-10, "delta": 1e-4}
"""Tolerances of the Poincaré maps (Newton's tolerance 1e-5; ``delta`` is the step of
``method="fd"``): with the exact sensitivities the eigenvalues are within 1e-8 of tighter
runs (within 5e-4 with finite differences; see :func:`pedexo.poincare_analysis`)."""


@dataclass
class ReproduceResult:
    """What :func:`reproduce` made: file paths, the two modes, the comparison table."""

    out: Path
    files: dict[str, Path] = field(default_factory=dict)
    paper: ModeResult | None = None
    default: ModeResult | None = None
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
) -> ReproduceResult:
    """Run the whole pipeline for the average child of ``age`` in both modes; write every result.

    The exoskeleton is set as in the paper's Tables 4 and 6 (thigh length = the child's thigh
    length); the nearest hole of the real frame is reported beside it. ``mujoco``: also walk
    pedexo's default in MuJoCo (skipped, with a note, when MuJoCo is not installed).
    ``parallel``: compute paper mode in a second process while this one computes the default
    (``None``: when this process may use two or more cores); the results are the same either
    way, the progress lines of both modes then come when both are done.

    Files in ``out``: ``child<age>.urdf``; ``gait<age>.json``, ``sim<age>.npz`` (pedexo's
    default), ``gait<age>_paper.json``, ``sim<age>_paper.npz`` (paper mode);
    ``stability<age>.json`` (both); ``normative<age>.csv``, ``normative<age>_paper.csv`` (the
    joint moments, powers and ground force against Schwartz 2008); ``mujoco<age>.npz``;
    ``plots/*.png`` and ``playback<age>.html`` (pedexo's default); ``summary<age>.json`` and
    ``manifest.json`` (inputs, version, every file's size and SHA-256). They are written as a
    complete set or not at all: into a temporary folder beside ``out``, moved into place at the
    end (replacing an earlier set of results; a folder of other files is refused).
    """
    child = Child.from_age(age)  # bad input fails before anything is written
    with StagedFolder(out) as stage:
        if parallel is None:
            parallel = len(os.sched_getaffinity(0)) >= 2
        modes = {"stability": stability, "mujoco": mujoco, "parallel": parallel}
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
    ``modes``: the ``stability``, ``mujoco`` and ``parallel`` flags of :func:`reproduce`."""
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
    urdf = build_urdf(child, fit)
    result.files["urdf"] = write_text_atomic(urdf, folder / f"child{tag}.urdf")
    model = BipedModel.from_urdf(urdf)
    done("urdf")

    result.paper, result.default = _both_modes(model, child, fit, progress, **modes)
    done("modes")
    result.files["gait_paper"] = result.paper.gait.save(folder / f"gait{tag}_paper.json")
    result.files["sim_paper"] = result.paper.simulation.save(folder / f"sim{tag}_paper.npz")
    result.files["gait"] = result.default.gait.save(folder / f"gait{tag}.json")
    result.files["simulation"] = result.default.simulation.save(folder / f"sim{tag}.npz")
    if result.default.mujoco is not None:
        result.files["mujoco"] = result.default.mujoco.save(folder / f"mujoco{tag}.npz")
    if result.paper.mujoco is not None:
        result.files["mujoco_paper"] = result.paper.mujoco.save(folder / f"mujoco{tag}_paper.npz")
    stabilities = {
        name: mode.stability.to_dict()
        for name, mode in (("paper", result.paper), ("default", result.default))
        if mode.stability is not None
    }
    if stabilities:
        text = json.dumps(jsonable(stabilities), indent=1)
        result.files["stability"] = write_text_atomic(text, folder / f"stability{tag}.json")
    for suffix, mode in (("", result.default), ("_paper", result.paper)):
        path = folder / f"normative{tag}{suffix}.csv"
        result.files[f"normative{suffix}"] = compare_to_normative(mode.gait).save(path)
    done("mode files")

    sim, gait = result.default.simulation, result.default.gait
    if plots:
        progress("[4/6] plots")
        for name, path in save_all_plots(sim, gait, folder / "plots").items():
            result.files[f"plot:{name}"] = path
        done("plots")
    if html:
        progress("[5/6] playback page")
        result.files["html"] = export_html(sim, folder / f"playback{tag}.html", ghost=True)
        done("html")
    progress("[6/6] comparison with the paper")
    targets = spatiotemporal(child.leg_length, "Free")
    result.table = comparison_table(child, fit, targets, result.paper, result.default)
    result.summary = {
        "pedexo_version": __version__,
        "inputs": {"age": age, "speed": "Free", "frame": "paper's configuration"},
        "paper_mode": result.paper.summary(),
        "default": result.default.summary(),
        "timings": result.timings,
        "files": {k: str(v.relative_to(folder)) for k, v in result.files.items()},
    }
    result.files["summary"] = write_text_atomic(
        json.dumps(jsonable(result.summary), indent=1), folder / f"summary{tag}.json"
    )
    done("table")
    return result


PAPER_HEADER = "[2/6] paper mode: the paper's constraints and PD law (18), as in the paper"
DEFAULT_HEADER = "[3/6] pedexo's default: contact-valid gait, feedforward + PD, checks on"


def _both_modes(
    model: BipedModel,
    child: Child,
    fit: Any,
    progress: Callable[[str], None],
    stability: bool,
    mujoco: bool,
    parallel: bool,
) -> tuple[ModeResult, ModeResult]:
    """(paper mode, pedexo's default). In parallel, paper mode runs in a spawned process (a
    fresh interpreter: no state shared with this one) while this one runs the default; its
    progress lines are kept and said with the default's when both are done. The worker is
    terminated if this process stops (an error, Ctrl-C or SIGTERM)."""
    if not parallel:
        progress(PAPER_HEADER)
        paper = _paper_mode(model, child, fit, progress, stability, mujoco)
        progress(DEFAULT_HEADER)
        return paper, _default_mode(model, child, fit, progress, stability, mujoco)
    with multiprocessing.get_context("spawn").Pool(1) as pool:  # __exit__ terminates it
        pending = pool.apply_async(_paper_mode_in_worker, (model, child, fit, stability, mujoco))
        said: list[str] = []
        default = _default_mode(model, child, fit, said.append, stability, mujoco)
        paper, paper_said = pending.get()
    for line in (PAPER_HEADER, *paper_said, DEFAULT_HEADER, *said):
        progress(line)
    return paper, default


def _paper_mode_in_worker(
    model: BipedModel, child: Child, fit: Any, stability: bool, mujoco: bool
) -> tuple[ModeResult, list[str]]:
    """:func:`_paper_mode` in the worker process of :func:`_both_modes`, with its progress."""
    said: list[str] = []
    return _paper_mode(model, child, fit, said.append, stability, mujoco), said


def _paper_mode(
    model: BipedModel,
    child: Child,
    fit: Any,
    progress: Callable[[str], None],
    stability: bool,
    mujoco: bool,
) -> ModeResult:
    gait = optimize_gait(model, child, fit=fit, options=GaitOptions.paper())
    law = PhasePD(gait)
    # the paper's simulation does not look
    unchecked: dict[str, Any] = {"check_stance_force": False}
    sim = simulate(model, gait, law, duration=DURATION, **unchecked)
    checked = simulate(model, gait, law, duration=DURATION)
    progress(
        f"      {sim.outcome} as in the paper, {len(sim.step_periods)} steps; with the contact "
        f"checks on: {checked.outcome}"
        + (
            f" at {checked.failure_time:.3f} s ({checked.failure_detail})"
            if not checked.completed
            else ""
        )
    )
    poincare = _stability(model, gait, law, progress, stability, **unchecked)
    walk = _mujoco(model, gait, law, progress) if mujoco else None
    return ModeResult("paper mode", gait, sim, checked, poincare, walk)


def _default_mode(
    model: BipedModel,
    child: Child,
    fit: Any,
    progress: Callable[[str], None],
    stability: bool,
    mujoco: bool,
) -> ModeResult:
    gait = optimize_gait(model, child, fit=fit)
    law = FeedforwardPD(gait)
    sim = simulate(model, gait, law, duration=DURATION)
    progress(
        f"      {gait.stats['iterations']} iterations, step period {gait.step_period:.4f} s; "
        f"5 s walk: {sim.outcome}, {len(sim.step_periods)} steps"
    )
    poincare = _stability(model, gait, law, progress, stability)
    walk = _mujoco(model, gait, law, progress) if mujoco else None
    return ModeResult("pedexo default", gait, sim, sim, poincare, walk)


def _mujoco(
    model: BipedModel, gait: Gait, law: Any, progress: Callable[[str], None]
) -> Simulation | None:
    """The same walk in MuJoCo, or None (with a note) when MuJoCo is not installed."""
    try:
        walk = simulate(model, gait, law, duration=MUJOCO_DURATION, engine="mujoco")
    except ImportError:
        progress("      MuJoCo is not installed (pip install pedexo[mujoco]): no MuJoCo walk")
        return None
    end = f" at {walk.failure_time:.3f} s" if not walk.completed else ""
    progress(f"      MuJoCo: {walk.outcome}{end}, {len(walk.step_periods)} steps")
    return walk


def _stability(
    model: BipedModel,
    gait: Gait,
    law: Any,
    progress: Callable[[str], None],
    enabled: bool,
    **options: Any,
) -> PoincareResult | None:
    if not enabled:
        return None
    try:
        return poincare_analysis(model, gait, law, **STABILITY, **options)
    except PedexoError as error:  # no fixed point is a result, reported in the table
        progress(f"      Poincaré analysis failed: {error}")
        return None
