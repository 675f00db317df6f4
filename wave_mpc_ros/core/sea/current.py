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

    def __post_init__(self) -> None:
        for name in ("speed_mps", "direction_rad", "tidal_amplitude_mps", "tidal_period_s"):
            if not math.isfinite(getattr(self, name)):
                raise InputError("must be a finite number", field=f"current.{name}")
        if not 0.0 <= self.speed_mps <= MAX_CURRENT_MPS:
            raise InputError(f"must be in [0, {MAX_CURRENT_MPS:g}] m/s, got {self.speed_mps:g}",
                             field="current.speed_mps")
        if not 0.0 <= self.tidal_amplitude_mps <= MAX_CURRENT_MPS:
            raise InputError(f"must be in [0, {MAX_CURRENT_MPS:g}] m/s, got "
                             f"{self.tidal_amplitude_mps:g}", field="current.tidal_amplitude_mps")
        if self.tidal_period_s <= 0:
            raise InputError("must be > 0 s", field="current.tidal_period_s")

    def packed(self) -> FloatArray:
        """[speed, cos(direction), sin(direction), tidal amplitude, tidal omega] for kernels."""
        return np.array([self.speed_mps, math.cos(self.direction_rad),
                         math.sin(self.direction_rad), self.tidal_amplitude_mps,
                         2.0 * math.pi / self.tidal_period_s])

    def velocity(self, t_s: float) -> tuple[float, float, float, float]:
        """(vx, vy, ax, ay) [m/s, m/s^2] at time ``t_s``."""
        w = 2.0 * math.pi / self.tidal_period_s
        s = self.speed_mps + self.tidal_amplitude_mps * math.sin(w * t_s)
        a = self.tidal_amplitude_mps * w * math.cos(w * t_s)
        c, n = math.cos(self.direction_rad), math.sin(self.direction_rad)
        return s * c, s * n, a * c, a * n


NO_CURRENT = Current()
