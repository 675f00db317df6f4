"""The sea at the vehicle from its own sensing, no buoy (ROS-free).

What the vehicle feels of the waves most cleanly is their dynamic pressure: its
depth sensor reads ``p = p_atm - rho g z + p_d(t)``. The vehicle's own depth
changes are known, to millimetres over a window, from its DVL's vertical
velocity integrated (bottom lock: noise 1 cm/s at 8 Hz is a random walk of
about 3 mm in the wave band); so over a window

    p_d(t_i) / (rho g) = (p_i - p_atm) / (rho g) + z_rel(t_i) + const,

up to a constant (the unknown start depth and the sensor's offset) and a drift
(a DVL bias), which the fit takes with the waves. That head record is fitted
like a buoy's (:func:`predictor.predict_from_buoy`: the vehicle is its own
buoy, distance 0) and each component's amplitude divided by the depth attenuation
``cosh(k (z + d)) / cosh(k d)`` at the vehicle's mean depth, so the result is a
surface sea whose kinematics at the vehicle are the fit's.

Why not the disturbance force the estimator infers (the route the issue
suggests): measured on Table II, the EKF's heave disturbance correlates 0.12
with the added-mass wave forcing, because quadratic drag on the particle
velocity dominates it and its sign and size depend on the vehicle's own
velocity; the pressure is linear in the sea.

Two forecasts, chosen by evidence (:func:`forecast_skill`, doc/studies/off-oracle.md "Own
sensing"): harmonic, the fitted components continued in time, which forecasts
a sea of a few discrete components (Table II) as long as the fit holds but
continues a broadband sea's past, not its future; and autoregressive
(Yule-Walker), which forecasts one point of a broadband sea for about a wave
period (Fusco & Ringwood 2010). :class:`OwnSensingForecaster`'s ``auto`` picks
at each update the one whose recent forecasts matched the record. The mean
direction is given (a pressure record cannot tell it), as for a heave buoy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import RHO_SEA, G
from ..errors import InputError
from ..sea.waves import SeaState, WaveField, solve_dispersion
from .predictor import Prediction, PredictorConfig, predict_from_buoy
from .sensors import P_ATM_PA, Measurement, SensorSimulator, SensorSuite

FloatArray = NDArray[np.float64]

#: The rate [Hz] the head record is fitted at (a Spotter's).
FIT_RATE_HZ = 2.5

#: ``ar``: the model's order, rate [Hz] and fitted stretch [s]; how much record and
#: forecast [s] its components are fitted to, and the taper at both ends [s]. 20
#: lags at 2 Hz span 10 s, about a period of the seas of interest.
AR_ORDER, AR_RATE_HZ, AR_WINDOW_S = 20, 2.0, 300.0
AR_PAST_S, AR_AHEAD_S, AR_TAPER_S = 30.0, 16.0, 8.0
#: ``auto`` picks, at each update, the one whose forecasts of the last
#: :data:`HINDCAST_S` came closest to the record (over the last few updates).
METHODS = ("harmonic", "ar", "auto")
HINDCAST_S = 6.0

#: The own-sensing fit's default: the harmonic fit of a buoy's record of a few
#: discrete components (a 400 s window resolves Table II's), and the AR model's
#: record; which of the two, :class:`OwnSensingForecaster` decides.
OWN_CONFIG = PredictorConfig(window_s=400.0, min_period_s=4.0, max_period_s=30.0,
                             frequencies="fitted", components=8)


def calm_sea(depth_m: float, reference_time_s: float = 0.0) -> SeaState:
    """The sea told before there is a fit: one component of zero height."""
    return SeaState.from_components([10.0], [0.0], depth_m=depth_m,
                                    reference_time_s=reference_time_s,
                                    name="calm (no own-sensing fit yet)")


def attenuation(period_s: ArrayLike, z_m: float, depth_m: float, g: float = G) -> FloatArray:
    """cosh(k (z + d)) / cosh(k d) of linear waves of ``period_s`` at ``z_m`` (<= 0)."""
    k = solve_dispersion(2.0 * np.pi / np.asarray(period_s, dtype=float), depth_m, g)
    kz, kd = k * z_m, k * depth_m
    return (np.exp(kz) + np.exp(-(kz + 2 * kd))) / (1.0 + np.exp(-2 * kd))


def dynamic_head(t_p: ArrayLike, p_pa: ArrayLike, t_v: ArrayLike, vz_m_s: ArrayLike, *,
                 rho_kg_m3: float = RHO_SEA, g: float = G,
                 p_atm_pa: float = P_ATM_PA) -> tuple[FloatArray, float]:
    """The waves' dynamic pressure as head [m] at the pressure samples (``t_p``,
    ``p_pa``: (N,)), from the DVL's vertical velocity (``t_v``, ``vz_m_s``: (M,),
    covering them), up to a constant (and a drift, if the DVL has a bias); and the
    mean depth z [m]."""
    tp, p = np.asarray(t_p, float), np.asarray(p_pa, float)
    tv, vz = np.asarray(t_v, float), np.asarray(vz_m_s, float)
    if tv.size < 2 or tp.size < 3:
        raise InputError("too few pressure or DVL samples for a fit")
    z_rel = np.concatenate([[0.0], np.cumsum(0.5 * (vz[1:] + vz[:-1]) * np.diff(tv))])
    head = (p - p_atm_pa) / (rho_kg_m3 * g) + np.interp(tp, tv, z_rel)
    z_mean = -float(np.mean((p - p_atm_pa) / (rho_kg_m3 * g)))
    return head - head.mean(), z_mean


def predict_from_own_sensing(t_p: ArrayLike, p_pa: ArrayLike, t_v: ArrayLike,
                             vz_m_s: ArrayLike, vehicle_xy: tuple[float, float],
                             depth_m: float, config: PredictorConfig = OWN_CONFIG, *,
                             method: str = "harmonic", t0_s: float | None = None,
                             g: float = G, rho_kg_m3: float = RHO_SEA) -> Prediction:
    """The sea at the vehicle from its pressure and DVL records over the window ending
    at ``t0_s`` (default: the last pressure sample); see the module docstring.

    ``method``: ``harmonic``, the window's head fitted as ``config`` says and
    continued; ``ar``, an autoregressive forecast of the head (:func:`ar_forecast`)
    made into components by a grid fit of the last :data:`AR_PAST_S` of the record
    and :data:`AR_AHEAD_S` of forecast (both ends tapered, so the components hold the
    forecast, not a wrap-around). The zone is the window's own (distance 0): a
    point forecast's reach is measured (:func:`forecast_skill`), not computed.
    """
    if method not in METHODS[:2]:
        raise InputError(f"method must be one of {', '.join(METHODS[:2])}, got {method!r}",
                         field="method")
    tp, p = np.asarray(t_p, float), np.asarray(p_pa, float)
    t0 = float(tp[-1]) if t0_s is None else float(t0_s)
    keep = (tp > t0 - config.window_s + 1e-9) & (tp <= t0 + 1e-9) & np.isfinite(p)
    head, z_mean = dynamic_head(tp[keep], p[keep], t_v, vz_m_s, rho_kg_m3=rho_kg_m3, g=g)
    if method == "harmonic":
        # fitted at a buoy's rate (a 10 Hz record gives nothing more in a band of
        # periods >= 4 s, and four times the samples make the fit four times slower)
        grid = t0 - np.arange(math.floor(config.window_s * FIT_RATE_HZ))[::-1] / FIT_RATE_HZ
        grid = grid[grid >= tp[keep][0]]
        pred = predict_from_buoy(grid, np.interp(grid, tp[keep], head), vehicle_xy, depth_m,
                                 config, vehicle_xy=vehicle_xy, t0_s=t0, g=g, trend=True)
    else:
        dt = 1.0 / AR_RATE_HZ
        recent = tp[keep] > t0 - AR_WINDOW_S
        ahead = dt * np.arange(1, round(AR_AHEAD_S / dt) + 1)
        future = ar_forecast(tp[keep][recent], head[recent], t0, ahead, AR_ORDER, AR_RATE_HZ)
        past = t0 - dt * np.arange(round(AR_PAST_S / dt))[::-1]
        times = np.concatenate([past, t0 + ahead])
        series = np.concatenate([np.interp(past, tp[keep], head), future])
        ramp = np.clip(np.minimum(times - times[0], times[-1] - times) / AR_TAPER_S, 0.0, 1.0)
        span = AR_PAST_S + AR_AHEAD_S
        grid_config = replace(config, window_s=span, frequencies="grid",
                              max_period_s=min(config.max_period_s, span))
        pred = predict_from_buoy(times, series * np.sin(0.5 * np.pi * ramp) ** 2, vehicle_xy,
                                 depth_m, grid_config, vehicle_xy=vehicle_xy,
                                 t0_s=float(times[-1]), g=g)
    sea = pred.sea
    gain = attenuation(sea.period_s, min(z_mean, 0.0), depth_m, g)
    sea = sea.with_(height_m=np.asarray(sea.height_m) / gain,
                    name=f"predicted from the vehicle's own sensing ({method})")
    return Prediction(sea, t0, (t0 - config.window_s, t0), pred.residual_std_m, pred.samples)


class OwnSensingRecord:
    """The vehicle's pressure and DVL samples the own-sensing fits use (stamp order
    not assumed; non-finite samples not kept), trimmed to the window."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self.pressure: list[tuple[float, float]] = []
        self.dvl: list[tuple[float, float]] = []

    def observe(self, m: Measurement) -> None:
        """Keep a pressure or a DVL sample (other kinds are ignored)."""
        if m.kind in ("pressure", "dvl"):
            v = float(m.value[0] if m.kind == "pressure" else m.value[1])  # DVL: vz
            if math.isfinite(m.stamp_s) and math.isfinite(v):
                (self.pressure if m.kind == "pressure" else self.dvl).append((m.stamp_s, v))

    def trim(self, t0_s: float) -> None:
        """Forget what is older than the window ending at ``t0_s`` (two seconds spare)."""
        start = t0_s - self.window_s - 2.0
        self.pressure = [s for s in self.pressure if s[0] > start]
        self.dvl = [s for s in self.dvl if s[0] > start]

    def missing(self, t0_s: float) -> str:
        """'' when both records cover the window ending at ``t0_s`` (to half a second),
        else what is missing."""
        for name, rec in (("pressure", self.pressure), ("DVL", self.dvl)):
            if len(rec) < 3:
                return f"no {name} record"
            first, last = min(rec)[0], max(rec)[0]
            if last < t0_s - 0.5:
                return f"the {name} record ends at {last:.1f} s"
            if first > t0_s - self.window_s + 0.5:
                return f"the {name} record starts at {first:.1f} s (window {self.window_s:g} s)"
        return ""

    def arrays(self, t0_s: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(pressure stamps, pressures up to ``t0_s``, DVL stamps, vz), in time order."""
        tp, p = np.array(sorted(self.pressure)).T
        tv, vz = np.array(sorted(self.dvl)).T
        upto = tp <= t0_s + 1e-9
        return tp[upto], p[upto], tv, vz


@dataclass
class OwnSensingForecaster:
    """The closed loop's wave information from the vehicle's own pressure and DVL
    samples (fed with :meth:`observe` as they arrive), refitted every
    ``update_period_s`` once the window is covered; before that, a calm sea.
    ``__call__(t)`` as :class:`predictor.BuoyForecaster`; ``preroll`` gives it
    samples from before the run (the vehicle on station before it starts).

    ``method="auto"`` makes both forecasts at each update and passes on the one
    whose forecasts made :data:`HINDCAST_S` ago matched the head recorded since
    best, summed over the last ten updates (a sea of few components: the harmonic
    fit; a broadband one: the AR model); ``chosen`` keeps each update's pick.
    """

    depth_m: float
    vehicle_xy: tuple[float, float]
    config: PredictorConfig = OWN_CONFIG
    method: str = "auto"
    update_period_s: float = 1.0
    g: float = G
    rho_kg_m3: float = RHO_SEA
    predictions: list[Prediction] = field(default_factory=list)
    chosen: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"method must be one of {', '.join(METHODS)}, "
                             f"got {self.method!r}", field="method")
        self.record = OwnSensingRecord(self.config.window_s)
        self._last_t0: float | None = None
        self._sea = calm_sea(self.depth_m)
        self._made: dict[str, list[Prediction]] = {m: [] for m in METHODS[:2]}
        self._score: dict[str, list[float]] = {m: [] for m in METHODS[:2]}

    def observe(self, m: Measurement) -> None:
        self.record.observe(m)

    def preroll(self, measurements: list[Measurement]) -> None:
        for m in measurements:
            self.record.observe(m)

    def __call__(self, t_s: float) -> SeaState:
        if self._last_t0 is not None and t_s < self._last_t0 + self.update_period_s - 1e-9:
            return self._sea
        t0 = math.floor(t_s / self.update_period_s + 1e-9) * self.update_period_s
        self._last_t0 = t0
        self.record.trim(t0)
        if self.record.missing(t0):
            return self._sea
        methods = METHODS[:2] if self.method == "auto" else (self.method,)
        arrays = self.record.arrays(t0)  # sorted once for every fit of this update
        made = {m: predict_from_own_sensing(*arrays, self.vehicle_xy, self.depth_m,
                                            self.config, method=m, t0_s=t0, g=self.g,
                                            rho_kg_m3=self.rho_kg_m3) for m in methods}
        pick = self.method
        if self.method == "auto":
            self._hindcast(t0, arrays)
            score = {m: sum(self._score[m][-10:]) for m in methods}
            pick = min(methods, key=lambda m: (score[m], m != "ar"))  # none yet: AR
            for m in methods:
                self._made[m] = [p for p in self._made[m] if p.t0_s > t0 - HINDCAST_S - 2.0]
                self._made[m].append(made[m])
        self.chosen.append(pick)
        self.predictions.append(made[pick])
        self._sea = made[pick].sea
        return self._sea

    def _hindcast(self, t0: float,
                  arrays: tuple[FloatArray, FloatArray, FloatArray, FloatArray]) -> None:
        """Score each method's forecast made HINDCAST_S ago against the head since."""
        tp, p, tv, vz = arrays
        keep = tp > t0 - self.config.window_s
        head, z_mean = dynamic_head(tp[keep], p[keep], tv, vz, rho_kg_m3=self.rho_kg_m3,
                                    g=self.g)
        since = tp[keep] > t0 - HINDCAST_S
        for m, made in self._made.items():
            old = [q for q in made if abs(q.t0_s - (t0 - HINDCAST_S)) < 1e-6]
            if not old or not since.any():
                continue
            then = WaveField(old[0].sea, self.g)
            guess = then.dynamic_pressure(self.vehicle_xy[0], z_mean, tp[keep][since],
                                          self.rho_kg_m3) / (self.rho_kg_m3 * self.g)
            err = head[since] - guess
            self._score[m].append(float(np.mean((err - err.mean()) ** 2)))


def station_samples(field_: WaveField, suite: SensorSuite, t_start_s: float, t_end_s: float,
                    xz: tuple[float, float], seed: int) -> list[Measurement]:
    """Pressure and DVL samples of a vehicle held exactly at ``xz`` in ``field_``."""
    sim = SensorSimulator(suite, field_, seed=seed)
    state = np.array([xz[0], xz[1], 0.0, 0.0])
    return [m for m in sim.sample(t_start_s, t_end_s, lambda t: (state, np.zeros(2)))
            if m.kind in ("pressure", "dvl")]


@dataclass(frozen=True)
class Skill:
    """How well a forecast of the sea at the vehicle holds over the next ``horizon_s``:
    RMS error of the particle velocity (vx, vz) [m/s] and of the dynamic head [m],
    each also as a fraction of the true one's RMS; per lead time, the head's."""

    name: str
    velocity_rms_m_s: float
    velocity_relative: float
    head_rms_m: float
    head_relative: float
    lead_s: FloatArray
    head_relative_by_lead: FloatArray


def forecast_skill(sea: SeaState, configs: dict[str, tuple[PredictorConfig, str]], *,
                   ar_orders: tuple[int, ...] = (), ar_window_s: float = 300.0,
                   updates: int = 120, horizon_s: float = 6.0,
                   xz: tuple[float, float] = (0.0, -15.0), direction_rad: float = 0.0,
                   seed: int = 3) -> list[Skill]:
    """Open-loop skill of own-sensing forecasts (realistic sensors, the vehicle held
    at ``xz``), one update per second for ``updates`` s after the windows fill:
    the forecasters of ``configs`` (name: (config, method), through
    :class:`OwnSensingForecaster`), the raw autoregressive forecasts of the dynamic
    head (:func:`ar_forecast`, order p at 2 Hz over ``ar_window_s``; head only: it
    gives no kinematics), and "none" (a calm forecast) for scale."""
    true = WaveField(sea)
    suite = SensorSuite()
    longest = max([c.window_s for c, _ in configs.values()] + [ar_window_s])
    t_end = longest + updates + horizon_s + 1.0
    samples = station_samples(true, suite, -2.0, t_end, xz, seed)
    lead = np.arange(0.0, horizon_s + 1e-9, 0.5)
    t0s = longest + 1.0 + np.arange(updates, dtype=float)
    truth_v = np.array([[true.kinematics_at(xz[0], xz[1], t0 + s)[:2] for s in lead]
                        for t0 in t0s])  # (U, L, 2)
    truth_h = np.array([true.dynamic_pressure(xz[0], xz[1], t0 + lead) for t0 in t0s]) / \
        (RHO_SEA * true.g)  # (U, L)
    ref_v = math.sqrt(float(np.mean(np.sum(truth_v ** 2, axis=-1))))
    ref_h = math.sqrt(float(np.mean(truth_h ** 2)))

    def skill(name: str, v: FloatArray | None, h: FloatArray) -> Skill:
        ev = math.sqrt(float(np.mean(np.sum((v - truth_v) ** 2, axis=-1)))) if v is not None \
            else math.nan
        by_lead = np.sqrt(np.mean((h - truth_h) ** 2, axis=0)) / ref_h
        eh = math.sqrt(float(np.mean((h - truth_h) ** 2)))
        return Skill(name, ev, ev / ref_v, eh, eh / ref_h, lead, by_lead)

    out = [skill("none", np.zeros_like(truth_v), np.zeros_like(truth_h))]
    for name, (config, method) in configs.items():
        fc = OwnSensingForecaster(sea.depth_m, (xz[0], 0.0),
                                  replace(config, direction_rad=direction_rad), method)
        v = np.empty_like(truth_v)
        h = np.empty_like(truth_h)
        arrived = iter(sorted(samples, key=lambda m: m.arrival_s))
        nxt = next(arrived, None)
        for i, t0 in enumerate(t0s):
            while nxt is not None and nxt.arrival_s <= t0 + 1e-9:
                fc.observe(nxt)
                nxt = next(arrived, None)
            f = WaveField(fc(t0))
            v[i] = [f.kinematics_at(xz[0], xz[1], t0 + s)[:2] for s in lead]
            h[i] = f.dynamic_pressure(xz[0], xz[1], t0 + lead) / (RHO_SEA * f.g)
        out.append(skill(name, v, h))
    if ar_orders:
        p_t = np.array([m.stamp_s for m in samples if m.kind == "pressure"])
        p_v = np.array([m.value[0] for m in samples if m.kind == "pressure"])
        d_t = np.array([m.stamp_s for m in samples if m.kind == "dvl"])
        d_v = np.array([m.value[1] for m in samples if m.kind == "dvl"])
        for order in ar_orders:
            h = np.empty_like(truth_h)
            for i, t0 in enumerate(t0s):
                known = (p_t > t0 - ar_window_s) & (p_t <= t0 - suite.pressure.latency_s)
                head, _ = dynamic_head(p_t[known], p_v[known], d_t[d_t <= t0], d_v[d_t <= t0])
                h[i] = ar_forecast(p_t[known], head, t0, lead, order)
            out.append(skill(f"AR({order}) at 2 Hz, {ar_window_s:g} s", None, h))
    return out


def ar_forecast(t_s: FloatArray, head_m: FloatArray, t0_s: float, lead_s: FloatArray,
                order: int, rate_hz: float = 2.0) -> FloatArray:
    """An AR(``order``) model of the head record resampled at ``rate_hz``, fitted by
    Yule-Walker and iterated ahead: the head at ``t0_s + lead_s`` (L,).

    Why Yule-Walker, not least squares: on a sea of few components the least-squares
    normal equations are nearly singular, the model's gain is large and a centimetre
    of sensor offset in the last samples became a forecast 2-3 times the sea (seen
    in the closed loop); Yule-Walker's model is always stable.
    """
    from scipy.linalg import solve_toeplitz

    dt = 1.0 / rate_hz
    grid = t0_s - dt * np.arange(math.floor((t0_s - t_s[0]) / dt), -1, -1)
    y = np.interp(grid, t_s, head_m)
    y = y - y.mean()
    n = y.size
    r = np.array([np.dot(y[: n - k], y[k:]) / n for k in range(order + 1)])
    coef = solve_toeplitz(r[:order], r[1:])  # y_t = sum_k coef_k y_(t-k)
    hist = list(y)
    steps = math.ceil(float(np.max(lead_s)) / dt + 1e-9)
    for _ in range(steps):
        hist.append(float(np.dot(coef, hist[:-order - 1:-1])))
    future = np.array(hist[n - 1:])  # value at t0 then each step ahead
    return np.interp(lead_s, dt * np.arange(future.size), future)
