"""Parametric wave spectra (JONSWAP, Pierson-Moskowitz) and random-phase seas from them.

``S(f)`` is a one-sided variance density [m^2/Hz]; a sea realisation takes n
bands of width ``df`` with amplitude ``a_i = sqrt(2 S(f_i) df)`` (so that
``sum a_i^2 / 2 = m0``) and seeded uniform random phases.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .waves import SeaState

FloatArray = NDArray[np.float64]


def pierson_moskowitz(f_hz: ArrayLike, hs_m: float, tp_s: float) -> FloatArray:
    """Pierson-Moskowitz spectrum from Hs and Tp [m^2/Hz] (Bretschneider form)."""
    f = np.asarray(f_hz, dtype=float)
    fp = 1.0 / tp_s
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = (5.0 / 16.0) * hs_m**2 * fp**4 / f**5 * np.exp(-1.25 * (fp / f) ** 4)
    return np.where(f > 0, s, 0.0)


def jonswap(f_hz: ArrayLike, hs_m: float, tp_s: float, gamma: float = 3.3,
            sigma_a: float = 0.07, sigma_b: float = 0.09) -> FloatArray:
    """JONSWAP spectrum [m^2/Hz] with peak enhancement ``gamma``, scaled to exactly Hs.

    The shape is Pierson-Moskowitz times ``gamma**r``; the normalisation is
    computed numerically so that 4*sqrt(m0) = Hs for any gamma.
    """
    if not (hs_m > 0 and tp_s > 0 and gamma >= 1):
        raise ValueError("JONSWAP needs Hs > 0, Tp > 0 and gamma >= 1")
    f = np.asarray(f_hz, dtype=float)
    fp = 1.0 / tp_s

    def shape(ff: FloatArray) -> FloatArray:
        sigma = np.where(ff <= fp, sigma_a, sigma_b)
        r = np.exp(-((ff - fp) ** 2) / (2 * sigma**2 * fp**2))
        return pierson_moskowitz(ff, 1.0, tp_s) * gamma**r

    grid = np.linspace(fp / 20, 20 * fp, 40_000)
    m0 = np.trapezoid(shape(grid), grid)
    return (hs_m / 4.0) ** 2 / m0 * shape(f)


def random_phase_sea(f_hz: ArrayLike, s_m2_hz: ArrayLike, *, depth_m: float, seed: int,
                     name: str = "", direction_rad: float = 0.0) -> SeaState:
    """A sea of one component per band (centre f, width from neighbours), random phases."""
    f = np.asarray(f_hz, dtype=float)
    s = np.asarray(s_m2_hz, dtype=float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or np.any(f <= 0):
        raise ValueError("frequencies must be increasing, positive, at least two")
    edges = np.concatenate([[f[0] - (f[1] - f[0]) / 2], (f[1:] + f[:-1]) / 2,
                            [f[-1] + (f[-1] - f[-2]) / 2]])
    df = np.diff(edges)
    amp = np.sqrt(2.0 * np.maximum(s, 0.0) * df)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(-math.pi, math.pi, f.size)
    return SeaState.from_components(1.0 / f, 2.0 * amp, phase,
                                    np.full(f.size, direction_rad), depth_m=depth_m,
                                    name=name or f"random-phase sea (seed {seed})")


def jonswap_sea(hs_m: float, tp_s: float, *, gamma: float = 3.3, depth_m: float,
                n_components: int = 48, f_min_hz: float | None = None,
                f_max_hz: float | None = None, seed: int = 0) -> SeaState:
    """A random-phase JONSWAP realisation with ``n_components`` bands over [f_min, f_max]."""
    fp = 1.0 / tp_s
    f = np.linspace(f_min_hz or 0.5 * fp, f_max_hz or 3.0 * fp, n_components)
    return random_phase_sea(f, jonswap(f, hs_m, tp_s, gamma), depth_m=depth_m, seed=seed,
                            name=f"JONSWAP Hs {hs_m:g} m Tp {tp_s:g} s gamma {gamma:g} "
                                 f"(seed {seed})")


def normal_spreading(n_directions: int) -> tuple[FloatArray, FloatArray]:
    """Where a normal spreading is sampled, in its std (``n_directions`` points over
    +-2.5), and each point's share of the energy (summing to 1)."""
    x = np.linspace(-2.5, 2.5, n_directions) if n_directions > 1 else np.zeros(1)
    w = np.exp(-0.5 * x**2)
    return x, w / w.sum()


def short_crested(sea: SeaState, spread_rad: ArrayLike, *, n_directions: int = 9,
                  seed: int = 0) -> SeaState:
    """A short-crested version of ``sea``: each component split into ``n_directions``
    components of its period around its direction, with the energy of a normal
    spreading of std ``spread_rad`` (n,) [rad] (NDBC's sqrt(2 (1 - r1)), Kuik 1988)
    sampled at ``n_directions`` points over +-2.5 std, and independent seeded phases
    (crests of one frequency from different directions). Energy per period, so Hs,
    is preserved exactly; a component with zero spread is kept as it is.
    """
    spread = np.broadcast_to(np.asarray(spread_rad, dtype=float), sea.period_s.shape)
    if np.any(~np.isfinite(spread) | (spread < 0)):
        raise InputError("directional spreading must be finite and >= 0", field="spread_rad")
    if n_directions < 1:
        raise InputError("n_directions must be >= 1", field="n_directions")
    x, w = normal_spreading(n_directions)
    rng = np.random.default_rng(seed)
    period, height, phase, direction = [], [], [], []
    for i in range(sea.n_components):
        if spread[i] == 0 or n_directions == 1:
            parts = [(sea.direction_rad[i], 1.0, sea.phase_rad[i])]
        else:
            parts = [(sea.direction_rad[i] + spread[i] * xj, wj, p) for xj, wj, p in
                     zip(x, w, rng.uniform(-np.pi, np.pi, n_directions), strict=True)]
        for d, wj, p in parts:
            period.append(sea.period_s[i])
            height.append(sea.height_m[i] * math.sqrt(wj))
            phase.append(p)
            direction.append(d)
    return SeaState.from_components(period, height, phase, direction, depth_m=sea.depth_m,
                                    reference_time_s=sea.reference_time_s,
                                    name=f"{sea.name} (short-crested, {n_directions} directions)",
                                    source=sea.source)
