"""wave_predictor_node: the sea at the vehicle, predicted from a buoy up-wave
(``source: buoy``) or from the vehicle's own sensing (``source: own``).

Keeps the last ``window_s`` of ``buoy/displacement`` (each message: where the
buoy floats, x, y, and its heave z, stamped; it is moored at the record's mean
x, y) and every ``update_period_s`` of sim
time fits and propagates it (:func:`core.predictor.predict_from_buoy`; only
once the record covers the whole window: a fit of part of it extrapolates), then
publishes the result on ``wave/spectrum`` (latched), in the layout the
controllers already read, with the update's time as the reference time. The
MPC needs no change. ``/diagnostics`` says how far ahead the prediction holds
at the vehicle (``horizon_s``: the predictable zone's end, from the group
velocities, the window and the distance) and the fit's residual. Beyond that
horizon the MPC still uses the fitted components (they are the best guess
there, not the truth); a horizon longer than ``horizon_s`` plans partly on
waves that have not reached the buoy yet.

``source: own`` (no buoy): keeps the vehicle's ``sensors/pressure`` and
``sensors/dvl`` instead and fits the waves' dynamic pressure the vehicle feels
(:mod:`core.own_sensing`; ``method``: harmonic, ar or auto, which picks by the
last updates' hindcast). Until the record covers the window it publishes a calm
sea at every update (the stack must start, and a spectrum that stops coming is
stale to the controllers; the vehicle learns the sea on station) and says so on
``/diagnostics``; the forecast's reach is not computed there but measured
(doc/studies/off-oracle.md, "Own sensing").
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray

from ..core.constants import TARGET_XZ
from ..core.errors import InputError
from ..core.sensing.own_sensing import METHODS, OwnSensingForecaster, calm_sea
from ..core.sensing.predictor import (
    FREQUENCIES,
    BuoyRecord,
    Prediction,
    PredictorConfig,
    predict_from_buoy,
)
from . import interfaces as itf
from .params import declare_bool, declare_choice, declare_float, declare_int
from .runtime import StackNode, main_for


class WavePredictorNode(StackNode):
    def __init__(self) -> None:
        super().__init__("wave_predictor_node")
        self.config = PredictorConfig(
            window_s=declare_float(self, "window_s", 400.0, 10.0, 1e5,
                                   "fitted window of the buoy record [s]"),
            min_period_s=declare_float(self, "min_period_s", 4.0, 0.5, 40.0,
                                       "shortest period fitted [s]"),
            max_period_s=declare_float(self, "max_period_s", 30.0, 0.5, 400.0,
                                       "longest period fitted [s]"),
            direction_rad=declare_float(self, "direction_rad", 0.0, -math.pi, math.pi,
                                        "where the waves travel to [rad, 0 = +x]"),
            frequencies=declare_choice(self, "frequencies", "fitted", FREQUENCIES,
                                       "fitted peaks (few discrete components), the "
                                       "window's DFT grid, or a finer grid, ridge-"
                                       "penalised (regularized: broadband)"),
            components=declare_int(self, "components", 16, 1, 10_000,
                                   "fitted: how many spectral peaks"),
            oversample=declare_int(self, "oversample", 2, 1, 16,
                                   "regularized: grid steps per DFT step of the window"),
            ridge=declare_float(self, "ridge", 1e-3, 1e-9, 0.5,
                                "regularized: penalty, relative to the normal "
                                "equations' mean diagonal"),
            directional=declare_bool(self, "directional", False,
                                     "use the buoy's horizontal displacement too: each "
                                     "frequency's direction and spreading from the "
                                     "record (direction_rad then unused)"),
            sway=declare_bool(self, "sway", False,
                              "directional: predict the sway v at the vehicle too (three "
                              "components per frequency, for a 3-D controller)"))
        self.depth = declare_float(self, "depth_m", 50.0, 0.1, 11_000.0, "water depth [m]")
        self.period = declare_float(self, "update_period_s", 1.0, 0.01, 3600.0,
                                    "sim time between fits [s]")
        self.vehicle = (declare_float(self, "vehicle_x_m", TARGET_XZ[0], -1e5, 1e5,
                                      "where the prediction is for (x) [m]"), 0.0)
        self.source = declare_choice(self, "source", "buoy", ("buoy", "own"),
                                     "buoy: buoy/displacement; own: the vehicle's "
                                     "sensors/pressure and sensors/dvl")
        method = declare_choice(self, "method", "auto", METHODS,
                                "own: harmonic fit, AR forecast, or the better by hindcast")
        self.own = OwnSensingForecaster(self.depth, self.vehicle, self.config, method) \
            if self.source == "own" else None
        self.record = BuoyRecord(self.config.window_s)
        self.next_t: float | None = None
        self.last: Prediction | None = None
        self.pending: float | None = None  # an update time not fitted yet
        self.pub = self.create_publisher(Float64MultiArray, itf.TOPIC_SPECTRUM, itf.QOS_LATCHED)
        self.pub_diag = self.create_publisher(DiagnosticArray, itf.TOPIC_DIAGNOSTICS,
                                              itf.QOS_STREAM)
        if self.own is None:
            self.create_subscription(itf.PointStamped, itf.TOPIC_BUOY, self._on_buoy,
                                     itf.QOS_STREAM)
        else:
            for kind in ("pressure", "dvl"):
                topic, cls = itf.SENSOR_TOPICS[kind]
                self.create_subscription(cls, topic,
                                         lambda msg, kind=kind: self._on_sensor(kind, msg),
                                         itf.QOS_STREAM)
        self.create_subscription(ClockMsg, itf.TOPIC_CLOCK, self._on_clock, itf.QOS_STREAM)
        self.create_timer(0.1, self._try_fit, clock=Clock(clock_type=ClockType.STEADY_TIME))
        what = itf.TOPIC_BUOY if self.own is None else f"own sensing ({method})"
        self.get_logger().info(f"predicting from {what}: {self.config.window_s:g} s "
                               f"window, {self.config.frequencies} frequencies")

    def _on_buoy(self, msg: itf.PointStamped) -> None:
        t = itf.time_to_seconds(msg.header.stamp)
        # a flagged (non-finite) sample is not kept: the fit goes around it
        self.record.add(t, msg.point.z, msg.point.x, msg.point.y)

    def _on_sensor(self, kind: str, msg: object) -> None:
        assert self.own is not None
        try:
            self.own.observe(itf.msg_to_measurement(kind, msg))
        except itf.MessageError as exc:
            self.get_logger().warning(f"rejected {kind} message: {exc}",
                                      throttle_duration_sec=5.0)

    def _on_clock(self, msg: ClockMsg) -> None:
        now = itf.time_to_seconds(msg.clock)
        if self.next_t is None:
            self.next_t = math.floor(now / self.period + 1e-9) * self.period
        if now + 1e-9 < self.next_t:
            return
        self.pending = math.floor(now / self.period + 1e-9) * self.period
        self.next_t = self.pending + self.period
        self._try_fit()

    def _try_fit(self) -> None:
        """Fit the pending update; a record that does not cover its window yet is
        tried again (steady clock: a lockstep clock stands still until the
        controllers, who wait for this spectrum, answer)."""
        if self.own is not None:
            self._try_own()
            return
        if self.pending is None:
            return
        t0 = self.pending
        self.record.trim(t0)
        missing = self.record.missing(t0)
        if missing:
            self.get_logger().info(f"no prediction for t = {t0:.1f} s yet: {missing}",
                                   throttle_duration_sec=5.0)
            return
        start = time.perf_counter()
        try:
            rec = self.record
            if self.config.directional and max(rec.x) == min(rec.x) and \
                    max(rec.y) == min(rec.y):
                self.get_logger().warning(
                    "directional, but the buoy reports no horizontal displacement (its "
                    "x, y never move: buoy_node horizontal: false?); the fit takes it as "
                    "a sea without direction", throttle_duration_sec=30.0)
            pred = predict_from_buoy(rec.t, rec.heave, rec.moored_xy, self.depth, self.config,
                                     vehicle_xy=self.vehicle, t0_s=t0,
                                     horizontal=(rec.x, rec.y))
        except InputError as exc:
            self.get_logger().info(f"no prediction yet: {exc}", throttle_duration_sec=10.0)
            return
        fit_ms = 1e3 * (time.perf_counter() - start)
        self.last, self.pending = pred, None
        self.pub.publish(itf.spectrum_to_msg(pred.sea))
        self._diagnostics(pred, fit_ms)

    def _try_own(self) -> None:
        """Own sensing: fit the pending update, or (record not covering the window
        yet) publish a calm sea with this update's time: the controllers start, and
        a spectrum that stops coming is stale to them (their PD fallback)."""
        assert self.own is not None
        if self.pending is None:
            return
        t0 = self.pending
        self.own.record.trim(t0)
        missing = self.own.record.missing(t0)
        if missing:
            self.pending = None  # not retried: the record only grows with sim time
            self.pub.publish(itf.spectrum_to_msg(calm_sea(self.depth, t0)))
            self._own_diagnostics(t0, missing, math.nan, "")
            return
        start = time.perf_counter()
        try:
            self.own(t0)
        except InputError as exc:
            self.pending = None
            self._own_diagnostics(t0, str(exc), math.nan, "")
            return
        fit_ms = 1e3 * (time.perf_counter() - start)
        pred = self.own.predictions[-1]
        self.last, self.pending = pred, None
        self.pub.publish(itf.spectrum_to_msg(pred.sea))
        self._own_diagnostics(t0, "", fit_ms, self.own.chosen[-1], pred)

    def _own_diagnostics(self, t0: float, missing: str, fit_ms: float, method: str,
                         pred: Prediction | None = None) -> None:
        values = {"t0_s": f"{t0:.2f}", "method": method, "fit_ms": f"{fit_ms:.3f}"}
        if pred is not None:
            values.update(components=str(pred.sea.n_components),
                          residual_std_m=f"{pred.residual_std_m:.4f}")
        self._publish_status(not missing, f"own sensing ({method})" if not missing else
                             f"calm until the record covers the window: {missing}",
                             "vehicle", values)

    def _diagnostics(self, pred: Prediction, fit_ms: float) -> None:
        ok = pred.horizon_s > 0
        values = {"t0_s": f"{pred.t0_s:.2f}", "horizon_s": f"{pred.horizon_s:.2f}",
                  "zone_start_s": f"{pred.zone_s[0]:.2f}", "zone_end_s": f"{pred.zone_s[1]:.2f}",
                  "components": str(pred.sea.n_components), "samples": str(pred.samples),
                  "residual_std_m": f"{pred.residual_std_m:.4f}", "fit_ms": f"{fit_ms:.3f}"}
        self._publish_status(ok, f"predictable {pred.horizon_s:.1f} s ahead" if ok
                             else "the vehicle is outside the predictable zone", "buoy", values)

    def _publish_status(self, ok: bool, message: str, hardware_id: str,
                        values: dict[str, str]) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(
            level=DiagnosticStatus.OK if ok else DiagnosticStatus.WARN,
            name=self.status_name("wave prediction"), message=message,
            hardware_id=f"{hardware_id} {self.get_namespace()}".rstrip(" /"),
            values=[KeyValue(key=k, value=v) for k, v in values.items()])]
        self.pub_diag.publish(msg)


main = main_for(WavePredictorNode)

if __name__ == "__main__":
    main()
