"""Tuning the PD baseline on a sea other than the test sea, so the baseline is strong
but not fitted to the run it is compared on.

The search minimises the standard 2-D RMS of a closed-loop run (corrected
physics) over the four gains of the paper's PD form, in log space, with
Nelder-Mead started from the paper's gains and from a coarse grid's best point.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..runs.metrics import standard_rms
from ..runs.simulation import Progress, simulate
from ..sea.waves import SeaState
from ..vehicle.plants import LwtPlant
from .controllers import PAPER_PD_KD, PAPER_PD_KP, PDController

#: The sea the shipped tuned gains come from: a JONSWAP realisation as severe as
#: Table II (Hs 4.5 m, Tp 10 s) but with different components and phases.
TUNING_SEA = {"hs_m": 4.5, "tp_s": 10.0, "gamma": 3.3, "depth_m": 50.0, "n_components": 48,
              "seed": 2026}


@dataclass(frozen=True)
class TunedPD:
    kp: tuple[float, float]
    kd: tuple[float, float]
    rms_m: float
    evaluations: int


def pd_rms(sea: SeaState, kp: tuple[float, float], kd: tuple[float, float],
           duration_s: float = 240.0) -> float:
    """Standard RMS of the paper-form PD with these gains on ``sea``."""
    res = simulate(PDController(kp, kd), LwtPlant(sea), duration_s=duration_s)
    return standard_rms(res.error_xz)


def _refine(objective, starts, budget: int):  # type: ignore[no-untyped-def]
    """Nelder-Mead from each start (log-gains), ``budget`` evaluations each; the best."""
    from scipy.optimize import minimize  # here: scipy.optimize is slow to load

    best = None
    for x0 in starts:
        res = minimize(objective, x0, method="Nelder-Mead",
                       options={"maxfev": budget, "xatol": 1e-3, "fatol": 1e-6})
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    return best


def tune_pd(sea: SeaState, *, duration_s: float = 240.0, max_evaluations: int = 200,
            progress: Progress | None = None) -> TunedPD:
    """Gains minimising the standard RMS on ``sea`` (see the module docstring)."""
    count = 0

    def objective(log_gains: np.ndarray) -> float:
        nonlocal count
        count += 1
        if progress is not None:
            progress(min(count, max_evaluations), max_evaluations)
        g = np.exp(np.clip(log_gains, -6.0, 6.0))
        value = pd_rms(sea, (g[0], g[1]), (g[2], g[3]), duration_s)
        return value if math.isfinite(value) else 1e9

    paper = np.log([*PAPER_PD_KP, *PAPER_PD_KD])
    # A coarse grid (same gains on both axes) to find the basin, then refine.
    grid = [np.log([kp, kp, kd, kd]) for kp, kd in
            itertools.product((0.5, 2.0, 8.0, 32.0), (1.0, 4.0, 16.0, 64.0))]
    starts = sorted([paper, *grid], key=objective)[:2]
    best = _refine(objective, starts, max(10, (max_evaluations - count) // len(starts)))
    g = np.exp(best.x)
    return TunedPD((float(g[0]), float(g[1])), (float(g[2]), float(g[3])), float(best.fun),
                   count)


#: The tuned 3-D PD's gains (x, y, z, yaw): x and z are the tuned 2-D PD's
#: (config/pd_tuned.yaml), y and yaw from :func:`tune_pd3d` on the tuning sea
#: turned 45 deg (`wave-mpc tune-pd --model 3d`: 119 closed-loop runs of 240 s;
#: objective 0.0397 there).
TUNED_PD3D_KP = (6.07222, 13.79715, 23.530421, 0.129821)
TUNED_PD3D_KD = (3.241244, 7.709753, 24.464766, 5.241163)

#: The direction the 3-D tuning sea comes from [rad]: oblique, so both surge and
#: sway (and through them yaw) are exercised.
TUNING_DIRECTION_RAD = math.radians(45.0)


@dataclass(frozen=True)
class TunedPD3D:
    kp: tuple[float, float, float, float]
    kd: tuple[float, float, float, float]
    rms_m: float
    evaluations: int


def tune_pd3d(sea: SeaState, kp_xz: tuple[float, float], kd_xz: tuple[float, float], *,
              duration_s: float = 240.0, max_evaluations: int = 120,
              progress: Progress | None = None) -> TunedPD3D:
    """The 3-D PD's sway and yaw gains minimising the 3-D RMS on ``sea`` (the tuning
    sea turned to :data:`TUNING_DIRECTION_RAD`), x and z kept at the tuned 2-D
    gains: the same search as :func:`tune_pd` (Nelder-Mead on log-gains from the
    best of a coarse grid)."""
    from ..runs.sim3d import metrics3d, simulate3d
    from ..vehicle.plants3d import SixDofPlant
    from .controllers3d import PD3D

    count = 0
    turned = sea.with_(direction_rad=sea.direction_rad + TUNING_DIRECTION_RAD)
    plant = SixDofPlant(turned)

    def gains(g: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return (kp_xz[0], g[0], kp_xz[1], g[1]), (kd_xz[0], g[2], kd_xz[1], g[3])

    def objective(log_gains: np.ndarray) -> float:
        nonlocal count
        count += 1
        if progress is not None:
            progress(min(count, max_evaluations), max_evaluations)
        kp, kd = gains(np.exp(np.clip(log_gains, -6.0, 6.0)))
        m = metrics3d(simulate3d(PD3D(kp, kd), plant, duration_s=duration_s))
        value = m.rms_m + 0.01 * m.rms_heading_deg  # 1 deg of heading = 1 cm
        return value if math.isfinite(value) else 1e9

    grid = [np.log([kp, kp, kd, kd]) for kp, kd in
            itertools.product((1.0, 4.0, 16.0), (1.0, 4.0, 16.0))]
    starts = sorted(grid, key=objective)[:2]
    best = _refine(objective, starts, max(10, (max_evaluations - count) // len(starts)))
    kp, kd = gains(np.exp(best.x))
    return TunedPD3D(tuple(kp), tuple(kd), float(best.fun), count)  # type: ignore[arg-type]


#: The current the PID's integral gains are tuned in [m/s, rad]: towards 0 deg in the
#: tuning sea turned 45 deg (a sea other than the test sea, and a current direction
#: across the waves').
TUNING_CURRENT = (0.2, 0.0)


#: The tuned 3-D PID's integral gains (x, y, z, yaw) [1/(m s), 1/(rad s)], the tuned
#: PD's kept: :func:`tune_pid3d` on the tuning sea turned 45 deg in the
#: :data:`TUNING_CURRENT` (`wave-mpc tune-pd --model 3d`: 116 closed-loop runs of 240 s;
#: objective 0.0620 there; x, y and z at the 10 s integral-time limit, yaw 9.4 s).
TUNED_PID3D_KI = (0.607222, 1.37971, 2.35304, 0.0138506)


#: The PID's slowest integral time Ti = Kp / Ki [s]: a station keeper must have removed
#: a current's offset within a minute; left free, the search on a rough sea takes
#: integral times of 70-600 s (integral action matters little beside the waves there),
#: which leave millimetres of offset in still water after a minute (measured).
MAX_INTEGRAL_TIME_S = 10.0
MIN_INTEGRAL_TIME_S = 0.2


@dataclass(frozen=True)
class TunedPID3D:
    ki: tuple[float, float, float, float]
    rms_m: float
    evaluations: int


def tune_pid3d(sea: SeaState, kp: tuple[float, ...] = TUNED_PD3D_KP,
               kd: tuple[float, ...] = TUNED_PD3D_KD, *, duration_s: float = 240.0,
               max_evaluations: int = 120, progress: Progress | None = None) -> TunedPID3D:
    """The 3-D PID's integral gains (x, y, z, yaw), the tuned PD's kept, minimising the
    objective of :func:`tune_pd3d` on ``sea`` turned 45 deg with the
    :data:`TUNING_CURRENT`: the same search (Nelder-Mead, here on the log integral
    times ``Ti = Kp / Ki``, from the best of a coarse grid), each Ti within
    [:data:`MIN_INTEGRAL_TIME_S`, :data:`MAX_INTEGRAL_TIME_S`]."""
    from ..runs.sim3d import metrics3d, simulate3d
    from ..sea.current import Current
    from ..vehicle.plants3d import SixDofPlant
    from .controllers3d import PID3D

    count = 0
    turned = sea.with_(direction_rad=sea.direction_rad + TUNING_DIRECTION_RAD)
    plant = SixDofPlant(turned, current=Current(*TUNING_CURRENT))
    kp_a = np.asarray(kp, dtype=float)
    lo, hi = math.log(MIN_INTEGRAL_TIME_S), math.log(MAX_INTEGRAL_TIME_S)

    def gains(log_ti: np.ndarray) -> np.ndarray:
        return kp_a / np.exp(np.clip(log_ti, lo, hi))

    def objective(log_ti: np.ndarray) -> float:
        nonlocal count
        count += 1
        if progress is not None:
            progress(min(count, max_evaluations), max_evaluations)
        m = metrics3d(simulate3d(PID3D(kp, kd, gains(log_ti)), plant, duration_s=duration_s))
        value = m.rms_m + 0.01 * m.rms_heading_deg
        return value if math.isfinite(value) else 1e9

    grid = [np.full(4, math.log(ti)) for ti in (1.0, 3.0, 10.0)]
    starts = sorted(grid, key=objective)[:2]
    best = _refine(objective, starts, max(10, (max_evaluations - count) // len(starts)))
    return TunedPID3D(tuple(float(v) for v in gains(best.x)), float(best.fun),  # type: ignore[arg-type]
                      count)
