"""ROS side of the stack's interfaces: topic types, QoS, message <-> array conversion.

Topic names live in :mod:`wave_mpc_ros.topics`, array layouts in
:mod:`wave_mpc_ros.layouts` (both ROS-free, shared with the bag tools):

=========================  ==================================  ===========================
topic                      type                                QoS
=========================  ==================================  ===========================
``wave/spectrum``          std_msgs/Float64MultiArray          reliable, transient-local, 1
``wave/spectrum/truth``    std_msgs/Float64MultiArray          reliable, transient-local, 1
``thrusters/cmd``          std_msgs/Float64MultiArray (6)      reliable, volatile, 10
``odom``                   nav_msgs/Odometry                   reliable, volatile, 10
``/clock``                 rosgraph_msgs/Clock                 reliable, volatile, 10
``sim/wave_state``         std_msgs/Float64MultiArray (5)      reliable, volatile, 10
``controller/status``      std_msgs/Float64MultiArray (7)      reliable, volatile, 10
``mpc/predicted_path``     nav_msgs/Path                       reliable, volatile, 10
``/diagnostics``           diagnostic_msgs/DiagnosticArray     reliable, volatile, 10
=========================  ==================================  ===========================

Odometry: frame ``world`` (REP-103, z up), child ``base_link``; the vehicle keeps
its heading, so the twist (child frame) equals the world velocity.
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .. import layouts, topics
from ..core.constants import NS_PER_S, ns_from_seconds, seconds_from_ns
from ..core.waves import SeaState
from ..layouts import MessageError  # noqa: F401 - re-exported for the nodes

TOPIC_SPECTRUM = topics.SPECTRUM
TOPIC_SPECTRUM_TRUTH = topics.SPECTRUM_TRUTH
TOPIC_COMMAND = topics.COMMAND
TOPIC_ODOM = topics.ODOM
TOPIC_CLOCK = topics.CLOCK
TOPIC_WAVE_STATE = topics.WAVE_STATE
TOPIC_STATUS = topics.STATUS
TOPIC_PATH = topics.PATH
TOPIC_DIAGNOSTICS = topics.DIAGNOSTICS

WORLD_FRAME = "world"
BODY_FRAME = "base_link"

#: Latched: late joiners get the last spectrum.
QOS_LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Commands, odometry and everything lockstep depends on: nothing dropped.
QOS_RELIABLE = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)


def seconds_to_time(t_s: float) -> Time:
    """builtin_interfaces/Time from seconds (integer nanoseconds, no float drift)."""
    ns = ns_from_seconds(t_s)
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def time_to_seconds(stamp: Time) -> float:
    return seconds_from_ns(stamp.sec * NS_PER_S + stamp.nanosec)


def _labelled(values: np.ndarray | list[float], label: str) -> Float64MultiArray:
    msg = Float64MultiArray()
    data = [float(v) for v in values]
    msg.layout.dim = [MultiArrayDimension(label=label, size=len(data), stride=len(data))]
    msg.data = data
    return msg


# ------------------------------------------------------------------ spectrum


def spectrum_to_msg(sea: SeaState) -> Float64MultiArray:
    """Encode a sea state in the documented spectrum layout."""
    dims, offset, data = layouts.spectrum_layout(sea)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=lab, size=size, stride=stride)
                      for lab, size, stride in dims]
    msg.layout.data_offset = offset
    msg.data = data
    return msg


msg_to_spectrum = layouts.spectrum_from
msg_to_command = layouts.command_from


def command_to_msg(command: np.ndarray) -> Float64MultiArray:
    return _labelled(command, layouts.THRUSTER_LABEL)


# ------------------------------------------------------------------ odometry


def state_to_odom(t_s: float, state: np.ndarray) -> Odometry:
    """nav_msgs/Odometry for state [x, z, vx, vz] at sim time ``t_s`` (REP-103, z up).

    The vehicle keeps its heading, so the twist (child frame) equals the world velocity.
    """
    msg = Odometry()
    msg.header.stamp = seconds_to_time(t_s)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = BODY_FRAME
    msg.pose.pose.position.x = float(state[0])
    msg.pose.pose.position.z = float(state[1])
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = float(state[2])
    msg.twist.twist.linear.z = float(state[3])
    return msg


def odom_to_state(msg: Odometry) -> tuple[float, np.ndarray]:
    """(stamp [s], state [x, z, vx, vz]) from odometry."""
    p, v = msg.pose.pose.position, msg.twist.twist.linear
    return time_to_seconds(msg.header.stamp), np.array([p.x, p.z, v.x, v.z], dtype=float)


def state_is_valid(state: np.ndarray, depth_m: float | None = None) -> bool:
    """Finite, and (if a depth is known) inside the water column."""
    if not np.all(np.isfinite(state)):
        return False
    return depth_m is None or (-depth_m <= state[1] <= 0.0)


# ------------------------------------------------------------------ diagnostics


def wave_state_to_msg(eta_m: float, kin: tuple[float, float, float, float]) -> Float64MultiArray:
    return _labelled([eta_m, *kin], layouts.WAVE_STATE_LABEL)


def status_to_msg(stamp_s: float, solve_time_s: float, cost: float, iterations: int,
                  converged: bool, efforts: np.ndarray) -> Float64MultiArray:
    return _labelled(layouts.status_values(stamp_s, solve_time_s, cost, iterations, converged,
                                           efforts), layouts.STATUS_LABEL)


def path_to_msg(t0_s: float, dt_s: float, xz: np.ndarray) -> Path:
    """Predicted positions (N+1, 2) as a nav_msgs/Path in the world frame."""
    path = Path()
    path.header.stamp = seconds_to_time(t0_s)
    path.header.frame_id = WORLD_FRAME
    for i, (x, z) in enumerate(xz):
        pose = PoseStamped()
        pose.header.stamp = seconds_to_time(t0_s + i * dt_s)
        pose.header.frame_id = WORLD_FRAME
        pose.pose.position.x = float(x)
        pose.pose.position.z = float(z)
        pose.pose.orientation.w = 1.0
        path.poses.append(pose)
    return path


def documented_topics() -> dict[str, tuple[type, QoSProfile]]:
    """Every topic of the stack with its type and QoS (for recorders and tools)."""
    return {
        TOPIC_SPECTRUM: (Float64MultiArray, QOS_LATCHED),
        TOPIC_SPECTRUM_TRUTH: (Float64MultiArray, QOS_LATCHED),
        TOPIC_COMMAND: (Float64MultiArray, QOS_RELIABLE),
        TOPIC_ODOM: (Odometry, QOS_RELIABLE),
        TOPIC_CLOCK: (ClockMsg, QOS_RELIABLE),
        TOPIC_WAVE_STATE: (Float64MultiArray, QOS_RELIABLE),
        TOPIC_STATUS: (Float64MultiArray, QOS_RELIABLE),
        TOPIC_PATH: (Path, QOS_RELIABLE),
        TOPIC_DIAGNOSTICS: (DiagnosticArray, QOS_RELIABLE),
    }
