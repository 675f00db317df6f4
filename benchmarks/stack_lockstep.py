#!/usr/bin/env python3
"""Benchmark: the Table II scenario through the ROS 2 node stack in lockstep.

Runs each scenario (default: drift, pd, mpc and mpc_sensors, 240 s of sim
time) with `wave-mpc bringup` one after the other in this one invocation, and
prints one table: wall time, real-time factor, per-step latency (the plant's
sample published -> command received, measured by the plant) median and p99,
and peak memory (VmHWM) of every node process. With sensors (``*_sensors``)
the latency is the whole chain: sensor messages -> state_estimator_node ->
odometry -> controller -> command, which must fit the 5 Hz tick (200 ms); the
estimator's own compute per odometry is a column of its own; with the buoy's
prediction (``realistic``) so is the predictor's fit per update (from its
``/diagnostics`` in the bag), which runs beside the tick at 1 Hz. A second table
gives each node's CPU time per step while the plant stepped, beside the wall time
per step: where a step's time goes. ``--executors events single`` runs each scenario
with the nodes' default executors and again with ``WAVE_MPC_EXECUTOR=single`` (every
node on rclpy's SingleThreadedExecutor), rows side by side. ``--repeat N`` runs the
whole list N times, one round after the other (so a change in the machine's speed
meets every row alike), and adds a table of each row's RTF over the rounds.

    .venv/bin/python benchmarks/stack_lockstep.py [--scenarios pd mpc] [--duration 240]
        [--executors events single] [--repeat N]

Not a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import isolate

from wave_mpc_ros.app.bringup import Bringup
from wave_mpc_ros.app.stack import SCENARIOS, plan
from wave_mpc_ros.bag.bags import decoded
from wave_mpc_ros.nodes.runtime import EXECUTOR_ENV


def fit_ms(bag: Path) -> tuple[float, float]:
    """(median, p99) [ms] of the wave predictor's fits, from its /diagnostics."""
    ms = [float(kv.value) for _, msg in decoded(bag, ["/diagnostics"]).get("/diagnostics", [])
          for status in msg.status if "wave prediction" in status.name
          for kv in status.values if kv.key == "fit_ms"]
    if not ms:
        return float("nan"), float("nan")
    return float(np.median(ms)), float(np.percentile(ms, 99))


def run_one(args: argparse.Namespace, tmp: str, scenario: str, executor: str,
            label: str) -> tuple:
    """One bringup of ``scenario`` with ``executor``: the row's raw figures."""
    print(f"running {label} ({args.duration:g} s sim time) ...", file=sys.stderr, flush=True)
    os.environ[EXECUTOR_ENV] = executor  # the bringup's children inherit it
    start = time.perf_counter()
    run = Bringup(plan(scenario, duration_s=args.duration, bag_dir=Path(tmp),
                       bag_name=label.replace(" ", "_").replace("#", "")), quiet=True).run()
    total = time.perf_counter() - start
    return (label, scenario, total, run.plant_stats, run.peak_rss_mb, run.first_solve_ms,
            run.estimator, fit_ms(run.bag), run.cpu_ms_per_step)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["drift", "pd", "mpc", "mpc_sensors"],
                        choices=sorted(SCENARIOS))
    parser.add_argument("--duration", type=float, default=240.0)
    parser.add_argument("--executors", nargs="+", default=["events"],
                        choices=["events", "single"],
                        help="WAVE_MPC_EXECUTOR of each run (default: %(default)s)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="rounds over the whole list (default: %(default)s)")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    isolate()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for round_ in range(1, args.repeat + 1):
            for scenario in args.scenarios:
                for executor in args.executors:
                    base = scenario if args.executors == ["events"] else f"{scenario} {executor}"
                    label = base if args.repeat == 1 else f"{base} #{round_}"
                    rows.append(run_one(args, tmp, scenario, executor, label))
    nodes = ["wave_spectrum_node", "plant_node", "recorder_node", "controller",
             "state_estimator_node", "wave_predictor_node", "buoy_node"]
    short = ["spectrum", "plant", "recorder", "controller", "estimator", "predictor", "buoy"]
    width = max([11] + [len(r[0]) for r in rows])  # the scenario column
    head = (f"{'scenario':<{width}} {'steps':>6} {'wall s':>7} {'incl. start':>11} {'RTF':>7} "
            f"{'1st solve':>10} {'lat p50 ms':>10} {'lat p99 ms':>10} {'est p50 ms':>10} "
            f"{'est p99 ms':>10} {'fit p50 ms':>10} {'fit p99 ms':>10} "
            + " ".join(f"{n:>10}" for n in short))
    print(f"Lockstep stack on Table II, {args.duration:g} s sim time; peak RSS per node in MB; "
          f"{os.cpu_count()} cores")
    print(head)
    print("-" * len(head))
    nan = float("nan")

    def per_node(values: dict[str, float], scenario: str) -> list[float]:
        """``values`` in the columns' order (the controller: the scenario's)."""
        names = [SCENARIOS[scenario] if n == "controller" else n for n in nodes]
        return [values.get(n, nan) for n in names]

    for label, scenario, total, s, rss, first, est, fit, _ in rows:
        mem = per_node(rss, scenario)
        print(f"{label:<{width}} {s['steps']:>6} {s['wall_time_s']:>7.1f} {total:>11.1f} "
              f"{s['real_time_factor']:>7.1f} {first:>10.2f} "
              f"{s['latency_ms_median']:>10.2f} {s['latency_ms_p99']:>10.2f} "
              f"{est.get('compute_ms_median', nan):>10.2f} {est.get('compute_ms_p99', nan):>10.2f} "
              f"{fit[0]:>10.2f} {fit[1]:>10.2f} "
              + " ".join(f"{m:>10.0f}" for m in mem))
    print("wall s: first odometry to last sample; incl. start: the whole bringup (process "
          "start, discovery, shutdown, reading the bag); latency: the plant's sample "
          "published -> command received at the plant (with sensors: through the estimator); "
          "est: the estimator's compute per odometry (the step's updates + prediction); "
          "fit: the wave predictor's fit per update (1 Hz, beside the tick); "
          "1st solve: the controller's solve time on the run's "
          "first tick [ms] (its solver compiled and primed on the sea before).")
    print()
    print(f"CPU time per plant step [ms] (user + system, from /proc, while the plant "
          f"stepped), per node; wall: wall time per step; {os.cpu_count()} cores")
    head = (f"{'scenario':<{width}} {'wall':>7} {'all CPU':>8} "
            + " ".join(f"{n:>10}" for n in short))
    print(head)
    print("-" * len(head))
    for label, scenario, _, s, _, _, _, _, cpu in rows:
        per = per_node(cpu, scenario)
        wall = 1e3 * s["wall_time_s"] / s["steps"] if s.get("steps") else nan
        print(f"{label:<{width}} {wall:>7.1f} {sum(cpu.values()):>8.1f} "
              + " ".join(f"{c:>10.1f}" for c in per))
    if args.repeat > 1:
        print()
        print(f"RTF over {args.repeat} rounds (one after the other)")
        head = f"{'scenario':<{width}} {'min':>7} {'median':>7} {'max':>7}"
        print(head)
        print("-" * len(head))
        rtf: dict[str, list[float]] = {}  # a row's label without its round
        for label, _, _, s, *_ in rows:
            rtf.setdefault(label.rsplit(" #", 1)[0], []).append(s["real_time_factor"])
        for base, values in rtf.items():
            print(f"{base:<{width}} {min(values):>7.1f} {float(np.median(values)):>7.1f} "
                  f"{max(values):>7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
