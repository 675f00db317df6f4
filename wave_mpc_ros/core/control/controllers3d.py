"""Controllers of the 6-DOF vehicle behind one interface:
``compute(t, state) -> ControlResult3D`` with the 12-state of :mod:`six_dof` and six
thruster commands out. The target is a pose (x, y, z [m], yaw [rad]).

* :class:`Drift3D` - no thrust.
* :class:`PD3D` - PD per axis (x, y, z, yaw) on the error in the level body frame,
  turned into thruster commands by :func:`allocate`; with the 2-D PD's x and z
  gains and a head sea it is the 2-D PD exactly.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import CONTROL_DT_S, TARGET_LIMITS_M, TARGET_POSE
from ..errors import InputError
from ..sea.current import NO_CURRENT, Current
from ..sea.waves import SeaState
from ..vehicle.frames import wrap_angle
from ..vehicle.six_dof import (
    IDEAL_THRUSTERS,
    VLBV300,
    SixDofParams,
    ThrusterModel,
    input_weights,
)
from .controllers import PAPER_PD_KD, PAPER_PD_KP

FloatArray = NDArray[np.float64]


def check_target(target: ArrayLike) -> FloatArray:
    """The target pose (x, y, z, yaw) as an array; InputError naming the field if out of
    range (z must be below the surface, yaw a finite angle)."""
    t = np.asarray(target, dtype=float).ravel()
    if t.shape != (4,):
        raise InputError(f"expected 4 values (x, y, z, yaw), got {t.size}", field="target")
    for name, value in zip(("target.x", "target.y", "target.z", "target.yaw"), t, strict=True):
        if not math.isfinite(value):
            raise InputError("must be a finite number", field=name)
    if abs(t[0]) > TARGET_LIMITS_M or abs(t[1]) > TARGET_LIMITS_M:
        raise InputError(f"must be within +-{TARGET_LIMITS_M:g} m of the origin",
                         field="target.x" if abs(t[0]) > TARGET_LIMITS_M else "target.y")
    if not -11000.0 <= t[2] < 0.0:
        raise InputError(f"must be below the surface (z < 0 m), got {t[2]:g}", field="target.z")
    if abs(t[3]) > 2 * math.pi:
        raise InputError(f"must be in [-2 pi, 2 pi] rad, got {t[3]:g}", field="target.yaw")
    return t


@dataclass
class ControlResult3D:
    """One control step: ``command`` (6,) in [-1, 1]; ``predicted`` (N+1, 4) the
    predicted (x, y, z, yaw) and ``planned`` (N, 6) the planned commands of a
    predictive controller; diagnostics as :class:`controllers.ControlResult`."""

    command: FloatArray
    predicted: FloatArray | None = None
    planned: FloatArray | None = None
    cost: float = math.nan
    iterations: int = 0
    solve_time_s: float = 0.0
    converged: bool = True
    info: dict[str, float] = field(default_factory=dict)


class Controller3D(ABC):
    """Station keeping of the 6-DOF vehicle: measured 12-state -> six commands."""

    name: str = "controller"

    def __init__(self, target: ArrayLike = TARGET_POSE, dt_s: float = CONTROL_DT_S) -> None:
        if not dt_s > 0:
            raise ValueError("control step must be > 0 s")
        self.target = check_target(target)
        self.dt = float(dt_s)
        self.sea: SeaState | None = None
        self.current: Current = NO_CURRENT
        #: The thrusters the controller believes in: it plans thrust fractions in
        #: [-reverse_ratio, 1] and sends ``thrusters.command_for`` them (ideal: as is).
        self.thrusters: ThrusterModel = IDEAL_THRUSTERS

    def set_thrusters(self, thrusters: ThrusterModel) -> None:
        """Tell the controller its thrusters' static map (deadband, reverse ratio)."""
        self.thrusters = thrusters

    def commands(self, thrust: FloatArray) -> FloatArray:
        """Commands (6,) for wanted thrust fractions (6,)."""
        if self.thrusters.ideal:
            return thrust
        return self.thrusters.command_for(thrust)

    def set_heading(self, yaw_rad: float) -> None:
        """Turn the station to heading ``yaw_rad`` (``heading_mode``), its position kept."""
        # in place: a predictive controller's problem holds this very array
        self.target[3] = float(yaw_rad)

    def reset(self) -> None:
        """Forget run memory (call before each run)."""

    def set_sea(self, sea: SeaState | None) -> None:
        """Wave knowledge for predictions (ignored by feedback laws)."""
        self.sea = sea

    def set_current(self, current: Current) -> None:
        """The current the controller believes in (default: none; the plant's is not told)."""
        self.current = current

    @abstractmethod
    def compute(self, t: float, state: FloatArray) -> ControlResult3D:
        """Commands for [t, t + dt) from the 12-state."""


class Drift3D(Controller3D):
    name = "drift"

    def compute(self, t: float, state: FloatArray) -> ControlResult3D:
        return ControlResult3D(np.zeros(6))


class Allocator:
    """Generalised force (Fx, Fy, Fz, Mz) -> six commands: the least-cost commands
    under the MPC's input weights (:func:`six_dof.input_weights`) that make that
    force with no roll moment (roll is left to its restoring), so a pure surge or
    heave force gets the paper's pattern. Saturation scales the whole command
    down (its direction kept). ``max_axis`` (4,): the largest pure force or moment
    of each axis [N, N m]."""

    def __init__(self, vehicle: SixDofParams = VLBV300) -> None:
        B = vehicle.thrust_matrix()[[0, 1, 2, 3, 5]]
        w_inv = 1.0 / input_weights(vehicle)
        full = (w_inv[:, None] * B.T) @ np.linalg.inv((B * w_inv) @ B.T)  # (6, 5)
        self.matrix = full[:, [0, 1, 2, 4]]  # roll moment 0
        self.max_axis = 1.0 / np.abs(self.matrix).max(axis=0)

    def __call__(self, efforts: ArrayLike) -> FloatArray:
        """Axis efforts (4,) in [-1, 1] (fractions of ``max_axis``) -> commands (6,)."""
        e = np.clip(np.asarray(efforts, dtype=float), -1.0, 1.0)
        u = self.matrix @ (e * self.max_axis)
        peak = np.abs(u).max()
        return u / peak if peak > 1.0 else u


class PD3D(Controller3D):
    """``efforts = clip(Kp e + Kd de)`` per axis on (x, y, z, yaw), the position error
    turned into the level body frame by the measured yaw; ``de`` the change of
    ``e`` over the last step (the 2-D PD's difference form). Gains (x, y, z, yaw);
    by default the paper's x and z gains, its x gains for sway and yaw too (the
    paper gives none for them)."""

    name = "pd"

    def __init__(self, kp: ArrayLike = (PAPER_PD_KP[0], PAPER_PD_KP[0], PAPER_PD_KP[1], 1.4),
                 kd: ArrayLike = (PAPER_PD_KD[0], PAPER_PD_KD[0], PAPER_PD_KD[1], 2.7), *,
                 vehicle: SixDofParams = VLBV300, target: ArrayLike = TARGET_POSE,
                 dt_s: float = CONTROL_DT_S) -> None:
        super().__init__(target, dt_s)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        if self.kp.shape != (4,) or self.kd.shape != (4,):
            raise ValueError("kp and kd take four gains each (x, y, z, yaw)")
        self.allocate = Allocator(vehicle)
        self._prev: FloatArray | None = None

    def reset(self) -> None:
        self._prev = None

    def error(self, state: FloatArray) -> FloatArray:
        """(e_surge, e_sway, e_z, e_yaw): target - pose, horizontal part in the body
        frame of the measured heading."""
        ex, ey = self.target[0] - state[0], self.target[1] - state[1]
        c, s = math.cos(state[5]), math.sin(state[5])
        return np.array([c * ex + s * ey, -s * ex + c * ey, self.target[2] - state[2],
                         float(wrap_angle(self.target[3] - state[5]))])

    def compute(self, t: float, state: FloatArray) -> ControlResult3D:
        start = time.perf_counter()
        e = self.error(np.asarray(state, dtype=float))
        de = e if self._prev is None else e - self._prev
        self._prev = e
        efforts = np.clip(self.kp * e + self.kd * de, -1.0, 1.0)
        return ControlResult3D(self.commands(self.allocate(efforts)),
                               solve_time_s=time.perf_counter() - start)


class PID3D(PD3D):
    """:class:`PD3D` plus integral action per axis: ``efforts = clip(Kp e + Kd de + Ki
    I)`` with ``I`` the error's integral [m s, rad s]. Anti-windup by conditional
    integration: an axis whose effort is saturated integrates only an error that
    drives it back out, and ``|Ki I|`` never exceeds a full effort. ``ki`` (4,) per
    axis (x, y, z, yaw) [1/(m s), 1/(rad s)]."""

    name = "pid"

    def __init__(self, kp: ArrayLike, kd: ArrayLike, ki: ArrayLike, *,
                 vehicle: SixDofParams = VLBV300, target: ArrayLike = TARGET_POSE,
                 dt_s: float = CONTROL_DT_S) -> None:
        super().__init__(kp, kd, vehicle=vehicle, target=target, dt_s=dt_s)
        self.ki = np.asarray(ki, dtype=float)
        if self.ki.shape != (4,) or not np.all(self.ki >= 0):
            raise ValueError("ki takes four gains >= 0 (x, y, z, yaw)")
        self.integral = np.zeros(4)

    def reset(self) -> None:
        super().reset()
        self.integral = np.zeros(4)

    def compute(self, t: float, state: FloatArray) -> ControlResult3D:
        start = time.perf_counter()
        e = self.error(np.asarray(state, dtype=float))
        de = e if self._prev is None else e - self._prev
        self._prev = e
        pd = self.kp * e + self.kd * de
        trial = self.integral + e * self.dt
        raw = pd + self.ki * trial
        # integrate unless saturated with the error pushing further into the limit
        grow = (np.abs(raw) <= 1.0) | (np.sign(raw) != np.sign(e))
        self.integral = np.where(grow, trial, self.integral)
        with np.errstate(divide="ignore"):
            cap = np.where(self.ki > 0, 1.0 / self.ki, 0.0)
        self.integral = np.clip(self.integral, -cap, cap)
        efforts = np.clip(pd + self.ki * self.integral, -1.0, 1.0)
        return ControlResult3D(self.commands(self.allocate(efforts)),
                               solve_time_s=time.perf_counter() - start,
                               info={"integral_x": float(self.integral[0]),
                                     "integral_y": float(self.integral[1]),
                                     "integral_z": float(self.integral[2]),
                                     "integral_yaw": float(self.integral[3])})
