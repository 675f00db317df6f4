"""Experiment: station keeping off the oracle (issue #9, core loop, no ROS).

The controllers fed by the state estimator instead of the plant's exact state:
ideal and realistic sensors against the truth-fed run, then model error (the
MPCs' and the estimator's vehicle model wrong by the stated fractions, the
plant unchanged). Metrics are the truth's. Runs go to the execution layer (:mod:`engine`, Dask).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..core.runs.closed_loop import simulate_with_sensors
from ..core.runs.metrics import compute_metrics
from ..core.runs.paper import table2_sea
from ..core.runs.scenario import make_controller
from ..core.runs.simulation import simulate
from ..core.sensing.estimator import StationEKF
from ..core.sensing.sensors import SensorSuite
from ..core.vehicle.plants import LwtPlant
from ..core.vehicle.vehicle import TABLE_I
from .engine import run_jobs

#: Wall-time budget per step of the paper's MPC [s]: the 5 Hz tick.
PAPER_MPC_BUDGET_S = 0.2
#: Model-error cases (fractions of added mass and drag coefficients).
MODEL_ERRORS: dict[str, dict[str, float]] = {
    "exact": {},
    "added mass -20 %": {"added_mass": -0.2},
    "added mass +20 %": {"added_mass": 0.2},
    "drag -30 %": {"drag": -0.3},
    "drag +30 %": {"drag": 0.3},
    "added mass -20 %, drag +30 %": {"added_mass": -0.2, "drag": 0.3},
    "added mass +20 %, drag -30 %": {"added_mass": 0.2, "drag": -0.3},
}


@dataclass
class OffOracleRow:
    controller: str
    sensors: str  # "truth" (the plant's state), "ideal" or "realistic"
    model_error: str
    rms_m: float
    paper_metric_m: float
    max_error_m: float
    estimate_rms_position_m: float
    estimate_rms_velocity_m_s: float
    estimator_ms_per_step: float
    solve_ms_per_step: float
    wall_s: float
    seed: int
    duration_s: float


def run_case(controller: str, sensors: str, model_error: str, seed: int = 1,
             duration_s: float = 240.0) -> OffOracleRow:
    """One 240 s run on Table II (see the module docstring)."""
    sea = table2_sea()
    model = TABLE_I.with_model_error(**MODEL_ERRORS[model_error])
    # The paper's MPC as the 5 Hz node runs it: its descent stops at the tick's budget
    # (best iterate kept); unbounded, a noisy estimate can cost it minutes per step.
    options = {"time_budget_s": PAPER_MPC_BUDGET_S} if controller == "mpc-paper" else {}
    ctl = make_controller(controller, model=model, **options)
    start = time.perf_counter()
    if sensors == "truth":
        result = simulate(ctl, LwtPlant(sea), duration_s=duration_s)
        est_pos = est_vel = est_ms = 0.0
    else:
        suite = SensorSuite.ideal() if sensors == "ideal" else SensorSuite()
        run = simulate_with_sensors(ctl, LwtPlant(sea), StationEKF(suite, vehicle=model),
                                    duration_s=duration_s, seed=seed)
        result, err = run.result, run.estimate_error
        est_pos = float(np.sqrt(np.mean(np.sum(err[:, :2] ** 2, axis=1))))
        est_vel = float(np.sqrt(np.mean(np.sum(err[:, 2:] ** 2, axis=1))))
        est_ms = 1e3 * float(np.mean(run.estimator_time_s))
    m = compute_metrics(result)
    return OffOracleRow(controller, sensors, model_error, m.rms_m, m.paper_metric_m,
                        m.max_error_m, est_pos, est_vel, est_ms, m.solve_ms_mean,
                        time.perf_counter() - start, seed, duration_s)


def cases(controllers: Sequence[str]) -> list[tuple[str, str, str]]:
    """The study: truth / ideal / realistic per controller, then every model error
    with realistic sensors."""
    out = [(c, s, "exact") for c in controllers for s in ("truth", "ideal", "realistic")]
    out += [(c, "realistic", e) for e in MODEL_ERRORS if e != "exact" for c in controllers]
    return out


def off_oracle_study(controllers: Sequence[str] = ("mpc", "pd-tuned", "mpc-paper"), *,
                     seed: int = 1, duration_s: float = 240.0, workers: int = 2,
                     scheduler: str | None = None,
                     on_done: Callable[[OffOracleRow, int, int], None] | None = None
                     ) -> list[OffOracleRow]:
    return run_jobs(run_case, [(c, s, e, seed, duration_s) for c, s, e in cases(controllers)],
                    workers=workers, scheduler=scheduler, on_done=on_done)


def format_study(rows: Sequence[OffOracleRow]) -> str:
    by = {(r.controller, r.sensors, r.model_error): r for r in rows}
    ctls = list(dict.fromkeys(r.controller for r in rows))
    duration = rows[0].duration_s if rows else 0.0
    lines = [f"Off the oracle: Table II, {duration:g} s, metrics of the true motion; sensors "
             "→ EKF → controller", "",
             f"{'controller':<10} {'state from':<24} {'RMS 2-D [m]':>11} {'vs truth-fed':>12} "
             f"{'paper metric':>12} {'est. pos RMS':>12} {'est. vel RMS':>12} "
             f"{'EKF ms/step':>11}"]
    for c in ctls:
        ref = by.get((c, "truth", "exact"))
        for s, label in (("truth", "the plant (oracle)"), ("ideal", "EKF, ideal sensors"),
                         ("realistic", "EKF, realistic sensors")):
            r = by.get((c, s, "exact"))
            if r is None:
                continue
            rel = f"{100 * (r.rms_m / ref.rms_m - 1):+.1f} %" if ref and s != "truth" else ""
            est = (f"{r.estimate_rms_position_m:>12.4f} {r.estimate_rms_velocity_m_s:>12.4f} "
                   f"{r.estimator_ms_per_step:>11.1f}" if s != "truth" else f"{'':>37}")
            lines.append(f"{c:<10} {label:<24} {r.rms_m:>11.4f} {rel:>12} "
                         f"{r.paper_metric_m:>12.3f} {est}")
    mpc_real = by.get(("mpc", "realistic", "exact"))
    pd_real = by.get(("pd-tuned", "realistic", "exact"))
    if mpc_real and pd_real:
        lines.append(f"our MPC vs the tuned PD, both on the EKF with realistic sensors: "
                     f"{100 * (1 - mpc_real.rms_m / pd_real.rms_m):.0f} % lower RMS 2-D")
    lines += ["", "Model error (the MPCs' and the EKF's vehicle model; the plant is Table I), "
              "realistic sensors, RMS 2-D [m] (paper metric):",
              f"{'model error':<30}" + "".join(f"{c:>20}" for c in ctls)
              + f"{'ours vs PD':>12}"]
    for e in MODEL_ERRORS:
        cells, vals = [], {}
        for c in ctls:
            r = by.get((c, "realistic", e))
            cells.append(f"{r.rms_m:>10.4f} ({r.paper_metric_m:.3f})" if r else f"{'—':>20}")
            if r:
                vals[c] = r.rms_m
        gain = (f"{100 * (1 - vals['mpc'] / vals['pd-tuned']):>10.0f} %"
                if "mpc" in vals and "pd-tuned" in vals else f"{'':>12}")
        lines.append(f"{e:<30}" + "".join(f"{x:>20}" for x in cells) + gain)
    lines.append(f"RMS 2-D = sqrt(mean(ex^2+ez^2)); paper metric = sqrt(((sum|ex|)^2+"
                 f"(sum|ez|)^2)/N); sensor seed {rows[0].seed if rows else '-'}; the paper's "
                 f"MPC stops each step at {PAPER_MPC_BUDGET_S:g} s (the 5 Hz tick); "
                 f"{os.cpu_count()} cores")
    return "\n".join(lines)
