"""What no real sea does: the limits every reader and loader checks (one place).

A value beyond these is an error naming the file, line and field, never a sea:
the largest wave ever measured was about 30 m crest to trough, wind-sea periods
lie within 0.5-40 s, and the deepest ocean is about 11 km; water shallower than
a metre has no room for a vehicle (a depth of 1e-9 m was taken, then the run
crashed).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError

MAX_HS_M = 30.0
#: The surface elevation, up or down, beyond any real sea [m] (it catches -999.99 fills too).
MAX_ELEVATION_M = 30.0
PERIOD_RANGE_S = (0.5, 40.0)
MAX_DEPTH_M = 11_000.0
MIN_DEPTH_M = 1.0
#: The most components a sea may have: a 20-minute record at 1.28 Hz gives 768, a
#: directional NDBC spectrum 47 bands x 36 directions 1692; beyond this the MPC's
#: sums dominate every step and a run does not finish in reasonable time.
MAX_COMPONENTS = 2048


def check_depth(depth_m: float, *, source: str | Path | None = None,
                field: str = "depth_m", line: int | None = None) -> float:
    """``depth_m`` if 1 <= depth <= 11 000 m, else an :class:`InputError`."""
    if not (math.isfinite(depth_m) and MIN_DEPTH_M <= depth_m <= MAX_DEPTH_M):
        raise InputError(f"water depth {depth_m:g} m is outside [{MIN_DEPTH_M:g}, "
                         f"{MAX_DEPTH_M:g}] m", source=source, line=line, field=field)
    return depth_m


def check_station(depth_m: float, station_z_m: float, *, source: str | Path | None = None,
                  field: str = "depth_m") -> None:
    """A station inside the water column: below the surface and above the seabed."""
    if not -depth_m < station_z_m <= 0.0:
        raise InputError(f"the station at z = {station_z_m:g} m is not inside the water "
                         f"column of {depth_m:g} m (z in ({-depth_m:g}, 0] m)", source=source,
                         field=field)


def check_hs(hs_m: float, *, source: str | Path | None = None, field: str = "Hs",
             line: int | None = None) -> float:
    if not (math.isfinite(hs_m) and 0.0 <= hs_m <= MAX_HS_M):
        raise InputError(f"significant wave height {hs_m:.4g} m is beyond any real sea "
                         f"(at most {MAX_HS_M:g} m)", source=source, line=line, field=field)
    return hs_m


def check_period(period_s: float, *, source: str | Path | None = None, field: str = "period",
                 line: int | None = None) -> float:
    lo, hi = PERIOD_RANGE_S
    if not (math.isfinite(period_s) and lo <= period_s <= hi):
        raise InputError(f"wave period {period_s:.4g} s is outside {lo:g}-{hi:g} s",
                         source=source, line=line, field=field)
    return period_s


def check_components(period_s: ArrayLike, height_m: ArrayLike, *,
                     source: str | Path | None = None, calm: bool = False) -> None:
    """Components a real sea could have: at most :data:`MAX_COMPONENTS`, Hs (of the
    heights) at most 30 m and above 0 (``calm``: or 0, a forecast that sees no waves
    yet), every period within 0.5-40 s."""
    period, height = np.asarray(period_s, dtype=float), np.asarray(height_m, dtype=float)
    if period.size > MAX_COMPONENTS:
        raise InputError(f"{period.size} components are more than a run takes "
                         f"({MAX_COMPONENTS})", source=source, field="components")
    with np.errstate(over="ignore"):
        hs = 4.0 * math.sqrt(float(np.sum(height**2)) / 8.0)
    check_hs(hs, source=source, field="Hs of the components")
    if not (hs > 0 or calm):
        raise InputError("the sea holds no waves (every height 0)", source=source)
    lo, hi = PERIOD_RANGE_S
    bad = np.nonzero(~((period >= lo) & (period <= hi)))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"component {i}: period {period[i]:.4g} s is outside "
                         f"{lo:g}-{hi:g} s", source=source, field="period_s")
