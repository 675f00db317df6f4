#!/usr/bin/env python3
"""Benchmark: does the recorder keep every sample when the machine is busy?

Runs the lockstep stack (default: our MPC on Table II, 240 s of sim time)
``--runs`` times one after the other while ``--hogs`` CPU-bound processes
(default: one per core) keep every core busy, and prints one row per run:
samples the stack published against samples in the bag, per topic, from the
bag's own completeness statement and the plant's published counts, and the
run's metrics, so a lost sample shows as a changed number too.

    .venv/bin/python benchmarks/recording_under_load.py [--runs 10] [--scenario mpc]

Not a test: it takes minutes and its timing depends on the machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import cpu_hogs, isolate

from wave_mpc_ros.app.bringup import Bringup
from wave_mpc_ros.app.stack import SCENARIOS, plan

STREAMS = ("/odom", "/clock", "/sim/wave_state", "/sim/applied_command", "/thrusters/cmd",
           "/controller/status")



def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="lockstep runs (default: %(default)s)")
    parser.add_argument("--scenario", default="mpc", choices=sorted(SCENARIOS),
                        help="default: %(default)s")
    parser.add_argument("--duration", type=float, default=240.0,
                        help="sim time per run [s] (default: %(default)s)")
    parser.add_argument("--hogs", type=int, default=os.cpu_count() or 2,
                        help="CPU-bound processes kept running (default: one per core)")
    args = parser.parse_args()
    isolate()
    rows = []
    with cpu_hogs(args.hogs), tempfile.TemporaryDirectory() as tmp:
            for i in range(args.runs):
                print(f"run {i + 1}/{args.runs} ({args.scenario}, {args.duration:g} s, "
                      f"{args.hogs} CPU hogs) ...", file=sys.stderr, flush=True)
                start = time.perf_counter()
                run = Bringup(plan(args.scenario, duration_s=args.duration, bag_dir=Path(tmp),
                                   bag_name=f"run{i}"), quiet=True).run()
                rows.append((i + 1, time.perf_counter() - start, run))
    short = [t.rsplit("/", 1)[-1] for t in STREAMS]
    rms = "RMS 3-D" if plan(args.scenario, record=False).model == "3d" else "RMS 2-D"
    head = (f"{'run':>3} {'wall s':>7} " + " ".join(f"{s:>16}" for s in short)
            + f" {'complete':>8} {rms:>8} {'paper':>7}")
    print(f"Recording under load: {args.scenario}, {args.duration:g} s lockstep, "
          f"{args.hogs} CPU hogs on {os.cpu_count()} cores; recorded/published samples")
    print(head)
    print("-" * len(head))
    complete = 0
    for i, wall, run in rows:
        rec = run.recording
        cells = []
        for t in STREAMS:
            got, exp = rec.rows.get(t, (0, None)) if rec else (0, None)
            cells.append(f"{got}/{exp if exp is not None else '?'}")
        ok = rec is not None and rec.complete
        complete += ok
        m = run.metrics
        print(f"{i:>3} {wall:>7.1f} " + " ".join(f"{c:>16}" for c in cells)
              + f" {'yes' if ok else 'NO':>8} {m.rms_m if m else float('nan'):>8.4f} "
              f"{m.paper_metric_m if m else float('nan'):>7.3f}")
    for i, _wall, run in rows:
        for problem in (run.recording.problems if run.recording else ["no completeness"]):
            print(f"run {i}: {problem}")
    print(f"{complete} of {len(rows)} runs recorded every published sample on every topic "
          f"(all {len(rows[0][2].recording.rows) if rows and rows[0][2].recording else '?'} "
          "topics checked, the columns above are the streams)")
    return 0 if complete == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
