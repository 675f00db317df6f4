"""Plants: advance the vehicle state over one zero-order-hold control interval.

:class:`LwtPlant` is the default, corrected physics: :func:`vehicle.dynamics`
(kinematics evaluated continuously at the vehicle's own position) integrated
by RK4 with sub-steps or by adaptive RK45.

:class:`PaperPlant` is the paper's original simulator as it was run (data
README, "The original simulator as it was run"): per-axis scalar ODEs with the
kinematics sampled once per step and held, the original's halved acceleration,
thrust divided by the dry mass only, one drag coefficient from the flow angle,
MATLAB ode45 and the position advanced over ode45's own output points. It
exists to reproduce the saved runs, not as a physical model.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Literal

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..constants import RK4_SUBSTEPS, TARGET_XZ
from ..sea.waves import PaperWaveField, SeaState, WaveField
from .integrators import ode45_compiled, rk4, rk45
from .kernels import new_chain, pack_field, pack_vehicle, rollout
from .vehicle import (
    PAPER_CODE_VEHICLE,
    TABLE_I,
    PlantParams,
    VehicleParams,
    dynamics,
    thruster_directions,
    thrusters_to_axis_efforts,
)

FloatArray = NDArray[np.float64]


class Plant(ABC):
    """One control interval of the vehicle under a sea."""

    #: The true wave field the plant lives in.
    field: WaveField

    def reset(self) -> None:
        """Forget any per-run memory (called at the start of every run)."""

    @abstractmethod
    def step(self, t: float, state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
        """State (4,) at ``t`` -> state (4,) at ``t + dt`` under six commands (6,)."""

    def kinematics(self, t: float, state: FloatArray) -> tuple[float, float, float, float]:
        """Particle (vx, vz, ax, az) the plant sees at ``state`` and ``t`` (for logging)."""
        return self.field.kinematics_at(float(state[0]), float(state[1]), t)


class LwtPlant(Plant):
    """Corrected physics: eq. (6) with drag opposing the relative velocity."""

    def __init__(
        self,
        sea: SeaState,
        vehicle: VehicleParams = TABLE_I,
        *,
        integrator: Literal["rk4", "rk45"] = "rk4",
        substeps: int = RK4_SUBSTEPS,
        froude_krylov: bool = False,
        convective_acceleration: bool = False,
    ) -> None:
        if integrator not in ("rk4", "rk45"):
            raise ValueError(f"unknown integrator {integrator!r} (rk4 or rk45)")
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        self.field = WaveField(sea)
        self.vehicle = vehicle
        self.params = PlantParams(vehicle, self.field, froude_krylov, convective_acceleration)
        self.integrator = integrator
        self.substeps = substeps

    def step(self, t: float, state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
        u = np.asarray(command, dtype=float)
        params = self.params

        def rhs(tt: float, xx: FloatArray) -> FloatArray:
            return dynamics(tt, xx, u, params)

        if self.integrator == "rk4":
            return rk4(rhs, t, np.asarray(state, dtype=float), dt, self.substeps)
        return rk45(rhs, t, np.asarray(state, dtype=float), dt)


class CompiledLwtPlant(LwtPlant):
    """:class:`LwtPlant` (RK4, no convective term) stepped by the MPC's compiled kernels.

    The same model and integrator as :func:`vehicle.dynamics` under :func:`integrators.rk4`,
    evaluated by :func:`kernels.rollout` (numba): ~15x faster on a buoy sea, equal to
    the numpy plant to rounding (a test bounds a whole run). For campaigns of many runs;
    the nodes keep the numpy plant.
    """

    def __init__(self, sea: SeaState, vehicle: VehicleParams = TABLE_I, *,
                 substeps: int = RK4_SUBSTEPS, froude_krylov: bool = False) -> None:
        super().__init__(sea, vehicle, substeps=substeps, froude_krylov=froude_krylov)
        self._W = pack_field(self.field)
        self._V = pack_vehicle(vehicle, froude_krylov)
        self._chain: tuple[FloatArray, FloatArray] | None = None
        self._chain_dt = math.nan
        self._no_offset = np.zeros((1, 4))

    def step(self, t: float, state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
        if self._chain is None or dt != self._chain_dt:
            self._chain, self._chain_dt = new_chain(self._W, dt / self.substeps), dt
        efforts = thrusters_to_axis_efforts(command, self.vehicle).reshape(1, 2)
        states, _ = rollout(float(t), np.asarray(state, dtype=float), efforts, float(dt),
                            self.substeps, self._W, self._V, False, self._no_offset,
                            *self._chain)
        return states[1].copy()


def paper_drag_coefficient(vx: float, vz: float) -> float:
    """The original code's single C_d from the flow angle: 1.05 - 0.25*|sin(2*beta)|.

    These are the constants of the commit that produced the saved runs
    (2015-09-02); the repository's later clean-up changed them to 1.06 - 0.22,
    which reproduces no saved run (data README).
    """
    return 1.05 - 0.25 * abs(math.sin(2.0 * math.atan2(vz, vx)))


@njit(cache=True)
def _paper_axis_rhs(_t: float, v: float, args: tuple[float, float, float]) -> float:
    """dv/dt of :class:`PaperAxisModel`; ``args`` = (c_force, c_drag, vp)."""
    c_force, c_drag, vp = args
    rel = v - vp
    return 0.5 * (c_force - c_drag * abs(rel) * rel)


# Not cached: numba cannot cache a function that passes another as a value (it compiles
# in about 2 s, once per process; a call from Python is then a few microseconds, where
# passing the right-hand side from Python cost more than the integration).
@njit
def _paper_axis_step(c_force: float, c_drag: float, vp: float, p0: float, v0: float,
                     dt: float) -> tuple[float, float, bool]:
    """ode45 over ``dt`` from ``v0``, then the original's odeDisplacement
    ``p0 + sum v(t_{i+1}) (t_{i+1} - t_i)`` over its output points: (p, v, ok)."""
    ts, vs, ok = ode45_compiled(_paper_axis_rhs, (c_force, c_drag, vp), 0.0, v0, dt,
                                1e-3, 1e-6, 4)
    p = p0
    for i in range(len(ts) - 1):
        p += vs[i + 1] * (ts[i + 1] - ts[i])
    return p, vs[-1], ok


class PaperAxisModel:
    """The original code's per-axis step (``x2dot``/``z2dot`` + ode45 + odeDisplacement).

    For axis j with held particle velocity ``vp`` and acceleration ``ap``::

        dv/dt = 1/2 * [ -(m_add*ap + 1/2*rho*A*C_d*|v - vp|*(v - vp)) / (m_dry + m_add)
                        + (T_max/m_dry) * b.u ]

    integrated with ode45 over ``dt``; position advanced by sum v(t_{i+1})*dt_i
    over ode45's output points.
    """

    def __init__(self, vehicle: VehicleParams = PAPER_CODE_VEHICLE) -> None:
        self.vehicle = vehicle
        self.mass_total = (vehicle.mass_dry_kg + vehicle.added_mass_x_kg,
                           vehicle.mass_dry_kg + vehicle.added_mass_z_kg)
        self.added = (vehicle.added_mass_x_kg, vehicle.added_mass_z_kg)
        self.area = (vehicle.area_x_m2, vehicle.area_z_m2)
        self.thrust_gain = vehicle.thrust_max_n / vehicle.mass_dry_kg
        directions = thruster_directions(vehicle)
        self._b = (directions[0], directions[2])
        #: b.u per unit surge / heave effort under the paper's pattern (2(cos f + cos a), 2 cos v).
        self.b_axis = (float(np.abs(directions[0]).sum()), float(np.abs(directions[2]).sum()))
        _paper_axis_step(0.0, 0.0, 0.0, 0.0, 0.0, 0.2)  # compile now, not in a (timed) step

    def axis_input(self, command: FloatArray) -> tuple[float, float]:
        """b.u per axis (dimensionless) from six commands (clipped to [-1, 1])."""
        u = np.clip(np.asarray(command, dtype=float), -1.0, 1.0)
        return float(self._b[0] @ u), float(self._b[1] @ u)

    def step_axis(self, axis: int, p0: float, v0: float, bu: float, vp: float, ap: float,
                  cd: float, dt: float) -> tuple[float, float, float]:
        """One axis over ``dt``: returns (position, velocity, acceleration) at the end."""
        c_force = -self.added[axis] * ap / self.mass_total[axis] + self.thrust_gain * bu
        c_drag = 0.5 * self.vehicle.rho_kg_m3 * self.area[axis] * cd / self.mass_total[axis]

        p, v1, ok = _paper_axis_step(c_force, c_drag, vp, p0, v0, dt)
        if not ok:
            raise RuntimeError(f"ode45: tolerance not met within a {dt} s step")
        return p, v1, _paper_axis_rhs(dt, v1, (c_force, c_drag, vp))

    def step(self, p: tuple[float, float], v: tuple[float, float], command: FloatArray,
             kin: tuple[float, float, float, float], dt: float) -> FloatArray:
        """Both axes: returns the state [x, z, vx, vz] after ``dt``."""
        vx_p, vz_p, ax_p, az_p = kin
        cd = paper_drag_coefficient(vx_p, vz_p)
        bx, bz = self.axis_input(command)
        x1, vx1, _ = self.step_axis(0, p[0], v[0], bx, vx_p, ax_p, cd, dt)
        z1, vz1, _ = self.step_axis(1, p[1], v[1], bz, vz_p, az_p, cd, dt)
        return np.array([x1, z1, vx1, vz1])


class PaperPlant(Plant):
    """The paper's original plant, for reproducing its saved runs.

    ``kinematics="robot"`` (PD and drift runs): particle kinematics sampled at
    the vehicle's position at the start of each step with the deep-water
    components left out, except on the very first step, which uses the stored
    sea kinematics at the start point (all components), as the original did.
    ``kinematics="fixed"`` (MPC run): the stored kinematics at the fixed point
    ``fixed_point`` with all components, every step. ``drift_velocity_bias``
    is added to vx after every step (the original drift code subtracted 1 mm/s).
    """

    def __init__(
        self,
        sea: SeaState,
        vehicle: VehicleParams = PAPER_CODE_VEHICLE,
        *,
        kinematics: Literal["robot", "fixed"] = "robot",
        fixed_point: tuple[float, float] = TARGET_XZ,
        drift_velocity_bias: float = 0.0,
        drop_deep_at_start: bool = False,
    ) -> None:
        if kinematics not in ("robot", "fixed"):
            raise ValueError("kinematics must be 'robot' or 'fixed'")
        self.field = PaperWaveField(sea, drop_deep=False)
        self.robot_field = PaperWaveField(sea, drop_deep=True)
        self.start_field = self.robot_field if drop_deep_at_start else self.field
        self.model = PaperAxisModel(vehicle)
        self.mode = kinematics
        self.fixed_point = fixed_point
        self.drift_velocity_bias = drift_velocity_bias
        self._first = True

    def reset(self) -> None:
        self._first = True

    def kinematics(self, t: float, state: FloatArray) -> tuple[float, float, float, float]:
        if self.mode == "fixed":
            return self.field.kinematics_at(self.fixed_point[0], self.fixed_point[1], t)
        if self._first:
            return self.start_field.kinematics_at(self.fixed_point[0], self.fixed_point[1], t)
        return self.robot_field.kinematics_at(float(state[0]), float(state[1]), t)

    def step(self, t: float, state: FloatArray, command: FloatArray, dt: float) -> FloatArray:
        kin = self.kinematics(t, state)
        self._first = False
        out = self.model.step((float(state[0]), float(state[1])),
                              (float(state[2]), float(state[3])), command, kin, dt)
        out[2] += self.drift_velocity_bias
        return out
