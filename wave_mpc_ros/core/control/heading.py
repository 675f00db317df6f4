"""Where the vehicle points on station (``heading_mode``).

``fixed``: the station's own heading. ``into_waves``: the bow into the sea's mean
wave direction, the buoy convention's (where the waves come from): the heading
opposite the energy-weighted circular mean of the components' directions of
travel. The vLBV300's hull and thruster layout are fore-aft symmetric in the
model, so a sea on the bow and one on the stern cost the same but for the
thrusters' weaker reverse; what turning into the waves buys is that the sea's
forcing falls on surge and heave, the axes the thrusters serve best, instead of
sway and yaw (doc/vehicle-3d.md, "Heading").
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..sea.waves import SeaState
from ..vehicle.frames import wrap_angle

HEADING_MODES = ("fixed", "into_waves")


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
