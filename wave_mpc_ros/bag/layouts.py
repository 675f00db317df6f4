"""Array layouts of the stack's std_msgs/Float64MultiArray messages (ROS-free).

The one definition of each layout, used by the nodes (to build messages) and by
the bag tools (to read recorded ones, duck-typed: anything with
``layout.dim[i].label/size``, ``layout.data_offset`` and ``data``).

Spectrum: ``layout.data_offset = 2`` header values ``[depth_m, reference_time_s]``
(reference time in the stack's clock, seconds), then an ``n x 4`` row-major
matrix; ``dim[0]`` is ``component`` (size n, stride 4n) and ``dim[1]`` is
``field`` (size 4, stride 4) labelled ``field:period_s,height_m,phase_rad,direction_rad``.

Thruster command: six values u1..u6 in [-1, 1] (fraction of full thrust, see
``core.vehicle``), one dim labelled ``thruster:u1,u2,u3,u4,u5,u6``: the layout a
real vLBV300 driver takes.

``sim/wave_state``: ``[stamp_s, eta_m, vx, vz, ax, az]``, the plant's truth at
the vehicle (surface elevation above it, particle velocity and acceleration)
at the stamp of the odometry it follows. (Bags before 0.3 hold the five values
without the stamp.)

``sim/applied_command``: ``[stamp_s, u1, ..., u6]``, the thruster command the
plant applied over the step that starts at ``stamp_s`` (what it integrated,
after clamping or a timeout's zero thrust), so a recorded run pairs samples
and commands by stamp, never by order.

``lockstep/step`` (a lockstep plant with sensors, after each step's
measurements): ``[stamp_s, zero_thrust_timeout, n_dvl, n_pressure, n_imu,
n_position]``: the step's time, 1 if the plant applied zero thrust because no
command came, and how many messages it has published on each sensor topic so
far. The estimator answers the step once it has received that many: the
lockstep barrier (DDS acknowledgements come only with heartbeats, 3 s apart in
Fast DDS). It says nothing of the vehicle's state.

``controller/status``: ``[stamp_s, solve_time_s, cost, iterations, converged,
effort_x, effort_z, error_x_m, error_z_m, error_y_m, error_yaw_rad]`` per control
tick (the error is target − pose of the odometry the tick used; the efforts are the
2-D model's surge and heave, NaN in 3-D; y and yaw are 0 in 2-D; before 0.3 the first
seven, bags before the 3-D stack the first nine).

``sim/wave_state`` of a 3-D plant (``model: 3d``): ``[stamp_s, eta_m, vx, vy, vz, ax,
ay, az]`` (label ``wave_state_3d:...``), the water at the vehicle in ``world``.

``odom`` and ``sim/ground_truth`` (nav_msgs/Odometry, frame ``world``, child
``base_link``): the 6-DOF state, the pose with its ZYX angles as a quaternion and the
body velocities as the twist (:func:`fill_odometry_6dof`); the 2-D model's state is
the level vehicle at heading 0 on y = 0, so there the twist is the world velocity.

``sim/markers`` and ``controller/markers`` (visualization_msgs/MarkerArray, frame
``world``): the vehicle (a 0.7 × 0.4 × 0.4 m box) and the sea surface profile
above it (±50 m) from the plant; the station (target) and, for the MPC, its
predicted path from the controller. For Foxglove's 3D panel
(``config/foxglove/station_keeping.json``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..core.control.disturbance import FIELDS as DISTURBANCE_FIELDS
from ..core.errors import InputError
from ..core.sea.limits import check_components, check_depth
from ..core.sea.waves import SeaState
from ..core.sensing.sensors import KINDS as SENSOR_KINDS
from ..core.vehicle.frames import euler_from_quaternion, quaternion_from_euler

SPECTRUM_FIELDS = ("period_s", "height_m", "phase_rad", "direction_rad")
SPECTRUM_HEADER = ("depth_m", "reference_time_s")
SPECTRUM_FIELD_LABEL = "field:" + ",".join(SPECTRUM_FIELDS)
THRUSTER_LABEL = "thruster:u1,u2,u3,u4,u5,u6"
WAVE_STATE_FIELDS = ("stamp_s", "eta_m", "vx_m_s", "vz_m_s", "ax_m_s2", "az_m_s2")
WAVE_STATE_LABEL = "wave_state:" + ",".join(WAVE_STATE_FIELDS)
APPLIED_FIELDS = ("stamp_s", "u1", "u2", "u3", "u4", "u5", "u6")
APPLIED_LABEL = "applied_command:" + ",".join(APPLIED_FIELDS)
WAVE_STATE_3D_FIELDS = ("stamp_s", "eta_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2",
                        "az_m_s2")
WAVE_STATE_3D_LABEL = "wave_state_3d:" + ",".join(WAVE_STATE_3D_FIELDS)
#: then what the controller estimates it does not know (the offset-free MPC's
#: disturbance, NaN from a controller that estimates none): the current (world, towards)
#: and the generalised acceleration bias on the body axes
STATUS_FIELDS = ("stamp_s", "solve_time_s", "cost", "iterations", "converged", "effort_x",
                 "effort_z", "error_x_m", "error_z_m", "error_y_m", "error_yaw_rad",
                 "target_yaw_rad", *DISTURBANCE_FIELDS)
STATUS_LABEL = "status:" + ",".join(STATUS_FIELDS)
#: then one message count per sensor kind, in core.sensors.KINDS' order
STEP_FIELDS = ("stamp_s", "zero_thrust_timeout", *SENSOR_KINDS)
STEP_LABEL = "lockstep_step:" + ",".join(STEP_FIELDS)

Dim = tuple[str, int, int]  # (label, size, stride)


class MessageError(ValueError):
    """A message that does not follow the documented layout."""


def spectrum_layout(sea: SeaState) -> tuple[list[Dim], int, list[float]]:
    """(dims, data_offset, data) of a sea in the spectrum layout."""
    n = sea.n_components
    table = np.column_stack([sea.period_s, sea.height_m, sea.phase_rad, sea.direction_rad])
    dims = [("component", n, 4 * n), (SPECTRUM_FIELD_LABEL, 4, 4)]
    return dims, len(SPECTRUM_HEADER), [float(sea.depth_m), float(sea.reference_time_s),
                                        *table.ravel().tolist()]


def spectrum_from(msg: Any, name: str = "wave/spectrum") -> SeaState:
    """Decode and validate a spectrum message (raises :class:`MessageError`)."""
    dims = list(msg.layout.dim)
    if len(dims) != 2 or dims[0].label != "component" or \
            dims[1].label != SPECTRUM_FIELD_LABEL or dims[1].size != 4:
        raise MessageError(f"spectrum layout must be component x {SPECTRUM_FIELD_LABEL}")
    n, off = int(dims[0].size), int(msg.layout.data_offset)
    data = np.asarray(msg.data, dtype=float)
    if off != len(SPECTRUM_HEADER) or data.size != off + 4 * n or n == 0:
        raise MessageError(f"spectrum data has {data.size} values, expected {off} + 4 x {n}")
    table = data[off:].reshape(n, 4)
    try:
        # The bounds every sea file is held to (a second publisher sent a sea of
        # million-metre waves, which the MPC took).
        check_components(table[:, 0], table[:, 1], calm=True)  # a forecast of no waves
        check_depth(float(data[0]))
        if not np.all(np.isfinite(table[:, 2:])):
            raise MessageError("phases and directions must be finite")
        return SeaState(period_s=table[:, 0], height_m=table[:, 1], phase_rad=table[:, 2],
                        direction_rad=table[:, 3], depth_m=float(data[0]),
                        reference_time_s=float(data[1]), name=name)
    except InputError as exc:
        raise MessageError(str(exc)) from None


def command_from(msg: Any) -> tuple[np.ndarray, bool]:
    """Six thruster commands, clamped to [-1, 1]; returns (command, was_clamped).

    Raises :class:`MessageError` for the wrong length or non-finite values.
    """
    data = np.asarray(msg.data, dtype=float)
    if data.shape != (6,):
        raise MessageError(f"expected 6 thruster commands, got {data.size}")
    if not np.all(np.isfinite(data)):
        raise MessageError("thruster commands must be finite")
    clamped = np.clip(data, -1.0, 1.0)
    return clamped, bool(np.any(clamped != data))


#: The 12-state's pose and body-velocity rows (core.vehicle.six_dof) in an odometry's
#: 6 x 6 pose and twist covariances (x, y, z, roll, pitch, yaw; u, v, w, p, q, r).
ODOM_POSE_ROWS = slice(0, 6)
ODOM_TWIST_ROWS = slice(6, 12)


def fill_odometry_6dof(msg: Any, state: np.ndarray, covariance: np.ndarray | None = None
                       ) -> Any:
    """Fill a nav_msgs/Odometry ``msg`` (its stamp and frames left as they are) from a
    6-DOF state (12,) ``[x, y, z, roll, pitch, yaw, u, v, w, p, q, r]``: the pose in the
    header's frame (REP-103, z up; ZYX angles as a quaternion), the twist in the child
    frame (the body velocities, REP-105's odometry convention). ``covariance`` (12, 12)
    of that state fills the pose's and the twist's blocks (the cross terms have no
    place in the message); without it they stay zero (the exact state)."""
    s = np.asarray(state, dtype=float)
    pos, ori = msg.pose.pose.position, msg.pose.pose.orientation
    pos.x, pos.y, pos.z = (float(v) for v in s[0:3])
    ori.x, ori.y, ori.z, ori.w = (float(v) for v in quaternion_from_euler(*s[3:6]))
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = (float(v) for v in s[6:9])
    ang.x, ang.y, ang.z = (float(v) for v in s[9:12])
    if covariance is not None:
        c = np.asarray(covariance, dtype=float)
        msg.pose.covariance = c[ODOM_POSE_ROWS, ODOM_POSE_ROWS].ravel().tolist()
        msg.twist.covariance = c[ODOM_TWIST_ROWS, ODOM_TWIST_ROWS].ravel().tolist()
    return msg


def odometry_6dof_from(msg: Any) -> np.ndarray:
    """The 6-DOF state (12,) of a nav_msgs/Odometry (see :func:`fill_odometry_6dof`).
    Raises :class:`MessageError` for a non-finite value or an orientation that is no
    rotation (a zero quaternion)."""
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    try:
        angles = euler_from_quaternion([o.x, o.y, o.z, o.w])
    except ValueError as exc:
        raise MessageError(str(exc)) from None
    s = np.array([p.x, p.y, p.z, *angles, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z],
                 dtype=float)
    if not np.all(np.isfinite(s)):
        raise MessageError("odometry must be finite")
    return s


def status_values(stamp_s: float, solve_time_s: float, cost: float, iterations: int,
                  converged: bool, efforts: np.ndarray | None,
                  error_m: np.ndarray | tuple[float, ...] = (math.nan, math.nan),
                  heading_error_rad: float = 0.0, target_yaw_rad: float = 0.0,
                  disturbance: dict[str, float] | None = None) -> list[float]:
    """The status layout's values; ``efforts`` (2,) or None (3-D), ``error_m`` (x, z) in
    2-D or (x, y, z) in 3-D [m]; ``target_yaw_rad`` the station heading the tick kept
    (it turns under ``heading_mode: into_waves``); ``disturbance`` the estimate by
    :data:`DISTURBANCE_FIELDS` (missing: NaN)."""
    known = disturbance or {}
    estimate = [float(known.get(name, math.nan)) for name in DISTURBANCE_FIELDS]
    e = [float(v) for v in error_m]
    ex, ey, ez = (e[0], 0.0, e[1]) if len(e) == 2 else e
    fx, fz = (math.nan, math.nan) if efforts is None else (float(efforts[0]), float(efforts[1]))
    return [stamp_s, solve_time_s, cost if math.isfinite(cost) else math.nan,
            float(iterations), 1.0 if converged else 0.0, fx, fz, ex, ez, ey,
            float(heading_error_rad), float(target_yaw_rad), *estimate]
