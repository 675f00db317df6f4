"""Station keeping under waves: the whole stack in a full ROS 2 install.

    ros2 launch wave_mpc_ros station_keeping.launch.py scenario:=mpc
    ros2 launch wave_mpc_ros station_keeping.launch.py scenario:=pd params_file:=/my/params.yaml

Starts wave_spectrum_node, plant_node, the scenario's controller node
(mpc_node for mpc, mpc_paper and noisy_mpc, pd_node for pd and pd_tuned,
drift_node) and recorder_node with
the scenario's params file from share/wave_mpc_ros/config/, and shuts
everything down when the plant has run its duration (the recorder then closes
the bag). ``record:=false`` leaves the recorder out. The pip-install
equivalent is ``wave-mpc bringup --scenario <scenario>``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription

CONTROLLERS = {"mpc": "mpc_node", "mpc_paper": "mpc_node", "noisy_mpc": "mpc_node",
               "pd": "pd_node", "pd_tuned": "pd_node", "drift": "drift_node"}


def _nodes(context, *args, **kwargs):
    scenario = LaunchConfiguration("scenario").perform(context)
    if scenario not in CONTROLLERS:
        raise RuntimeError(f"scenario must be one of {', '.join(CONTROLLERS)}, got {scenario!r}")
    params = LaunchConfiguration("params_file").perform(context) or os.path.join(
        get_package_share_directory("wave_mpc_ros"), "config", f"{scenario}.yaml")
    record = LaunchConfiguration("record")
    plant = Node(package="wave_mpc_ros", executable="plant_node", name="plant_node",
                 parameters=[params], output="screen")
    return [
        Node(package="wave_mpc_ros", executable="recorder_node", name="recorder_node",
             parameters=[params], output="screen", condition=IfCondition(record)),
        Node(package="wave_mpc_ros", executable="wave_spectrum_node", name="wave_spectrum_node",
             parameters=[params], output="screen"),
        Node(package="wave_mpc_ros", executable=CONTROLLERS[scenario],
             name=CONTROLLERS[scenario], parameters=[params], output="screen"),
        plant,
        RegisterEventHandler(OnProcessExit(
            target_action=plant, on_exit=[EmitEvent(event=Shutdown(reason="run complete"))])),
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="mpc",
                              description="mpc, mpc_paper, noisy_mpc, pd, pd_tuned or drift"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="ROS 2 params file (default: the scenario's)"),
        DeclareLaunchArgument("record", default_value="true",
                              description="record the run to an MCAP bag"),
        OpaqueFunction(function=_nodes),
    ])
