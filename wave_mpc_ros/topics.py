"""Topic names of the stack (ROS-free, shared by the nodes and the bag tools).

Relative names, so a namespace moves the whole stack; :func:`qualified` gives
the recorded name. Types and QoS: see :mod:`wave_mpc_ros.nodes.interfaces`.
"""

from __future__ import annotations

SPECTRUM = "wave/spectrum"
SPECTRUM_TRUTH = "wave/spectrum/truth"
COMMAND = "thrusters/cmd"
ODOM = "odom"
CLOCK = "/clock"
WAVE_STATE = "sim/wave_state"
STATUS = "controller/status"
PATH = "mpc/predicted_path"
DIAGNOSTICS = "/diagnostics"


def qualified(topic: str, namespace: str = "") -> str:
    """Fully qualified name of a (relative) topic in ``namespace``."""
    if topic.startswith("/"):
        return topic
    ns = namespace.strip("/")
    return f"/{ns}/{topic}" if ns else f"/{topic}"
