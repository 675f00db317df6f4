"""SeaBotix vLBV300 in surge (x) and heave (z): parameters, thrusters, dynamics.

State ``x = [x, z, vx, vz]`` (shape ``(..., 4)``) in the REP-103 world frame
(x forward, z up) [m, m/s]; the vehicle keeps its heading along +x (the paper's
2-D model: no roll, pitch or yaw), so body and world axes coincide.

Thrusters (Table I, Fig. 2, eq. (9)): six commands ``u`` in [-1, 1] (fraction of
``thrust_max_n``), ordered u1, u2 forward pair, u3, u4 aft pair, u5, u6
vertical pair. Thruster ``i`` pushes along the unit vector column ``i`` of
:func:`thruster_directions`::

    forward  (35 deg):  ( cos f, +-sin f, 0)
    aft      (45 deg):  (-cos a, +-sin a, 0)
    vertical (20 deg):  ( 0,     +-sin v, -cos v)

so the paper's input pattern ``[ux, ux, -ux, -ux, -uz, -uz]`` gives surge
``2*T*(cos f + cos a)*ux``, heave ``2*T*cos v*uz`` and no sway: exactly the
``B*u`` of the original code. This pattern is also the allocation with the
largest force along each axis, so axis efforts ``(ux, uz)`` in [-1, 1]^2 span
the whole achievable box.

Dynamics, eq. (5)-(6) per axis with the relative velocity ``v_r = v - v_p``::

    (m_dry + m_add) * dv/dt = F_thrust + m_add * a_p - 1/2 * rho * A * C_d * |v_r| * v_r

The paper prints ``+ 1/2 rho A C_d |v_r| v_r``: that sign is a typo (it would
accelerate the vehicle away from the water's velocity); drag opposes the
relative velocity, as in the original code. Added mass acts on the relative
acceleration. With ``froude_krylov=True`` the undisturbed-pressure force
``m_displaced * a_p`` (neutrally buoyant: m_displaced = m_dry) is added too,
giving the full Morison inertia term; the paper leaves it out, so it is off by
default. ``a_p`` is linear theory's local acceleration ``du/dt`` (the paper's
choice); ``convective_acceleration=True`` uses the material ``Du/Dt`` instead,
a second-order term without which even a body that follows the water exactly
(Froude-Krylov on) slowly sinks, because the quadratic drag rectifies the
missing ``grad(|u|^2/2)``. Off by default, as in eq. (6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import RHO_SEA
from ..sea.waves import Kinematics, WaveField

FloatArray = NDArray[np.float64]
N_THRUSTERS = 6
STATE_DIM = 4


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle constants (Table I unless stated). SI units."""

    rho_kg_m3: float = RHO_SEA
    area_x_m2: float = 0.156
    area_z_m2: float = 0.273
    inertia_xx_kg_m2: float = 0.62  # unused by the translational 2-D model
    inertia_zz_kg_m2: float = 1.60  # unused by the translational 2-D model
    mass_dry_kg: float = 22.2
    added_mass_x_kg: float = 8.1
    added_mass_z_kg: float = 36.7
    drag_coeff_x: float = 0.84
    drag_coeff_z: float = 1.06
    thrust_max_n: float = 29.7
    thruster_angle_forward_rad: float = math.radians(35.0)
    thruster_angle_aft_rad: float = math.radians(45.0)
    thruster_angle_vertical_rad: float = math.radians(20.0)

    def __post_init__(self) -> None:
        for name in ("rho_kg_m3", "area_x_m2", "area_z_m2", "mass_dry_kg", "thrust_max_n"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value}")
        for name in ("added_mass_x_kg", "added_mass_z_kg", "drag_coeff_x", "drag_coeff_z"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value}")

    def with_model_error(self, *, added_mass: float = 0.0, drag: float = 0.0,
                         thrust: float = 0.0, dry_mass: float = 0.0) -> VehicleParams:
        """This vehicle as a model that is wrong by the given fractions (e.g.
        ``added_mass=-0.2, drag=0.3``: added mass 20 % low, drag coefficients 30 %
        high): what a controller or estimator predicts with, not the plant."""
        for name, f in (("added_mass", added_mass), ("drag", drag), ("thrust", thrust),
                        ("dry_mass", dry_mass)):
            if not (math.isfinite(f) and f > -1.0):
                raise ValueError(f"model error {name} must be a fraction > -1, got {f}")
        return replace(self, added_mass_x_kg=self.added_mass_x_kg * (1 + added_mass),
                       added_mass_z_kg=self.added_mass_z_kg * (1 + added_mass),
                       drag_coeff_x=self.drag_coeff_x * (1 + drag),
                       drag_coeff_z=self.drag_coeff_z * (1 + drag),
                       thrust_max_n=self.thrust_max_n * (1 + thrust),
                       mass_dry_kg=self.mass_dry_kg * (1 + dry_mass))

    @property
    def mass_total_kg(self) -> FloatArray:
        """(m_dry + m_add) per axis, shape (2,) for (x, z)."""
        return np.array([self.mass_dry_kg + self.added_mass_x_kg,
                         self.mass_dry_kg + self.added_mass_z_kg])

    @property
    def added_mass_kg(self) -> FloatArray:
        return np.array([self.added_mass_x_kg, self.added_mass_z_kg])

    @property
    def drag_factor(self) -> FloatArray:
        """1/2*rho*A*C_d per axis [kg/m], shape (2,)."""
        return 0.5 * self.rho_kg_m3 * np.array([self.area_x_m2 * self.drag_coeff_x,
                                                self.area_z_m2 * self.drag_coeff_z])

    @property
    def max_axis_force_n(self) -> FloatArray:
        """Largest surge and heave force [N] (all thrusters at full effort), shape (2,)."""
        f, a, v = (self.thruster_angle_forward_rad, self.thruster_angle_aft_rad,
                   self.thruster_angle_vertical_rad)
        return self.thrust_max_n * np.array([2 * (math.cos(f) + math.cos(a)), 2 * math.cos(v)])


#: Table I of the paper.
TABLE_I = VehicleParams()

#: The values stored in the paper's saved runs (data README): m_dry 22 kg, hull
#: 0.7 x 0.4 x 0.4 m so A_x = 0.16 and A_z = 0.28 m^2, T_max = 30 N.
PAPER_CODE_VEHICLE = VehicleParams(mass_dry_kg=22.0, area_x_m2=0.16, area_z_m2=0.28,
                                   thrust_max_n=30.0)


def thruster_directions(params: VehicleParams) -> FloatArray:
    """Unit thrust directions, shape (3, 6): rows (x, y, z), columns u1..u6."""
    f, a, v = (params.thruster_angle_forward_rad, params.thruster_angle_aft_rad,
               params.thruster_angle_vertical_rad)
    cf, sf, ca, sa, cv, sv = (math.cos(f), math.sin(f), math.cos(a), math.sin(a),
                              math.cos(v), math.sin(v))
    return np.array([
        [cf, cf, -ca, -ca, 0.0, 0.0],
        [sf, -sf, sa, -sa, sv, -sv],
        [0.0, 0.0, 0.0, 0.0, -cv, -cv],
    ])


def thruster_forces(u: ArrayLike, params: VehicleParams) -> FloatArray:
    """Body force [N] (x, y, z), shape (..., 3), from commands ``u`` of shape (..., 6).

    Commands are clipped to [-1, 1] (thrusters saturate).
    """
    u = np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
    if u.shape[-1] != N_THRUSTERS:
        raise ValueError(f"expected {N_THRUSTERS} thruster commands, got shape {u.shape}")
    return params.thrust_max_n * (u @ thruster_directions(params).T)


def axis_efforts_to_thrusters(u_xz: ArrayLike) -> FloatArray:
    """Surge/heave efforts (..., 2) in [-1, 1] -> six commands (..., 6), the paper's pattern."""
    u_xz = np.clip(np.asarray(u_xz, dtype=float), -1.0, 1.0)
    ux, uz = u_xz[..., 0], u_xz[..., 1]
    return np.stack([ux, ux, -ux, -ux, -uz, -uz], axis=-1)


def thrusters_to_axis_efforts(u: ArrayLike, params: VehicleParams) -> FloatArray:
    """Six commands (..., 6) -> equivalent surge/heave efforts (..., 2) (force / max force)."""
    force = thruster_forces(u, params)
    return force[..., [0, 2]] / params.max_axis_force_n


def allocate(force_xz_n: ArrayLike, params: VehicleParams) -> tuple[FloatArray, FloatArray]:
    """Inverse allocation: wanted (Fx, Fz) [N], shape (..., 2) -> six commands (..., 6).

    Sway and yaw are cancelled by the pattern of :func:`axis_efforts_to_thrusters`.
    Saturation: surge and heave use disjoint thrusters, so each axis saturates on
    its own at its maximum force (the direction of a saturated (Fx, Fz) is not
    kept). Returns ``(u, achieved_force_xz_n)``.
    """
    force = np.asarray(force_xz_n, dtype=float)
    efforts = np.clip(force / params.max_axis_force_n, -1.0, 1.0)
    return axis_efforts_to_thrusters(efforts), efforts * params.max_axis_force_n


def relative_acceleration_terms(
    v: FloatArray, kin_v: FloatArray, kin_a: FloatArray, params: VehicleParams,
    froude_krylov: bool = False,
) -> FloatArray:
    """Wave force per axis [N] (added mass + optional Froude-Krylov - drag), shape (..., 2)."""
    rel = v - kin_v
    inertia = params.added_mass_kg + (params.mass_dry_kg if froude_krylov else 0.0)
    return inertia * kin_a - params.drag_factor * np.abs(rel) * rel


def acceleration(
    v: FloatArray, force_xz: FloatArray, kin: Kinematics, params: VehicleParams,
    froude_krylov: bool = False,
) -> FloatArray:
    """dv/dt [m/s^2], shape (..., 2), for velocity ``v`` (..., 2), thrust (..., 2) [N]."""
    kin_v = np.stack([kin.vx, kin.vz], axis=-1)
    kin_a = np.stack([kin.ax, kin.az], axis=-1)
    wave = relative_acceleration_terms(v, kin_v, kin_a, params, froude_krylov)
    return (force_xz + wave) / params.mass_total_kg


@dataclass(frozen=True, eq=False)
class PlantParams:
    """Everything :func:`dynamics` needs: vehicle, the true wave field, options."""

    vehicle: VehicleParams
    field: WaveField
    froude_krylov: bool = False
    convective_acceleration: bool = False


def dynamics(t: float, x: ArrayLike, u: ArrayLike, params: PlantParams) -> FloatArray:
    """xdot = f(t, x, u, params): state (..., 4), six commands (..., 6) -> (..., 4).

    The wave kinematics are evaluated at the vehicle's own position and time.
    """
    x = np.asarray(x, dtype=float)
    kin = params.field.kinematics(x[..., 0], x[..., 1], t, params.convective_acceleration)
    force = thruster_forces(u, params.vehicle)[..., [0, 2]]
    acc = acceleration(x[..., 2:4], force, kin, params.vehicle, params.froude_krylov)
    return np.concatenate([x[..., 2:4], acc], axis=-1)
