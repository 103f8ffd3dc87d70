"""A gait library for a population of children: :class:`LibraryOptions` → :func:`library` →
:class:`Library`.

The cases are children (the census child of each age of a grid, :meth:`Child.from_age`, and/or
the measured children of a CSV file, :data:`~pedexo.library_index.CHILD_COLUMNS`) × Schwartz's
speed groups (:data:`~pedexo.gait.SPEEDS`) × option sets (named :class:`~pedexo.GaitOptions`
overrides). A case is one :func:`~pedexo.optimize_gait`, with ``stability=True`` one
:func:`~pedexo.poincare_analysis` too (≈ 1 s), and with ``mujoco=SECONDS`` a walk of the gait
in MuJoCo for that long (≈ 0.3 s per simulated second). The folder holds:

* ``gaits/<case>.json``: the gait of every solved case (:meth:`Gait.save`'s format);
* ``index.csv``: one row per case, failed ones included with their reason
  (:data:`~pedexo.library_index.COLUMNS`); ``pandas.read_csv("index.csv")`` reads it;
* ``library.png``: the population figure (:func:`~pedexo.library_figure.plot_library`);
* ``library.json``: what marks the folder as a pedexo library (options, counts, version,
  ``complete``), written before the first case;
* ``cases/<case>.json``: the cache, one record per finished case (its key, its row, the
  SHA-256 of its gait file).

**Resuming.** A case's key is the SHA-256 of its inputs (the child's values and frame settings,
the speed group, the whole resolved options, the stability and MuJoCo settings) and the pedexo
version. A case whose record has its key (and, if solved, a gait file with the recorded SHA-256)
is reused: running :func:`library` again on the folder after an interruption, or with more
children, computes only what is missing. A solver failure (``failed``) or a bad child
(``invalid``) is a result and is reused too (``retry_failed=True`` runs them again;
``pedexo library`` refuses a bad child of ``--children`` before any file,
:func:`~pedexo.library_index.check_children`); an ``error`` (an unexpected exception, a worker
that died) is not. Every file is written through a temporary file and a rename
(:mod:`pedexo._files`). A folder that holds other files is refused, and so is a second run on a
folder in use (a ``.lock``, removed when the run ends). A Dask scheduler is reached before the
folder is made (an unreachable one: a one-line error).

**Engines** (:mod:`pedexo.library_engines`). ``workers=1``: serial, in this process. By
default a local process pool (joblib's loky) of ``workers`` processes (default: every CPU of
this process). With
``scheduler="tcp://host:8786"`` or ``client=`` a :class:`dask.distributed.Client`: the cases run
on Dask's workers, e.g. on SLURM or PBS through dask-jobqueue (the workers need the same pedexo;
a row made by another version is an error)::

    from dask.distributed import Client
    from dask_jobqueue import SLURMCluster  # PBSCluster alike

    cluster = SLURMCluster(cores=1, processes=1, memory="2GB", walltime="04:00:00")
    cluster.adapt(maximum_jobs=200)  # one solver per worker process (threads_per_worker=1)
    with Client(cluster) as client:
        lib = pedexo.library("population", children="children.csv", client=client)

**Warm starts.** The cases run in chunks (:mod:`pedexo.library_chunks`): up to three cases of
one option set and speed group, children next in size. A chunk runs in one process, which
builds the NLP once per problem structure (:class:`~pedexo.gait.GaitProblem`); its first case
is solved cold and every next one from the nearest case solved before it (age, height, mass):
the same gait as a cold start, to the solver's tolerance, in about half the iterations (the
``warm_start_from`` column names the neighbour). The chunks follow from the cases alone, so
the results do not depend on the engine, the number of workers or the order in which chunks
finish; a resumed chunk starts its cases from the cached neighbours' gait files.

Only a chunk's small dicts (and, on resume, its cached neighbours' gait files) travel to a
worker, and only its rows and its gait files' text come back: every file is written by this
process, so the workers need not share its file system. The results do not depend on the
engine (:mod:`pedexo.library_engines`).
"""

from __future__ import annotations

import csv
import dataclasses
import importlib
import io
import json
import math
import os
import sys
import time
import types
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._files import jsonable, write_text_atomic
from ._loading import read_json_object
from ._version import __version__
from .errors import InvalidInputError, OutOfRangeError, PedexoError
from .fitting.config import child_config
from .gait import SPEEDS, Gait, GaitOptions
from .gait.schwartz import check_speed
from .library_chunks import run_chunk, work
from .library_engines import Engine, connect, engine, optional_module
from .library_figure import plot_library
from .library_folder import FORMAT, KINDS, MARKER, LibraryFolder, Result, format_value, parse_value
from .library_index import (
    COLUMNS,
    NAME,
    blank_row,
    plan_cases,
    resolve_option_set,
)

__all__ = [
    "FORMAT",
    "MARKER",
    "STATUSES",
    "Library",
    "LibraryOptions",
    "device_option_set",
    "library",
]


def device_option_set(**overrides: Any) -> dict[str, Any]:
    """The option set of device mode, the default: rocker feet and ``GaitOptions.device()``
    (``overrides``: GaitOptions fields that replace its values), named ``device``."""
    GaitOptions.device(**overrides)  # a bad override fails here
    return {"name": "device", "mode": "device", "foot": "rocker", **overrides}


STATUSES = ("ok", "failed", "invalid", "error", "pending")
"""A case's status: solved; the solver failed; a bad child or frame setting; an unexpected
error or a lost worker (run again on resume); not run yet (an interrupted library)."""


@dataclass(frozen=True)
class LibraryOptions:
    """Options of :func:`library`.

    Attributes:
        ages: ages of census children [yr], each 6-11 (default, with no ``children``: the
            integer ages 6-11).
        children: a CSV file of measured children (columns: ``CHILD_COLUMNS`` of
            :mod:`pedexo.library_index`), or its rows as mappings.
        speeds: speed groups (default all five, :data:`~pedexo.gait.SPEEDS`).
        option_sets: option sets, each a mapping of a ``name``, optionally a ``mode`` (one
            of :data:`~pedexo.gait.MODES`, default ``"device"``), a ``foot`` (``"point"`` or
            ``"rocker"``, default the mode's) and :class:`GaitOptions` overrides of the mode's
            options, e.g. ``{"name": "limited", "torque_limit": 21.1}`` (default one set,
            ``device``: device mode, :func:`device_option_set`). A set that names no
            ``max_iter`` gets :data:`~pedexo.library_index.LIBRARY_MAX_ITER`.
        snap_to_hole: the fitted thigh length on the nearest hole (see ``fit_exoskeleton``).
        stability: also run the Poincaré analysis of every gait (≈ 1 s per case).
        mujoco: also walk every gait in MuJoCo for this long [s], in (0, 600] (the ``mujoco_``
            columns; ``None``: no walk).
        workers: processes of the local pool (default: every CPU); 1: serial, in this process.
        scheduler: the address of a Dask scheduler (``tcp://host:8786``) to run the cases on.
        retry_failed: run again the cases recorded as failed or invalid.
        figure: write ``library.png``.
        quiet: no progress bar.
    """

    ages: tuple[float, ...] = ()
    children: str | os.PathLike[str] | tuple[Mapping[str, Any], ...] | None = None
    speeds: tuple[str, ...] = SPEEDS
    option_sets: tuple[Mapping[str, Any], ...] = ()
    snap_to_hole: bool = True
    stability: bool = False
    mujoco: float | None = None
    workers: int | None = None
    scheduler: str | None = None
    retry_failed: bool = False
    figure: bool = True
    quiet: bool = False

    def validated(self) -> LibraryOptions:
        """Self with canonical values (tuples, speed-group names), or an error naming the
        first bad option."""
        ages = tuple(dict.fromkeys(_number("ages", a) for a in _sequence("ages", self.ages)))
        youngest, oldest = child_config()["age_range"]
        for age in ages:
            OutOfRangeError.check("age", age, youngest, oldest, "yr")
        speeds = tuple(check_speed(s) for s in _sequence("speeds", self.speeds))
        if not speeds or len(set(speeds)) != len(speeds):
            raise InvalidInputError("speeds", self.speeds, "distinct speed groups")
        sets = tuple(dict(s) for s in _sequence("option_sets", self.option_sets))
        names = [s.get("name") for s in sets]
        for s, name in zip(sets, names):
            if not isinstance(name, str) or not NAME.match(name):
                raise InvalidInputError("option set name", name, "a name of A-Z a-z 0-9 _ . -")
            resolve_option_set(s)
        if len(set(names)) != len(names):
            raise InvalidInputError("option set names", names, "distinct names")
        workers = self.workers
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise InvalidInputError("workers", workers, "a positive integer")
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise InvalidInputError("scheduler", self.scheduler, "a Dask scheduler address")
        children = self.children
        if isinstance(children, os.PathLike):
            children = os.fspath(children)
        elif children is not None and not isinstance(children, str):
            children = tuple(dict(r) for r in _sequence("children", children))
        return dataclasses.replace(
            self, ages=ages, children=children, speeds=speeds, option_sets=sets
        )


def _sequence(name: str, value: object) -> tuple:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise InvalidInputError(name, value, "a list")
    return tuple(value)


def _number(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise InvalidInputError(name, value, "numbers")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, "numbers") from None
    if not math.isfinite(x):
        raise InvalidInputError(name, value, "finite numbers")
    return x


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def _error(case: Mapping[str, Any], reason: str) -> Result:
    return {"row": blank_row(case, "error", reason), "gait": None}


def _lost(item: Mapping[str, Any], reason: str) -> list[Result]:
    """The results of a work item that the engine lost: an error row per case to run."""
    return [_error(c, reason) for c, run in zip(item["cases"], item["run"]) if run]


# -- the result ----------------------------------------------------------------------------------
@dataclass
class Library:
    """A gait library: its folder, its index rows (in the cases' order) and how it was run.

    Attributes:
        folder: the library folder.
        rows: one dict per case (columns: ``COLUMNS`` of :mod:`pedexo.library_index`).
        options: the :class:`LibraryOptions` as a JSON-ready dict.
        engine: where the computed cases ran; computed, reused: cases run by this call and
            cases taken from the cache; wall_time: of the call [s].
        complete: every case has a result (none ``pending``).
    """

    folder: Path
    rows: list[dict[str, Any]]
    options: dict[str, Any] = field(default_factory=dict)
    engine: str = ""
    computed: int = 0
    reused: int = 0
    wall_time: float = 0.0
    complete: bool = False

    @property
    def counts(self) -> dict[str, int]:
        """The number of cases per status (statuses that occur)."""
        counts = {s: sum(r["status"] == s for r in self.rows) for s in STATUSES}
        return {s: n for s, n in counts.items() if n}

    def row(self, case: str) -> dict[str, Any]:
        """The index row of ``case``."""
        for row in self.rows:
            if row["case"] == case:
                return row
        raise InvalidInputError("case", case, "a case of this library")

    def gait(self, case: str) -> Gait:
        """The gait of a solved case (its file, read by :meth:`Gait.load`)."""
        row = self.row(case)
        if row["status"] != "ok":
            raise PedexoError(f"case {case} has no gait ({row['status']}: {row['reason']})")
        return Gait.load(self.folder / row["gait_file"])

    def index_text(self) -> str:
        """The text of ``index.csv``: a header of the column names, a row per case, an empty
        cell for a missing value, floats in full precision."""
        stream = io.StringIO()
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow([name for name, _, _ in COLUMNS])
        for row in self.rows:
            writer.writerow([format_value(row.get(name)) for name, _, _ in COLUMNS])
        return stream.getvalue()

    def to_dataframe(self) -> Any:
        """The index as a :class:`pandas.DataFrame` (pandas is needed here only)."""
        return importlib.import_module("pandas").read_csv(io.StringIO(self.index_text()))

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures of the library (``library.json``'s content)."""
        return {
            "format": FORMAT,
            "format_version": 1,
            "pedexo_version": __version__,
            "complete": self.complete,
            "cases": len(self.rows),
            "counts": self.counts,
            "computed": self.computed,
            "reused": self.reused,
            "engine": self.engine,
            "wall_time": self.wall_time,
            "options": self.options,
            "index": "index.csv",
        }

    def table(self) -> str:
        """Two lines for humans: the counts, the engine, the index's path."""
        counts = ", ".join(f"{n} {s}" for s, n in self.counts.items())
        engine = f" on {self.engine}" if self.engine else ""
        return (
            f"gait library {self.folder}: {len(self.rows)} cases ({counts}); {self.computed} "
            f"computed{engine}, {self.reused} reused, {self.wall_time:.1f} s\n"
            f"index: {self.folder / 'index.csv'}"
        )

    def save(self, figure: bool = True) -> Path:
        """Write ``index.csv``, ``library.json`` and (``figure``) ``library.png`` into the
        folder, each through a temporary file; returns the index's path."""
        index = write_text_atomic(self.index_text(), self.folder / "index.csv")
        if figure:
            plot_library(self.rows, self.folder / "library.png")
        text = json.dumps(jsonable(self.summary()), indent=1, allow_nan=False) + "\n"
        write_text_atomic(text, self.folder / MARKER)
        return index

    @classmethod
    def load(cls, folder: str | os.PathLike[str]) -> Library:
        """The library in ``folder`` (its ``library.json`` and ``index.csv``)."""
        path = Path(folder)
        meta = read_json_object(path / MARKER, "pedexo library")
        if meta.get("format") != FORMAT:
            raise InvalidInputError(str(path / MARKER), meta.get("format"), f"{FORMAT!r}")
        try:
            text = (path / "index.csv").read_text(encoding="utf-8")
        except OSError as error:
            raise PedexoError(f"cannot read {path / 'index.csv'}: {error.strerror}") from None
        reader = csv.DictReader(io.StringIO(text))
        rows = [{k: parse_value(k, r.get(k) or "") for k in KINDS} for r in reader]
        return cls(
            folder=path,
            rows=rows,
            options=meta.get("options", {}),
            engine=str(meta.get("engine", "")),
            computed=int(meta.get("computed", 0)),
            reused=int(meta.get("reused", 0)),
            wall_time=float(meta.get("wall_time", 0.0)),
            complete=bool(meta.get("complete", False)),
        )


# -- the verb ------------------------------------------------------------------------------------
def library(
    out: str | os.PathLike[str],
    options: LibraryOptions | None = None,
    *,
    client: Any = None,
    **overrides: Any,
) -> Library:
    """Optimize the gaits of a population of children into the folder ``out`` (see the module).

    Args:
        out: the library folder: new, empty, or a library to resume or extend.
        options: a :class:`LibraryOptions`; ``overrides`` replace its fields (``ages``,
            ``children``, ``speeds``, ``option_sets``, ``stability``, ``workers``, ...).
        client: a :class:`dask.distributed.Client` to run the cases on (left open).

    Returns:
        The :class:`Library`, saved (``index.csv``, ``library.json``, ``library.png``).

    Raises:
        InvalidInputError, OutOfRangeError: bad options or a bad children file, before any
            case runs (a bad child in a good file is a row with the status ``invalid``).
        PedexoError: ``out`` cannot hold a library.
    """
    started = time.perf_counter()
    base = dataclasses.asdict(options) if options is not None else {}
    unknown = set(overrides) - {f.name for f in dataclasses.fields(LibraryOptions)}
    if unknown:
        raise InvalidInputError("option", sorted(unknown)[0], "a field of LibraryOptions")
    opts = LibraryOptions(**{**base, **overrides}).validated()
    cases = plan_cases(
        opts.ages,
        opts.children,
        opts.speeds,
        opts.option_sets,
        snap_to_hole=opts.snap_to_hole,
        stability=opts.stability,
        mujoco=opts.mujoco,
    )
    owned = None  # the scheduler is reached before the folder is made
    if opts.scheduler is not None:
        if client is not None:
            raise InvalidInputError("scheduler", opts.scheduler, "not set when client= is given")
        client = owned = connect(opts.scheduler)
    try:
        return _library(opts, cases, out, client, started)
    finally:
        if owned is not None:
            owned.close()


def _library(
    opts: LibraryOptions,
    cases: list[dict[str, Any]],
    out: str | os.PathLike[str],
    client: Any,
    started: float,
) -> Library:
    """:func:`library` once its options, cases and Dask client are known."""
    folder = LibraryFolder(out)
    result = Library(folder=folder.path, rows=[], options=jsonable(dataclasses.asdict(opts)))
    rows: dict[str, dict[str, Any]] = {}

    def snapshot(figure: bool = False) -> None:
        result.rows = [rows.get(c["name"]) or blank_row(c) for c in cases]
        result.complete = len(rows) == len(cases)
        result.wall_time = time.perf_counter() - started
        result.save(figure=figure)

    try:
        for case in cases:
            row = folder.cached(case, opts.retry_failed)
            if row is not None:
                rows[case["name"]] = row
        todo = [c for c in cases if c["name"] not in rows]
        result.reused = len(rows)
        snapshot()  # the marker first: an interrupted library is still a library
        tqdm = optional_module("tqdm").tqdm
        items = work(cases, {c["name"] for c in todo}, folder.gait_text)
        with engine(opts.workers, None, client, len(items)) as (where, run):
            result.engine = where if todo else ""
            if todo and not opts.quiet:
                print(
                    f"gait library {folder.path}: {len(todo)} cases to run on {where}, "
                    f"{len(rows)} reused",
                    file=sys.stderr,
                    flush=True,
                )
            bar = tqdm(
                total=len(cases),
                initial=len(rows),
                unit="case",
                desc="gait library",
                file=sys.stderr,
                disable=opts.quiet,
                dynamic_ncols=True,
            )
            try:
                _run(todo, items, run, folder, rows, bar, snapshot)
            finally:
                bar.close()
                result.computed = sum(c["name"] in rows for c in todo)
                snapshot(figure=opts.figure and len(rows) == len(cases))
    finally:
        folder.close()
    return result


def _run(
    todo: list[dict[str, Any]],
    items: list[dict[str, Any]],
    run: Engine,
    folder: LibraryFolder,
    rows: dict[str, dict[str, Any]],
    bar: Any,
    snapshot: Callable[[], None],
) -> None:
    """Run the work items (chunks of ``todo``, :mod:`pedexo.library_chunks`) on the engine and
    store each result as it comes (and the index, for its readers, every minute). A failing
    engine (a lost pool or cluster) makes the cases it did not finish ``error`` rows."""
    by_name = {c["name"]: c for c in todo}
    written = time.monotonic()
    results = run(run_chunk, items, _lost)
    try:
        while True:
            try:
                chunk = next(results)
            except StopIteration:
                break
            except Exception as error:
                reason = f"engine failure: {type(error).__name__}: {_one_line(error)}"
                for case in todo:
                    if case["name"] not in rows:
                        rows[case["name"]] = folder.store(case, _error(case, reason))
                        bar.update()
                break
            for result in chunk:
                row = folder.store(by_name[result["row"]["case"]], result)
                rows[row["case"]] = row
                others = sum(r["status"] != "ok" for r in rows.values())
                bar.set_postfix_str(
                    f"{row['case']} {row['status']}; {others} not ok", refresh=False
                )
                bar.update()
            if time.monotonic() - written > 60.0:
                written = time.monotonic()
                snapshot()
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()


class _CallableModule(types.ModuleType):
    """``pedexo.library`` is this module once ``import pedexo.library`` has run, and the
    function before: calling the module calls :func:`library`, so that both work."""

    def __call__(self, *args: Any, **kwargs: Any) -> Library:
        return library(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
