"""Rotations of the 6-DOF pose (REP-103: x forward, y left, z up; ZYX Euler angles,
roll about x, then pitch about y, then yaw about z, as ROS's tf2 takes them).
Numpy only: the bag tools and the nodes' messages use it without numba."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: The 6-DOF state: pose (x, y, z [m], roll, pitch, yaw [rad]) in the world frame, then
#: the body velocities (u, v, w [m/s], p, q, r [rad/s]) in base_link.
STATE_DIM_6DOF = 12
X, Y, Z, ROLL, PITCH, YAW, U, V, W, P, Q, R = range(STATE_DIM_6DOF)
#: Where the 2-D model's state [x, z, vx, vz] sits in it (level, heading 0, y = 0).
PLANE_IN_6DOF = (X, Z, U, W)
#: The model a run's nodes share: the paper's surge-heave plane, or six degrees of freedom.
MODELS = ("2d", "3d")


def plane_to_6dof(state: ArrayLike) -> FloatArray:
    """The 2-D model's state [x, z, vx, vz] (4,) as the 6-DOF state (12,)."""
    full = np.zeros(STATE_DIM_6DOF)
    full[list(PLANE_IN_6DOF)] = np.asarray(state, dtype=float)
    return full


def rotation_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """R (3, 3), body to world, ZYX Euler angles [rad]."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> FloatArray:
    """The unit quaternion (x, y, z, w) of ZYX Euler angles [rad] (ROS's order), the
    rotation :func:`rotation_matrix` gives."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy])


def euler_from_quaternion(q: ArrayLike) -> FloatArray:
    """ZYX Euler angles (roll, pitch, yaw) [rad] of a quaternion (x, y, z, w), normalised
    first; pitch in [-pi/2, pi/2], roll and yaw in [-pi, pi]. ValueError if it is not
    finite or has no length."""
    x, y, z, w = np.asarray(q, dtype=float)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm > 1e-9):
        raise ValueError("the orientation quaternion must be finite and non-zero")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array([math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
                     math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x)))),
                     math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))])


def cross3(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """a x b of two 3-vectors: np.cross's result, several times cheaper for one pair."""
    a0, a1, a2 = np.asarray(a, dtype=float).tolist()  # Python floats: fast scalar math
    b0, b1, b2 = np.asarray(b, dtype=float).tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def wrap_angle(a: ArrayLike) -> FloatArray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi
