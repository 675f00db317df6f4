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

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..constants import (
    CONTROL_DT_S,
    CONTROLLERS,
    DURATION_S,
    FAST_MPC_HORIZON_S,
    PAPER_MPC_HORIZON_S,
    whole_steps,
)
from ..control.controllers import (
    Controller,
    DriftController,
    LwtStepModel,
    PaperMPC,
    PaperStepModel,
    PDController,
)
from ..control.fast_mpc import FastMPC
from ..errors import InputError
from ..paths import config_path
from ..sea.waves import SeaState
from ..vehicle.plants import LwtPlant, PaperPlant, Plant
from ..vehicle.vehicle import TABLE_I, VehicleParams
from .metrics import Metrics, compute_metrics
from .paper import PAPER_SAMPLES, PAPER_T0_S
from .simulation import Progress, SimResult, simulate

#: Default MPC horizons [s]: the paper's choice for its MPC; for ours the shortest
#: horizon whose closed loop on Table II is at the clairvoyant bound (doc/studies/our-mpc.md).
DEFAULT_HORIZON_S = {"mpc-paper": PAPER_MPC_HORIZON_S, "mpc": FAST_MPC_HORIZON_S}


def tuned_pd_gains() -> tuple[tuple[float, float], tuple[float, float]]:
    """(kp, kd) of the best-tuned PD, from the shipped ``config/pd_tuned.yaml``."""
    p = load_ros_params(config_path("pd_tuned.yaml"), "pd_node")
    return (float(p["kp_x"]), float(p["kp_z"])), (float(p["kd_x"]), float(p["kd_z"]))


def load_ros_params(path: Path, node: str) -> dict[str, object]:
    """The ``ros__parameters`` of one node in a ROS 2 params file."""
    data = yaml.safe_load(path.read_text()) or {}
    try:  # an entry for any namespace (``/**/node``), or the bare name
        return dict(data.get(f"/**/{node}", data.get(node))["ros__parameters"])
    except (KeyError, TypeError, AttributeError):
        raise InputError(f"no ros__parameters for {node}", source=path) from None


def make_controller(name: str, *, paper_mode: bool = False, horizon_s: float | None = None,
                    dt_s: float = CONTROL_DT_S, model: VehicleParams = TABLE_I,
                    **options: object) -> Controller:
    """A controller by name (see :data:`CONTROLLERS`); ``options`` go to its constructor.

    ``horizon_s`` defaults per MPC (:data:`DEFAULT_HORIZON_S`); ``model`` is the
    vehicle the MPCs predict with (default: the plant's Table I; see
    :meth:`VehicleParams.with_model_error`). The feedback laws use no model.
    """
    horizon_s = DEFAULT_HORIZON_S.get(name, 0.0) if horizon_s is None else horizon_s
    if name == "drift":
        return DriftController(dt_s=dt_s)
    if name == "pd":
        return PDController(dt_s=dt_s, **options)  # type: ignore[arg-type]
    if name == "pd-tuned":
        kp, kd = tuned_pd_gains()
        ctl = PDController(kp, kd, dt_s=dt_s)
        ctl.name = "pd-tuned"
        return ctl
    if name == "mpc":
        if paper_mode:
            raise ValueError("the fast MPC models the corrected physics; no paper mode")
        return FastMPC(model, horizon_s=horizon_s, dt_s=dt_s, **options)  # type: ignore[arg-type]
    if name == "mpc-paper":
        if paper_mode:
            roundoff = options.pop("roundoff", None)  # (relative, seed): see PaperStepModel
            step_model = PaperStepModel() if roundoff is None else PaperStepModel(
                roundoff=float(roundoff[0]), seed=int(roundoff[1]))  # type: ignore[index]
            return PaperMPC(step_model, horizon_s=horizon_s, dt_s=dt_s,
                            first_step_quirk=True, original_rules=True, **options)  # type: ignore[arg-type]
        return PaperMPC(LwtStepModel(model), horizon_s=horizon_s, dt_s=dt_s,
                        **options)  # type: ignore[arg-type]
    raise ValueError(f"unknown controller {name!r} (choose from {', '.join(CONTROLLERS)})")


def make_plant(sea: SeaState, controller: str, *, paper_mode: bool = False) -> Plant:
    """The plant for a run; in paper mode the one the original used for that controller."""
    if not paper_mode:
        return LwtPlant(sea, TABLE_I)
    if controller == "mpc-paper":
        return PaperPlant(sea, kinematics="fixed")
    if controller == "mpc":
        raise ValueError("the fast MPC models the corrected physics; no paper mode")
    # The drift run's stored start kinematics were computed without the deep-water
    # components (an older version of the original code); the PD run's with them.
    return PaperPlant(sea, kinematics="robot", drop_deep_at_start=(controller == "drift"))


def time_vector(controller: Controller, paper_mode: bool,
                duration_s: float = DURATION_S) -> tuple[int, float, int | None]:
    """(steps, start time [s], paper-metric normalisation) of a run.

    Paper mode: the original's samples t = 0.2 ... 241 s, normalised by its 1205
    samples, the MPC stopping its horizon before the end as the original did; a
    shorter or longer ``duration_s`` keeps that start and those rules on its own
    number of samples.
    """
    if paper_mode:
        samples = (PAPER_SAMPLES if math.isclose(duration_s, DURATION_S)
                   else whole_steps(duration_s, controller.dt) + 1)
        return (samples - 1 - getattr(controller, "horizon_steps", 0), PAPER_T0_S, samples)
    return whole_steps(duration_s, controller.dt), 0.0, None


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
    horizon_s: float | None = None,
    duration_s: float = DURATION_S,
    dt_s: float = CONTROL_DT_S,
    progress: Progress | None = None,
    **options: object,
) -> Run:
    """Simulate one controller on ``sea`` and compute its metrics."""
    controller = make_controller(name, paper_mode=paper_mode, horizon_s=horizon_s, dt_s=dt_s,
                                 **options)
    plant = make_plant(sea, name, paper_mode=paper_mode)
    steps, t0, norm = time_vector(controller, paper_mode, duration_s)
    result = simulate(controller, plant, duration_s=steps * dt_s, dt_s=dt_s, t0_s=t0,
                      progress=progress)
    metrics = compute_metrics(result, paper_n_norm=norm)
    result.meta["paper_mode"] = paper_mode
    return Run(name, result, metrics)
