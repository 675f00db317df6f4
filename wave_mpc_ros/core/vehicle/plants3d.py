"""The 6-DOF plant: :func:`six_dof.rhs6` with the thrusters' own dynamics, stepped
by RK4 over each zero-order-hold control interval (compiled; see ``six_dof``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..constants import RK4_SUBSTEPS
from ..sea.current import NO_CURRENT, Current
from ..sea.waves import SeaState, WaveField
from .six_dof import (
    IDEAL_THRUSTERS,
    VLBV300,
    SixDofParams,
    ThrusterModel,
    pack_field3d,
    pack_vehicle6,
    rhs6,
    step6,
    water3d,
)

FloatArray = NDArray[np.float64]


class SixDofPlant:
    """The vehicle in 6 DOF under a sea and a current.

    ``step(t, state, command, dt)``: 12-state at ``t`` -> at ``t + dt`` under six
    commands held over the interval. With non-ideal ``thrusters`` the plant keeps
    each thruster's actual thrust between steps (``reset()`` zeroes it).
    """

    def __init__(self, sea: SeaState, vehicle: SixDofParams = VLBV300, *,
                 current: Current = NO_CURRENT, thrusters: ThrusterModel = IDEAL_THRUSTERS,
                 substeps: int = RK4_SUBSTEPS, froude_krylov: bool = False) -> None:
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        self.field = WaveField(sea)
        self.vehicle = vehicle
        self.current = current
        self.thrusters = thrusters
        self.substeps = substeps
        self._W = pack_field3d(self.field)
        self._V = pack_vehicle6(vehicle, froude_krylov)
        self._cur = current.packed()
        self.thrust = np.zeros(6)

    def reset(self) -> None:
        self.thrust = np.zeros(6)

    def step(self, t: float, state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
        if self.current.changes:
            self._cur = self.current.packed(float(t))
        setpoint = self.thrusters.set_point(command)
        state1, self.thrust = step6(float(t), np.asarray(state, dtype=float), self.thrust,
                                    setpoint, self.thrusters.time_constant_s, float(dt),
                                    self.substeps, self._W, self._V, self._cur)
        return state1

    def derivative(self, t: float, state: FloatArray, thrust: FloatArray) -> FloatArray:
        """The model's xdot (12,) at ``state`` under the thrust fractions (6,) ``thrust``
        (the truth the sensors sample between steps)."""
        out = np.empty(12)
        cur = self.current.packed(float(t)) if self.current.changes else self._cur
        rhs6(float(t), np.asarray(state, dtype=float), np.asarray(thrust, dtype=float),
             self._W, self._V, cur, out, np.empty(12))
        return out

    def water(self, t: float, state: FloatArray) -> FloatArray:
        """The water's (vx, vy, vz, ax, ay, az) at the vehicle (world frame), waves and
        current."""
        out = np.empty(6)
        cur = self.current.packed(float(t)) if self.current.changes else self._cur
        water3d(float(state[0]), float(state[1]), float(state[2]), float(t), self._W,
                cur, out)
        return out
