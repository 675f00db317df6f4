"""Closed-loop runs of the 6-DOF vehicle, and their metrics.

The 3-D error is ``sqrt(ex^2 + ey^2 + ez^2)``; every table gives its standard
RMS, each axis, the heading error and the paper's metric extended to three
axes, ``sqrt(((sum|ex|)^2 + (sum|ey|)^2 + (sum|ez|)^2) / N)`` (not a true RMS;
labelled as in 2-D).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from ..constants import CONTROL_DT_S, DURATION_S, ns_from_seconds, whole_steps
from ..control.controllers3d import Controller3D
from ..control.heading import HeadingSchedule
from ..sea.waves import SeaState
from ..vehicle.frames import wrap_angle
from ..vehicle.plants3d import SixDofPlant
from ..vehicle.six_dof import STATE_DIM_6DOF, state_at
from .simulation import SimulationError

FloatArray = NDArray[np.float64]
Progress = Callable[[int, int], None]


@dataclass
class SimResult3D:
    """One run: ``t_s`` (K+1,), ``state`` (K+1, 12), ``command`` (K, 6), ``water``
    (K, 6) the water (vx, vy, vz, ax, ay, az) at the vehicle at each step's start,
    ``solve_time_s``, ``cost``, ``iterations`` (K,), ``target`` (4,) pose."""

    controller: str
    t_s: FloatArray
    state: FloatArray
    command: FloatArray
    water: FloatArray
    solve_time_s: FloatArray
    cost: FloatArray
    iterations: FloatArray
    #: the station pose (4,), or each step's (K+1, 4) when its heading turns
    target: FloatArray
    dt_s: float = CONTROL_DT_S
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def error_xyz(self) -> FloatArray:
        """target - position (K+1, 3) [m]."""
        return self.target[..., :3] - self.state[:, :3]

    @property
    def heading_error_rad(self) -> FloatArray:
        return wrap_angle(self.target[..., 3] - self.state[:, 5])

    @property
    def error_xz(self) -> FloatArray:
        """(ex, ez), for the 2-D comparison."""
        return self.error_xyz[:, [0, 2]]

    def index_at(self, t_s: float) -> int:
        """The first sample at or after ``t_s`` (to a nanosecond)."""
        return int(np.searchsorted(self.t_s, t_s - 1e-9))

    def since(self, t_s: float) -> SimResult3D:
        """The run from the first sample at or after ``t_s`` on (samples and steps)."""
        i = self.index_at(t_s)
        target = self.target[i:] if self.target.ndim == 2 else self.target
        return replace(self, t_s=self.t_s[i:], state=self.state[i:], command=self.command[i:],
                       water=self.water[i:], solve_time_s=self.solve_time_s[i:],
                       cost=self.cost[i:], iterations=self.iterations[i:], target=target)


def simulate3d(controller: Controller3D, plant: SixDofPlant, *, sea: SeaState | None = None,
               duration_s: float = DURATION_S, dt_s: float = CONTROL_DT_S, t0_s: float = 0.0,
               initial_state: FloatArray | None = None, progress: Progress | None = None,
               stop: Callable[[], bool] | None = None,
               forecast: Callable[[float], SeaState] | None = None,
               heading: HeadingSchedule | None = None) -> SimResult3D:
    """Run ``controller`` on ``plant`` for ``duration_s`` (the controller sees ``sea``,
    default the plant's, and no current unless told); the vehicle starts at rest at
    the target pose unless ``initial_state`` (12,) is given. ``stop()``, checked after
    every step, ends the run early (the result holds the steps done). ``forecast(t)``,
    if given, is the sea the controller is told at each step instead (a buoy's
    prediction, :class:`~..sensing.predictor.BuoyForecaster`; passed on when it
    changes), as in :func:`~.closed_loop.simulate_with_sensors`. ``heading`` turns the
    station at each step from the sea the controller is told (the node stack's
    ``heading_mode``); the result's target is then each step's."""
    n = whole_steps(duration_s, dt_s)
    if abs(controller.dt - dt_s) > 1e-12:
        raise ValueError(f"controller step {controller.dt} s differs from simulation {dt_s} s")
    target = controller.target
    if initial_state is None:
        state = state_at(target)
    else:
        state = np.asarray(initial_state, dtype=float).copy()
        if state.shape != (STATE_DIM_6DOF,):
            raise ValueError("initial_state must be the 12-state")
    controller.reset()
    plant.reset()
    told = sea if sea is not None else plant.field.sea
    controller.set_sea(told)
    t = (ns_from_seconds(t0_s) + ns_from_seconds(dt_s) * np.arange(n + 1, dtype=np.int64)) / 1e9
    states = np.empty((n + 1, STATE_DIM_6DOF))
    states[0] = state
    commands = np.empty((n, 6))
    water = np.empty((n, 6))
    solve, cost, iters = np.empty(n), np.empty(n), np.empty(n)
    targets = np.tile(target, (n + 1, 1))
    for k in range(n):
        tk = float(t[k])
        if forecast is not None and (now := forecast(tk)) is not told:
            told = now
            controller.set_sea(told)
        if heading is not None:
            controller.set_heading(heading.update(tk, told))
            targets[k] = controller.target
        res = controller.compute(tk, state)
        water[k] = plant.water(tk, state)
        state = plant.step(tk, state, res.command, dt_s)
        if not np.all(np.isfinite(state)):
            raise SimulationError(f"non-finite vehicle state at t = {t[k + 1]:.2f} s")
        states[k + 1] = state
        commands[k] = res.command
        solve[k], cost[k], iters[k] = res.solve_time_s, res.cost, res.iterations
        if progress is not None:
            progress(k + 1, n)
        if stop is not None and k + 1 < n and stop():
            n = k + 1
            t, states, commands, water = t[:n + 1], states[:n + 1], commands[:n], water[:n]
            solve, cost, iters = solve[:n], cost[:n], iters[:n]
            break
    return SimResult3D(controller.name, t, states, commands, water, solve, cost, iters,
                       target.copy() if heading is None else held_last(targets[:n + 1]),
                       dt_s, meta={"sea": plant.field.sea.name})


def held_last(targets: FloatArray) -> FloatArray:
    """Each step's target (K+1, 4), the last (after the run's last command) the one
    before it."""
    targets[-1] = targets[-2] if len(targets) > 1 else targets[-1]
    return targets


@dataclass(frozen=True)
class Metrics3D:
    """Summary of a 3-D run: lengths in m, angles in deg, efforts in [0, 1], times in ms."""

    rms_m: float
    rms_x_m: float
    rms_y_m: float
    rms_z_m: float
    rms_heading_deg: float
    max_error_m: float
    paper_metric_m: float
    max_roll_deg: float
    max_pitch_deg: float
    thrust_usage: float
    solve_ms_mean: float
    solve_ms_p50: float
    solve_ms_p99: float
    iterations_mean: float
    n_samples: int


def metrics_of(error_xyz: FloatArray, heading_error_rad: FloatArray, command: FloatArray, *,
               roll_rad: FloatArray | None = None, pitch_rad: FloatArray | None = None,
               solve_time_s: FloatArray | None = None,
               iterations: FloatArray | None = None) -> Metrics3D:
    """:class:`Metrics3D` of errors (K+1, 3) [m] and (K+1,) [rad] and commands (K, 6);
    what is not given (a bound has no solve times or roll) counts as zero."""
    e = np.asarray(error_xyz, dtype=float)
    ms = np.zeros(1) if solve_time_s is None else 1e3 * np.asarray(solve_time_s)
    zero = np.zeros(1)
    return Metrics3D(
        rms_m=float(math.sqrt(np.mean(np.sum(e * e, axis=1)))),
        rms_x_m=float(math.sqrt(np.mean(e[:, 0] ** 2))),
        rms_y_m=float(math.sqrt(np.mean(e[:, 1] ** 2))),
        rms_z_m=float(math.sqrt(np.mean(e[:, 2] ** 2))),
        rms_heading_deg=float(np.degrees(math.sqrt(np.mean(heading_error_rad ** 2)))),
        max_error_m=float(np.max(np.linalg.norm(e, axis=1))),
        paper_metric_m=float(math.sqrt(np.sum(np.abs(e).sum(axis=0) ** 2) / e.shape[0])),
        max_roll_deg=float(np.degrees(np.max(np.abs(zero if roll_rad is None else roll_rad)))),
        max_pitch_deg=float(np.degrees(np.max(np.abs(zero if pitch_rad is None
                                                     else pitch_rad)))),
        thrust_usage=float(np.mean(np.abs(command))),
        solve_ms_mean=float(np.mean(ms)), solve_ms_p50=float(np.percentile(ms, 50)),
        solve_ms_p99=float(np.percentile(ms, 99)),
        iterations_mean=float(np.mean(zero if iterations is None else iterations)),
        n_samples=int(e.shape[0]))


def metrics3d(result: SimResult3D) -> Metrics3D:
    """Metrics over all K+1 samples (as in 2-D)."""
    return metrics_of(result.error_xyz, result.heading_error_rad, result.command,
                      roll_rad=result.state[:, 3], pitch_rad=result.state[:, 4],
                      solve_time_s=result.solve_time_s, iterations=result.iterations)


def format_table3d(rows: list[tuple[str, Metrics3D]], title: str = "",
                   bound: Metrics3D | None = None) -> str:
    """A plain-text table of 3-D runs; with ``bound``, each RMS above the bound's."""
    head = (f"{'controller':<22} {'RMS 3-D [m]':>11} {'RMS x':>7} {'RMS y':>7} {'RMS z':>7} "
            f"{'yaw [deg]':>9} {'max [m]':>8} {'paper metric':>12}")
    if bound:
        head += f" {'vs bound':>8}"
    head += f" {'roll/pitch max':>14} {'thrust':>7} {'ms/step':>8} {'iters':>6}"
    lines = [title] if title else []
    lines += [head, "-" * len(head)]
    for name, m in rows:
        line = (f"{name:<22} {m.rms_m:>11.4f} {m.rms_x_m:>7.4f} {m.rms_y_m:>7.4f} "
                f"{m.rms_z_m:>7.4f} {m.rms_heading_deg:>9.3f} {m.max_error_m:>8.3f} "
                f"{m.paper_metric_m:>12.3f}")
        if bound:
            line += f" {100 * (m.rms_m / bound.rms_m - 1):>+7.1f}%"
        rp = f"{m.max_roll_deg:.2f}/{m.max_pitch_deg:.2f}"
        line += (f" {rp:>14} {100 * m.thrust_usage:>6.1f}% {m.solve_ms_mean:>8.2f} "
                 f"{m.iterations_mean:>6.1f}")
        lines.append(line)
    lines.append("RMS 3-D = sqrt(mean(ex^2+ey^2+ez^2)) (standard); yaw = RMS heading error; "
                 "paper metric = sqrt(((sum|ex|)^2+(sum|ey|)^2+(sum|ez|)^2)/N) (the paper's "
                 "'RMS' in 3-D, not a true RMS); roll/pitch max in deg; thrust = mean |u|.")
    return "\n".join(lines)
