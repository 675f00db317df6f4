#!/usr/bin/env python3
"""Benchmark: several vehicles in one domain, a rogue on the thrusters, a replay that
loses nothing, and real-time bags without a stamp twice, with every core busy.

Each case prints one table; ``--cases`` picks some (default: all):

- ``vehicles``: mpc in ``/rov1`` and pd in ``/rov2``, lockstep, side by side (the
  bringup), each against the same scenario run alone: equal to the bit, only its own
  vehicle's topics in its bag, complete.
- ``rogue``: a node publishing full thrust at 10 Hz on the commands during a pd run,
  lockstep (bitwise against the undisturbed run) and real time (RMS against an
  undisturbed real-time run): samples rejected, samples applied (0 expected).
- ``replay``: ``--replay-bag`` (e.g. rosbag2's 5-file ``wbag`` test bag, 6074
  messages, all stamped within 411 ns) played ``--runs`` times to a reliable
  KEEP_ALL subscriber in another process: messages received of those in the bag.
- ``realtime``: ``--runs`` real-time pd bringups: stamps recorded twice.

    .venv/bin/python benchmarks/vehicles_under_load.py [--duration 240] [--runs 10] \\
        [--replay-bag PATH] [--cases vehicles rogue replay realtime]

Not a test: it takes many minutes and its timing depends on the machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import cpu_hogs, isolate

from wave_mpc_ros.bag.bags import bag_completeness, bag_topics, completeness, decoded, run_from_bag
from wave_mpc_ros.core.runs.metrics import compute_metrics

GLOBAL = ("/diagnostics", "/rosout", "/parameter_events")
ROGUE = """
import rclpy
from std_msgs.msg import Float64MultiArray
rclpy.init()
node = rclpy.create_node("rogue")
pub = node.create_publisher(Float64MultiArray, "/thrusters/cmd", 10)
try:
    while True:
        pub.publish(Float64MultiArray(data=[1.0] * 6))
        rclpy.spin_once(node, timeout_sec=0.1)
except KeyboardInterrupt:
    pass
"""
READER = """
import sys, threading, time
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from wave_mpc_ros.bag.bags import bag_topics
from wave_mpc_ros.nodes.recorder_node import message_class
topics = bag_topics(sys.argv[1])
rclpy.init()
node = rclpy.create_node("keep_all_reader")
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
got = {t: 0 for t in topics}
def take(t):
    def cb(msg):
        got[t] += 1
    return cb
subs = [node.create_subscription(message_class(i.type_name), t, take(t), qos, raw=True)
        for t, i in topics.items()]
print("ready", flush=True)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end and sum(got.values()) < sum(i.count for i in topics.values()):
    rclpy.spin_once(node, timeout_sec=0.05)
print(sum(got.values()), flush=True)
"""


def bringup(tmp: Path, name: str, scenario: str, duration: float, *extra: str
            ) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "wave_mpc_ros.app.cli", "bringup", "--scenario", scenario,
         "--duration", str(duration), "--bag-dir", str(tmp), "--bag-name", name, "--quiet",
         *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen) -> tuple[int, str]:
    out, _ = proc.communicate()
    return proc.returncode, out


def case_vehicles(tmp: Path, duration: float) -> None:
    codes = {ns: finish(bringup(tmp, f"alone{i}", sc, duration, "--namespace", ns))[0]
             for i, (ns, sc) in enumerate((("rov1", "mpc"), ("rov2", "pd")))}  # one by one
    start = time.perf_counter()
    both = {ns: bringup(tmp, f"both{i}", sc, duration, "--namespace", ns)
            for i, (ns, sc) in enumerate((("rov1", "mpc"), ("rov2", "pd")))}
    done = {ns: finish(p) for ns, p in both.items()}
    wall = time.perf_counter() - start
    print(f"\nTwo vehicles side by side, lockstep, {duration:g} s ({wall:.0f} s wall for both)")
    print(f"{'vehicle':<8} {'exit':>4} {'RMS alone':>10} {'RMS both':>9} {'bitwise':>8} "
          f"{'own topics only':>16} {'complete':>9}")
    for i, ns in enumerate(("rov1", "rov2")):
        code, out = done[ns]
        if code != 0 or codes[ns] != 0:
            print(f"/{ns:<7} {code:>4} (alone: {codes[ns]}) {out.strip().splitlines()[-1]}")
            continue
        a, b = (run_from_bag(tmp / f"{k}{i}", namespace=f"/{ns}") for k in ("alone", "both"))
        same = a.state.shape == b.state.shape and bool((a.state == b.state).all()
                                                       and (a.command == b.command).all())
        names = set(bag_topics(tmp / f"both{i}"))
        statement = bag_completeness(tmp / f"both{i}")
        own = all(t.startswith(f"/{ns}/") or t in GLOBAL for t in names) and all(
            w.startswith(f"/{ns}/") for t in GLOBAL
            for w in (statement.get(t) or {}).get("by_publisher", {}))
        print(f"/{ns:<7} {code:>4} {compute_metrics(a).rms_m:>10.4f} "
              f"{compute_metrics(b).rms_m:>9.4f} {'yes' if same else 'NO':>8} "
              f"{'yes' if own else 'NO':>16} "
              f"{'yes' if completeness(tmp / f'both{i}').complete else 'NO':>9}")


def case_rogue(tmp: Path, duration: float) -> None:
    print(f"\nA rogue publishing full thrust at 10 Hz on /thrusters/cmd, pd, {duration:g} s")
    print(f"{'mode':<9} {'RMS alone':>10} {'RMS rogue':>10} {'bitwise':>8} {'rejected':>9} "
          f"{'exit':>4}")
    for mode in ("lockstep", "realtime"):
        code0, _ = finish(bringup(tmp, f"calm_{mode}", "pd", duration, "--mode", mode))
        rogue = subprocess.Popen([sys.executable, "-c", ROGUE], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
        try:
            code, out = finish(bringup(tmp, f"rogue_{mode}", "pd", duration, "--mode", mode))
        finally:
            rogue.terminate()
            rogue.wait()
        if code or code0:
            print(f"{mode:<9} exit {code0}/{code}: {out.strip().splitlines()[-1]}")
            continue
        a, b = run_from_bag(tmp / f"calm_{mode}"), run_from_bag(tmp / f"rogue_{mode}")
        same = a.state.shape == b.state.shape and bool((a.state == b.state).all())
        rejected = completeness(tmp / f"rogue_{mode}").rejections
        n = sum(sum(by.values()) for by in rejected.values())
        print(f"{mode:<9} {compute_metrics(a).rms_m:>10.4f} {compute_metrics(b).rms_m:>10.4f} "
              f"{('yes' if same else 'no') if mode == 'lockstep' else '-':>8} {n:>9} "
              f"{code:>4}")


def case_replay(bag: Path, runs: int) -> None:
    total = sum(t.count for t in bag_topics(bag).values())
    print(f"\nReplay of {bag} ({total} messages) to a reliable KEEP_ALL reader, {runs} runs")
    print(f"{'run':>3} {'received':>9} {'of':>6} {'replay exit':>11} {'wall s':>7}")
    for i in range(runs):
        reader = subprocess.Popen([sys.executable, "-c", READER, str(bag), "120"],
                                  stdout=subprocess.PIPE, text=True)
        assert reader.stdout is not None and reader.stdout.readline().strip() == "ready"
        start = time.perf_counter()
        play = subprocess.run([sys.executable, "-m", "wave_mpc_ros.app.cli", "replay", str(bag),
                               "--quiet", "--wait-for-subscribers", "20"],
                              capture_output=True, text=True)
        got = int(reader.stdout.readline().strip() or 0)
        reader.wait()
        print(f"{i + 1:>3} {got:>9} {total:>6} {play.returncode:>11} "
              f"{time.perf_counter() - start:>7.1f}")


def case_realtime(tmp: Path, runs: int, duration: float) -> None:
    print(f"\nReal-time pd bringups ({duration:g} s): stamps recorded twice")
    print(f"{'run':>3} {'exit':>4} {'/odom':>6} {'/clock':>7} {'/sim/markers':>13}")
    for i in range(runs):
        code, out = finish(bringup(tmp, f"rt{i}", "pd", duration, "--mode", "realtime"))
        if code:
            print(f"{i + 1:>3} {code:>4} {out.strip().splitlines()[-1]}")
            continue
        found = decoded(tmp / f"rt{i}", ["/odom", "/clock", "/sim/markers"])
        twice = {}
        for topic, rows in found.items():
            stamps = [(m.clock if topic == "/clock" else m.header.stamp if topic == "/odom"
                       else m.markers[0].header.stamp) for _, m in rows]
            keys = Counter((s.sec, s.nanosec) for s in stamps)
            twice[topic] = sum(n - 1 for n in keys.values())
        print(f"{i + 1:>3} {code:>4} {twice['/odom']:>6} {twice['/clock']:>7} "
              f"{twice['/sim/markers']:>13}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=["vehicles", "rogue", "replay", "realtime"],
                        choices=("vehicles", "rogue", "replay", "realtime"))
    parser.add_argument("--duration", type=float, default=240.0,
                        help="sim time of the vehicles and rogue runs [s] (default: %(default)s)")
    parser.add_argument("--runs", type=int, default=10,
                        help="replay and real-time runs (default: %(default)s)")
    parser.add_argument("--replay-bag", type=Path, help="the bag of the replay case")
    parser.add_argument("--hogs", type=int, default=os.cpu_count() or 2,
                        help="CPU-bound processes kept running (default: one per core)")
    args = parser.parse_args()
    isolate()
    with cpu_hogs(args.hogs), tempfile.TemporaryDirectory() as tmp:
        print(f"{args.hogs} CPU-bound processes beside every case; ROS_DOMAIN_ID="
              f"{os.environ['ROS_DOMAIN_ID']}")
        if "vehicles" in args.cases:
            case_vehicles(Path(tmp), args.duration)
        if "rogue" in args.cases:
            case_rogue(Path(tmp), min(args.duration, 60.0))
        if "replay" in args.cases:
            if args.replay_bag is None:
                print("\nreplay: skipped (no --replay-bag)")
            else:
                case_replay(args.replay_bag, args.runs)
        if "realtime" in args.cases:
            case_realtime(Path(tmp), args.runs, 10.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
