"""Where the gait library's work runs (:mod:`pedexo.library`): in this process, in a local
process pool (joblib's loky) or on a Dask cluster.

An engine maps a picklable function over work items and yields the results as they finish
(in any order): ``engine(function, items, on_failure)``. A work item that the engine itself
loses (a Dask worker that died, a cancelled task) yields ``on_failure(item, reason)`` instead;
a failure of the whole engine (a lost pool or cluster) is raised from the iterator. What the
function computes never depends on the engine, nor on the order in which items finish.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import sys
import types
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar, cast

from .errors import InvalidInputError, PedexoError

__all__ = ["CONNECT_TIMEOUT", "Engine", "connect", "cpus", "engine", "optional_module"]

Item = TypeVar("Item")
Out = TypeVar("Out")
Engine = Callable[[Callable[[Any], Any], Sequence[Any], Callable[[Any, str], Any]], Iterator[Any]]
"""``engine(function, items, on_failure)``: the results of ``function(item)`` as they finish."""


def optional_module(module: str) -> types.ModuleType:
    """Import a module of the ``library`` extra, or an ImportError that names the extra."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise ImportError(
            f"{error}; the gait library needs the 'library' extra: pip install 'pedexo[library]'"
        ) from error


CONNECT_TIMEOUT = 10.0
"""Seconds to reach a Dask scheduler before :func:`connect` gives up [s]."""


def connect(address: str) -> Any:
    """A :class:`dask.distributed.Client` of the scheduler at ``address``, or a one-line
    :class:`PedexoError` naming it (a bad address, or no scheduler there within
    :data:`CONNECT_TIMEOUT`), before any file is written."""
    distributed = optional_module("dask.distributed")
    try:
        return distributed.Client(address, set_as_default=False, timeout=CONNECT_TIMEOUT)
    except (OSError, ValueError, TypeError) as error:
        reason = " ".join(str(error).split()) or type(error).__name__
        message = f"cannot connect to the Dask scheduler {address!r}: {reason}"
    hook = sys.unraisablehook  # the half-made client complains as it is collected
    sys.unraisablehook = lambda unraisable: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = hook
    raise PedexoError(message)


def _serial(
    function: Callable[[Item], Out], items: Sequence[Item], on_failure: Callable[[Item, str], Out]
) -> Iterator[Out]:
    for item in items:
        yield function(item)


def _pool(
    function: Callable[[Item], Out],
    items: Sequence[Item],
    on_failure: Callable[[Item, str], Out],
    workers: int,
) -> Iterator[Out]:
    joblib = optional_module("joblib")
    run = joblib.delayed(function)
    parallel = joblib.Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered")
    yield from parallel(run(item) for item in items)


def _dask(
    function: Callable[[Item], Out],
    items: Sequence[Item],
    on_failure: Callable[[Item, str], Out],
    client: Any,
) -> Iterator[Out]:
    distributed = optional_module("dask.distributed")
    futures = client.map(function, items, pure=False)
    by_key = {future.key: item for future, item in zip(futures, items)}
    try:
        for future in distributed.as_completed(futures, loop=client.loop):
            if future.status == "finished":
                yield future.result()
            else:  # a worker died (KilledWorker), the task was cancelled, ...
                error = future.exception() if future.status == "error" else future.status
                yield on_failure(by_key[future.key], f"Dask: {error!r}")
            future.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


def cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def engine(
    workers: int | None, scheduler: str | None, client: Any, count: int
) -> Iterator[tuple[str, Engine]]:
    """(description, engine) for ``count`` work items: ``workers`` local processes (default:
    every CPU; 1: serial, in this process), or the Dask ``client`` or ``scheduler`` address. A
    Dask client made here from ``scheduler`` is closed afterwards; one given is not."""
    if client is None and scheduler is None:
        n = min(workers or cpus(), max(count, 1))
        if n == 1:
            yield "serial", _serial
        else:
            yield f"{n} local processes", lambda f, items, fail: _pool(f, items, fail, n)
        return
    if client is not None and scheduler is not None:
        raise InvalidInputError("scheduler", scheduler, "not set when client= is given")
    owned = None
    if client is None:
        client = owned = connect(cast(str, scheduler))
    try:
        address = getattr(client.scheduler, "address", "")
        yield f"Dask {address}".strip(), lambda f, items, fail: _dask(f, items, fail, client)
    finally:
        if owned is not None:
            owned.close()
