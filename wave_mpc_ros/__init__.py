"""wave_mpc_ros: wave-aware station keeping for a SeaBotix vLBV300 ROV.

`wave_mpc_ros.core` is the ROS-free physics, control and data layer;
`wave_mpc_ros.nodes` holds the thin rclpy adapters around it.
"""

__version__ = "0.1.0"
