"""Closed-loop simulation: any controller against any plant/sea, with time series."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..constants import CONTROL_DT_S, DURATION_S, TARGET_XZ, ns_from_seconds, whole_steps
from ..control.controllers import Controller
from ..sea.waves import SeaState
from ..vehicle.plants import Plant

FloatArray = NDArray[np.float64]
SeaObserver = Callable[[int, float], SeaState]
Progress = Callable[[int, int], None]


@dataclass
class SimResult:
    """Time series of one run; K control steps, K + 1 samples.

    ``t_s`` (K+1,) sample times [s]; ``state`` (K+1, 4) [x, z, vx, vz];
    ``efforts`` (K, 2) and ``command`` (K, 6) applied over [t_k, t_k+1);
    ``kinematics`` (K, 4) particle (vx, vz, ax, az) the plant saw at the start of
    each step; ``eta_m`` (K+1,) surface elevation above the vehicle;
    ``solve_time_s``, ``cost``, ``iterations`` (K,) controller diagnostics.
    """

    controller: str
    t_s: FloatArray
    state: FloatArray
    efforts: FloatArray
    command: FloatArray
    kinematics: FloatArray
    eta_m: FloatArray
    solve_time_s: FloatArray
    cost: FloatArray
    iterations: FloatArray
    target_xz: tuple[float, float] = TARGET_XZ
    dt_s: float = CONTROL_DT_S
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def error_xz(self) -> FloatArray:
        """Position error target - position, shape (K+1, 2) [m]."""
        return np.asarray(self.target_xz) - self.state[:, :2]

    @property
    def n_steps(self) -> int:
        return int(self.efforts.shape[0])

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Flat arrays for ``np.savez`` / CSV export."""
        return {
            "t_s": self.t_s, "state": self.state, "efforts": self.efforts,
            "command": self.command, "kinematics": self.kinematics, "eta_m": self.eta_m,
            "solve_time_s": self.solve_time_s, "cost": self.cost, "iterations": self.iterations,
        }


class SimulationError(RuntimeError):
    """The closed loop produced a non-finite state."""


def simulate(
    controller: Controller,
    plant: Plant,
    *,
    sea: SeaState | None = None,
    duration_s: float = DURATION_S,
    dt_s: float = CONTROL_DT_S,
    t0_s: float = 0.0,
    initial_state: FloatArray | None = None,
    observe: SeaObserver | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> SimResult:
    """Run ``controller`` on ``plant`` for ``round(duration_s/dt_s)`` steps from ``t0_s``.

    The controller sees ``sea`` (default: the plant's true sea) once, or, with
    ``observe(k, t)``, a freshly observed sea before every step (noise studies).
    The vehicle starts at rest at the target unless ``initial_state`` is given.
    ``stop()``, checked after every step, ends the run early: the result then
    holds the steps done and ``meta["stopped_after"]`` says how many.
    """
    n = whole_steps(duration_s, dt_s)
    if abs(controller.dt - dt_s) > 1e-12:
        raise ValueError(f"controller step {controller.dt} s differs from simulation {dt_s} s")
    target = tuple(float(v) for v in controller.target)
    state = (np.array([target[0], target[1], 0.0, 0.0]) if initial_state is None
             else np.asarray(initial_state, dtype=float).copy())
    if state.shape != (4,):
        raise ValueError("initial_state must be [x, z, vx, vz]")
    true_sea = plant.field.sea
    controller.reset()
    plant.reset()
    if observe is None:
        controller.set_sea(sea if sea is not None else true_sea)

    # Sample times on the integer-nanosecond grid of ROS time (see seconds_from_ns).
    t = (ns_from_seconds(t0_s) + ns_from_seconds(dt_s) * np.arange(n + 1, dtype=np.int64)) / 1e9
    states = np.empty((n + 1, 4))
    states[0] = state
    efforts = np.empty((n, 2))
    commands = np.empty((n, 6))
    kin = np.empty((n, 4))
    solve = np.empty(n)
    cost = np.empty(n)
    iters = np.empty(n)
    for k in range(n):
        tk = float(t[k])
        if observe is not None:
            controller.set_sea(observe(k, tk))
        res = controller.compute(tk, state)
        kin[k] = plant.kinematics(tk, state)
        state = plant.step(tk, state, res.command, dt_s)
        if not np.all(np.isfinite(state)):
            raise SimulationError(f"non-finite vehicle state at t = {t[k + 1]:.2f} s")
        states[k + 1] = state
        efforts[k] = res.efforts
        commands[k] = res.command
        solve[k] = res.solve_time_s
        cost[k] = res.cost
        iters[k] = res.iterations
        if progress is not None:
            progress(k + 1, n)
        if stop is not None and k + 1 < n and stop():
            n = k + 1
            t, states, efforts, commands = t[:n + 1], states[:n + 1], efforts[:n], commands[:n]
            kin, solve, cost, iters = kin[:n], solve[:n], cost[:n], iters[:n]
            break
    eta = plant.field.eta(states[:, 0], t)
    return SimResult(
        controller=controller.name, t_s=t, state=states, efforts=efforts, command=commands,
        kinematics=kin, eta_m=np.asarray(eta), solve_time_s=solve, cost=cost,
        iterations=iters, target_xz=(target[0], target[1]), dt_s=dt_s,
        meta={"sea": true_sea.name, "plant": type(plant).__name__, "stopped_after": n},
    )
