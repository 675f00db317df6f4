"""One description of a run of the node stack, for ``wave-mpc bringup`` and the launch file.

A run is a scenario's params file (``config/<scenario>.yaml``, or the user's),
the controller node that file configures, the nodes in start order (the four
of every run; the state estimator when the plant's ``sensors`` are on; the
buoy and the wave predictor when the file configures them), and
the few entries every recorded run needs merged in: the recorder's bag folder
(``<bag_dir>/<scenario>_<UTC time>`` unless named), the plant and the
controller waiting for the recorder (so the bag holds the first tick), and the
plant's ``mode``/``duration_s`` when asked for. Both front ends write the
merged file to ``<bag>/logs/params.yaml`` and start every node with it, so a
``ros2 launch`` and a bringup of the same scenario run the same nodes with the
same parameters. ROS-free (no rclpy, no launch).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .core.atomic import write_text_atomic
from .core.errors import InputError
from .core.paths import config_path
from .registry import CONTROLLER_NODES

#: Scenario -> the controller node its params file configures.
SCENARIOS = {"mpc": "mpc_node", "mpc_paper": "mpc_node", "pd": "pd_node",
             "pd_tuned": "pd_node", "drift": "drift_node", "noisy_mpc": "mpc_node",
             "mpc_sensors": "mpc_node", "pd_sensors": "pd_node", "realistic": "mpc_node",
             "own_sensing": "mpc_node"}
ESTIMATOR = "state_estimator_node"
#: Started when the params file configures them (the sea from a buoy up-wave).
WAVE_INFORMATION = ("buoy_node", "wave_predictor_node")
CONTROLLERS = CONTROLLER_NODES
MODES = ("lockstep", "realtime")
DEFAULT_BAG_DIR = Path("bags")


def scenario_params(scenario: str) -> Path:
    """The shipped params file of a scenario."""
    if scenario not in SCENARIOS:
        raise InputError(f"unknown scenario {scenario!r} (choose from {', '.join(SCENARIOS)})",
                         field="--scenario")
    return config_path(f"{scenario}.yaml")


def read_params(params_file: Path) -> dict[str, Any]:
    """A ROS 2 params file as a dict (node -> {'ros__parameters': {...}})."""
    try:
        data = yaml.safe_load(params_file.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise InputError(f"not a readable ROS 2 params file ({exc})", source=params_file) \
            from None
    if not isinstance(data, dict) or not all(
            isinstance(v, dict) and isinstance(v.get("ros__parameters", {}), dict)
            for v in data.values()):
        raise InputError("a ROS 2 params file maps node names to ros__parameters",
                         source=params_file)
    return data


def controller_of(params_file: Path, default: str) -> str:
    """The controller node a params file configures (the one of our three it names)."""
    named = [n for n in CONTROLLERS if n in read_params(params_file)]
    if len(named) > 1:
        raise InputError(f"configures several controllers ({', '.join(named)}); pick one",
                         source=params_file)
    return named[0] if named else default


def assignment(text: str) -> tuple[str, object]:
    """'name:=value' -> (name, YAML-typed value), as ROS parses -p."""
    name, sep, value = text.partition(":=")
    if not sep or not name:
        raise InputError(f"expected name:=value, got {text!r}", field="--set")
    return name, yaml.safe_load(value) if value else ""


@dataclass
class StackPlan:
    """What to start, in order, with which merged parameters."""

    scenario: str
    source: Path
    controller: str
    nodes: list[str]
    params: dict[str, Any]
    bag: Path | None

    def write_params(self, path: Path) -> Path:
        write_text_atomic(path, f"# {self.source} with this run's entries\n"
                          + yaml.safe_dump(self.params, sort_keys=False))
        return path


def plan(scenario: str = "mpc", params_file: Path | None = None, *, mode: str = "",
         duration_s: float | None = None, record: bool = True,
         bag_dir: Path = DEFAULT_BAG_DIR, bag_name: str = "",
         overrides: dict[str, list[str]] | None = None,
         bag_stamp: str = "") -> StackPlan:
    """The run of ``scenario`` (or of ``params_file``, its controller read from it).

    ``overrides``: node -> ['name:=value', ...], merged into that node's entry (a
    node-specific entry, so it beats the file's, unlike ``-p`` after
    ``--params-file``). ``bag_stamp`` names the bag ``<scenario>_<stamp>`` when
    ``bag_name`` is empty (default: now, UTC).
    """
    source = Path(params_file) if params_file else scenario_params(scenario)
    if not source.is_file():
        raise InputError("no such params file", source=source, field="--params")
    if mode and mode not in MODES:
        raise InputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}", field="mode")
    if duration_s is not None and not duration_s >= 0:
        raise InputError(f"duration must be >= 0 s, got {duration_s}", field="duration")
    controller = controller_of(source, SCENARIOS.get(scenario, "mpc_node"))
    data = read_params(source)

    def entry(node: str) -> dict[str, Any]:
        return data.setdefault(node, {}).setdefault("ros__parameters", {})

    for node, items in (overrides or {}).items():
        entry(node).update(dict(assignment(a) for a in items))
    if mode:
        entry("plant_node")["mode"] = mode
    # With sensors on, the controllers read the estimator's odometry (same mode as the
    # plant: a lockstep estimator answers each step's /clock).
    sensors = str(entry("plant_node").get("sensors", "off")) != "off"
    estimator = [ESTIMATOR] if sensors else []
    if sensors:
        entry(ESTIMATOR)["mode"] = entry("plant_node").get("mode", "lockstep")
        entry(ESTIMATOR).setdefault("sensors", entry("plant_node")["sensors"])
    elif ESTIMATOR in data:
        raise InputError(f"configures {ESTIMATOR} but plant_node has sensors off "
                         "(set plant_node's sensors: realistic or ideal)", source=source)
    waves = [n for n in WAVE_INFORMATION if n in data]
    if "wave_predictor_node" in waves and \
            entry("wave_spectrum_node").get("observed", True) is not False:
        raise InputError("wave_predictor_node publishes wave/spectrum: set "
                         "wave_spectrum_node's observed: false", source=source)
    nodes = (["recorder_node"] if record else []) + ["wave_spectrum_node", *waves,
                                                     *estimator, controller, "plant_node"]
    if duration_s is not None:
        entry("plant_node")["duration_s"] = float(duration_s)
    bag = None
    if record:
        if not bag_name:
            from datetime import UTC, datetime

            bag_name = f"{scenario}_{bag_stamp or datetime.now(UTC).strftime('%Y%m%d_%H%M%S')}"
        bag = Path(bag_dir) / bag_name
        entry("recorder_node").update({"output_dir": str(bag.parent), "bag_name": bag.name})
        buoy = ["buoy_node"] if "buoy_node" in waves else []
        for node in (*estimator, controller, "plant_node", *buoy):
            waits = list(entry(node).get("wait_for_nodes") or [])
            entry(node)["wait_for_nodes"] = waits + [n for n in ["recorder_node"]
                                                     if n not in waits]
    return StackPlan(scenario, source, controller, nodes, data, bag)
