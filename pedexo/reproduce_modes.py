"""The modes of ``pedexo reproduce`` and where their pieces run.

A mode is a gait, its walks, its Poincaré analysis and its MuJoCo walk
(:class:`~pedexo.comparison.ModeResult`):

* **paper mode**: the paper's optimization constraints and its PD law (18), simulated as in the
  paper (without contact checks) and again with every check on;
* **pedexo's default, device mode**: rocker feet and ``GaitOptions.device()`` (a child's
  torques and ground forces), feedforward + PD, every check on;
* **point feet** (``reproduce(point_feet=True)``): the contact-valid gait on the paper's point
  feet (the default ``GaitOptions``), feedforward + PD, every check on.

The pieces that do not depend on each other go to a :class:`Runner`: :class:`InlineRunner`
computes them at once in this process; :class:`WorkerRunner` hands them to one spawned worker
process (a fresh interpreter that imports this module's pipeline, and matplotlib for the
plots: no viewer), in the order given, while this process goes on. ``reproduce`` gives it paper
mode whole and, once the default's gait is known, the default's MuJoCo walk
(:func:`mujoco_walk`), and meanwhile computes the default's gait, walk and Poincaré analysis,
the playback page and the plots (:func:`save_plots`). With the point-foot mode the worker
computes that mode after paper mode and the default's plots, and this process walks the
default in MuJoCo instead. The two processes then take about as long. The results are the
same either way (``tests/test_reproduce.py``: the worker's are this process's, bit for bit).

Every piece returns ``(value, lines)``: its progress lines travel with its value and are said
when the value is collected (:meth:`Job.collect`).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, Protocol

from ._lazy import viz
from .comparison import ModeResult
from .dynamics import BipedModel
from .errors import PedexoError
from .fitting import Child
from .gait import Gait, GaitOptions, optimize_gait
from .simulation import (
    FeedforwardPD,
    PhasePD,
    PoincareResult,
    Simulation,
    poincare_analysis,
    simulate,
)
from .simulation.stability import STABILITY_TOLERANCES

__all__ = [
    "DEVICE_MUJOCO_DURATION",
    "DURATION",
    "MUJOCO_DURATION",
    "InlineRunner",
    "Job",
    "Runner",
    "WorkerRunner",
    "default_law",
    "default_mode",
    "mujoco_walk",
    "paper_mode",
    "point_mode",
    "save_plots",
]

DURATION = 5.0
"""Simulated time of each closed-loop walk [s] (the paper's Figure 6)."""
MUJOCO_DURATION = 10.0
"""Simulated time of the point-foot modes' MuJoCo walks [s]."""
DEVICE_MUJOCO_DURATION = 12.0
"""Simulated time of device mode's MuJoCo walk [s]: its steps there are 3-4 % longer than the
rigid ones (the contact's compliance under a rolling foot); 20 of them need 12 s."""

Said = list[str]


class Job:
    """A piece of work handed to a :class:`Runner`; :meth:`collect` waits for its value."""

    def __init__(self, get: Callable[[], tuple[Any, Said]]) -> None:
        self._get = get

    def collect(self, progress: Callable[[str], None]) -> Any:
        """The piece's value, once its progress lines have been said to ``progress``."""
        value, said = self._get()
        for line in said:
            progress(line)
        return value


class Runner(Protocol):
    """Where the independent pieces of ``reproduce`` run."""

    parallel: bool

    def submit(self, piece: Callable[..., tuple[Any, Said]], *args: Any) -> Job:
        """Start ``piece(*args)`` (a module-level function returning ``(value, lines)``)."""
        ...


class InlineRunner:
    """Computes each piece at once, in this process."""

    parallel = False

    def submit(self, piece: Callable[..., tuple[Any, Said]], *args: Any) -> Job:
        """``piece(*args)`` now."""
        done = piece(*args)
        return Job(lambda: done)


class WorkerRunner:
    """One spawned worker process that computes the pieces in the order they are submitted.

    A context manager: leaving it (at the end, or on an error, Ctrl-C or SIGTERM here)
    terminates the worker, so that no computation outlives ``reproduce``.
    """

    parallel = True

    def __init__(self) -> None:
        self._pool = multiprocessing.get_context("spawn").Pool(1)

    def __enter__(self) -> WorkerRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self._pool.terminate()
        self._pool.join()

    def submit(self, piece: Callable[..., tuple[Any, Said]], *args: Any) -> Job:
        """Queue ``piece(*args)`` for the worker (its arguments and value are pickled)."""
        return Job(self._pool.apply_async(piece, args).get)


def paper_mode(
    model: BipedModel, child: Child, fit: Any, stability: bool, mujoco: bool
) -> tuple[ModeResult, Said]:
    """Paper mode: the paper's gait (``GaitOptions.paper()``) and PD law (18), walked 5 s as
    in the paper (no contact checks) and with every check on, its Poincaré analysis (no
    contact checks, as the walk it analyses) and its MuJoCo walk."""
    said: Said = []
    gait = optimize_gait(model, child, fit=fit, options=GaitOptions.paper())
    law = PhasePD(gait)
    unchecked: dict[str, Any] = {"check_stance_force": False}  # the paper does not look
    sim = simulate(model, gait, law, duration=DURATION, **unchecked)
    checked = simulate(model, gait, law, duration=DURATION)
    failure = (
        f" at {checked.failure_time:.3f} s ({checked.failure_detail})"
        if not checked.completed
        else ""
    )
    said.append(
        f"      {sim.outcome} as in the paper, {len(sim.step_periods)} steps; with the contact "
        f"checks on: {checked.outcome}{failure}"
    )
    poincare = _stability(model, gait, law, said, stability, **unchecked)
    walk = None
    if mujoco:
        walk, lines = mujoco_walk(model, gait, law)
        said += lines
    return ModeResult("paper mode", gait, sim, checked, poincare, walk), said


def default_mode(
    model: BipedModel,
    child: Child,
    fit: Any,
    progress: Callable[[str], None],
    stability: bool,
) -> ModeResult:
    """pedexo's default, device mode: ``GaitOptions.device()`` on ``model`` (the child's URDF
    with rocker feet), feedforward + PD (:func:`default_law`), a 5 s walk with every check on
    and its Poincaré analysis (finite differences: the exact sensitivities pin a point foot),
    without its MuJoCo walk (:func:`mujoco_walk` with :data:`DEVICE_MUJOCO_DURATION`, then
    ``dataclasses.replace(mode, mujoco=walk)``)."""
    gait = optimize_gait(model, child, fit=fit, options=GaitOptions.device())
    return _feedforward_mode("pedexo default (device mode)", model, gait, progress, stability)


def point_mode(
    model: BipedModel, child: Child, fit: Any, stability: bool, mujoco: bool
) -> tuple[ModeResult, Said]:
    """Point feet: the contact-valid gait on ``model`` (the child's URDF with the paper's
    point feet) of the default :class:`GaitOptions`, feedforward + PD, a 5 s walk with every
    check on, its Poincaré analysis and its MuJoCo walk (:data:`MUJOCO_DURATION`)."""
    said: Said = []
    gait = optimize_gait(model, child, fit=fit)
    mode = _feedforward_mode("pedexo point feet", model, gait, said.append, stability)
    if mujoco:
        walk, lines = mujoco_walk(model, gait, default_law(gait))
        said += lines
        mode = replace(mode, mujoco=walk)
    return mode, said


def _feedforward_mode(
    name: str, model: BipedModel, gait: Gait, say: Callable[[str], None], stability: bool
) -> ModeResult:
    """``gait`` under :func:`default_law`: its 5 s walk with every check on and its Poincaré
    analysis (their lines to ``say``), without a MuJoCo walk."""
    law = default_law(gait)
    sim = simulate(model, gait, law, duration=DURATION)
    say(
        f"      {gait.stats['iterations']} iterations, step period {gait.step_period:.4f} s; "
        f"5 s walk: {sim.outcome}, {len(sim.step_periods)} steps"
    )
    said: Said = []
    poincare = _stability(model, gait, law, said, stability)
    for line in said:
        say(line)
    return ModeResult(name, gait, sim, sim, poincare, None)


def default_law(gait: Gait) -> FeedforwardPD:
    """The default's controller: the gait's torques fed forward by phase, plus PD."""
    return FeedforwardPD(gait)


def save_plots(sim: Simulation, gait: Gait, folder: Path) -> tuple[dict[str, Path], Said]:
    """The default's figures (:func:`pedexo.viz.save_all_plots`) in ``folder``."""
    return viz().save_all_plots(sim, gait, folder), []


def mujoco_walk(
    model: BipedModel, gait: Gait, law: Any, duration: float = MUJOCO_DURATION
) -> tuple[Simulation | None, Said]:
    """The same walk in MuJoCo (``duration`` [s]), or None (with a note) when MuJoCo is not
    installed."""
    try:
        walk = simulate(model, gait, law, duration=duration, engine="mujoco")
    except ImportError:
        return None, ["      MuJoCo is not installed (pip install pedexo[mujoco]): no MuJoCo walk"]
    end = f" at {walk.failure_time:.3f} s" if not walk.completed else ""
    return walk, [f"      MuJoCo: {walk.outcome}{end}, {len(walk.step_periods)} steps"]


def _stability(
    model: BipedModel, gait: Gait, law: Any, said: Said, enabled: bool, **options: Any
) -> PoincareResult | None:
    if not enabled:
        return None
    try:
        return poincare_analysis(model, gait, law, **STABILITY_TOLERANCES, **options)
    except PedexoError as error:  # no fixed point is a result, reported in the table
        said.append(f"      Poincaré analysis failed: {error}")
        return None
