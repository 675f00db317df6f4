"""Experiment: station keeping off the oracle (issue #9, core loop, no ROS).

The controllers fed by the state estimator instead of the plant's exact state:
ideal and realistic sensors against the truth-fed run, then model error (the
MPCs' and the estimator's vehicle model wrong by the stated fractions, the
plant unchanged). Metrics are the truth's. In 3-D (:func:`off_oracle_study3d`)
the same on the 6-DOF vehicle, the model errors including each value the 6-DOF
model assumes. Runs go to the execution layer (:mod:`engine`, Dask).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import InputError
from ..core.runs.closed_loop import simulate_with_sensors, simulate_with_sensors3d
from ..core.runs.metrics import compute_metrics
from ..core.runs.paper import table2_sea
from ..core.runs.scenario import make_controller
from ..core.runs.scenario3d import make_controller3d
from ..core.runs.sim3d import metrics3d, simulate3d
from ..core.runs.simulation import simulate
from ..core.sensing.estimator import StationEKF
from ..core.sensing.estimator3d import StationEKF3D
from ..core.sensing.sensors import SensorSuite
from ..core.sensing.sensors3d import SensorSuite3D
from ..core.vehicle.plants import LwtPlant
from ..core.vehicle.plants3d import SixDofPlant
from ..core.vehicle.six_dof import ASSUMED, VLBV300, SixDofParams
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


def _measured(sensors: str, on_truth: Callable[[], Any],
              through_sensors: Callable[[bool], Any], position: slice,
              velocity: slice) -> tuple[Any, float, float, float]:
    """(the run's truth, the estimate's position RMS [m] and velocity RMS [m/s], the
    estimator's mean compute per step [ms]) of a case: ``on_truth()`` for ``truth``
    (no estimate: zeros), else ``through_sensors(ideal)`` (an estimated run whose
    estimate's ``position`` and ``velocity`` columns are compared with the truth's)."""
    if sensors == "truth":
        return on_truth(), 0.0, 0.0, 0.0
    run = through_sensors(sensors == "ideal")
    err = run.estimate_error

    def rms(e: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum(e ** 2, axis=1))))

    return (run.result, rms(err[:, position]), rms(err[:, velocity]),
            1e3 * float(np.mean(run.estimator_time_s)))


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
    result, est_pos, est_vel, est_ms = _measured(
        sensors, lambda: simulate(ctl, LwtPlant(sea), duration_s=duration_s),
        lambda ideal: simulate_with_sensors(
            ctl, LwtPlant(sea), StationEKF(SensorSuite.ideal() if ideal else SensorSuite(),
                                           vehicle=model), duration_s=duration_s, seed=seed),
        slice(0, 2), slice(2, 4))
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


def _state_source_lines(by: dict[tuple[str, str, str], OffOracleRow], ctls: Sequence[str],
                        model: str) -> list[str]:
    """The table of where the state comes from (truth / ideal / realistic sensors) per
    controller; ``model`` "2-D" adds the paper's metric."""
    paper = model == "2-D"
    lines = [f"{'controller':<10} {'state from':<24} {f'RMS {model} [m]':>11} "
             f"{'vs truth-fed':>12} " + (f"{'paper metric':>12} " if paper else "")
             + f"{'est. pos RMS':>12} {'est. vel RMS':>12} {'EKF ms/step':>11}"]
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
                         + (f"{r.paper_metric_m:>12.3f} " if paper else "") + est)
    return lines


def format_study(rows: Sequence[OffOracleRow]) -> str:
    by = {(r.controller, r.sensors, r.model_error): r for r in rows}
    ctls = list(dict.fromkeys(r.controller for r in rows))
    duration = rows[0].duration_s if rows else 0.0
    lines = [f"Off the oracle: Table II, {duration:g} s, metrics of the true motion; sensors "
             "→ EKF → controller", "", *_state_source_lines(by, ctls, "2-D")]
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


# ------------------------------------------------------------------ the 6-DOF vehicle

#: The 3-D study's sea: Table II turned this far off the station's heading [deg].
TURN_3D_DEG = 45.0
#: The factors each assumed 6-DOF value (``six_dof.ASSUMED``) is wrong by, alone.
ASSUMED_FACTORS = (0.7, 1.3)


def model_errors3d() -> dict[str, Callable[[SixDofParams], SixDofParams]]:
    """The 3-D model-error cases, by name: the 2-D study's fractions
    (:data:`MODEL_ERRORS`; :meth:`SixDofParams.with_model_error` carries them to the
    sway and rotational added mass and drag too), then each value the 6-DOF model
    assumes (no source gives it) at :data:`ASSUMED_FACTORS` alone."""
    out: dict[str, Callable[[SixDofParams], SixDofParams]] = {
        name: (lambda v, e=errors: v.with_model_error(**e))
        for name, errors in MODEL_ERRORS.items()}
    for name in ASSUMED:
        for f in ASSUMED_FACTORS:
            out[f"{name} x{f:g}"] = lambda v, n=name, f=f: v.scaled(n, f)
    return out


def run_case3d(controller: str, sensors: str, model_error: str, seed: int = 1,
               duration_s: float = 240.0) -> OffOracleRow:
    """One run of the 6-DOF vehicle on Table II turned :data:`TURN_3D_DEG` (RMS 3-D): the
    controller's and the 6-DOF estimator's vehicle ``model_error``
    (:func:`model_errors3d`), the plant the nominal vLBV300, the state the plant's
    (``truth``) or :class:`StationEKF3D`'s from the ideal or realistic 6-DOF instruments."""
    cases = model_errors3d()
    if model_error not in cases:
        raise InputError(f"unknown model error {model_error!r}", field="model_error")
    sea = table2_sea()
    sea = sea.with_(direction_rad=sea.direction_rad + np.radians(TURN_3D_DEG))
    model = cases[model_error](VLBV300)
    ctl = make_controller3d(controller, vehicle=model)
    start = time.perf_counter()
    result, est_pos, est_vel, est_ms = _measured(
        sensors, lambda: simulate3d(ctl, SixDofPlant(sea), duration_s=duration_s),
        lambda ideal: simulate_with_sensors3d(
            ctl, SixDofPlant(sea), StationEKF3D(SensorSuite3D.ideal() if ideal else
                                                SensorSuite3D(), vehicle6=model),
            duration_s=duration_s, seed=seed),
        slice(0, 3), slice(6, 9))
    m = metrics3d(result)
    return OffOracleRow(controller, sensors, model_error, m.rms_m, m.paper_metric_m,
                        m.max_error_m, est_pos, est_vel, est_ms, m.solve_ms_mean,
                        time.perf_counter() - start, seed, duration_s)


def off_oracle_study3d(controllers: Sequence[str] = ("mpc", "pd-tuned"), *, seed: int = 1,
                       duration_s: float = 240.0, workers: int = 2,
                       scheduler: str | None = None,
                       on_done: Callable[[OffOracleRow, int, int], None] | None = None
                       ) -> list[OffOracleRow]:
    """:func:`off_oracle_study` for the 6-DOF vehicle: truth / ideal / realistic per
    controller, then every 3-D model error with realistic instruments."""
    jobs = [(c, s, "exact") for c in controllers for s in ("truth", "ideal", "realistic")]
    jobs += [(c, "realistic", e) for e in model_errors3d() if e != "exact" for c in controllers]
    return run_jobs(run_case3d, [(c, s, e, seed, duration_s) for c, s, e in jobs],
                    workers=workers, scheduler=scheduler, on_done=on_done)


def format_study3d(rows: Sequence[OffOracleRow]) -> str:
    """The 3-D study's tables: the state's source, then the model errors (RMS 3-D)."""
    by = {(r.controller, r.sensors, r.model_error): r for r in rows}
    ctls = list(dict.fromkeys(r.controller for r in rows))
    duration = rows[0].duration_s if rows else 0.0
    lines = [f"Off the oracle in 3-D: the vLBV300 in 6 DOF, Table II from {TURN_3D_DEG:g} deg, "
             f"{duration:g} s, metrics of the true motion; 6-DOF instruments -> StationEKF3D "
             "-> controller", "", *_state_source_lines(by, ctls, "3-D")]
    lines += ["", "Model error (the controller's and the EKF's vehicle; the plant is the "
              "nominal vLBV300), realistic instruments, RMS 3-D [m]:",
              f"{'model error':<30}" + "".join(f"{c:>12}" for c in ctls) + f"{'ours vs PD':>12}"]
    exact = {c: by.get((c, "realistic", "exact")) for c in ctls}
    for e in model_errors3d():
        vals = {c: r.rms_m for c in ctls if (r := by.get((c, "realistic", e)))}
        if not vals:
            continue
        cells = "".join(f"{vals[c]:>12.4f}" if c in vals else f"{'-':>12}" for c in ctls)
        gain = (f"{100 * (1 - vals['mpc'] / vals['pd-tuned']):>10.0f} %"
                if "mpc" in vals and "pd-tuned" in vals else f"{'':>12}")
        worst = (f"   (ours {100 * (vals['mpc'] / exact['mpc'].rms_m - 1):+.1f} %)"
                 if "mpc" in vals and exact.get("mpc") and e != "exact" else "")
        lines.append(f"{e:<30}{cells}{gain}{worst}")
    lines.append("RMS 3-D = sqrt(mean(ex^2+ey^2+ez^2)); the fractions reach the sway and "
                 "rotational values too; 'NAME xF': one assumed 6-DOF value times F; sensor "
                 f"seed {rows[0].seed if rows else '-'}")
    return "\n".join(lines)
