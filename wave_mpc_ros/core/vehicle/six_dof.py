"""The SeaBotix vLBV300 in six degrees of freedom (Fossen's form), its thrusters and
their layout.

State ``x = [x, y, z, roll, pitch, yaw, u, v, w, p, q, r]`` (shape ``(12,)``):
the pose in the REP-103/105 world frame (x, y horizontal, z up; ZYX Euler
angles) and the body velocities in the REP-103 body frame (x forward, y left,
z up), whose origin is the centre of gravity::

    p_dot     = R(roll, pitch, yaw) v              Theta_dot = T(roll, pitch) w
    (M_RB + M_A) nu_dot = tau_thrust - C_RB(nu) nu + M_A (R^T a_p - w x v_c)
                          - w x (M_A,t v_r) [- v_r x (M_A,t v_r)]
                          - D(nu_r) nu_r + g(eta) [+ m R^T a_p]

with the water's velocity ``v_c = R^T (wave + current)`` in the body frame and
``v_r = v - v_c`` (relative velocity), ``a_p`` the waves' local acceleration
(plus the tidal current's), diagonal added mass ``M_A`` acting on the relative
acceleration, quadratic drag per body axis as in the 2-D model
(``1/2 rho A C_d |v_r| v_r``) and quadratic plus linear rotational damping.
Bracketed terms are options: the Munk moments ``v_r x (M_A v_r)`` (off by
default: the 2-D model has none, and their pitch part would turn a head sea's
surge and heave into pitch) and the Froude-Krylov force (off, as in 2-D).
The vehicle is neutrally buoyant with the centre of buoyancy ``cb_above_cg_m``
above the centre of gravity, so roll and pitch are restored passively: no
thruster combination makes a pitch moment (the paper: six thrusters for five
degrees of freedom), and roll is restored and left uncontrolled.

With roll = pitch = yaw = y = 0, a sea whose components all travel along x and
commands that are mirror-symmetric (u1 = u2, u3 = u4, u5 = u6, as the paper's
pattern is), the model is :func:`vehicle.dynamics` term for term: the 2-D model
is its exact special case (tested to 1e-9).

Every value beyond Table I, with its source or marked as an assumption, is in
:data:`PARAMETER_SOURCES` (rendered in ``doc/physics.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ..constants import G
from ..errors import InputError
from ..sea.current import NO_CURRENT, Current
from ..sea.waves import WaveField
from .frames import (  # the 12-state's layout, defined numba-free
    STATE_DIM_6DOF,
    YAW,
    R,
    U,
    V,
    W,
    X,
    Y,
    Z,
)
from .vehicle import TABLE_I, VehicleParams

FloatArray = NDArray[np.float64]
#: The pose the station is a target for (x, y, z, yaw), and the 3-D MPC's model state.
POSE_4DOF = [X, Y, Z, YAW]
MODEL_4DOF = [X, Y, Z, YAW, U, V, W, R]


def state_at(pose: ArrayLike) -> FloatArray:
    """The 12-state at rest at ``pose`` (x, y, z [m], yaw [rad]), level."""
    s = np.zeros(STATE_DIM_6DOF)
    s[POSE_4DOF] = np.asarray(pose, dtype=float)
    return s


def _default_positions() -> FloatArray:
    # u1, u2 forward pair at the front corners, u3, u4 aft pair at the rear corners,
    # u5, u6 vertical pair amidships on the sides; all in the CG's horizontal plane.
    return np.array([[0.25, -0.15, 0.0], [0.25, 0.15, 0.0], [-0.25, -0.15, 0.0],
                     [-0.25, 0.15, 0.0], [0.0, -0.17, 0.0], [0.0, 0.17, 0.0]])


@dataclass(frozen=True, eq=False)
class ThrusterLayout:
    """Where each thruster sits [m] (body frame, from the CG) and which way it pushes
    (unit vectors), shapes (6, 3), rows u1..u6."""

    positions_m: FloatArray = field(default_factory=_default_positions)
    directions: FloatArray | None = None  # None: from the Table I angles

    def resolved(self, vehicle: VehicleParams) -> tuple[FloatArray, FloatArray]:
        """(positions (6, 3), directions (6, 3)), validated."""
        pos = np.asarray(self.positions_m, dtype=float)
        if self.directions is None:
            f, a, v = (vehicle.thruster_angle_forward_rad, vehicle.thruster_angle_aft_rad,
                       vehicle.thruster_angle_vertical_rad)
            cf, sf, ca, sa, cv, sv = (math.cos(f), math.sin(f), math.cos(a), math.sin(a),
                                      math.cos(v), math.sin(v))
            dirs = np.array([[cf, sf, 0.0], [cf, -sf, 0.0], [-ca, sa, 0.0], [-ca, -sa, 0.0],
                             [0.0, sv, -cv], [0.0, -sv, -cv]])
        else:
            dirs = np.asarray(self.directions, dtype=float)
        for name, arr in (("positions_m", pos), ("directions", dirs)):
            if arr.shape != (6, 3):
                raise InputError(f"expected 6 rows of (x, y, z), got shape {arr.shape}",
                                 field=f"thrusters.{name}")
            if not np.all(np.isfinite(arr)):
                raise InputError("values must be finite numbers", field=f"thrusters.{name}")
        if np.any(np.abs(pos) > 2.0):
            i = int(np.argmax(np.any(np.abs(pos) > 2.0, axis=1)))
            raise InputError(f"thruster u{i + 1} is more than 2 m from the centre of gravity",
                             field="thrusters.positions_m")
        norms = np.linalg.norm(dirs, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-6):
            i = int(np.argmax(np.abs(norms - 1.0)))
            raise InputError(f"direction of u{i + 1} must be a unit vector (norm {norms[i]:.4g})",
                             field="thrusters.directions")
        return pos, dirs


@dataclass(frozen=True)
class ThrusterModel:
    """What a real thruster does between the command and the thrust.

    ``time_constant_s``: first-order response of the thrust to its set point
    (0: instant). ``reverse_ratio``: reverse thrust / forward thrust at the same
    command magnitude. ``deadband``: commands with ``|u|`` below it give no
    thrust; above it the thrust rises linearly to full at ``|u| = 1``.
    """

    time_constant_s: float = 0.0
    reverse_ratio: float = 1.0
    deadband: float = 0.0

    def __post_init__(self) -> None:
        checks = (("time_constant_s", 0.0, 2.0), ("reverse_ratio", 0.1, 1.0),
                  ("deadband", 0.0, 0.5))
        for name, lo, hi in checks:
            value = getattr(self, name)
            if not (math.isfinite(value) and lo <= value <= hi):
                raise InputError(f"must be in [{lo:g}, {hi:g}], got {value}",
                                 field=f"thrusters.{name}")

    @property
    def ideal(self) -> bool:
        return self == IDEAL_THRUSTERS

    def set_point(self, u: ArrayLike) -> FloatArray:
        """Steady thrust fraction (of forward T_max) for commands ``u``, shape (..., 6)."""
        u = np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
        mag = np.maximum(np.abs(u) - self.deadband, 0.0) / (1.0 - self.deadband)
        return np.where(u >= 0, mag, -self.reverse_ratio * mag)

    def command_for(self, thrust: ArrayLike) -> FloatArray:
        """The commands (..., 6) whose steady thrust is ``thrust`` (fractions of forward
        T_max, clipped to what the thruster gives: [-reverse_ratio, 1]): the inverse
        of :meth:`set_point`, which a controller that knows its thrusters applies to
        what it wants (the deadband jumped, reverse scaled up)."""
        f = np.clip(np.asarray(thrust, dtype=float), -self.reverse_ratio, 1.0)
        mag = np.where(f >= 0, f, -f / self.reverse_ratio)
        u = np.where(mag > 0, self.deadband + (1.0 - self.deadband) * mag, 0.0)
        return np.where(f >= 0, u, -u)


#: The paper's thrusters: thrust = command x T_max, instantly, both ways.
IDEAL_THRUSTERS = ThrusterModel()
#: Thrusters of the vLBV300's class (see PARAMETER_SOURCES): 0.15 s response,
#: reverse 78 % of forward (Blue Robotics T200 at 16 V: 4.1 / 5.25 kgf), 6 %
#: deadband (the T200's ESC: +-25 of +-400 us around neutral).
REALISTIC_THRUSTERS = ThrusterModel(time_constant_s=0.15, reverse_ratio=0.78, deadband=0.0625)


#: Bounds no vehicle of this class reaches (generous: ten times the vLBV300's or more).
VALUE_BOUNDS = {"area_y_m2": 10.0, "drag_coeff_y": 10.0, "added_mass_y_kg": 1e4,
                "inertia_yy_kg_m2": 1e3, "added_inertia_kg_m2": 1e3,
                "rot_drag_quadratic": 1e4, "rot_drag_linear": 1e4}
#: Each rotational inertia with its added inertia, at least [kg m^2].
MIN_INERTIA_KG_M2 = 1e-3
#: The centre of buoyancy above the CG, at most [m] (the hull is about 0.25 m tall).
MAX_CB_ABOVE_CG_M = 0.5
#: The thrust matrix's rows x, y, z, yaw: largest over smallest singular value.
MAX_ALLOCATION_CONDITION = 1e3


@dataclass(frozen=True, eq=False)
class SixDofParams:
    """The vehicle in 6 DOF: Table I (``base``) and the values it lacks. SI units."""

    base: VehicleParams = TABLE_I
    area_y_m2: float = 0.273
    drag_coeff_y: float = 1.06
    added_mass_y_kg: float = 36.7
    inertia_yy_kg_m2: float = 1.60
    added_inertia_kg_m2: tuple[float, float, float] = (0.84, 1.50, 1.50)
    rot_drag_quadratic: tuple[float, float, float] = (0.30, 1.63, 1.63)  # N m s^2
    rot_drag_linear: tuple[float, float, float] = (0.20, 0.20, 0.20)  # N m s
    cb_above_cg_m: float = 0.03
    thrusters: ThrusterLayout = field(default_factory=ThrusterLayout)
    munk_moments: bool = False

    def __post_init__(self) -> None:
        scalars = ("area_y_m2", "drag_coeff_y", "added_mass_y_kg", "inertia_yy_kg_m2",
                   "cb_above_cg_m")
        for name in scalars:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"must be a finite number >= 0, got {value}", field=name)
        if not self.cb_above_cg_m > 0:
            raise InputError("must be > 0 (the vehicle must right itself)",
                             field="cb_above_cg_m")
        for name in ("added_inertia_kg_m2", "rot_drag_quadratic", "rot_drag_linear"):
            vals = getattr(self, name)
            if len(vals) != 3 or not all(math.isfinite(v) and v >= 0 for v in vals):
                raise InputError("expected three finite numbers >= 0", field=name)
        self.thrusters.resolved(self.base)
        self._check_physics()

    def _check_physics(self) -> None:
        """A vehicle the model can integrate and the controllers steer: each value
        below a bound no ROV of this class reaches (1e300 passed as finite, then the
        state was not), a positive-definite mass matrix (a zero inertia with a zero
        added inertia made it singular), the centre of buoyancy within the hull, and
        thrusters that push every controlled axis (x, y, z, yaw) with a condition a
        solver can use (all at the centre, or all one way, cannot)."""
        for name, bound in VALUE_BOUNDS.items():
            for v in np.atleast_1d(getattr(self, name)):
                if v > bound:
                    raise InputError(f"{v:g} is beyond any vehicle of this class (at most "
                                     f"{bound:g})", field=name)
        rot = self.inertia + np.asarray(self.added_inertia_kg_m2)
        if np.any(rot < MIN_INERTIA_KG_M2):
            axis = ("roll", "pitch", "yaw")[int(np.argmin(rot))]
            raise InputError(f"the {axis} inertia with its added inertia is {rot.min():g} "
                             f"kg m^2: the mass matrix is singular (at least "
                             f"{MIN_INERTIA_KG_M2:g})", field="added_inertia_kg_m2")
        if self.cb_above_cg_m > MAX_CB_ABOVE_CG_M:
            raise InputError(f"{self.cb_above_cg_m:g} m puts the centre of buoyancy outside "
                             f"the hull (at most {MAX_CB_ABOVE_CG_M:g} m above the CG)",
                             field="cb_above_cg_m")
        sv = np.linalg.svd(self.thrust_matrix()[[0, 1, 2, 5]], compute_uv=False)
        if not sv[-1] > sv[0] / MAX_ALLOCATION_CONDITION:
            cond = sv[0] / sv[-1] if sv[-1] > 1e-12 * sv[0] else math.inf
            raise InputError(f"the thrusters cannot push every controlled axis (x, y, z, "
                             f"yaw): the allocation's condition is {cond:.3g} (at most "
                             f"{MAX_ALLOCATION_CONDITION:g})", field="thrusters")

    def with_(self, **changes: object) -> SixDofParams:
        return replace(self, **changes)

    def with_model_error(self, *, added_mass: float = 0.0, drag: float = 0.0,
                         thrust: float = 0.0, dry_mass: float = 0.0) -> SixDofParams:
        """This vehicle as a model wrong by the given fractions, as
        :meth:`VehicleParams.with_model_error` on Table I, and the same fractions on
        the values the 6-DOF model adds: sway and rotational added mass (``added_mass``),
        sway and rotational drag (``drag``)."""
        a, d = 1.0 + added_mass, 1.0 + drag
        return replace(
            self, base=self.base.with_model_error(added_mass=added_mass, drag=drag,
                                                  thrust=thrust, dry_mass=dry_mass),
            added_mass_y_kg=self.added_mass_y_kg * a,
            added_inertia_kg_m2=tuple(v * a for v in self.added_inertia_kg_m2),
            drag_coeff_y=self.drag_coeff_y * d,
            rot_drag_quadratic=tuple(v * d for v in self.rot_drag_quadratic),
            rot_drag_linear=tuple(v * d for v in self.rot_drag_linear))

    def scaled(self, name: str, factor: float) -> SixDofParams:
        """This vehicle with one assumed value (a :data:`ASSUMED` name) times ``factor``."""
        value = getattr(self, name)
        if isinstance(value, tuple):
            return replace(self, **{name: tuple(v * factor for v in value)})
        return replace(self, **{name: value * factor})

    @property
    def mass_kg(self) -> float:
        return self.base.mass_dry_kg

    @property
    def added_mass(self) -> FloatArray:
        """Diagonal of M_A (6,): kg for translation, kg m^2 for rotation."""
        b = self.base
        return np.array([b.added_mass_x_kg, self.added_mass_y_kg, b.added_mass_z_kg,
                         *self.added_inertia_kg_m2])

    @property
    def inertia(self) -> FloatArray:
        """(I_xx, I_yy, I_zz) [kg m^2] about the CG."""
        return np.array([self.base.inertia_xx_kg_m2, self.inertia_yy_kg_m2,
                         self.base.inertia_zz_kg_m2])

    @property
    def drag_factor(self) -> FloatArray:
        """1/2 rho A C_d per body axis (x, y, z) [kg/m]."""
        b = self.base
        return 0.5 * b.rho_kg_m3 * np.array([b.area_x_m2 * b.drag_coeff_x,
                                             self.area_y_m2 * self.drag_coeff_y,
                                             b.area_z_m2 * b.drag_coeff_z])

    def thrust_matrix(self) -> FloatArray:
        """Generalised force (Fx, Fy, Fz, Mx, My, Mz) per unit command [N, N m], (6, 6):
        column i is thruster u_i at full forward thrust."""
        pos, dirs = self.thrusters.resolved(self.base)
        force = self.base.thrust_max_n * dirs
        return np.vstack([force.T, np.cross(pos, force).T])


#: The 6-DOF vLBV300 (see PARAMETER_SOURCES).
VLBV300 = SixDofParams()

#: Values the docs mark as assumptions: the sensitivity run scales each by +-30 %.
ASSUMED = ("area_y_m2", "drag_coeff_y", "added_mass_y_kg", "inertia_yy_kg_m2",
           "added_inertia_kg_m2", "rot_drag_quadratic", "rot_drag_linear", "cb_above_cg_m")

#: (quantity, value, source) for every 6-DOF value beyond Table I.
PARAMETER_SOURCES: tuple[tuple[str, str, str], ...] = (
    ("hull (L x W x H)", "0.7 x 0.4 x 0.4 m",
     "the paper's original code (data README); Table I's A_x = 0.156 and A_z = 0.273 m^2 "
     "are these faces"),
    ("sway area A_y", "0.273 m^2", "assumption: W = H, so the side face (L x H) equals the "
     "bottom face of Table I"),
    ("sway drag coefficient", "1.06", "assumption: as heave (the same face shape)"),
    ("sway added mass", "36.7 kg", "assumption: as heave (Table I, Ansys AQWA); a box with "
     "W = H has the same added mass across both"),
    ("I_yy", "1.60 kg m^2", "assumption: as I_zz (Table I); with W = H pitch and yaw see the "
     "same mass distribution (a uniform box gives 1.20 for both)"),
    ("added inertia roll, pitch, yaw", "0.84, 1.50, 1.50 kg m^2",
     "strip theory on the box: pitch and yaw = heave / sway added mass x L^2 / 12; roll = "
     "the square section's rotational added inertia, 0.234 rho pi (W/2)^4 per metre x L "
     "(Blevins, Formulas for Natural Frequency and Mode Shape; cited from memory)"),
    ("rotational quadratic drag roll, pitch, yaw", "0.30, 1.63, 1.63 N m s^2",
     "strip theory: integral of 1/2 rho C_d (face height) abs(x)^3 dx over the hull with "
     "Table I's heave C_d 1.06"),
    ("rotational linear damping", "0.20 N m s per axis", "assumption, of the order of "
     "published BlueROV2 identifications scaled to this vehicle's size (von Benzon et al., "
     "J. Mar. Sci. Eng. 10 (2022) 1898: K_p = M_q = N_r = 0.07 at 11.5 kg)"),
    ("centre of buoyancy above the CG", "0.03 m", "assumption: foam on top as on this class "
     "(the BlueROV2 identification gives 0.02 m)"),
    ("thruster positions", "horizontal at (+-0.25, -+0.15, 0) m, vertical at (0, -+0.17, 0) m",
     "assumption from the hull's dimensions: corners and sides, thrust lines through the CG's "
     "height (Table I and Fig. 2 give only the angles)"),
    ("thruster directions", "35 deg / 45 deg / 20 deg", "Table I (forward, aft, vertical)"),
    ("thruster response", "0.15 s first order", "assumption, of the order of measured "
     "responses of small ROV thrusters; no datasheet gives it (realistic_thrusters only)"),
    ("reverse thrust", "78 % of forward", "Blue Robotics T200 datasheet, 16 V: 5.25 kgf "
     "forward, 4.1 kgf reverse (realistic_thrusters only)"),
    ("deadband", "6.25 % of full command", "Blue Robotics Basic ESC: +-25 us of the +-400 us "
     "range (realistic_thrusters only)"),
)


def input_weights(params: SixDofParams) -> FloatArray:
    """Per-thruster weights w (6,) of the input cost ``sum w_i u_i^2``, under which
    the paper's pattern is the cheapest way to make a surge or heave force and
    costs ``ux^2 + uz^2``: each pair's weight is proportional to its thrust's
    projection on the axis (forward ``cos f``, aft ``cos a``), so the 3-D MPC
    in a head sea solves exactly the 2-D MPC's problem."""
    B = params.thrust_matrix()
    fx = np.abs(B[0, :4])
    return np.concatenate([fx / (2.0 * fx[[0, 2]].sum()), [0.5, 0.5]])


def pack_vehicle6(params: SixDofParams, froude_krylov: bool = False) -> FloatArray:
    """The numbers :func:`rhs6` reads (see its layout)."""
    B = params.thrust_matrix()
    m = params.mass_kg
    return np.concatenate([
        [m], params.added_mass, params.inertia, params.drag_factor,
        params.rot_drag_quadratic, params.rot_drag_linear,
        [m * G * params.cb_above_cg_m, m if froude_krylov else 0.0,
         1.0 if params.munk_moments else 0.0],
        B.ravel()]).astype(float)


# Rows of the packed 3-D wave field.
_KX, _KY, _K, _OMEGA, _PHASE, _CU, _CV, _CW, _CAU, _CAV, _CAW, _E2D, _DEN = range(13)


def pack_field3d(field_: WaveField) -> FloatArray:
    """The field as the (13, n) array the 3-D kernels read."""
    f = field_
    return np.ascontiguousarray(np.vstack([
        f.kx, f.ky, f.k, f.omega, f.phase, f.cu, f.cv, f.cw, f.cau, f.cav, f.caw, f.e2d,
        f.den]))


@njit(cache=True)
def water3d(x, y, z, t, W, cur, out):
    """out[0:6] = the water's (vx, vy, vz, ax, ay, az) at (x, y, z, t): waves (W)
    plus the current ``cur`` (:meth:`Current.packed`)."""
    vx = vy = vz = ax = ay = az = 0.0
    for i in range(W.shape[1]):
        th = W[_KX, i] * x + W[_KY, i] * y - W[_OMEGA, i] * t + W[_PHASE, i]
        c = math.cos(th)
        s = math.sin(th)
        e1 = math.exp(W[_K, i] * z)
        e2 = W[_E2D, i] / e1
        ch = (e1 + e2) / W[_DEN, i]
        sh = (e1 - e2) / W[_DEN, i]
        vx += W[_CU, i] * ch * c
        vy += W[_CV, i] * ch * c
        vz += W[_CW, i] * sh * s
        ax += W[_CAU, i] * ch * s
        ay += W[_CAV, i] * ch * s
        az -= W[_CAW, i] * sh * c
    speed = cur[0] + cur[3] * math.sin(cur[4] * t)
    acc = cur[3] * cur[4] * math.cos(cur[4] * t)
    out[0] = vx + speed * cur[1]
    out[1] = vy + speed * cur[2]
    out[2] = vz
    out[3] = ax + acc * cur[1]
    out[4] = ay + acc * cur[2]
    out[5] = az


@njit(cache=True)
def rhs6(t, s, thrust, W, Vp, cur, out, work):
    """out (12) = ds/dt for the 12-state ``s`` with thrust fractions ``thrust`` (6,
    of T_max per thruster), wave field W, vehicle Vp (:func:`pack_vehicle6`);
    ``work``: 12 floats of scratch (the integrator's, so a step allocates nothing)."""
    water = work[:6]
    water3d(s[0], s[1], s[2], t, W, cur, water)
    m = Vp[0]
    a = Vp[1:7]
    inert = Vp[7:10]
    dq = Vp[10:13]
    rq = Vp[13:16]
    rl = Vp[16:19]
    mgh, fk, munk = Vp[19], Vp[20], Vp[21]
    cphi, sphi = math.cos(s[3]), math.sin(s[3])
    cth, sth = math.cos(s[4]), math.sin(s[4])
    cpsi, spsi = math.cos(s[5]), math.sin(s[5])
    # R (body -> world), ZYX
    R00 = cpsi * cth
    R01 = cpsi * sth * sphi - spsi * cphi
    R02 = cpsi * sth * cphi + spsi * sphi
    R10 = spsi * cth
    R11 = spsi * sth * sphi + cpsi * cphi
    R12 = spsi * sth * cphi - cpsi * sphi
    R20 = -sth
    R21 = cth * sphi
    R22 = cth * cphi
    u, v, w, p, q, r = s[6], s[7], s[8], s[9], s[10], s[11]
    out[0] = R00 * u + R01 * v + R02 * w
    out[1] = R10 * u + R11 * v + R12 * w
    out[2] = R20 * u + R21 * v + R22 * w
    out[3] = p + (q * sphi + r * cphi) * sth / cth
    out[4] = q * cphi - r * sphi
    out[5] = (q * sphi + r * cphi) / cth
    # the water in the body frame: velocity and (local) acceleration, R^T (.)
    cu = R00 * water[0] + R10 * water[1] + R20 * water[2]
    cv = R01 * water[0] + R11 * water[1] + R21 * water[2]
    cw = R02 * water[0] + R12 * water[1] + R22 * water[2]
    au = R00 * water[3] + R10 * water[4] + R20 * water[5]
    av = R01 * water[3] + R11 * water[4] + R21 * water[5]
    aw = R02 * water[3] + R12 * water[4] + R22 * water[5]
    ur, vr, wr = u - cu, v - cv, w - cw
    # generalised thrust B @ thrust
    tau = work[6:12]
    tau[:] = 0.0
    for i in range(6):
        for j in range(6):
            tau[i] += Vp[22 + 6 * i + j] * thrust[j]
    # d/dt of the water's body velocity: R^T a_p - omega x v_c
    dcu = au - (q * cw - r * cv)
    dcv = av - (r * cu - p * cw)
    dcw = aw - (p * cv - q * cu)
    # added-mass momentum A v_r, and omega x it
    Au, Av, Aw = a[0] * ur, a[1] * vr, a[2] * wr
    fx = tau[0] + m * (r * v - q * w) + a[0] * dcu - (q * Aw - r * Av) \
        - dq[0] * abs(ur) * ur + fk * au
    fy = tau[1] + m * (p * w - r * u) + a[1] * dcv - (r * Au - p * Aw) \
        - dq[1] * abs(vr) * vr + fk * av
    fz = tau[2] + m * (q * u - p * v) + a[2] * dcw - (p * Av - q * Au) \
        - dq[2] * abs(wr) * wr + fk * aw
    out[6] = fx / (m + a[0])
    out[7] = fy / (m + a[1])
    out[8] = fz / (m + a[2])
    # rotation: I w_dot = M - w x (I w) - w x (A_r w) [- v_r x (A_t v_r)] + restoring
    Ip, Iq, Ir = (inert[0] + a[3]) * p, (inert[1] + a[4]) * q, (inert[2] + a[5]) * r
    mx = tau[3] - (q * Ir - r * Iq) - (rq[0] * abs(p) + rl[0]) * p - mgh * cth * sphi
    my = tau[4] - (r * Ip - p * Ir) - (rq[1] * abs(q) + rl[1]) * q - mgh * sth
    mz = tau[5] - (p * Iq - q * Ip) - (rq[2] * abs(r) + rl[2]) * r
    if munk != 0.0:
        mx -= vr * Aw - wr * Av
        my -= wr * Au - ur * Aw
        mz -= ur * Av - vr * Au
    out[9] = mx / (inert[0] + a[3])
    out[10] = my / (inert[1] + a[4])
    out[11] = mz / (inert[2] + a[5])


@njit(cache=True)
def _rhs18(t, y, out, setpoint, tau_s, W, Vp, cur, work):
    rhs6(t, y[:12], y[12:], W, Vp, cur, out[:12], work)
    for i in range(6):
        out[12 + i] = 0.0 if tau_s <= 0.0 else (setpoint[i] - y[12 + i]) / tau_s


@njit(cache=True)
def step6(t0, s0, thrust0, setpoint, tau_s, dt, substeps, W, Vp, cur):
    """RK4 over one control step of the 12-state and the six thrust states (first
    order towards ``setpoint`` with time constant ``tau_s``; 0: thrust = set point).
    Returns (state (12,), thrust (6,)) at t0 + dt."""
    y = np.empty(18)
    y[:12] = s0
    y[12:] = setpoint if tau_s <= 0.0 else thrust0
    h = dt / substeps
    k1, k2, k3, k4, tmp = (np.empty(18), np.empty(18), np.empty(18), np.empty(18),
                           np.empty(18))
    work = np.empty(12)
    for m in range(substeps):
        t = t0 + m * h
        _rhs18(t, y, k1, setpoint, tau_s, W, Vp, cur, work)
        for i in range(18):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        _rhs18(t + 0.5 * h, tmp, k2, setpoint, tau_s, W, Vp, cur, work)
        for i in range(18):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        _rhs18(t + 0.5 * h, tmp, k3, setpoint, tau_s, W, Vp, cur, work)
        for i in range(18):
            tmp[i] = y[i] + h * k3[i]
        _rhs18(t + h, tmp, k4, setpoint, tau_s, W, Vp, cur, work)
        for i in range(18):
            y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return y[:12].copy(), y[12:].copy()


@dataclass(frozen=True, eq=False)
class SixDofPlantParams:
    """Everything :func:`dynamics6` needs: the vehicle, the true sea, the current."""

    vehicle: SixDofParams
    field: WaveField
    current: Current = NO_CURRENT
    froude_krylov: bool = False


def dynamics6(t: float, x: ArrayLike, u: ArrayLike, params: SixDofPlantParams) -> FloatArray:
    """xdot = f(t, x, u, params): 12-state (12,), six commands (6,) in [-1, 1] acting
    as ideal thrusters -> (12,)."""
    out = np.empty(12)
    rhs6(float(t), np.asarray(x, dtype=float), np.clip(np.asarray(u, dtype=float), -1, 1),
         pack_field3d(params.field), pack_vehicle6(params.vehicle, params.froude_krylov),
         params.current.packed(), out, np.empty(12))
    return out


