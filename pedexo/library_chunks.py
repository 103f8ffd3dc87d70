"""Warm starts of the gait library (:mod:`pedexo.library`): which cases are solved together,
and from which solved neighbour each case starts.

The cases are grouped by option set and speed group (a neighbour of another speed group tracks
another reference: starting from it is slower than a cold start, see
:meth:`~pedexo.gait.GaitProblem.solve`), ordered by the child's size (height, then mass, then
age) and cut into *chunks* of at most :data:`CHUNK_SIZE` consecutive cases, as even as
possible. A chunk is one work item of the library's engine, run in one process (which builds
the NLP once per problem structure and reuses it, :mod:`pedexo.gait.problem`): its first case
is solved cold (from the reference gait), every later one warm, from the case of the chunk
solved before it that is nearest in age, height and mass (:func:`distance`). A warm start
converges to the cold start's gait, to the solver's tolerance, in about half the iterations.

The chunks go to the engine fastest speed group first, since those solves are the longest (the
30 census cases: 11-26 iterations a case from Very Slow to Free, 34-209 at Fast, 150-330 at
Very Fast). Started last, the largest chunk would leave one worker alone with it at the end.

**Determinism.** The chunks follow from the list of cases alone: not from the engine, the
number of workers or the order in which chunks finish; a chunk runs its cases in order, so a
case starts from the same neighbour on every engine and gives the same gait, bit for bit. A
resumed library keeps its chunks too: a chunk's cases taken from the cache are not solved
again, their gait files travel with the chunk, and the others start from the neighbours of an
uninterrupted run (a neighbour always starts a solve from its gait file's numbers).
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from .errors import PedexoError
from .fitting.child import Child
from .gait.gait import Gait
from .gait.schwartz import SPEEDS
from .library_index import run_case

__all__ = ["CHUNK_SIZE", "SCALES", "distance", "features", "plan_chunks", "run_chunk", "work"]

CHUNK_SIZE = 3
"""Most cases in a chunk: one cold solve and up to two warm ones. Smaller chunks spread a small
library over more processes, larger ones start more cases warm (30 cases on 2 processes: 3 is
fastest)."""

SCALES = {"age": 1.0, "height": 0.06, "mass": 4.0}
"""Scales of the neighbour distance: a year of age, and about a year's growth in height [m]
and mass [kg] of the census children (Table 1)."""


def features(case: Mapping[str, Any]) -> dict[str, float]:
    """The child's age [yr], height [m] and mass [kg], those that are known numbers (a census
    child: Table 1's means at its age)."""
    values = dict(case["child"])
    if case["source"] == "census":
        try:
            child = Child.from_age(values["age"])
        except PedexoError:  # an invalid case: no neighbour
            return {}
        values = {"age": child.age, "height": child.height, "mass": child.mass}
    known = {}
    for name in SCALES:
        value = values.get(name)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            known[name] = float(value)
    return known


def distance(a: Mapping[str, float], b: Mapping[str, float]) -> float:
    """The distance of two children's :func:`features`, each difference divided by its
    :data:`SCALES` entry (over what both have; ``inf`` when nothing)."""
    common = [name for name in SCALES if name in a and name in b]
    if not common:
        return math.inf
    return math.sqrt(sum(((a[n] - b[n]) / SCALES[n]) ** 2 for n in common))


def plan_chunks(cases: Sequence[Mapping[str, Any]]) -> list[list[int]]:
    """The chunks of ``cases`` (see the module) as lists of indices into ``cases``, each in its
    solve order; the chunks ordered by their speed group, fastest first, then by their first
    case in ``cases``."""
    groups: dict[tuple[str, str], list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault((case["option_set"], case["speed"]), []).append(i)
    chunks = []
    for members in groups.values():
        size = [features(cases[i]) for i in members]

        def order(k: int, size: list[dict[str, float]] = size, members: list[int] = members):
            f = size[k]
            return (*(f.get(n, math.inf) for n in ("height", "mass", "age")), members[k])

        ordered = [members[k] for k in sorted(range(len(members)), key=order)]
        count = -(-len(ordered) // CHUNK_SIZE)
        small, extra = divmod(len(ordered), count)
        start = 0
        for c in range(count):
            end = start + small + (c < extra)
            chunks.append(ordered[start:end])
            start = end
    return sorted(chunks, key=lambda chunk: (-_speed_rank(cases[chunk[0]]["speed"]), min(chunk)))


def _speed_rank(speed: object) -> int:
    """The place of a speed group in :data:`~pedexo.gait.SPEEDS` (slowest 0; -1: not one)."""
    return SPEEDS.index(speed) if speed in SPEEDS else -1


def nearest(case: Mapping[str, Any], solved: Sequence[tuple[Mapping[str, Any], Gait]]) -> int:
    """The index in ``solved`` of the case nearest to ``case`` (the earliest of equals), or -1
    when none is comparable."""
    mine = features(case)
    best, chosen = math.inf, -1
    for k, (other, _) in enumerate(solved):
        d = distance(mine, features(other))
        if d < best:
            best, chosen = d, k
    return chosen


def work(
    cases: Sequence[Mapping[str, Any]],
    todo: set[str],
    gait_text: Callable[[str], str | None],
) -> list[dict[str, Any]]:
    """The work items of a library run: one per chunk that holds a case in ``todo`` (names),
    with the chunk's cases, which of them to run, and the gait files' text of its cases taken
    from the cache (``gait_text(name)``; ``None``: no gait) that a case to run may start from."""
    items = []
    for chunk in plan_chunks(cases):
        names = [cases[i]["name"] for i in chunk]
        if not todo.intersection(names):
            continue
        runs = [name in todo for name in names]
        last = max(k for k, run in enumerate(runs) if run)
        gaits = {}
        for name, run in zip(names[:last], runs[:last]):
            text = None if run else gait_text(name)
            if text is not None:
                gaits[name] = text
        items.append({"cases": [dict(cases[i]) for i in chunk], "run": runs, "gaits": gaits})
    return items


def run_chunk(item: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run a work item of :func:`work` wherever it is sent: the results of
    :func:`~pedexo.library_index.run_case` of its cases to run, in order, each started from
    its nearest solved predecessor of the chunk (``None``: cold)."""
    solved: list[tuple[Mapping[str, Any], Gait]] = []
    results = []
    for case, run in zip(item["cases"], item["run"]):
        if run:
            k = nearest(case, solved)
            start = (solved[k][0]["name"], solved[k][1]) if k >= 0 else None
            result = run_case(case, start)
            results.append(result)
            text = result["gait"]
        else:
            text = item["gaits"].get(case["name"])
        if text is not None:
            # a warm start reads the neighbour's numbers as its gait file holds them
            with contextlib.suppress(PedexoError, ValueError):
                solved.append((case, Gait.from_dict(json.loads(text), case["name"])))
    return results
