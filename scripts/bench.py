"""Benchmarks of pedexo: prints the median time of each case (run: python scripts/bench.py).

Speed targets of the issues are printed beside the medians; nothing here asserts. Pass case
name prefixes to run a subset, e.g. ``python scripts/bench.py urdf dynamics``.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

Case = tuple[str, Callable[[], object], str]


def median_time(fn: Callable[[], object], *, min_time: float = 0.2, max_runs: int = 100000) -> float:
    """Median wall time of one call [s], over batches sized to take ~1 ms each."""
    fn()
    start = time.perf_counter()
    fn()
    once = max(time.perf_counter() - start, 1e-7)
    batch = max(1, int(1e-3 / once))
    samples: list[float] = []
    spent = 0.0
    while (spent < min_time or len(samples) < 5) and len(samples) * batch < max_runs:
        start = time.perf_counter()
        for _ in range(batch):
            fn()
        elapsed = time.perf_counter() - start
        samples.append(elapsed / batch)
        spent += elapsed
    return statistics.median(samples)


def urdf_cases() -> list[Case]:
    import pedexo

    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    return [("urdf: build_urdf (8-year-old)", lambda: pedexo.build_urdf(child, fit), "<= 50 ms")]


SECTIONS: dict[str, Callable[[], list[Case]]] = {
    "urdf": urdf_cases,
}


def _format(seconds: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:8.2f} {unit}"
    return f"{seconds / 1e-9:8.1f} ns"


def main(argv: list[str]) -> int:
    wanted = argv or list(SECTIONS)
    np.random.seed(0)
    print(f"{'case':56s} {'median':>11s}  target")
    for name, make_cases in SECTIONS.items():
        if not any(name.startswith(w) or w.startswith(name) for w in wanted):
            continue
        for label, fn, target in make_cases():
            print(f"{label:56s} {_format(median_time(fn)):>11s}  {target}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
