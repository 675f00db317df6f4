"""Station keeping under waves: the whole stack in a full ROS 2 install.

    ros2 launch wave_mpc_ros station_keeping.launch.py scenario:=mpc
    ros2 launch wave_mpc_ros station_keeping.launch.py scenario:=pd mode:=realtime duration:=60
    ros2 launch wave_mpc_ros station_keeping.launch.py params_file:=/my/params.yaml
    ros2 launch wave_mpc_ros station_keeping.launch.py scenario:=pd namespace:=rov2

The same run as ``wave-mpc bringup --scenario <scenario>``: both take it from
one description (``wave_mpc_ros.app.stack.plan``): the scenario's params file from
share/wave_mpc_ros/config/ (or ``params_file``), the controller node that file
configures, recorder_node first and waited for by the plant and the controller,
``mode``/``duration`` as the plant's entries, and the bag in
``<bag_dir>/<scenario>_<UTC time>/`` (``bag_name`` to choose), its merged
params file in ``<bag>/logs/params.yaml``. Everything shuts down when the plant
has run its duration; the recorder then takes what is still in flight and
closes the bag. ``record:=false`` leaves the recorder out.

``namespace:=rov1`` (or a ``PushRosNamespace`` around this file, or both: they
join) runs the whole stack in that namespace with its own ``/clock``
(remapped to ``<namespace>/clock``) and bag ``<namespace>_<scenario>_<UTC time>``,
so several vehicles share one domain.
"""

import tempfile
from pathlib import Path

from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from wave_mpc_ros.app.stack import SCENARIOS, plan


def _nodes(context, *args, **kwargs):
    def arg(name):
        return LaunchConfiguration(name).perform(context)

    duration = arg("duration")
    # A namespace pushed around this file (PushRosNamespace) and our own argument join.
    pushed = context.launch_configurations.get("ros_namespace", "") or ""
    own = arg("namespace").strip("/")
    namespace = f"{pushed.rstrip('/')}/{own}" if own else pushed
    try:
        run = plan(arg("scenario"), Path(arg("params_file")) if arg("params_file") else None,
                   mode=arg("mode"), duration_s=float(duration) if duration else None,
                   record=arg("record").lower() in ("true", "1", "yes"),
                   bag_dir=Path(arg("bag_dir")), bag_name=arg("bag_name"),
                   namespace=namespace)
    except ValueError as exc:  # InputError is a ValueError: one line, no traceback
        raise RuntimeError(str(exc)) from None
    logs = run.bag / "logs" if run.bag else Path(tempfile.mkdtemp(prefix="wave_mpc_"))
    params = str(run.write_params(logs / "params.yaml"))
    # An absolute namespace: launch_ros does not prefix the pushed one a second time.
    nodes = {name: Node(package="wave_mpc_ros", executable=name, name=name,
                        namespace=run.namespace or "/", remappings=run.remaps,
                        parameters=[params], output="screen") for name in run.nodes}
    return [
        *nodes.values(),
        RegisterEventHandler(OnProcessExit(
            target_action=nodes["plant_node"],
            on_exit=[EmitEvent(event=Shutdown(reason="run complete"))])),
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="mpc",
                              description=", ".join(SCENARIOS)),
        DeclareLaunchArgument("params_file", default_value="",
                              description="ROS 2 params file (default: the scenario's)"),
        DeclareLaunchArgument("mode", default_value="",
                              description="plant mode: lockstep or realtime (default: file's)"),
        DeclareLaunchArgument("duration", default_value="",
                              description="sim time to run [s] (default: the file's)"),
        DeclareLaunchArgument("record", default_value="true",
                              description="record the run to an MCAP bag"),
        DeclareLaunchArgument("bag_dir", default_value="bags",
                              description="folder the bag folder goes in"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="run the stack in this namespace (e.g. rov1): its "
                                          "own clock, bag and commands"),
        DeclareLaunchArgument("bag_name", default_value="",
                              description="bag folder name (default: <scenario>_<UTC time>)"),
        OpaqueFunction(function=_nodes),
    ])
