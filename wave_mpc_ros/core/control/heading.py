"""Where the vehicle points on station (``heading_mode``).

``fixed``: the station's own heading. ``into_waves``: the bow into the sea's mean
wave direction, the buoy convention's (where the waves come from): the heading
opposite the energy-weighted circular mean of the components' directions of
travel. The vLBV300's hull and thruster layout are fore-aft symmetric in the
model, so a sea on the bow and one on the stern cost the same but for the
thrusters' weaker reverse; what turning into the waves buys is that the sea's
forcing falls on surge and heave, the axes the thrusters serve best, instead of
sway and yaw (doc/vehicle-3d.md, "Heading").

:class:`HeadingSchedule` is the station heading of a running vehicle that learns the
sea as it goes (the node stack's ``heading_mode``): the mean direction low-passed,
the heading turned towards it at a bounded rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..constants import HEADING_FILTER_S, HEADING_RATE_RAD_S
from ..errors import InputError
from ..sea.waves import SeaState
from ..vehicle.frames import wrap_angle

HEADING_MODES = ("fixed", "into_waves")
#: A smaller turn is none: where the mean direction's round trip through its unit
#: vector moves the last bits, a station already into the waves stays put.
HEADING_DEADBAND_RAD = 1e-9


def mean_travel_direction_rad(sea: SeaState) -> float | None:
    """The energy-weighted (H^2) circular mean of where the components travel to
    [rad, 0 = +x]; None for a sea without one (calm, or opposed seas of equal energy)."""
    w = np.asarray(sea.height_m, dtype=float) ** 2
    d = np.asarray(sea.direction_rad, dtype=float)
    c, s = float(np.sum(w * np.cos(d))), float(np.sum(w * np.sin(d)))
    if math.hypot(c, s) <= 1e-9 * max(float(np.sum(w)), 1e-300):
        return None
    return math.atan2(s, c)


def station_heading_rad(mode: str, sea: SeaState, fixed_yaw_rad: float) -> float:
    """The heading [rad] the station is kept at under ``mode`` (see the module)."""
    if mode == "fixed":
        return float(fixed_yaw_rad)
    if mode != "into_waves":
        raise InputError(f"must be one of {', '.join(HEADING_MODES)}, got {mode!r}",
                         field="heading_mode")
    travel = mean_travel_direction_rad(sea)
    if travel is None:
        raise InputError("into_waves needs a sea with a mean wave direction (this one is "
                         "calm or has none)", field="heading_mode")
    return float(wrap_angle(travel + math.pi))


@dataclass
class HeadingSchedule:
    """The station heading [rad] under ``mode``, updated at each control step by
    :meth:`update` from the sea the controller is told: ``fixed`` keeps ``yaw_rad``;
    ``into_waves`` low-passes the unit vector of the mean travel direction (time
    constant ``filter_s``, started at the first sea's) and turns ``yaw_rad`` towards
    the bow into it at most ``rate_rad_s``. A sea without a mean direction (calm, the
    predictor's start-up) keeps the heading."""

    mode: str = "fixed"
    yaw_rad: float = 0.0
    rate_rad_s: float = HEADING_RATE_RAD_S
    filter_s: float = HEADING_FILTER_S
    _unit: np.ndarray | None = field(default=None, repr=False)
    _t_s: float | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.mode not in HEADING_MODES:
            raise InputError(f"must be one of {', '.join(HEADING_MODES)}, got {self.mode!r}",
                             field="heading_mode")
        if not (self.rate_rad_s > 0 and math.isfinite(self.rate_rad_s)):
            raise InputError(f"must be > 0, got {self.rate_rad_s:g}", field="heading_rate_rad_s")
        if not (self.filter_s >= 0 and math.isfinite(self.filter_s)):
            raise InputError(f"must be >= 0, got {self.filter_s:g}", field="heading_filter_s")
        self.yaw_rad = float(self.yaw_rad)

    def update(self, t_s: float, sea: SeaState | None) -> float:
        """The heading [rad] at ``t_s`` (times non-decreasing)."""
        if self.mode == "fixed":
            return self.yaw_rad
        dt = 0.0 if self._t_s is None else max(t_s - self._t_s, 0.0)
        self._t_s = t_s
        travel = None if sea is None else mean_travel_direction_rad(sea)
        if travel is not None:
            unit = np.array([math.cos(travel), math.sin(travel)])
            if self._unit is None:
                self._unit = unit
            else:
                gain = 1.0 if self.filter_s == 0 else -math.expm1(-dt / self.filter_s)
                self._unit = self._unit + gain * (unit - self._unit)
        if self._unit is None or not np.any(self._unit):
            return self.yaw_rad
        wanted = math.atan2(self._unit[1], self._unit[0]) + math.pi
        turn = float(wrap_angle(wanted - self.yaw_rad))
        if abs(turn) < HEADING_DEADBAND_RAD:
            return self.yaw_rad
        step = self.rate_rad_s * dt
        self.yaw_rad = float(wrap_angle(self.yaw_rad + max(-step, min(step, turn))))
        return self.yaw_rad
