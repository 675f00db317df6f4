"""What no real sea does: the limits every reader and loader checks (one place).

A value beyond these is an error naming the file, line and field, never a sea:
the largest wave ever measured was about 30 m crest to trough, wind-sea periods
lie within 0.5-40 s, and the deepest ocean is about 11 km.
"""

from __future__ import annotations

import math
from pathlib import Path

from .errors import InputError

MAX_HS_M = 30.0
#: |surface elevation| beyond any real sea [m] (also what catches -999.99 fill values).
MAX_ELEVATION_M = 30.0
PERIOD_RANGE_S = (0.5, 40.0)
MAX_DEPTH_M = 11_000.0


def check_depth(depth_m: float, *, source: str | Path | None = None,
                field: str = "depth_m", line: int | None = None) -> float:
    """``depth_m`` if 0 < depth <= 11 000 m, else an :class:`InputError`."""
    if not (math.isfinite(depth_m) and 0.0 < depth_m <= MAX_DEPTH_M):
        raise InputError(f"water depth {depth_m:g} m is outside (0, {MAX_DEPTH_M:g}] m",
                         source=source, line=line, field=field)
    return depth_m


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
