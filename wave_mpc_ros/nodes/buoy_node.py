"""buoy_node: a simulated wave buoy (a Spotter) up-wave of the vehicle.

Follows the true sea (``wave/spectrum/truth``: the buoy and the plant are the
only readers of the truth) at ``(x_m, y_m)`` and reports, every 1/``rate_hz``
s of sim time, ``geometry_msgs/PointStamped`` on ``buoy/displacement``: where
it floats (x, y, world frame: its mooring plus, ``horizontal: true``, the
surface's horizontal displacement, as a Spotter reports it) and its heave z
[m, up], each with white noise ``noise_std_m`` (seeded). Samples go out as the
clock reaches them, each stamped with its own time; at the first tick it also
sends the record of the ``history_s`` before it (the buoy was deployed before
the run; times before 0 are not sent: start the plant at ``start_time_s`` >=
``history_s`` for a full window).
"""

from __future__ import annotations

import math

import numpy as np
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray

from ..core.predictor import BuoySimulator
from ..core.waves import WaveField
from . import interfaces as itf
from .params import declare_bool, declare_float, declare_int
from .runtime import StackNode, main_for


class BuoyNode(StackNode):
    def __init__(self) -> None:
        super().__init__("buoy_node")
        self.x = declare_float(self, "x_m", -100.0, -1e5, 1e5, "buoy position x [m]")
        self.y = declare_float(self, "y_m", 0.0, -1e5, 1e5, "buoy position y [m]")
        self.rate = declare_float(self, "rate_hz", 2.5, 0.1, 100.0,
                                  "sampling rate [Hz] (a Spotter: 2.5)")
        self.noise = declare_float(self, "noise_std_m", 0.01, 0.0, 10.0,
                                   "std of the noise on heave (and x, y) [m]")
        self.seed = declare_int(self, "seed", 0, 0, 2**31 - 1, "seed of the noise")
        self.history = declare_float(self, "history_s", 400.0, 0.0, 1e5,
                                     "record sent at the first tick [s]")
        self.horizontal = declare_bool(self, "horizontal", True,
                                       "report the horizontal displacement too (a "
                                       "Spotter's x, y); false: the mooring only")
        self.sim: BuoySimulator | None = None
        self.sent_until: float | None = None
        self.sent = 0
        self.pub = self.create_publisher(itf.PointStamped, itf.TOPIC_BUOY, itf.QOS_STREAM)
        self.create_subscription(Float64MultiArray, itf.TOPIC_SPECTRUM_TRUTH, self._on_sea,
                                 itf.QOS_LATCHED)
        self.create_subscription(ClockMsg, itf.TOPIC_CLOCK, self._on_clock, itf.QOS_STREAM)
        self.get_logger().info(f"buoy at ({self.x:g}, {self.y:g}) m, {self.rate:g} Hz")

    def _on_sea(self, msg: Float64MultiArray) -> None:
        if self.sim is not None:
            return  # the truth is fixed for a run
        sea = self.true_sea(msg)
        if sea is None:
            return
        self.sim = BuoySimulator(WaveField(sea), self.x, self.y, self.rate, self.noise,
                                 self.seed)

    def _on_clock(self, msg: ClockMsg) -> None:
        if self.sim is None:
            return
        now = itf.time_to_seconds(msg.clock)
        dt = 1.0 / self.rate
        if self.sent_until is None:  # the record before the first tick
            first = max(0.0, math.ceil((now - self.history) / dt - 1e-9) * dt)
            self.sent_until = first - dt
        if now < self.sent_until + dt - 1e-9:
            return
        if self.horizontal:
            t, x, y, heave = self.sim.record_xyz(self.sent_until + dt, now)
        else:
            t, heave = self.sim.record(self.sent_until + dt, now)
            x, y = np.full(t.size, self.x), np.full(t.size, self.y)
        for ti, xi, yi, hi in zip(t, x, y, heave, strict=True):
            self.pub.publish(itf.buoy_to_msg(float(ti), float(xi), float(yi), float(hi)))
        self.sent += t.size
        self.sent_until = float(t[-1])


main = main_for(BuoyNode)

if __name__ == "__main__":
    main()
