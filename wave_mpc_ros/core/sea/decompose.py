"""DFT decomposition of a surface-elevation record into wave components (T, H, phi).

The paper's route (Section IV): a buoy's heave series, decomposed by a DFT; each
bin is a linear component with the bin frequency, amplitude ``a = 2|X|/M`` and
phase from ``atan2(Im X, Re X)``. With this project's convention
``eta = sum a cos(-omega (t - t_ref) + phi)`` at x = 0, a bin ``X = (M a / 2) e^{i psi}``
gives ``phi = -psi``; ``t_ref`` is the start of the analysed window (sim time 0).
Keeping every bin reconstructs the window exactly (Parseval: sum a^2/2 = variance);
the ``n`` most energetic bins keep the explained variance reported.

Real records need a clean, uniformly sampled window first (:func:`clean_window`):
gaps (time jumps or flagged / missing samples) either bound the window
(``gap_policy="longest"``: the longest run without a gap) or, when no longer than
``max_gap_s``, are bridged by linear interpolation (``"interpolate"``). Samples
are put on a uniform grid by linear interpolation; jitter beyond 5 % of the
sampling interval is an error unless ``resample=True``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from datetime import datetime, timedelta
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .buoy import ElevationRecord
from .waves import SeaState

FloatArray = NDArray[np.float64]
#: Default number of components. On the shared records the top 128 DFT bins of
#: a 20-min window explain 91 % (CDIP 067) and 79 % (Spotter) of the variance
#: (64 bins: 81 % / 63 %); the fast MPC's cost grows linearly with the count.
#: ``wave-mpc sea --plots`` draws the whole explained-variance curve.
DEFAULT_COMPONENTS = 128
#: A record whose detrended variance is below this is flat: no waves (std 10 um) [m^2].
FLAT_VARIANCE_M2 = 1e-10
#: Default analysed window [s]: a buoy's usual 20-30 min burst.
DEFAULT_WINDOW_S = 1200.0


@dataclass
class CleanWindow:
    t_s: FloatArray  # uniform grid [s after the record epoch]
    eta_m: FloatArray
    notes: list[str] = field(default_factory=list)

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])


def clean_window(rec: ElevationRecord, *, gap_policy: Literal["longest", "interpolate"] =
                 "interpolate", max_gap_s: float = 5.0, resample: bool = False,
                 window_s: float | None = None, start_s: float | None = None) -> CleanWindow:
    """A gap-free, uniformly sampled window of the record (see the module docstring)."""
    t = np.asarray(rec.t_s, dtype=float)
    z = np.asarray(rec.eta_m, dtype=float)
    if not (t.ndim == z.ndim == 1 and t.size == z.size == np.asarray(rec.valid).size):
        raise InputError(f"times ({t.size}) and elevations ({z.size}) differ in number",
                         source=rec.source)
    finite = np.nonzero(np.isfinite(t))[0]
    steps = np.diff(t[finite])
    if np.any(steps <= 0):  # a record runs forward in time: reversed, shuffled, repeated
        k = int(np.argmax(steps <= 0))
        i, j = int(finite[k]), int(finite[k + 1])
        where = (f"line {rec.lines[j]}" if rec.lines is not None and j < len(rec.lines)
                 else f"sample {j}")
        what = "repeats" if steps[k] == 0 else "is before"
        raise InputError(f"{where}: time {t[j]:.6g} s {what} the previous sample's "
                         f"{t[i]:.6g} s: a record's times must increase",
                         source=rec.source, field="time")
    ok = np.asarray(rec.valid, dtype=bool) & np.isfinite(z) & np.isfinite(t)
    if np.sum(ok) < 16:
        raise InputError(f"only {int(np.sum(ok))} usable samples", source=rec.source)
    tv, zv = t[ok], z[ok]
    dt = float(np.median(steps))
    steps = np.diff(tv)
    gap = steps > 1.5 * dt
    bridged = gap & (steps <= max_gap_s) if gap_policy == "interpolate" else np.zeros_like(gap)
    breaks = np.nonzero(gap & ~bridged)[0]
    # Segments between unbridged gaps; take the longest (or the one holding start_s).
    bounds = np.concatenate([[0], breaks + 1, [tv.size]])
    segs = [(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b - a > 1]
    if not segs:
        raise InputError(f"no two consecutive usable samples within {1.5 * dt:g} s (1.5 "
                         f"sample steps) or a bridged gap (--max-gap {max_gap_s:g} s): no "
                         "gap-free window", source=rec.source)
    if start_s is not None:
        span = _span(rec, float(tv[0]), float(tv[-1]))
        if not tv[0] <= start_s <= tv[-1]:
            raise InputError(f"the record spans {span}: nothing at the asked time",
                             source=rec.source, field="--time")
        inside = [s for s in segs if tv[s[0]] <= start_s <= tv[s[1] - 1]]
        if not inside:
            raise InputError("the asked time falls in a gap of the record (gap-free runs: "
                             + ", ".join(_span(rec, float(tv[a]), float(tv[b - 1]))
                                         for a, b in segs[:4])
                             + (", ..." if len(segs) > 4 else "") + ")",
                             source=rec.source, field="--time")
        segs = inside
    a, b = max(segs, key=lambda s: tv[s[1] - 1] - tv[s[0]])
    ts, zs = tv[a:b], zv[a:b]
    inner = np.diff(ts)
    jitter = float(np.max(np.abs(inner[inner <= 1.5 * dt] - dt)) / dt) if inner.size else 0.0
    if jitter > 0.05 and not resample:
        raise InputError(f"uneven sampling (interval jitter {100 * jitter:.0f} % of "
                         f"{dt:g} s); pass resample to interpolate onto a uniform grid",
                         source=rec.source)
    t0 = ts[0] if start_s is None else max(ts[0], start_s)
    t1 = ts[-1] if window_s is None else min(ts[-1], t0 + window_s)
    # round, not floor: a median interval a hair too long must not drop the last sample
    grid = t0 + dt * np.arange(round((t1 - t0) / dt) + 1)
    if grid.size < 16:
        raise InputError("the clean window is too short (< 16 samples)", source=rec.source)
    eta = np.interp(grid, ts, zs)
    notes = []
    n_gaps = int(np.sum(gap))
    if n_gaps:
        notes.append(f"{n_gaps} gap(s) in the record; {int(np.sum(bridged))} of at most "
                     f"{max_gap_s:g} s bridged by linear interpolation; the analysed window "
                     "is the longest gap-free run" if gap_policy == "interpolate" else
                     f"{n_gaps} gap(s) in the record; the analysed window is the longest "
                     "gap-free run")
    if jitter > 1e-6:
        notes.append(f"resampled to a uniform {dt:g} s grid (jitter {100 * jitter:.2g} %)")
    epoch = rec.epoch
    start = (epoch + timedelta(seconds=float(grid[0]))).isoformat() if epoch else \
        f"t = {grid[0]:g} s"
    notes.append(f"window {start}, {grid[-1] - grid[0]:.0f} s, {grid.size} samples at "
                 f"{1 / dt:.4g} Hz")
    return CleanWindow(grid, eta, notes)


def _span(rec: ElevationRecord, t0: float, t1: float) -> str:
    """'<UTC> to <UTC>' of two record times (or 't = a to b s' without an epoch)."""
    if rec.epoch is None:
        return f"t = {t0:g} to {t1:g} s"
    return " to ".join((rec.epoch + timedelta(seconds=x)).strftime("%Y-%m-%d %H:%M:%S UTC")
                       for x in (t0, t1))


@dataclass
class Decomposition:
    """All DFT components of a window, sorted by energy, and the chosen sea."""

    sea: SeaState
    freq_hz: FloatArray
    amplitude_m: FloatArray
    phase_rad: FloatArray
    power_m2: FloatArray  # variance of each component: a^2/2, a^2 for the Nyquist bin
    variance_m2: float
    window: CleanWindow
    epoch: datetime | None
    notes: list[str]

    @property
    def hs_record_m(self) -> float:
        """4 std of the detrended window (the record's significant wave height)."""
        return 4.0 * math.sqrt(self.variance_m2)

    def explained(self, n: int | None = None) -> FloatArray | float:
        """Variance fraction explained by the top ``n`` components (all n if None)."""
        frac = np.cumsum(self.power_m2) / self.variance_m2
        return frac if n is None else float(frac[min(n, frac.size) - 1])


def decompose(rec: ElevationRecord, n_components: int | None = DEFAULT_COMPONENTS, *,
              depth_m: float | None = None, min_period_s: float = 1.0,
              max_period_s: float = 40.0, detrend: Literal["linear", "mean", "none"] = "linear",
              window_s: float | None = DEFAULT_WINDOW_S, **window_options: object
              ) -> Decomposition:
    """Decompose a record (see the module docstring); ``None`` keeps every bin.

    Bins with periods outside [min_period_s, max_period_s] are left out (0 and
    inf keep them all). ``window_s`` (default 20 min, ``None``: the whole clean
    run) limits the analysed window. ``detrend``: the linear trend (default, for real records),
    the mean, or nothing is removed first; components exactly on DFT bins come
    back exactly only without the linear detrend.
    """
    depth = depth_m if depth_m is not None else rec.depth_m
    if depth is None or not depth > 0:
        raise InputError("the water depth is unknown for this record: give it (--depth, "
                         "or depth_m of the spectrum node)",
                         source=rec.source, field="depth_m")
    win = clean_window(rec, window_s=window_s, **window_options)  # type: ignore[arg-type]
    eta = win.eta_m
    m = eta.size
    x = np.arange(m)
    if detrend == "linear":
        eta = eta - np.polyval(np.polyfit(x, eta, 1), x)
    elif detrend == "mean":
        eta = eta - eta.mean()
    elif detrend != "none":
        raise ValueError("detrend must be 'linear', 'mean' or 'none'")
    variance = float(np.mean((eta - eta.mean()) ** 2))
    if not variance > FLAT_VARIANCE_M2:
        raise InputError(f"the record is flat (elevation std {math.sqrt(max(variance, 0)):.2g} m"
                         "): no waves to decompose", source=rec.source)
    X = np.fft.rfft(eta)
    f = np.fft.rfftfreq(m, win.dt_s)
    amp = 2.0 * np.abs(X) / m
    power = amp**2 / 2.0
    if m % 2 == 0:
        amp[-1] /= 2.0  # the Nyquist bin is not doubled, and its cosine has power a^2
        power[-1] = amp[-1] ** 2
    phase = -np.angle(X)
    long_ok = np.ones(f.size, bool) if math.isinf(max_period_s) else f * max_period_s >= 1.0
    band = (f > 0) & long_ok & (f * min_period_s <= 1.0)
    order = np.argsort(-(amp[band] ** 2), kind="stable")
    fb, ab, pb = f[band][order], amp[band][order], phase[band][order]
    pw = power[band][order]
    n = fb.size if n_components is None else min(int(n_components), fb.size)
    if n < 1:
        raise InputError("no DFT components in the period band", source=rec.source)
    when = (rec.epoch + timedelta(seconds=float(win.t_s[0]))).strftime(
        "%Y-%m-%d %H:%M:%S UTC") if rec.epoch else f"t = {win.t_s[0]:g} s"
    sea = SeaState.from_components(
        1.0 / fb[:n], 2.0 * ab[:n], pb[:n], depth_m=float(depth),
        name=f"{rec.kind} record, window from {when}: top {n} of {fb.size} DFT components",
        source=rec.source)
    decomposition = Decomposition(sea, fb, ab, pb, pw, variance, win, rec.epoch,
                                  [*rec.notes, *win.notes])
    decomposition.notes.append(
        f"{n} components explain {100 * decomposition.explained(n):.1f} % of the variance; "
        f"phases referenced to the window start (sim time 0)")
    return decomposition
