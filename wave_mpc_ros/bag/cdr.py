"""CDR bytes of a message that is a ``std_msgs/Header`` then float64 fields only (ROS-free).

The four sensor messages are such (:data:`DOUBLES`). rclpy reads and writes a
message through a Python object per message and sub-message (an ``Imu`` is seven),
which was most of a lockstep step's message cost in the plant and the estimator
(``benchmarks/sensor_step_costs.py``); these pack and unpack the same bytes
directly. Written: XCDR1 little-endian (what rmw_fastrtps writes; the tests hold
the bytes to rclpy's ``serialize_message``); read: XCDR1 in either byte order, any
other encapsulation is a :class:`CdrError` (the caller falls back to rclpy).
"""

from __future__ import annotations

import struct

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .layouts import MessageError

#: How many float64 follow the header, per type, in the .msg's field order.
DOUBLES = {
    "sensor_msgs/msg/Imu": 37,  # orientation 4, its covariance 9, angular_velocity 3,
    # its covariance 9, linear_acceleration 3, its covariance 9
    "geometry_msgs/msg/TwistWithCovarianceStamped": 42,  # linear 3, angular 3, cov 36
    "sensor_msgs/msg/FluidPressure": 2,  # fluid_pressure, variance
    "geometry_msgs/msg/PoseWithCovarianceStamped": 43,  # position 3, orientation 4, cov 36
}

_CDR_LE = b"\x00\x01\x00\x00"
#: encapsulation (representation identifier) -> struct byte order (XCDR1: 8-aligned)
_ORDER = {0x0000: ">", 0x0001: "<"}


class CdrError(MessageError):
    """Bytes these functions do not read (another encapsulation, or too short)."""


def encode_stamped(sec: int, nanosec: int, frame_id: str, values: ArrayLike) -> bytes:
    """The XCDR1 little-endian bytes of a header (stamp, ``frame_id``) and float64s."""
    name = frame_id.encode() + b"\x00"
    head = struct.pack("<iII", sec, nanosec, len(name)) + name
    return (_CDR_LE + head + b"\x00" * (-len(head) % 8)
            + np.ascontiguousarray(values, dtype="<f8").tobytes())


def decode_stamped(data: bytes, n: int) -> tuple[int, int, str, NDArray[np.float64]]:
    """(sec, nanosec, frame_id, the ``n`` float64 (n,)) of :func:`encode_stamped`'s
    layout in either byte order."""
    if len(data) < 16:
        raise CdrError(f"{len(data)} bytes: too short for a header")
    order = _ORDER.get(int.from_bytes(data[0:2], "big"))
    if order is None:
        raise CdrError(f"CDR encapsulation {data[0:2].hex()} not read here")
    sec, nanosec, length = struct.unpack_from(order + "iII", data, 4)
    body = 12 + length  # the header's bytes, counted from after the encapsulation
    offset = 4 + body + (-body % 8)
    if length == 0 or offset + 8 * n > len(data):
        raise CdrError(f"{len(data)} bytes: too short for a header and {n} float64")
    frame = data[16:16 + length - 1].decode("utf-8", errors="replace")
    values = np.frombuffer(data, dtype=order + "f8", count=n, offset=offset).astype(float)
    return sec, nanosec, frame, values
