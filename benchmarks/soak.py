#!/usr/bin/env python3
"""Load benchmark: long runs of the node stack, memory over time, missed ticks.

1. Lockstep, ``--lockstep-s`` of sim time (default 3600 s = 1 h), our MPC.
2. Real time at 5 Hz, ``--realtime-s`` (default 600 s = 10 min), our MPC,
   while back-to-back lockstep runs keep the other core busy all along
   (separate DDS domains, so they do not see each other).

Prints per run: steps, wall time, ticks answered, command timeouts at the
plant (a missed tick: no command within the plant's timeout), controller
overruns (solve over its budget), latency median / p99 / max, and each node's
resident memory at the start, after the 60 s warm-up (imports, the solver's
compile), at the end and its peak, sampled every 10 s; growth is end minus
the 60 s value.

    .venv/bin/python benchmarks/soak.py [--lockstep-s 3600] [--realtime-s 600]

Not a test: it takes about 12 minutes here and depends on the machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import domain_id

from wave_mpc_ros.app.bringup import Bringup
from wave_mpc_ros.app.stack import plan
from wave_mpc_ros.bag.bags import decoded

WARM_UP_SAMPLES = 6  # RSS samples (10 s apart) before memory counts as grown
BACKGROUND_RUN_S = 1200.0  # sim time of each background run (about 45 s of wall time)


def run(name: str, bag_dir: Path, duration: float, mode: str, domain: int) -> dict:
    b = Bringup(plan("mpc", mode=mode, duration_s=duration, bag_dir=bag_dir, bag_name=name,
                     overrides={"plant_node": ["command_timeout_s:=0.5" if mode == "realtime"
                                               else "command_timeout_s:=30.0"]}),
                quiet=True, rss_every_s=10.0, env={"ROS_DOMAIN_ID": str(domain)})
    res = b.run()
    diags = decoded(bag_dir / name, ["/diagnostics"]).get("/diagnostics", [])
    last = {kv.key: kv.value for kv in diags[-1][1].status[0].values} if diags else {}
    return {"name": name, "mode": mode, "stats": res.plant_stats, "diag": last,
            "rss": b.rss_trace, "peak": res.peak_rss_mb}


def report(r: dict) -> list[str]:
    s, d = r["stats"], r["diag"]
    lines = [f"{r['name']} ({r['mode']}): {s['steps']} steps = {s['sim_time_s']:.0f} s sim in "
             f"{s['wall_time_s']:.0f} s wall; controller ticks {d.get('ticks', '?')}, "
             f"overruns {d.get('overruns', '?')}, fallbacks {d.get('fallback_ticks', '?')}; "
             f"plant command timeouts (missed ticks) {s['command_timeouts']}; latency median "
             f"{s['latency_ms_median']:.2f} ms, p99 {s['latency_ms_p99']:.2f} ms, max "
             f"{s['latency_ms_max']:.1f} ms"]
    trace = r["rss"]
    if trace:
        nodes = sorted(trace[0][1])
        lines.append(f"  {'node':<20} {'RSS start':>10} {'at 60 s':>8} {'end':>8} {'peak':>8} "
                     f"{'growth':>8}  (MB, {len(trace)} samples every 10 s)")
        for n in nodes:
            values = np.array([t[1].get(n, np.nan) for t in trace])
            values = values[np.isfinite(values)]
            if values.size:
                warm = values[min(WARM_UP_SAMPLES, values.size - 1)]
                lines.append(f"  {n:<20} {values[0]:>10.1f} {warm:>8.1f} {values[-1]:>8.1f} "
                             f"{values.max():>8.1f} {values[-1] - warm:>+8.1f}")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lockstep-s", type=float, default=3600.0)
    parser.add_argument("--realtime-s", type=float, default=600.0)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domains = [domain_id() for _ in range(3)]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        tmpd = Path(tmp)
        print("1/2 lockstep ...", file=sys.stderr, flush=True)
        out.append(run("lockstep_1h", tmpd, args.lockstep_s, "lockstep", domains[0]))
        print("2/2 real time, with a second run beside it ...", file=sys.stderr, flush=True)
        results: dict[str, dict] = {}
        background_runs: list[dict] = []
        rt_done = threading.Event()

        def background() -> None:  # back-to-back lockstep runs until the real-time one ends
            while not rt_done.is_set():
                background_runs.append(run(f"background_{len(background_runs)}", tmpd,
                                           BACKGROUND_RUN_S, "lockstep", domains[1]))

        t = threading.Thread(target=background)
        t.start()
        time.sleep(5.0)  # the background run is up and computing before the real-time one
        results["rt"] = run("realtime_10min", tmpd, args.realtime_s, "realtime", domains[2])
        rt_done.set()
        t.join()
        out.append(results["rt"])
    print(f"Soak test, {os.cpu_count()} cores")
    for r in out:
        print("\n".join(report(r)))
    steps = sum(r["stats"]["steps"] for r in background_runs)
    timeouts = sum(r["stats"]["command_timeouts"] for r in background_runs)
    peak = max(max(r["peak"].values(), default=0.0) for r in background_runs)
    print(f"beside it: {len(background_runs)} back-to-back lockstep runs of {BACKGROUND_RUN_S:g} s "
          f"sim time (the other core busy throughout), {steps} steps, command timeouts "
          f"{timeouts}, peak RSS of any node {peak:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
