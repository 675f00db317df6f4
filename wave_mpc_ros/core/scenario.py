"""Build controllers and plants by name, in the default or the paper-faithful mode.

Default mode: corrected physics (Table I vehicle, exact dispersion, drag
opposing the relative velocity, kinematics along the vehicle's path, RK4),
240 s from t = 0 (1200 steps, 1201 samples).

Paper mode (``paper_mode=True``): the original simulator as it was run (see
:mod:`plants`): the saved runs' vehicle values, Eckart dispersion, the
original plant and prediction model, samples t = 0.2 ... 241 s; the MPC stops
``horizon`` steps before the end as the original did, and the paper metric is
normalised by the original's 1205 samples.
"""

from __future__ import annotations

from dataclasses import dataclass

from .constants import CONTROL_DT_S, DURATION_S
from .controllers import (
    Controller,
    DriftController,
    LwtStepModel,
    PaperMPC,
    PaperStepModel,
    PDController,
)
from .metrics import Metrics, compute_metrics
from .paper import PAPER_SAMPLES, PAPER_T0_S
from .plants import LwtPlant, PaperPlant, Plant
from .simulation import Progress, SimResult, simulate
from .vehicle import TABLE_I
from .waves import SeaState

CONTROLLERS = ("drift", "pd", "mpc-paper")


def make_controller(name: str, *, paper_mode: bool = False, horizon_s: float = 0.8,
                    dt_s: float = CONTROL_DT_S, **options: object) -> Controller:
    """A controller by name (see :data:`CONTROLLERS`); ``options`` go to its constructor."""
    if name == "drift":
        return DriftController(dt_s=dt_s)
    if name == "pd":
        return PDController(dt_s=dt_s, **options)  # type: ignore[arg-type]
    if name == "mpc-paper":
        if paper_mode:
            return PaperMPC(PaperStepModel(), horizon_s=horizon_s, dt_s=dt_s,
                            first_step_quirk=True, **options)  # type: ignore[arg-type]
        return PaperMPC(LwtStepModel(TABLE_I), horizon_s=horizon_s, dt_s=dt_s,
                        **options)  # type: ignore[arg-type]
    raise ValueError(f"unknown controller {name!r} (choose from {', '.join(CONTROLLERS)})")


def make_plant(sea: SeaState, controller: str, *, paper_mode: bool = False) -> Plant:
    """The plant for a run; in paper mode the one the original used for that controller."""
    if not paper_mode:
        return LwtPlant(sea, TABLE_I)
    if controller == "mpc-paper":
        return PaperPlant(sea, kinematics="fixed")
    # The drift run's stored start kinematics were computed without the deep-water
    # components (an older version of the original code); the PD run's with them.
    return PaperPlant(sea, kinematics="robot", drop_deep_at_start=(controller == "drift"))


@dataclass
class Run:
    """A finished run: the time series and its metrics."""

    name: str
    result: SimResult
    metrics: Metrics


def run_controller(
    name: str,
    sea: SeaState,
    *,
    paper_mode: bool = False,
    horizon_s: float = 0.8,
    duration_s: float = DURATION_S,
    dt_s: float = CONTROL_DT_S,
    progress: Progress | None = None,
    **options: object,
) -> Run:
    """Simulate one controller on ``sea`` and compute its metrics."""
    controller = make_controller(name, paper_mode=paper_mode, horizon_s=horizon_s, dt_s=dt_s,
                                 **options)
    plant = make_plant(sea, name, paper_mode=paper_mode)
    if paper_mode:
        steps = PAPER_SAMPLES - 1
        if isinstance(controller, PaperMPC):
            steps -= controller.horizon_steps
        result = simulate(controller, plant, duration_s=steps * dt_s, dt_s=dt_s,
                          t0_s=PAPER_T0_S, progress=progress)
        metrics = compute_metrics(result, paper_n_norm=PAPER_SAMPLES)
    else:
        result = simulate(controller, plant, duration_s=duration_s, dt_s=dt_s,
                          progress=progress)
        metrics = compute_metrics(result)
    result.meta["paper_mode"] = paper_mode
    return Run(name, result, metrics)
