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

``record``: instead of following the true sea, replay a real buoy's heave record
(a CDIP NetCDF or CSV, a Spotter ``*_FLT.csv``, a time,elevation CSV;
:class:`core.predictor.RecordReplay`): the sample taken ``record_start_s`` + t
after the record's first goes out at sim time t, as the clock reaches it, at the
mooring (x, y; heave only: the files' horizontal axes are not the stack's, so
fit it with ``wave_predictor_node directional: false``), flagged samples left out,
no noise added. The node then reads no truth. The plant's sea is not the
replayed one: a replay exercises the predictor and the stack on a real record;
the station-keeping metrics of such a run measure a prediction of another sea.
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray

from ..core.errors import InputError
from ..core.sea.sources import read_elevation
from ..core.sea.waves import WaveField
from ..core.sensing.predictor import BuoySimulator, RecordReplay
from . import interfaces as itf
from .params import (
    declare_bool,
    declare_float,
    declare_int,
    declare_string,
    declare_strings,
)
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
        record = declare_string(self, "record", "",
                                "replay this heave record instead of following the true "
                                "sea (CDIP .nc/.csv, Spotter *_FLT.csv, time,elevation "
                                "CSV); empty: simulate")
        start = declare_float(self, "record_start_s", 0.0, 0.0, 1e7,
                              "replay: the record's time [s after its first sample] "
                              "shown at sim time 0")
        self.wait_for = declare_strings(
            self, "wait_for_nodes", [],
            "send the first samples (and the record before them) only once these nodes "
            "listen to buoy/displacement")
        self.sim: BuoySimulator | None = None
        self.replay: RecordReplay | None = None
        self.sent_until: float | None = None
        self.sent = 0
        self._ended = False
        self.pub = self.create_publisher(itf.PointStamped, itf.TOPIC_BUOY, itf.QOS_STREAM)
        if record:
            self.replay = RecordReplay(read_elevation(record), self.x, self.y, start)
            if self.replay.end_s < 0.0:
                raise InputError(f"record_start_s {start:g} s is past the record's end",
                                 source=record, field="record_start_s")
            what = f"replaying {record} ({self.replay.rec.sample_rate_hz:.2f} Hz) from " \
                   f"{start:g} s, until sim time {self.replay.end_s:.1f} s"
        else:
            self.create_subscription(Float64MultiArray, itf.TOPIC_SPECTRUM_TRUTH,
                                     self._on_sea, itf.QOS_LATEST)
            what = f"{self.rate:g} Hz, following the true sea"
        self.create_subscription(ClockMsg, itf.TOPIC_CLOCK, self._on_clock, itf.QOS_STREAM)
        # A lockstep plant sends its first clock once and waits for a command, which
        # waits for a prediction from this record: so the first tick is retried on
        # wall time until the record can go out (it waited 30 s for the plant's
        # command timeout when the recorder matched after the first clock).
        self._first_clock: ClockMsg | None = None
        self._retry_timer = self.create_timer(
            0.1, self._retry_first, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"buoy at ({self.x:g}, {self.y:g}) m, {what}")

    def _retry_first(self) -> None:
        if self.sent_until is not None:
            self._retry_timer.cancel()
        elif self._first_clock is not None:
            self._on_clock(self._first_clock)

    def _on_sea(self, msg: Float64MultiArray) -> None:
        if self.sim is not None:
            return  # the truth is fixed for a run
        sea = self.true_sea(msg)
        if sea is None:
            return
        self.sim = BuoySimulator(WaveField(sea), self.x, self.y, self.rate, self.noise,
                                 self.seed)

    def _on_clock(self, msg: ClockMsg) -> None:
        if self.sent_until is None:
            self._first_clock = msg
            # The record before the first tick goes out once, at the first tick it
            # can: a recorder not yet matched would lose it (1001 samples, seen once
            # with both cores busy); later samples keep their own stamps.
            missing = self.outputs_ready([self.pub], self.wait_for)
            if missing:
                self.get_logger().info(f"waiting for {', '.join(missing)}",
                                       throttle_duration_sec=5.0)
                return
        if self.replay is not None:
            self._replay_to(itf.time_to_seconds(msg.clock))
            return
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

    def _replay_to(self, now: float) -> None:
        """Send the record's samples up to ``now`` (at the first tick, ``history_s`` of
        them; never a time before 0)."""
        assert self.replay is not None
        since = max(0.0, now - self.history) if self.sent_until is None else self.sent_until
        t, heave = self.replay.record(since, now)
        if self.sent_until is not None:
            keep = t > self.sent_until + 1e-9
            t, heave = t[keep], heave[keep]
        for ti, hi in zip(t, heave, strict=True):
            self.pub.publish(itf.buoy_to_msg(float(ti), self.x, self.y, float(hi)))
        self.sent += t.size
        self.sent_until = max(now, self.sent_until or 0.0)
        if now > self.replay.end_s and not self._ended:
            self._ended = True
            self.get_logger().warning(f"the record ended at sim time "
                                      f"{self.replay.end_s:.1f} s: nothing more to send")


main = main_for(BuoyNode)

if __name__ == "__main__":
    main()
