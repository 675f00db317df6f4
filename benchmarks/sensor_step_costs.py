#!/usr/bin/env python3
"""Benchmark: where a 0.2 s step of the 6-DOF chain with instruments spends its time.

Two tables in one run:

1. In one process, no ROS: per 0.2 s step of our vLBV300 on Table II from 45 deg
   (constant 10 % thrust, realistic 6-DOF instruments), the plant's step, the
   instruments' sampling, the step's measurements to the bytes the plant publishes
   and back as the estimator reads them (``interfaces.measurement_to_cdr`` /
   ``cdr_to_measurement``), beside them the same through rclpy's message objects
   (``measurement_to_msg`` / ``msg_to_measurement``), and :class:`StationEKF3D`'s
   updates and prediction (mean ms per step).
2. rclpy's cost per message: a publisher and a subscriber in one process (8 topics,
   a 20-value Float64MultiArray), received in batches of 25 as a step's sensor
   messages are, with each executor rclpy has (the stack's nodes use the
   EventsExecutor: ``nodes.runtime.make_executor``), through a plain subscription and
   through the plant's and the recorder's kind, which hands the callback each
   sample's ``MessageInfo`` too (``nodes.runtime.InfoSubscription``).

    .venv/bin/python benchmarks/sensor_step_costs.py [--steps 300] [--messages 4000]

Not a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import isolate


def step_costs(steps: int) -> dict[str, float]:
    """Mean ms per 0.2 s step of each part (see the module docstring)."""
    from wave_mpc_ros.core.runs.paper import table2_sea
    from wave_mpc_ros.core.sensing.estimator3d import StationEKF3D, warm_up
    from wave_mpc_ros.core.sensing.sensors3d import SensorSimulator3D, SensorSuite3D, step_truth6
    from wave_mpc_ros.core.vehicle.plants3d import SixDofPlant
    from wave_mpc_ros.core.vehicle.six_dof import state_at
    from wave_mpc_ros.nodes import interfaces as itf

    sea = table2_sea()
    sea = sea.with_(direction_rad=sea.direction_rad + math.radians(45.0))
    plant = SixDofPlant(sea)
    warm_up()
    sim = SensorSimulator3D(SensorSuite3D(), plant.field, seed=1)
    ekf = StationEKF3D(SensorSuite3D())
    ekf.set_sea(sea)
    state, u = state_at((0.0, 0.0, -15.0, 0.0)), np.full(6, 0.1)
    plant.step(0.0, state, u, 0.2)  # compiled here, not in the first timed step (no cache yet)
    plant.reset()
    ekf.reset(0.0, state)
    spent = dict.fromkeys(("plant step", "instruments", "to bytes", "from bytes",
                           "to rclpy objects", "from rclpy objects", "6-DOF filter"), 0.0)
    per_step = 0
    for k in range(steps):
        t0, t1 = 0.2 * k, 0.2 * (k + 1)
        a = time.perf_counter()
        nxt = plant.step(t0, state, u, 0.2)
        b = time.perf_counter()
        ms = sim.sample(t0, t1, step_truth6(plant.derivative, t0, t1, state, nxt,
                                            plant.thrusters.set_point(u)))
        c = time.perf_counter()
        raw = [(m.kind, itf.measurement_to_cdr(m)) for m in ms]
        d = time.perf_counter()
        [itf.cdr_to_measurement(kind, data, "3d") for kind, data in raw]
        e = time.perf_counter()
        msgs = [(m.kind, itf.measurement_to_msg(m)) for m in ms]
        f = time.perf_counter()
        [itf.msg_to_measurement(kind, msg, "3d") for kind, msg in msgs]
        g = time.perf_counter()
        ekf.command(t0, u)
        for m in ms:
            ekf.feed(m)
        ekf.estimate(t1)
        h = time.perf_counter()
        for key, dt in zip(spent, (b - a, c - b, d - c, e - d, f - e, g - f, h - g),
                           strict=True):
            spent[key] += dt
        per_step += len(ms)
        state = nxt
    out = {key: 1e3 * v / steps for key, v in spent.items()}
    out["messages per step"] = per_step / steps
    return out


def message_cost_us(executor: str, n: int, with_info: bool = False) -> float:
    """rclpy's µs per message, publish to callback (see the module docstring)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    from wave_mpc_ros.nodes.runtime import StackNode

    rclpy.init()
    try:
        pub_node, sub_node = rclpy.create_node("bench_pub"), StackNode("bench_sub")
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST)
        got = [0]

        def received(_msg: Float64MultiArray) -> None:
            got[0] += 1

        def received_with_info(_msg: Float64MultiArray, _info: object) -> None:
            got[0] += 1

        for i in range(8):
            if with_info:
                sub_node.create_draining_subscription(Float64MultiArray, f"bench{i}",
                                                      received_with_info, qos, with_info=True)
            else:
                sub_node.create_subscription(Float64MultiArray, f"bench{i}", received, qos)
        pubs = [pub_node.create_publisher(Float64MultiArray, f"bench{i}", qos)
                for i in range(8)]
        if executor == "events":
            from rclpy.experimental.events_executor import EventsExecutor

            ex = EventsExecutor()
        else:
            ex = SingleThreadedExecutor()
        ex.add_node(sub_node)
        deadline = time.monotonic() + 10.0
        while any(p.get_subscription_count() == 0 for p in pubs) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        msg = Float64MultiArray(data=[1.0] * 20)
        start = time.perf_counter()
        for i in range(n):
            pubs[i % 8].publish(msg)
            if i % 25 == 24:
                while got[0] < i + 1:
                    ex.spin_once(timeout_sec=0.1)
        return 1e6 * (time.perf_counter() - start) / n
    finally:
        rclpy.shutdown()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="0.2 s steps (default: %(default)s)")
    parser.add_argument("--messages", type=int, default=4000,
                        help="messages per executor (default: %(default)s)")
    args = parser.parse_args()
    isolate()
    costs = step_costs(args.steps)
    print(f"One 0.2 s step of the 6-DOF chain with realistic instruments, in one process, "
          f"mean of {args.steps} steps; {os.cpu_count()} cores")
    for key, value in costs.items():
        unit = "" if key == "messages per step" else " ms"
        print(f"  {key:<20} {value:8.2f}{unit}")
    print(f"rclpy, publish to callback in one process, {args.messages} messages, batches of 25")
    for kind in ("plain", "info"):
        for executor in ("single", "events"):
            # each in a fresh process: rclpy is initialised once per process here
            out = subprocess.run([sys.executable, __file__, "--executor-child", executor,
                                  str(args.messages), kind], capture_output=True, text=True,
                                 timeout=300)
            value = out.stdout.strip().splitlines()[-1] if out.returncode == 0 else \
                f"failed: {out.stderr.strip().splitlines()[-1:]}"
            label = ("SingleThreadedExecutor" if executor == "single" else "EventsExecutor") \
                + (", with MessageInfo" if kind == "info" else "")
            print(f"  {label:<41} {value} µs per message")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--executor-child":
        isolate()
        print(f"{message_cost_us(sys.argv[2], int(sys.argv[3]), sys.argv[4] == 'info'):.0f}")
        sys.exit(0)
    sys.exit(main())
