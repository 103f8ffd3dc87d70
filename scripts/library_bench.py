"""Benchmark of the gait library: one 30-gait library (ages 6-11 × the five speed groups) on
each engine: serial, a local pool of 2 processes, and a Dask LocalCluster of 2 worker
processes (1 thread each). Prints per engine the library's wall time (the cluster's start
apart), the median and total of the cases' own wall times, the speed-up over the sum of the
cases and the statuses, and checks that every engine gives the serial rows. The machine's load
average is printed too: other processes on the cores slow every engine down.

Run: ``.venv/bin/python scripts/library_bench.py [engines=serial,pool,dask] [ages=6,7,...]
[speeds=all|Free,...] [mode=device|point|paper]`` (the issue's target: <= 30 s for the 30 gaits
on 2 cores; ``mode``: the one option set's, default device, the library's default).
"""

from __future__ import annotations

import logging
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pedexo
from pedexo.library import Library, library

TIMES = {"wall_time", "optimize_time", "stability_time"}


def report(name: str, lib: Library, wall: float, extra: str = "") -> None:
    times = [r["wall_time"] for r in lib.rows if r["wall_time"] is not None]
    counts = ", ".join(f"{n} {s}" for s, n in lib.counts.items())
    print(
        f"{name:>8s} {wall:8.1f} {statistics.median(times):8.2f} {sum(times):8.1f} "
        f"{sum(times) / wall:6.2f}  {counts}{extra}",
        flush=True,
    )


def same(a: Library, b: Library) -> str:
    worst = 0.0
    for x, y in zip(a.rows, b.rows):
        for key, value in x.items():
            other = y[key]
            if key in TIMES:
                continue
            if isinstance(value, float) and isinstance(other, float):
                worst = max(worst, abs(value - other) / max(1.0, abs(value)))
            elif value != other:
                return f"  (differs from serial in {x['case']}: {key})"
    return f"  (= serial, largest relative difference {worst:.1e})"


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv)
    engines = args.get("engines", "serial,pool,dask").split(",")
    ages = tuple(float(a) for a in args.get("ages", "6,7,8,9,10,11").split(","))
    speeds = pedexo.SPEEDS if args.get("speeds", "all") == "all" else args["speeds"].split(",")
    mode = args.get("mode", "device")
    cases = len(ages) * len(speeds)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(
        f"{cases} gaits ({len(ages)} ages x {len(speeds)} speeds, {mode} mode) on "
        f"{os.cpu_count()} CPUs; "
        f"load average {load}"
    )
    print(f"{'engine':>8s} {'wall [s]':>8s} {'median':>8s} {'sum':>8s} {'x':>6s}  statuses")
    option_sets = ({"name": mode, "mode": mode},)
    options = {"ages": ages, "speeds": tuple(speeds), "option_sets": option_sets, "quiet": True}
    serial = None
    with tempfile.TemporaryDirectory(prefix="library_bench.") as root:
        for engine in engines:
            out = Path(root) / engine
            extra = ""
            if engine == "dask":
                from dask.distributed import LocalCluster

                clock = time.perf_counter()
                cluster = LocalCluster(
                    n_workers=2,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                extra = f"; cluster start {time.perf_counter() - clock:.1f} s"
                try:
                    start = time.perf_counter()
                    lib = library(out, scheduler=cluster.scheduler_address, **options)
                    wall = time.perf_counter() - start
                finally:
                    cluster.close()
            else:
                start = time.perf_counter()
                lib = library(out, workers=1 if engine == "serial" else 2, **options)
                wall = time.perf_counter() - start
            if serial is None and engine == "serial":
                serial = lib
            elif serial is not None:
                extra += same(serial, lib)
            report(engine, lib, wall, extra)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average at the end {load}; median: of the cases' own wall times on their worker")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
