"""The 6-DOF pose's rotations and its odometry layout: against the rotation matrix,
round trips, the 2-D odometry as the level special case, bad quaternions."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from wave_mpc_ros.bag.layouts import MessageError, fill_odometry_6dof, odometry_6dof_from
from wave_mpc_ros.core.vehicle.frames import (
    euler_from_quaternion,
    quaternion_from_euler,
    rotation_matrix,
)

ANGLES = [(0.0, 0.0, 0.0), (0.3, -0.2, 2.5), (-1.0, 1.2, -3.0), (0.1, 0.05, np.pi / 2)]


def _matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion (x, y, z, w): the textbook formula."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("angles", ANGLES)
def test_the_quaternion_is_the_rotation_matrixs_and_comes_back(angles):
    q = quaternion_from_euler(*angles)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(_matrix(q), rotation_matrix(*angles), atol=1e-14)
    np.testing.assert_allclose(euler_from_quaternion(q), angles, atol=1e-12)
    # -q is the same rotation; a scaled one too (normalised first)
    np.testing.assert_allclose(euler_from_quaternion(-3.0 * q), angles, atol=1e-12)


def _odometry() -> SimpleNamespace:
    def vec():
        return SimpleNamespace(x=0.0, y=0.0, z=0.0)
    pose = SimpleNamespace(position=vec(), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0,
                                                                       w=1.0))
    twist = SimpleNamespace(linear=vec(), angular=vec())
    return SimpleNamespace(pose=SimpleNamespace(pose=pose, covariance=[0.0] * 36),
                           twist=SimpleNamespace(twist=twist, covariance=[0.0] * 36))


def test_the_6dof_odometry_round_trips_with_its_covariance():
    s = np.array([1.0, -2.0, -15.0, 0.02, -0.01, 0.7, 0.3, -0.1, 0.05, 0.01, 0.02, -0.03])
    rng = np.random.default_rng(0)
    a = rng.normal(size=(12, 12))
    cov = a @ a.T
    msg = fill_odometry_6dof(_odometry(), s, cov)
    np.testing.assert_allclose(odometry_6dof_from(msg), s, atol=1e-14)
    np.testing.assert_array_equal(np.reshape(msg.pose.covariance, (6, 6)), cov[:6, :6])
    np.testing.assert_array_equal(np.reshape(msg.twist.covariance, (6, 6)), cov[6:, 6:])


def test_the_2d_odometry_is_the_level_heading_zero_case():
    """The 2-D stack's odometry (x, z, world velocity, orientation w = 1) read as 6-DOF:
    level, heading 0, the body velocities the world ones."""
    msg = _odometry()
    msg.pose.pose.position.x, msg.pose.pose.position.z = 0.4, -15.2
    msg.twist.twist.linear.x, msg.twist.twist.linear.z = 0.1, -0.05
    s = odometry_6dof_from(msg)
    np.testing.assert_array_equal(s, [0.4, 0.0, -15.2, 0, 0, 0, 0.1, 0.0, -0.05, 0, 0, 0])


@pytest.mark.parametrize(("field", "value", "said"), [
    ("w", 0.0, "quaternion must be finite and non-zero"),
    ("w", float("nan"), "quaternion must be finite and non-zero"),
])
def test_bad_orientations_are_message_errors(field, value, said):
    msg = _odometry()
    setattr(msg.pose.pose.orientation, field, value)
    with pytest.raises(MessageError, match=said):
        odometry_6dof_from(msg)


def test_a_non_finite_velocity_is_a_message_error():
    msg = _odometry()
    msg.twist.twist.angular.z = float("inf")
    with pytest.raises(MessageError, match="finite"):
        odometry_6dof_from(msg)
