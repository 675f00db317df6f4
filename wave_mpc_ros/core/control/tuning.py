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
from scipy.optimize import minimize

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
    best = None
    budget = max(10, (max_evaluations - count) // len(starts))
    for x0 in starts:
        res = minimize(objective, x0, method="Nelder-Mead",
                       options={"maxfev": budget, "xatol": 1e-3, "fatol": 1e-6})
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    g = np.exp(best.x)
    return TunedPD((float(g[0]), float(g[1])), (float(g[2]), float(g[3])), float(best.fun),
                   count)
