"""Phase-resolved wave prediction at the vehicle from a buoy up-wave (ROS-free).

A buoy at ``(x_b, y_b)`` records its heave ``eta_b(t_i)``. Over the window
``[t0 - W, t0]`` the predictor fits

    eta_b(t) = sum_j a_j cos(w_j (t - t0)) + b_j sin(w_j (t - t0)),   w_j = 2 pi j / W,

by least squares, for the ``j`` whose periods lie in ``[min_period_s,
max_period_s]``. Why least squares at the window's own DFT frequencies: on a
complete, evenly sampled window the columns are orthogonal and the fit *is*
the DFT (the paper's decomposition, :mod:`decompose`); it also takes a record
with dropouts (a buoy's flagged samples) without interpolating, and a fixed
grid makes the predictor a linear filter whose limit is stated: the window's
resolution ``1/W``.

``frequencies="regularized"`` (a broadband sea) fits ``w_j = 2 pi j / (q W)``,
``q = oversample`` times finer than the window resolves, with a ridge penalty
(Tikhonov; ridge regression on an over-complete basis). Why: the DFT grid's fit
is ``W``-periodic, so what it propagates to the vehicle near the window's end
is partly the window's *start* wrapped around (the record's jump between its
ends, dispersed). The penalised over-complete fit matches the record as well
but has no period ``W``; it decays outside the window instead of repeating.
Measured (``wave-mpc realism --lead``: CDIP 067's spectrum at random
frequencies, no period, a buoy 100 m up-wave, 400 s window): particle velocity
error at the vehicle 15 % now and 40 % 6 s ahead on the grid, 2 % and 8 %
regularized.

Each fitted component becomes a :class:`SeaState` component travelling in
``direction_rad`` (a heave-only buoy cannot measure it: the mean direction is
given), referenced to ``t0`` and shifted so that its phase is right at the
buoy; evaluated at any ``x`` on ``y = 0``, where the vehicle moves, the field
is the prediction propagated with the finite-depth dispersion relation. With
``directional`` the buoy's horizontal displacement is fitted too, and each
frequency's direction and spreading come from the record (:func:`_directional`).

Predictable zone (Wu 2004; Naaijen, Trulsen & Blondel-Couprie 2014): energy
measured at the buoy during the window reaches a point ``D`` down-wave (along
the direction) ``D / c_g`` later, ``c_g`` its group velocity; the prediction
there is complete for ``t`` in ``[t0 - W + D / c_g,min, t0 + D / c_g,max]``
over the fitted band. Ahead of ``t0 + D / c_g,max`` the fastest (longest)
waves of the future have not reached the buoy yet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import G
from ..errors import InputError
from ..sea.buoy import ElevationRecord
from ..sea.spectra import normal_spreading
from ..sea.waves import SeaState, WaveField, solve_dispersion

FloatArray = NDArray[np.float64]


def group_velocity(period_s: ArrayLike, depth_m: float, g: float = G) -> FloatArray:
    """Group velocity c_g = d(omega)/dk [m/s] of linear waves of ``period_s`` at depth."""
    omega = 2.0 * np.pi / np.asarray(period_s, dtype=float)
    k = solve_dispersion(omega, depth_m, g)
    kd = k * depth_m
    # 2kd/sinh(2kd), written to stay finite in deep water
    ratio = np.where(kd > 20.0, 0.0, 2.0 * kd / np.sinh(np.minimum(2.0 * kd, 80.0)))
    return 0.5 * (omega / k) * (1.0 + ratio)


#: How a window's frequencies are chosen (see :class:`PredictorConfig`).
FREQUENCIES = ("grid", "regularized", "fitted")


@dataclass(frozen=True)
class PredictorConfig:
    """How the sea is fitted from the buoy's record (times in s, lengths in m)."""

    window_s: float = 200.0
    min_period_s: float = 3.0
    max_period_s: float = 25.0
    #: where the waves travel to [rad, 0 = +x]; one heave buoy cannot tell.
    direction_rad: float = 0.0
    #: ``grid``: the window's DFT frequencies; ``regularized``: ``oversample`` times
    #: finer, ridge-penalised (a broadband sea); ``fitted``: the ``components``
    #: strongest spectral peaks, their frequencies refined by least squares (a sea
    #: of few discrete components, which a grid smears).
    frequencies: str = "grid"
    components: int = 16
    oversample: int = 2
    #: the ridge penalty, relative to the mean diagonal of the normal equations
    ridge: float = 1e-3
    #: use the buoy's horizontal displacement too (a Spotter's x, y): each
    #: frequency's direction and spreading from the record (``direction_rad`` is
    #: then not used) and the prediction the conditional mean under that spreading
    directional: bool = False
    #: directional: also predict the sway velocity v at the vehicle (three directions
    #: per frequency, exact for the elevation and u, v, w there: the 6-DOF vehicle);
    #: off, one component forward and one back along x (exact for the elevation, u
    #: and w on y = 0: the 2-D model, as the 2-D studies were measured)
    sway: bool = False

    def __post_init__(self) -> None:
        if not (self.window_s > 0 and math.isfinite(self.window_s)):
            raise InputError(f"window must be > 0 s, got {self.window_s}", field="window_s")
        if not 0 < self.min_period_s < self.max_period_s:
            raise InputError("need 0 < min_period_s < max_period_s", field="min_period_s")
        if self.max_period_s > self.window_s:
            raise InputError("max_period_s must not exceed the window", field="max_period_s")
        if self.frequencies not in FREQUENCIES:
            raise InputError(f"frequencies must be one of {', '.join(FREQUENCIES)}, got "
                             f"{self.frequencies!r}", field="frequencies")
        if self.components < 1:
            raise InputError("components must be >= 1", field="components")
        if not 1 <= self.oversample <= 16:
            raise InputError(f"oversample must be in [1, 16], got {self.oversample}",
                             field="oversample")
        if not (0.0 < self.ridge < 1.0):
            raise InputError(f"ridge must be in (0, 1), got {self.ridge}", field="ridge")
        if self.sway and not self.directional:
            raise InputError("sway is the directional fit's option (without it every "
                             "component travels along direction_rad, its sway included)",
                             field="sway")


@dataclass(frozen=True)
class Prediction:
    """A fitted sea (phases at the vehicle's line y = 0, referenced to ``t0_s``), the
    times [s] it is complete for at the vehicle, and the fit's residual std [m]."""

    sea: SeaState
    t0_s: float
    zone_s: tuple[float, float]
    residual_std_m: float
    samples: int

    @property
    def horizon_s(self) -> float:
        """How far ahead of ``t0_s`` the prediction holds (may be < 0: not at all)."""
        return self.zone_s[1] - self.t0_s


def predictable_zone(period_s: ArrayLike, depth_m: float, distance_m: float, window_s: float,
                     t0_s: float, g: float = G) -> tuple[float, float]:
    """[start, end] [s] of the predictable zone ``distance_m`` down-wave of the buoy
    (see the module docstring); negative distances (the point is up-wave) give the
    mirrored zone of waves that reach the point first."""
    cg = group_velocity(period_s, depth_m, g)
    d = float(distance_m)
    lag = d / cg
    return float(t0_s - window_s + lag.max()), float(t0_s + lag.min())


def predict_from_buoy(t_s: ArrayLike, eta_m: ArrayLike, buoy_xy: tuple[float, float],
                      depth_m: float, config: PredictorConfig = PredictorConfig(), *,
                      vehicle_xy: tuple[float, float] = (0.0, 0.0),
                      t0_s: float | None = None, g: float = G, trend: bool = False,
                      horizontal: tuple[ArrayLike, ArrayLike] | None = None
                      ) -> Prediction:
    """Fit the window ending at ``t0_s`` (default: the last sample) of a buoy record
    (``t_s``, ``eta_m``: (N,) [s], [m]; NaN = a dropped sample) and propagate it.

    ``vehicle_xy`` sets the distance of the predictable zone (and, directional,
    where the prediction is made); ``trend`` fits a linear drift of the record with
    the waves (a record integrated from a velocity: taken out beforehand it would
    leak into every component). ``horizontal``: the buoy's x, y positions (N,) [m]
    at the same times, needed by ``config.directional`` (see
    :func:`_directional`); ``buoy_xy`` is then where it is moored (their mean).
    Raises :class:`InputError` when the window holds too few samples for its
    components.
    """
    t = np.asarray(t_s, dtype=float)
    eta = np.asarray(eta_m, dtype=float)
    if t.shape != eta.shape or t.ndim != 1:
        raise InputError("buoy times and elevations must be 1-D arrays of one length")
    channels = [eta]
    if config.directional:
        if horizontal is None:
            raise InputError("a directional prediction needs the buoy's horizontal "
                             "displacement", field="directional")
        channels += [np.asarray(h, dtype=float) for h in horizontal]
        if any(c.shape != t.shape for c in channels):
            raise InputError("buoy times, elevations and positions must be of one length")
    t0 = float(t[-1]) if t0_s is None else float(t0_s)
    W = config.window_s
    finite = np.all([np.isfinite(c) for c in channels], axis=0)
    keep = (t > t0 - W + 1e-9) & (t <= t0 + 1e-9) & finite  # (t0 - W, t0]
    tw, yw = t[keep] - t0, eta[keep]
    q = config.oversample if config.frequencies == "regularized" else 1
    j = np.arange(max(1, math.ceil(q * W / config.max_period_s - 1e-9)),
                  math.floor(q * W / config.min_period_s + 1e-9) + 1)
    omega = 2.0 * np.pi * j / (q * W)
    need = 2 * math.ceil(j.size / q) + 1  # the penalty, not the samples, fixes the rest
    if tw.size < need:
        raise InputError(f"the window holds {tw.size} samples, too few for {j.size // q} "
                         f"components (need {need})", field="window_s")
    if config.frequencies == "fitted":
        omega = _fitted_frequencies(tw, yw, omega, config, trend)
    ridge = config.ridge if config.frequencies == "regularized" else 0.0
    ys = np.stack([c[keep] for c in channels], axis=1)  # (N, channels)
    coef, residual = _amplitudes(tw, ys, omega, reuse=config.frequencies != "fitted",
                                 trend=trend, ridge=ridge)
    n = omega.size
    # a cos(w s) + b sin(w s) = Re(C exp(-i w s)) with C = a + i b, s = t - t0
    C = coef[:n] + 1j * coef[n: 2 * n]  # (n, channels)
    period = 2.0 * np.pi / omega
    k = solve_dispersion(omega, depth_m, g)
    residual_std = float(np.std(residual[:, 0]))
    if config.directional:
        sea, beta = _directional(omega, k, C, depth_m, buoy_xy, vehicle_xy, t0,
                                 noise_var=4.0 * residual_std ** 2 / max(tw.size, 1),
                                 sway=config.sway)
    else:
        beta = config.direction_rad
        along = buoy_xy[0] * math.cos(beta) + buoy_xy[1] * math.sin(beta)
        # at the buoy theta = k*along - w (t - t0) + phi must equal -w (t - t0) + arg C
        phase = np.angle(C[:, 0] * np.exp(-1j * k * along))
        sea = SeaState.from_components(period, 2.0 * np.abs(C[:, 0]), phase,
                                       np.full(n, beta), depth_m=depth_m,
                                       reference_time_s=t0, name="predicted from the buoy")
    distance = (vehicle_xy[0] - buoy_xy[0]) * math.cos(beta) + \
        (vehicle_xy[1] - buoy_xy[1]) * math.sin(beta)
    zone = predictable_zone(period, depth_m, distance, W, t0, g)
    return Prediction(sea, t0, zone, residual_std, int(tw.size))


#: Directions of the spreading each frequency's prior is sampled at, in its std
#: (as :func:`spectra.short_crested` spreads a band), and their weights.
_SPREAD_X, _SPREAD_W = normal_spreading(15)
#: Half the band [Hz] over which a buoy's directional moments are averaged
#: (NDBC reports them in bands of 0.005-0.02 Hz).
MOMENT_HALF_BAND_HZ = 0.005
#: The x, y fits' error relative to the signal: on a finite window they do not
#: follow the heave's fit exactly (noise-free long-crested record: X / (i coth Z)
#: within 4-6 % on the strongest bins), and taken as exact they would pass that
#: on to the amplitudes (broadband sea, 200 m: 8-9 % velocity error, 5-6 % with this).
HORIZONTAL_ERROR = 0.15


def _directional(omega: FloatArray, k: FloatArray, C: FloatArray, depth_m: float,
                 buoy_xy: tuple[float, float], vehicle_xy: tuple[float, float],
                 t0: float, noise_var: float, sway: bool = False
                 ) -> tuple[SeaState, float]:
    """The sea at the vehicle given a directional buoy's heave and horizontal
    displacement, each (n,) complex amplitudes at ``omega`` (``C``: (n, 3)).

    Per frequency the buoy gives three numbers, a short-crested sea has more: the
    crests from each direction reach the vehicle with their own phase. So (i) the
    directional moments a1, b1, a2, b2 (Longuet-Higgins et al. 1963; what a Spotter
    or NDBC reports, averaged over a band of frequencies) give a mean direction
    (from a1, b1) and a spreading (of a wrapped normal, from r1 and r2; cf. Kuik et
    al. 1988), the prior; (ii) the prediction is the conditional mean of the
    directional amplitudes given the three numbers under that prior (Gaussian
    sea), propagated each along its direction: it shrinks what the buoy cannot tell
    and is exact for a long-crested sea (r1 = 1). At the vehicle the result is, per
    frequency, one forward and one backward component along x, which give its
    elevation and the particle velocities u, w exactly there (on y = 0: the 2-D
    model); with ``sway``, three components, along the frequency's mean direction and
    120 degrees either side of it, which give the elevation and u, v, w exactly
    there (and are the one component of a long-crested sea).
    Returns the sea and the energy-weighted mean direction [rad].
    """
    coth = 1.0 / np.tanh(np.minimum(k * depth_m, 20.0))
    Z, X, Y = C[:, 0], C[:, 1], C[:, 2]
    # a surface particle's horizontal displacement: X = i coth(kd) sum cos(th) A, Y: sin
    band = np.abs(omega[:, None] - omega[None, :]) <= 2.0 * np.pi * MOMENT_HALF_BAND_HZ + 1e-12
    power = band @ np.abs(Z) ** 2
    safe = np.maximum(power, 1e-300)
    a1 = band @ (np.imag(np.conj(Z) * X) / coth) / safe
    b1 = band @ (np.imag(np.conj(Z) * Y) / coth) / safe
    a2 = band @ ((np.abs(X) ** 2 - np.abs(Y) ** 2) / coth ** 2) / safe
    b2 = band @ (2.0 * np.real(X * np.conj(Y)) / coth ** 2) / safe
    mean = np.arctan2(b1, a1)
    # the spreading of a wrapped normal from r1 = exp(-s^2 / 2) and r2 = exp(-2 s^2);
    # noise and the window's leakage bias both low, and a bias d in r1 puts 2d in
    # s^2, in r2 d/2: the smaller of the two spreads
    r1 = np.clip(np.hypot(a1, b1), 1e-6, 1.0)
    r2 = np.clip(np.hypot(a2, b2), 1e-6, 1.0)
    spread = np.minimum(np.sqrt(-2.0 * np.log(r1)), np.sqrt(-0.5 * np.log(r2)))
    theta = mean[:, None] + spread[:, None] * _SPREAD_X[None, :]  # (n, J)
    prior = (power / band.sum(axis=1))[:, None] * _SPREAD_W[None, :]  # E|A_j|^2
    H = np.stack([np.ones_like(theta), 1j * coth[:, None] * np.cos(theta),
                  1j * coth[:, None] * np.sin(theta)], axis=1)  # (n, 3, J)
    Hh = np.conj(np.swapaxes(H, 1, 2))  # (n, J, 3)
    G = H @ (prior[:, :, None] * Hh)
    # + the fit's noise: at least 1e-9 of the signal (a long-crested prior is rank 1),
    # and for x, y HORIZONTAL_ERROR of it (see there)
    signal = np.real(np.trace(G, axis1=1, axis2=2)) / 3.0
    floor = np.maximum(noise_var, 1e-9 * signal)
    horiz = np.maximum(floor, HORIZONTAL_ERROR ** 2 * signal)
    G = G + 1e-300 * np.eye(3)
    G[:, 0, 0] += floor
    G[:, 1, 1] += horiz
    G[:, 2, 2] += horiz
    gain = prior[:, :, None] * Hh @ np.linalg.inv(G)  # (n, J, 3)
    A = np.einsum("njc,nc->nj", gain, C)  # each direction's amplitude at the buoy
    rx, ry = vehicle_xy[0] - buoy_xy[0], vehicle_xy[1] - buoy_xy[1]
    at_vehicle = A * np.exp(1j * k[:, None] * (np.cos(theta) * rx + np.sin(theta) * ry))
    g_eta = at_vehicle.sum(axis=1)
    g_u = (np.cos(theta) * at_vehicle).sum(axis=1)  # what vx sees of each direction
    if sway:
        g_v = (np.sin(theta) * at_vehicle).sum(axis=1)
        dirs = mean[:, None] + np.array([0.0, 2.0 * np.pi / 3.0, -2.0 * np.pi / 3.0])
        M = np.stack([np.ones_like(dirs), np.cos(dirs), np.sin(dirs)], axis=1)  # (n, 3, 3)
        amp = np.linalg.solve(M, np.stack([g_eta, g_u, g_v], axis=1)[:, :, None])[:, :, 0]
    else:
        dirs = np.stack([np.zeros(omega.size), np.full(omega.size, np.pi)], axis=1)
        amp = np.stack([0.5 * (g_eta + g_u), 0.5 * (g_eta - g_u)], axis=1)
    # each component's phase at the origin, from its amplitude at the vehicle
    at_origin = amp * np.exp(-1j * k[:, None] * (np.cos(dirs) * vehicle_xy[0]
                                                 + np.sin(dirs) * vehicle_xy[1]))
    period = np.tile(2.0 * np.pi / omega, dirs.shape[1])
    height, phase = 2.0 * np.abs(amp.T.ravel()), np.angle(at_origin.T.ravel())
    direction = dirs.T.ravel()
    sea = SeaState.from_components(period, height, phase, direction, depth_m=depth_m,
                                   reference_time_s=t0,
                                   name="predicted from a directional buoy")
    e = np.abs(Z) ** 2
    beta = float(math.atan2(np.sum(e * np.sin(mean)), np.sum(e * np.cos(mean))))
    return sea, beta


def _design(tw: FloatArray, omega: FloatArray, trend: bool = False) -> FloatArray:
    arg = np.outer(tw, omega)
    extra = [np.ones((tw.size, 1))]  # + the mean level (and a drift)
    if trend:
        extra.append(tw[:, None] / max(float(np.ptp(tw)), 1.0))
    return np.hstack([np.cos(arg), np.sin(arg), *extra])


@lru_cache(maxsize=4)
def _grid_solver(tw_bytes: bytes, omega_bytes: bytes, trend: bool = False,
                 ridge: float = 0.0) -> tuple[FloatArray, FloatArray]:
    """(design matrix, its pseudo-inverse) of a window's sample offsets and the grid.
    A buoy sampled on a fixed clock and refitted on whole seconds sees the same few
    offset patterns again and again: one SVD each, then a product per fit.
    ``ridge`` > 0: the penalised solve instead, the harmonics' coefficients only
    penalised (by ``ridge`` times the normal matrix's mean diagonal)."""
    A = _design(np.frombuffer(tw_bytes), np.frombuffer(omega_bytes), trend)
    if ridge == 0.0:
        return A, np.linalg.pinv(A)
    normal = A.T @ A
    n = 2 * (np.frombuffer(omega_bytes).size)
    penalty = np.zeros(A.shape[1])
    penalty[:n] = ridge * float(np.trace(normal)) / A.shape[1]
    return A, np.linalg.solve(normal + np.diag(penalty), A.T)


def _amplitudes(tw: FloatArray, yw: FloatArray, omega: FloatArray, *, reuse: bool = False,
                trend: bool = False, ridge: float = 0.0) -> tuple[FloatArray, FloatArray]:
    """Least-squares [a (n), b (n), mean] of ``yw`` ((N,) or (N, channels)) at ``omega``
    (``ridge``: penalised, see :func:`_grid_solver`), and the residual. ``reuse``:
    keep the solver for these sample offsets and frequencies (a grid)."""
    if reuse or ridge:  # offsets to the nanosecond: the same clock gives the same key
        A, pinv = _grid_solver(np.round(np.asarray(tw, float), 9).tobytes(),
                               np.ascontiguousarray(omega, float).tobytes(), trend, ridge)
        coef = pinv @ yw
    else:
        A = _design(tw, omega, trend)
        coef, *_ = np.linalg.lstsq(A, yw, rcond=None)
    return coef, yw - A @ coef


def _fitted_frequencies(tw: FloatArray, yw: FloatArray, grid: FloatArray,
                        config: PredictorConfig, trend: bool = False) -> FloatArray:
    """The ``components`` strongest peaks of a Hann-windowed, 8x zero-padded
    periodogram inside the band, then all frequencies refined together by
    least squares on the fit's residual (variable projection: the amplitudes are
    the linear solve at each trial set)."""
    from scipy.optimize import least_squares
    from scipy.signal import find_peaks

    dt = float(np.median(np.diff(tw))) if tw.size > 1 else 1.0
    n = round((tw[-1] - tw[0]) / dt) + 1
    even = np.interp(tw[0] + dt * np.arange(n), tw, yw)  # dropouts bridged for the search only
    spec = np.abs(np.fft.rfft((even - even.mean()) * np.hanning(n), 8 * n))
    freq = 2.0 * np.pi * np.fft.rfftfreq(8 * n, dt)
    band = (freq >= grid.min() * 0.999) & (freq <= grid.max() * 1.001)
    peaks, _ = find_peaks(np.where(band, spec, 0.0))
    if peaks.size == 0:
        return grid
    top = peaks[np.argsort(spec[peaks])[::-1][: config.components]]
    start = np.sort(freq[top])
    # each within half a DFT step of its peak: two frequencies closer than the window
    # resolves make the solve singular (their amplitudes grow without bound)
    half = np.pi / config.window_s
    lo = np.maximum(start - half, grid.min() * 0.9)
    hi = np.maximum(np.minimum(start + half, grid.max() * 1.1), lo + 1e-9)
    res = least_squares(lambda w: _amplitudes(tw, yw, w, trend=trend)[1],
                        np.clip(start, lo, hi),
                        bounds=(lo, hi), x_scale=1e-3)
    return np.sort(res.x)


class BuoyRecord:
    """The buoy's record the fits use: heave and where it floats (x, y), samples in
    time order (a repeated or older stamp, or a non-finite value, is not kept),
    trimmed to the window."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self.t: list[float] = []
        self.heave: list[float] = []
        self.x: list[float] = []
        self.y: list[float] = []

    def add(self, t_s: float, heave_m: float, x_m: float = 0.0, y_m: float = 0.0) -> bool:
        """Append one sample; False if it was not kept."""
        if not all(math.isfinite(v) for v in (t_s, heave_m, x_m, y_m)) or \
                (self.t and t_s <= self.t[-1]):
            return False
        self.t.append(float(t_s))
        self.heave.append(float(heave_m))
        self.x.append(float(x_m))
        self.y.append(float(y_m))
        return True

    def extend(self, t_s: ArrayLike, heave_m: ArrayLike, x_m: ArrayLike | None = None,
               y_m: ArrayLike | None = None) -> None:
        t = np.asarray(t_s, float)
        x = np.zeros(t.size) if x_m is None else np.asarray(x_m, float)
        y = np.zeros(t.size) if y_m is None else np.asarray(y_m, float)
        for ti, h, xi, yi in zip(t, np.asarray(heave_m, float), x, y, strict=True):
            self.add(ti, h, xi, yi)

    @property
    def moored_xy(self) -> tuple[float, float]:
        """Where the buoy is moored: the mean of where it floated over the record."""
        return float(np.mean(self.x)), float(np.mean(self.y))

    def trim(self, t0_s: float) -> None:
        """Forget what is older than the window ending at ``t0_s`` (one second kept spare)."""
        first = next((i for i, t in enumerate(self.t) if t > t0_s - self.window_s - 1.0),
                     len(self.t))
        del self.t[:first], self.heave[:first], self.x[:first], self.y[:first]

    def missing(self, t0_s: float) -> str:
        """'' when the record covers the window ending at ``t0_s`` (to two samples), else
        what is missing: a fit of part of the window extrapolates, worse than none."""
        if len(self.t) < 3:
            return "no buoy record"
        dt = float(np.median(np.diff(self.t)))
        if self.t[-1] < t0_s - 2 * dt:
            return f"the buoy record ends at {self.t[-1]:.1f} s"
        if self.t[0] > t0_s - self.window_s + 2 * dt:
            return (f"the buoy record starts at {self.t[0]:.1f} s "
                    f"(window {self.window_s:g} s)")
        return ""


@dataclass
class BuoySimulator:
    """A wave buoy at ``(x_m, y_m)`` following the true sea's surface: its heave every
    1/``rate_hz`` s (a Spotter: 2.5 Hz) with white noise ``noise_std_m``, seeded."""

    field: WaveField
    x_m: float
    y_m: float
    rate_hz: float = 2.5
    noise_std_m: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def record(self, t_start_s: float, t_end_s: float) -> tuple[FloatArray, FloatArray]:
        """(times (N,), heave (N,)) sampled in [t_start_s, t_end_s]."""
        t = self._times(t_start_s, t_end_s)
        eta = self.field.eta_xy(self.x_m, self.y_m, t)
        return t, eta + self.noise_std_m * self._rng.standard_normal(t.size)

    def record_xyz(self, t_start_s: float, t_end_s: float
                   ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(times, x, y, heave), each (N,): where the buoy floats (its mooring plus
        the surface's horizontal displacement, :meth:`WaveField.surface_displacement_xy`)
        and its heave, each with the noise; a directional buoy's record."""
        t = self._times(t_start_s, t_end_s)
        eta = self.field.eta_xy(self.x_m, self.y_m, t)
        dx, dy = self.field.surface_displacement_xy(self.x_m, self.y_m, t)
        noise = self.noise_std_m * self._rng.standard_normal((3, t.size))
        return t, self.x_m + dx + noise[0], self.y_m + dy + noise[1], eta + noise[2]

    def _times(self, t_start_s: float, t_end_s: float) -> FloatArray:
        dt = 1.0 / self.rate_hz
        return t_start_s + dt * np.arange(math.floor((t_end_s - t_start_s) / dt + 1e-9) + 1)


@dataclass
class RecordReplay:
    """A real buoy's heave record (:func:`sources.read_elevation`) played back as a
    buoy at ``(x_m, y_m)``: the sample taken ``start_s`` + t after the record's first
    is reported at sim time t. Its flagged samples are not reported (a buoy's
    dropouts, which the predictor takes as they come); nor is anything after the
    record's end. Heave only: the files' horizontal axes are not mapped to the
    stack's frame, so a replay is fitted with the mean direction given."""

    rec: ElevationRecord
    x_m: float
    y_m: float
    start_s: float = 0.0

    def __post_init__(self) -> None:
        t = np.asarray(self.rec.t_s, float)
        ok = np.asarray(self.rec.valid, bool) & np.isfinite(self.rec.eta_m)
        self._t = t[ok] - t[0] - self.start_s
        self._eta = np.asarray(self.rec.eta_m, float)[ok]

    @property
    def end_s(self) -> float:
        """Sim time [s] of the record's last reported sample."""
        return float(self._t[-1]) if self._t.size else -math.inf

    def record(self, t_start_s: float, t_end_s: float) -> tuple[FloatArray, FloatArray]:
        """(sim times (N,), heave (N,)) of the samples in [t_start_s, t_end_s]."""
        keep = (self._t >= t_start_s - 1e-9) & (self._t <= t_end_s + 1e-9)
        return self._t[keep], self._eta[keep]


@dataclass
class BuoyForecaster:
    """The live chain's wave information: a buoy recording since ``W`` before the run
    (deployed earlier), refitted every ``update_period_s`` on its latest window.

    ``__call__(t)`` gives the predicted sea to use at time ``t`` (a new object at
    each update; the buoy's record covers the window from the start);
    ``predictions`` keeps every fit with its zone.
    """

    buoy: BuoySimulator
    depth_m: float
    config: PredictorConfig = PredictorConfig()
    update_period_s: float = 1.0
    vehicle_xy: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        self.record = BuoyRecord(self.config.window_s)
        self._extend(-self.config.window_s, 0.0)
        self._last: Prediction | None = None
        self.predictions: list[Prediction] = []

    def __call__(self, t_s: float) -> SeaState:
        due = self._last is None or t_s >= self._last.t0_s + self.update_period_s - 1e-9
        if due:
            t0 = math.floor(t_s / self.update_period_s + 1e-9) * self.update_period_s
            rec = self.record
            if t0 > rec.t[-1] + 1e-9:
                self._extend(rec.t[-1], t0)  # its first sample is rec's last
            rec.trim(t0)
            self._last = predict_from_buoy(rec.t, rec.heave, (self.buoy.x_m, self.buoy.y_m),
                                           self.depth_m, self.config,
                                           vehicle_xy=self.vehicle_xy, t0_s=t0,
                                           g=self.buoy.field.g,
                                           horizontal=(rec.x, rec.y))
            self.predictions.append(self._last)
        assert self._last is not None
        return self._last.sea

    def _extend(self, t_start_s: float, t_end_s: float) -> None:
        if self.config.directional:
            t, x, y, heave = self.buoy.record_xyz(t_start_s, t_end_s)
            self.record.extend(t, heave, x, y)
        else:
            self.record.extend(*self.buoy.record(t_start_s, t_end_s))
