"""A horizontal current: steady, optionally with a tidal (sinusoidal) part.

World frame (REP-103: x, y horizontal, z up). The current is uniform over the
vehicle's depth and is added to the waves' particle velocity; its time
derivative is added to their acceleration. It is the plant's: the controllers
are not told it (what it costs them is measured in ``doc/physics.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

FloatArray = NDArray[np.float64]

#: Faster than this is no station-keeping current for a vehicle of this class
#: (the vLBV300's rated current is about 1.5 m/s, 3 knots).
MAX_CURRENT_MPS = 3.0


@dataclass(frozen=True)
class Current:
    """``speed_mps`` towards ``direction_rad`` (0 = towards +x), plus a tidal part
    ``tidal_amplitude_mps * sin(2 pi t / tidal_period_s)`` along the same direction."""

    speed_mps: float = 0.0
    direction_rad: float = 0.0
    tidal_amplitude_mps: float = 0.0
    tidal_period_s: float = 44712.0  # M2, 12.42 h
    #: A current that changes: from ``speed_mps`` towards ``direction_rad`` at
    #: ``change_start_s`` to ``end_speed_mps`` towards ``end_direction_rad`` at
    #: ``change_start_s + change_s``, speed and direction each linearly, then held
    #: (``change_s`` 0: steady; a short ``change_s`` is a step).
    change_s: float = 0.0
    change_start_s: float = 0.0
    end_speed_mps: float = 0.0
    end_direction_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in ("speed_mps", "direction_rad", "tidal_amplitude_mps", "tidal_period_s",
                     "change_s", "change_start_s", "end_speed_mps", "end_direction_rad"):
            if not math.isfinite(getattr(self, name)):
                raise InputError("must be a finite number", field=f"current.{name}")
        if self.change_s < 0 or self.change_start_s < 0:
            raise InputError("must be >= 0 s", field="current.change_s"
                             if self.change_s < 0 else "current.change_start_s")
        if self.change_s > 0 and not 0.0 <= self.end_speed_mps <= MAX_CURRENT_MPS:
            raise InputError(f"must be in [0, {MAX_CURRENT_MPS:g}] m/s, got "
                             f"{self.end_speed_mps:g}", field="current.end_speed_mps")
        if not 0.0 <= self.speed_mps <= MAX_CURRENT_MPS:
            raise InputError(f"must be in [0, {MAX_CURRENT_MPS:g}] m/s, got {self.speed_mps:g}",
                             field="current.speed_mps")
        if not 0.0 <= self.tidal_amplitude_mps <= MAX_CURRENT_MPS:
            raise InputError(f"must be in [0, {MAX_CURRENT_MPS:g}] m/s, got "
                             f"{self.tidal_amplitude_mps:g}", field="current.tidal_amplitude_mps")
        if self.tidal_period_s <= 0:
            raise InputError("must be > 0 s", field="current.tidal_period_s")

    @property
    def changes(self) -> bool:
        return self.change_s > 0

    def steady_at(self, t_s: float) -> tuple[float, float]:
        """The steady part's (speed [m/s], direction [rad]) at ``t_s``."""
        if not self.changes:
            return self.speed_mps, self.direction_rad
        f = min(max((t_s - self.change_start_s) / self.change_s, 0.0), 1.0)
        return (self.speed_mps + f * (self.end_speed_mps - self.speed_mps),
                self.direction_rad + f * (self.end_direction_rad - self.direction_rad))

    def packed(self, t_s: float = 0.0) -> FloatArray:
        """[speed, cos(direction), sin(direction), tidal amplitude, tidal omega] for
        kernels, the steady part's at ``t_s`` (kernels hold it over a control step: a
        change over minutes moves it by under 1e-3 of itself in a step)."""
        speed, direction = self.steady_at(t_s)
        return np.array([speed, math.cos(direction), math.sin(direction),
                         self.tidal_amplitude_mps, 2.0 * math.pi / self.tidal_period_s])

    def velocity(self, t_s: float) -> tuple[float, float, float, float]:
        """(vx, vy, ax, ay) [m/s, m/s^2] at time ``t_s`` (the tidal part's acceleration;
        a change's, below 1e-3 m/s^2 over minutes, is left out as in the kernels)."""
        w = 2.0 * math.pi / self.tidal_period_s
        speed, direction = self.steady_at(t_s)
        s = speed + self.tidal_amplitude_mps * math.sin(w * t_s)
        a = self.tidal_amplitude_mps * w * math.cos(w * t_s)
        c, n = math.cos(direction), math.sin(direction)
        return s * c, s * n, a * c, a * n


NO_CURRENT = Current()
