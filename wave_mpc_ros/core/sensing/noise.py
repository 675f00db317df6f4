"""Observation-noise models for the noise study (the paper's Table IV).

Two models, selectable:

* :class:`ParamNoise` — the original code's: MATLAB ``awgn`` on the wave
  parameters H, T and phi, redrawn every control step, SNR 10 dB on H and 25 dB
  on T and phi. ``awgn(x, snr)`` assumes a signal power of 0 dBW unless told
  ``'measured'``: the noise variance is ``10^(-snr/10)`` (times ``mean(x^2)`` when
  measured), so the defaults give sigma_H = 0.316 m and sigma_T = sigma_phi =
  0.0562. ``period_first_step_only=True`` reproduces the original loop, whose
  per-step update assigned the noisy phases to ``T`` (a typo) and then solved
  the dispersion relation with the true periods, so the periods were noisy on
  the first step only.
* :class:`KinematicsNoise` — the paper's text: Gaussian noise on the perceived
  particle velocity and acceleration, per control step and horizon step, held
  over the optimiser's iterations, with an SNR against the signal's measured
  power at the station point.
* :class:`BlindAfterFirstStep` — no noise but no sea: the true sea on the first
  control step, a calm one (every height 0) afterwards. Not a noise model of
  anyone's; it bounds what any forecast noise that leaves the first step
  intact can cost (data README: the original's noisy runs started from the
  true sea).

The plant always sees the true sea.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..sea.waves import SeaState, WaveField

FloatArray = NDArray[np.float64]
Power = Literal["0dBW", "measured"]


def awgn(x: ArrayLike, snr_db: float, rng: np.random.Generator,
         power: Power = "0dBW") -> FloatArray:
    """MATLAB ``awgn(x, snr_db)`` (``power="measured"``: ``awgn(x, snr_db, 'measured')``)."""
    x = np.asarray(x, dtype=float)
    signal = float(np.mean(x**2)) if power == "measured" else 1.0
    sigma = math.sqrt(signal * 10.0 ** (-snr_db / 10.0))
    return x + sigma * rng.standard_normal(x.shape)


def awgn_sigma(snr_db: float, x: ArrayLike | None = None, power: Power = "0dBW") -> float:
    """The noise standard deviation ``awgn`` adds."""
    signal = float(np.mean(np.asarray(x, dtype=float) ** 2)) if power == "measured" else 1.0
    return math.sqrt(signal * 10.0 ** (-snr_db / 10.0))


def perturb(sea: SeaState, rng: np.random.Generator, sigma_height_m: float,
            sigma_period_s: float, sigma_phase_rad: float, *, periods: bool = True) -> SeaState:
    """The sea with additive Gaussian noise on H, T (if ``periods``) and phi.

    A negative noisy height is the same surface as a positive one half a cycle
    later (phase + pi); periods are kept >= 0.5 s.
    """
    n = sea.n_components
    height = sea.height_m + sigma_height_m * rng.standard_normal(n)
    noise_t = sigma_period_s * rng.standard_normal(n)  # drawn always: aligned streams
    period = sea.period_s + noise_t if periods else np.array(sea.period_s)
    phase = sea.phase_rad + sigma_phase_rad * rng.standard_normal(n)
    phase = np.where(height < 0, phase + math.pi, phase)
    return sea.with_(height_m=np.abs(height), period_s=np.maximum(period, 0.5),
                     phase_rad=phase, name=f"{sea.name} + noise")


@dataclass
class ParamNoise:
    """awgn on H, T, phi (see the module docstring)."""

    snr_height_db: float = 10.0
    snr_period_db: float = 25.0
    snr_phase_db: float = 25.0
    power: Power = "0dBW"
    period_first_step_only: bool = False

    def sigmas(self, sea: SeaState) -> tuple[float, float, float]:
        """awgn's noise std on (H, T, phi) for this sea."""
        return (awgn_sigma(self.snr_height_db, sea.height_m, self.power),
                awgn_sigma(self.snr_period_db, sea.period_s, self.power),
                awgn_sigma(self.snr_phase_db, sea.phase_rad, self.power))

    def observe(self, sea: SeaState, rng: np.random.Generator, step: int) -> SeaState:
        return perturb(sea, rng, *self.sigmas(sea),
                       periods=not (self.period_first_step_only and step > 0))


@dataclass
class KinematicsNoise:
    """Gaussian noise on the particle velocity and acceleration the MPC perceives."""

    snr_db: float = 20.0

    def sigmas(self, sea: SeaState, point: tuple[float, float], duration_s: float = 240.0,
               dt_s: float = 0.2) -> FloatArray:
        """Noise std per channel (vx, vz, ax, az) from the signal's power at ``point``."""
        field = WaveField(sea)
        t = np.arange(0.0, duration_s, dt_s)
        kin = np.stack(field.kinematics(point[0], point[1], t + sea.reference_time_s), axis=-1)
        return np.array([awgn_sigma(self.snr_db, kin[:, j], "measured") for j in range(4)])

    @staticmethod
    def offsets(sigmas: FloatArray, horizon_steps: int,
                rng: np.random.Generator) -> FloatArray:
        """One control step's noise, (N, 4): held over the horizon step and the iterations."""
        return rng.standard_normal((horizon_steps, 4)) * sigmas


@dataclass
class BlindAfterFirstStep:
    """The true sea on step 0, a calm sea (all heights 0) on every later step."""

    def observe(self, sea: SeaState, rng: np.random.Generator, step: int) -> SeaState:
        if step == 0:
            return sea
        return sea.with_(height_m=np.zeros(sea.n_components), name=f"{sea.name}, blind")
