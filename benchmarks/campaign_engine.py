#!/usr/bin/env python3
"""Benchmark: a campaign's runs on the execution layer (Dask), side by side in one run.

The same runs (NDBC 46050 records x pd-tuned and our MPC, 240 s each) three
ways: one after another in this process (no engine), then on the embedded Dask
cluster with 1 and with 2 worker processes. Prints one table: wall time, the
cluster's start-up, runs per hour per core, the speed-up from 1 to 2 workers,
the engine's overhead per run (the mean gap between one run's end and the next
one's start on the same worker: scheduling, transfer, storing; against a run's
mean compute), how long a worker idled at the end, and the peak memory (RSS) of each worker process.

    .venv/bin/python benchmarks/campaign_engine.py [--records 12] [--duration 240]

Not a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from wave_mpc_ros.core.sea.buoy import parse_time
from wave_mpc_ros.studies.campaign import (
    RunSpec,
    Store,
    archive_records,
    code_version,
    cost_of,
    run_one,
    warm_worker,
)
from wave_mpc_ros.studies.engine import run_jobs

ARCHIVE = Path(__file__).resolve().parents[1] / "data" / "buoy" / "ndbc_46050" / "46050.data_spec"


class ChildMemory:
    """Peak RSS of each child process of this one (the engine's workers), sampled."""

    def __init__(self, period_s: float = 0.2) -> None:
        self.peak: dict[int, int] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(period_s,), daemon=True)

    def _run(self, period_s: float) -> None:
        me = psutil.Process()
        while not self._stop.is_set():
            for p in me.children(recursive=True):
                with contextlib.suppress(psutil.Error):  # a process gone meanwhile
                    self.peak[p.pid] = max(self.peak.get(p.pid, 0), p.memory_info().rss)
            time.sleep(period_s)

    def __enter__(self) -> ChildMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def on_engine(specs: list[RunSpec], workers: int) -> tuple[float, float, list[dict],
                                                          dict[int, int]]:
    """The runs on an embedded cluster of ``workers``, stored as a campaign stores them:
    (wall, start-up, results, peak RSS per child process)."""
    up = [0.0]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, ChildMemory() as mem:
        store = Store(Path(tmp) / "c.sqlite")
        results = run_jobs(run_one, [(s,) for s in specs], workers=workers,
                           cost=[cost_of(s) for s in specs],
                           on_start=lambda _: up.__setitem__(0, time.perf_counter() - t0),
                           on_result=lambda i, r: store.put(specs[i], r), warm=warm_worker)
        wall = time.perf_counter() - t0
        store.close()
    return wall, up[0], results, mem.peak


def gaps(results: list[dict]) -> tuple[float, float]:
    """(mean gap between one run's end and the next run's start on the same worker:
    the engine's cost per run; the longest time a worker sat idle at the end)."""
    by: dict[int, list[dict]] = {}
    for r in results:
        by.setdefault(r["pid"], []).append(r)
    between, last = [], []
    for rs in by.values():
        rs.sort(key=lambda r: r["started_unix"])
        between += [b["started_unix"] - a["ended_unix"] for a, b in itertools.pairwise(rs)]
        last.append(rs[-1]["ended_unix"])
    return (sum(between) / len(between) if between else 0.0), max(last) - min(last)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=12)
    parser.add_argument("--duration", type=float, default=240.0)
    args = parser.parse_args()

    times = archive_records(ARCHIVE, parse_time("2024-04-30T00:00"))[:args.records]
    version = code_version()
    specs = [RunSpec(str(ARCHIVE), t.strftime("%Y-%m-%dT%H:%M"), c, 128.0, 0, args.duration,
                     0.25, version) for t in times for c in ("pd-tuned", "mpc")]
    specs.sort(key=lambda s: -cost_of(s))  # longest first, as the engine submits them
    run_one(specs[1])  # this process's kernels loaded before its timing

    rows = []
    start = time.perf_counter()
    compute = [run_one(s)["wall_s"] for s in specs]
    rows.append(("in-process loop", 1, time.perf_counter() - start, 0.0, sum(compute), 0.0,
                 0.0, {}))
    for workers in (1, 2):
        wall, up, results, peak = on_engine(specs, workers)
        gap, tail = gaps(results)
        rows.append((f"Dask, {workers} worker(s)", workers, wall, up,
                     sum(r["wall_s"] for r in results), gap, tail, peak))

    n = len(specs)
    print(f"{n} runs ({len(times)} records x pd-tuned, mpc; {args.duration:g} s each; "
          f"longest first), this machine ({psutil.cpu_count()} cores)\n")
    head = (f"{'how':<20} {'wall [s]':>9} {'start-up [s]':>12} {'runs/h/core':>12} "
            f"{'compute/run [s]':>15} {'engine gap/run':>18} {'end idle [s]':>12} "
            f"{'worker RSS peak [MiB]':>22}")
    print(head)
    print("-" * len(head))
    for how, workers, wall, up, comp, gap, tail, peak in rows:
        per_run = comp / n
        workers_rss = sorted(v / 2**20 for v in peak.values() if v > 150 * 2**20)
        rss = ", ".join(f"{v:.0f}" for v in workers_rss) or "—"
        print(f"{how:<20} {wall:>9.1f} {up:>12.1f} {3600 * n / (wall * workers):>12.0f} "
              f"{per_run:>15.3f} {f'{1e3 * gap:.1f} ms ({100 * gap / per_run:.2f} %)':>18} "
              f"{tail:>12.2f} {rss:>22}")
    one, two = rows[1][2], rows[2][2]
    print(f"\nspeed-up 1 -> 2 workers: {one / two:.2f}x (wall, start-up included); "
          f"{(one - rows[1][3]) / (two - rows[2][3]):.2f}x without the start-up")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
