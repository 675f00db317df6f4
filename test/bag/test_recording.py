"""Recording that states its completeness, pairing by stamps, split bags, one run plan.

ROS-free except for CDR serialisation of test messages (rclpy.serialization).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import REPO

from wave_mpc_ros.app import stack
from wave_mpc_ros.bag import layouts, topics
from wave_mpc_ros.bag.bags import (
    BagWriter,
    SequenceTally,
    TopicTally,
    bag_files,
    bag_topics,
    completeness,
    iter_messages,
    run_from_bag,
)
from wave_mpc_ros.core.constants import seconds_from_ns
from wave_mpc_ros.core.errors import InputError

F64 = "std_msgs/msg/Float64MultiArray"
ODOM = "nav_msgs/msg/Odometry"
DT_NS = 200_000_000


def _odom(t_ns: int, x: float) -> bytes:
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    m = Odometry()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    m.pose.pose.position.x = x
    m.pose.pose.position.z = -15.0
    return serialize_message(m)


def _f64(values: list[float], label: str) -> bytes:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label=label, size=len(values), stride=len(values))]
    m.data = [float(v) for v in values]
    return serialize_message(m)


# ------------------------------------------------------------------ sequence tally


def test_tally_counts_gaps_and_what_came_before_the_recorder():
    t = SequenceTally()
    assert [t.add(s) for s in (3, 4, 7, 8)] == [0, 0, 2, 0]
    assert t.summary() == {"recorded": 4, "sent_before_recording": 2, "lost": 2}


def test_tally_gives_up_on_interleaved_publishers_and_missing_numbers():
    t = SequenceTally()
    for s in (1, 2, 1, 3):
        t.add(s)
    assert t.summary() == {"recorded": 4, "sent_before_recording": None, "lost": None}
    u = SequenceTally()
    u.add(None)
    assert u.summary()["lost"] is None


def test_topic_tally_checks_each_publisher_and_a_restarted_one():
    t = TopicTally()
    # two controllers interleaved, then the first restarted: heard from its 13th sample
    seen = [t.add(seq, gid) for seq, gid in ((1, b"a"), (1, b"b"), (2, b"a"), (4, b"b"),
                                              (13, b"c"), (14, b"c"))]
    assert seen == [(0, 0), (0, 0), (0, 0), (2, 0), (0, 12), (0, 0)]
    assert t.count == 6
    t.names[b"a"] = "/rov1/mpc_node"
    assert t.summary() == {"recorded": 6, "sent_before_recording": 12, "lost": 2,
                           "publishers": 3,
                           "by_publisher": {
                               "/rov1/mpc_node": {"recorded": 2, "sent_before_recording": 0,
                                                  "lost": 0},
                               "(publisher 62)": {"recorded": 2, "sent_before_recording": 0,
                                                  "lost": 2},
                               "(publisher 63)": {"recorded": 2, "sent_before_recording": 12,
                                                  "lost": 0}}}


def test_topic_tally_without_ids_gives_up_once_several_publishers_are_seen():
    t = TopicTally()
    for seq in (1, 2, 3):
        t.add(seq)
    assert t.summary()["lost"] == 0
    t.shared = True
    t.add(7)  # another publisher's number, or a loss: cannot be told
    assert t.summary() == {"recorded": 4, "sent_before_recording": None, "lost": None,
                           "publishers": 1, "by_publisher": {"(no publisher id)": {
                               "recorded": 4, "sent_before_recording": None, "lost": None}}}


def _statement_bag(tmp_path: Path, statement: dict) -> Path:
    w = BagWriter(tmp_path / "b")
    w.add_topic("/odom", ODOM)
    w.write("/odom", _odom(0, 0.0), 0)
    w.close(completeness=statement)
    return tmp_path / "b"


def test_completeness_flags_loss_and_a_late_recorder_on_streams_only(tmp_path):
    bag = _statement_bag(tmp_path, {
        "/odom": {"recorded": 10, "sent_before_recording": 0, "lost": 2},
        "/controller/status": {"recorded": 12, "sent_before_recording": 1, "lost": 0},
        "/wave/spectrum": {"recorded": 3, "sent_before_recording": 5, "lost": 0},
        "/rosout": {"recorded": 9, "sent_before_recording": None, "lost": None},
        "/diagnostics": {"recorded": 7, "sent_before_recording": 1, "lost": 0},
    })
    c = completeness(bag)
    assert not c.complete
    assert c.rows["/odom"] == (10, 12)
    assert c.rows["/controller/status"] == (12, 13)
    assert c.rows["/wave/spectrum"] == (3, 3)  # latched: joining late loses nothing owed
    assert c.rows["/rosout"] == (9, None)
    # a node's start-up report before the recorder heard it is not owed
    assert c.rows["/diagnostics"] == (7, 7)
    assert len(c.problems) == 2 and "2 lost" in c.problems[0] + c.problems[1]
    assert "INCOMPLETE" in c.format()


def test_completeness_checks_the_publishers_own_counts(tmp_path):
    bag = _statement_bag(tmp_path, {"/odom": {"recorded": 11, "sent_before_recording": 0,
                                              "lost": 0}})
    assert completeness(bag, {"/odom": 11}).complete
    c = completeness(bag, {"/odom": 12, "/sim/applied_command": 10})
    assert not c.complete
    assert c.rows["/sim/applied_command"] == (0, 10)


def test_a_bag_without_a_statement_says_so(tmp_path):
    w = BagWriter(tmp_path / "b")
    w.close()
    with pytest.raises(InputError, match="states no completeness"):
        completeness(tmp_path / "b")


def test_streams_are_known_in_any_namespace():
    assert topics.is_stream("/odom") and topics.is_stream("/auv1/odom")
    assert topics.is_stream("/diagnostics") and not topics.is_stream("/auv1/diagnostics")
    assert not topics.is_stream("/wave/spectrum") and not topics.is_stream("/rosout")


# ------------------------------------------------------------------ pairing by stamps


def _run_bag(tmp_path: Path, *, drop: int, repeat: int, applied: bool = True) -> Path:
    """11 samples; odometry of step ``drop`` lost, of step ``repeat`` recorded twice;
    commands and status written out of order; command k = k/10 on every thruster."""
    w = BagWriter(tmp_path / "run")
    for name, t in ((topics.qualified(topics.ODOM), ODOM),
                    (topics.qualified(topics.APPLIED_COMMAND), F64),
                    (topics.qualified(topics.COMMAND), F64),
                    (topics.qualified(topics.STATUS), F64),
                    (topics.qualified(topics.WAVE_STATE), F64)):
        w.add_topic(name, t)
    for k in range(11):
        t = k * DT_NS
        if k != drop:
            w.write("/odom", _odom(t, 0.01 * k), t)
        if k == repeat:
            w.write("/odom", _odom(t, 0.01 * k), t + 1)
        w.write("/sim/wave_state", _f64([seconds_from_ns(t), 0.1 * k, 0, 0, 0, 0],
                                        layouts.WAVE_STATE_LABEL), t)
    for k in reversed(range(10)):  # order must not matter
        t = k * DT_NS
        if applied:
            w.write("/sim/applied_command", _f64([seconds_from_ns(t), *[k / 10] * 6],
                                                 layouts.APPLIED_LABEL), t)
        w.write("/controller/status", _f64([seconds_from_ns(t), 1e-3 * k, k, k, 1, 0, 0],
                                           layouts.STATUS_LABEL), t)
    for k in range(10):
        if k != 4:  # one command lost on the controller's topic
            w.write("/thrusters/cmd", _f64([k / 10] * 6, layouts.THRUSTER_LABEL), k * DT_NS)
    w.close()
    return tmp_path / "run"


def test_run_from_bag_pairs_every_series_by_stamp(tmp_path):
    res = run_from_bag(_run_bag(tmp_path, drop=5, repeat=2))
    assert res.meta["pairing"] == "stamps"
    stamps = [k for k in range(11) if k != 5]
    np.testing.assert_allclose(res.t_s, np.array(stamps) * 0.2)
    np.testing.assert_allclose(res.state[:, 0], 0.01 * np.array(stamps))
    # Step i of the result starts at stamps[i]: its command, status and wave state.
    for i, k in enumerate(stamps[:-1]):
        assert res.command[i, 0] == pytest.approx(k / 10)
        assert res.iterations[i] == k
        assert res.eta_m[i] == pytest.approx(0.1 * k)


def test_without_applied_commands_pairing_is_by_order_and_says_so(tmp_path):
    res = run_from_bag(_run_bag(tmp_path, drop=99, repeat=99, applied=False))
    assert res.meta["pairing"] == "order"
    assert res.state.shape[0] == 11 and res.command.shape == (10, 6)
    assert np.isnan(res.command[-1]).all()  # 9 commands for 10 steps: the tail is NaN


# ------------------------------------------------------------------ split bags


def _split_bag(tmp_path: Path) -> Path:
    folder = tmp_path / "split"
    folder.mkdir()
    for part in (0, 1):
        w = BagWriter(tmp_path / f"p{part}")
        w.add_topic("/odom", ODOM)
        for k in range(5):
            t = (part * 5 + k) * DT_NS
            w.write("/odom", _odom(t, float(part * 5 + k)), t)
        w.close()
        shutil.move(str(w.file), folder / f"split_{part}.mcap")
    meta = yaml.safe_load((tmp_path / "p0" / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info["relative_file_paths"] = ["split_0.mcap", "split_1.mcap"]
    (folder / "metadata.yaml").write_text(yaml.safe_dump(meta))
    return folder


def test_split_bags_are_read_across_their_files(tmp_path):
    bag = _split_bag(tmp_path)
    assert [f.name for f in bag_files(bag)] == ["split_0.mcap", "split_1.mcap"]
    assert set(bag_topics(bag)) == {"/odom"}
    times = [m.log_time_ns for m in iter_messages(bag)]
    assert times == sorted(times) and len(times) == 10
    np.testing.assert_allclose(run_from_bag(bag).state[:, 0], np.arange(10.0))
    out = subprocess.run([sys.executable, "-m", "wave_mpc_ros.app.cli", "bag", "info", str(bag)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "in 2 files" in out.stdout, out.stderr


def test_a_split_bag_missing_a_file_is_one_line_error(tmp_path):
    bag = _split_bag(tmp_path)
    (bag / "split_1.mcap").unlink()
    with pytest.raises(InputError, match=r"split_1\.mcap, which is missing"):
        bag_files(bag)


# ------------------------------------------------------------------ one run plan


def test_plan_is_what_both_front_ends_start(tmp_path):
    p = stack.plan("pd", mode="realtime", duration_s=60, bag_dir=tmp_path, bag_stamp="X")
    assert p.nodes == ["recorder_node", "wave_spectrum_node", "pd_node", "plant_node"]
    assert p.bag == tmp_path / "pd_X"
    entry = {n: p.params[n]["ros__parameters"] for n in p.params if n != "/**"}
    assert entry["plant_node"]["mode"] == "realtime"
    assert entry["plant_node"]["duration_s"] == 60.0
    assert entry["plant_node"]["wait_for_nodes"] == ["recorder_node"]
    assert entry["pd_node"]["wait_for_nodes"] == ["recorder_node"]
    assert entry["recorder_node"] == {**entry["recorder_node"], "output_dir": str(tmp_path),
                                      "bag_name": "pd_X"}
    assert entry["plant_node"]["command_publishers"] == ["pd_node"]
    assert entry["plant_node"]["armed_at_start"] is True
    written = yaml.safe_load(p.write_params(tmp_path / "params.yaml").read_text())
    # every node's entry applies in any namespace (a bare key matches the root only)
    assert written == {("/**/" + k if k != "/**" else k): v for k, v in p.params.items()}
    assert p.namespace == "" and p.remaps == []
    assert p.ros_args(Path("f.yaml")) == ["--ros-args", "--params-file", "f.yaml"]


def test_a_3d_plan_passes_the_plants_model_on_and_refuses_a_controller_of_another(tmp_path):
    p = stack.plan("pd", record=False, overrides={"plant_node": ["model:=3d"],
                                                  "pd_node": ["target_y_m:=2.0"]})
    assert p.model == "3d" and p.params["pd_node"]["ros__parameters"]["model"] == "3d"
    assert p.target() == (0.0, 2.0, -15.0, 0.0)
    assert stack.plan("pd", record=False).target() == (0.0, -15.0)
    assert stack.plan("mpc_3d", record=False).model == "3d"
    sensed = stack.plan("mpc_sensors_3d", record=False)
    assert sensed.params[stack.ESTIMATOR]["ros__parameters"]["model"] == "3d"
    with pytest.raises(InputError, match="pd_node has model 2d but plant_node 3d: it must"):
        stack.plan("pd", record=False, overrides={"plant_node": ["model:=3d"],
                                                  "pd_node": ["model:=2d"]})


def test_the_3d_pd_scenario_holds_the_tuned_3d_gains():
    from wave_mpc_ros.core.control.tuning import TUNED_PD3D_KD, TUNED_PD3D_KP

    e = stack.plan("pd_tuned_3d", record=False).params["pd_node"]["ros__parameters"]
    assert tuple(e[f"kp_{a}"] for a in ("x", "y", "z", "yaw")) == TUNED_PD3D_KP
    assert tuple(e[f"kd_{a}"] for a in ("x", "y", "z", "yaw")) == TUNED_PD3D_KD


def test_plan_in_a_namespace_has_its_own_clock_bag_and_entries(tmp_path):
    p = stack.plan("pd", bag_dir=tmp_path, bag_stamp="X", namespace="rov1/")
    assert p.namespace == "/rov1" and p.bag == tmp_path / "rov1_pd_X"
    assert p.remaps == [("/clock", "/rov1/clock")]
    assert p.ros_args(Path("f.yaml")) == ["--ros-args", "-r", "__ns:=/rov1", "-r",
                                          "/clock:=/rov1/clock", "--params-file", "f.yaml"]
    # waits name nodes relative to the namespace: the nodes resolve them in /rov1
    assert p.params["plant_node"]["ros__parameters"]["wait_for_nodes"] == ["recorder_node"]
    for bad in ("1rov", "rov-1", "a//b"):
        with pytest.raises(InputError, match="not a ROS namespace"):
            stack.plan("pd", namespace=bad)


@pytest.mark.parametrize(("text", "message"), [
    ("pd_nod:\n  ros__parameters: {}\n", "no node 'pd_nod' in the stack; did you mean pd_node"),
    ("pd_node:\n  ros__parameters: {kp_x: 1}\npd_node:\n  ros__parameters: {}\n",
     ":3: pd_node: duplicate key 'pd_node' (first on line 1)"),
    ("pd_node:\n  ros__parameters: {}\n/**/pd_node:\n  ros__parameters: {}\n",
     "two entries for pd_node"),
    ("/rov2/pd_node:\n  ros__parameters: {}\n", "in namespace /rov1"),
])
def test_plan_refuses_params_entries_that_would_be_ignored(tmp_path, text, message):
    f = tmp_path / "mine.yaml"
    f.write_text(text)
    with pytest.raises(InputError, match=re.escape(message)):
        stack.plan("mpc", f, namespace="rov1", record=False)


def test_params_entries_of_every_form_configure_their_node(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text("/**/pd_node:\n  ros__parameters: {kp_x: 2.0}\n"
                 "/rov1/plant_node:\n  ros__parameters: {duration_s: 30.0}\n")
    p = stack.plan("mpc", f, namespace="/rov1", record=False)
    assert p.controller == "pd_node"
    assert p.params["pd_node"]["ros__parameters"]["kp_x"] == 2.0
    assert p.params["plant_node"]["ros__parameters"]["duration_s"] == 30.0


def test_plan_takes_the_controller_from_the_params_file(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text(yaml.safe_dump({"pd_node": {"ros__parameters": {"kp_x": 2.0}}}))
    p = stack.plan("mpc", f, record=False)
    assert p.controller == "pd_node" and p.bag is None
    assert p.nodes == ["wave_spectrum_node", "pd_node", "plant_node"]


def test_plan_with_sensors_starts_the_estimator_in_the_plants_mode(tmp_path):
    p = stack.plan("mpc_sensors", mode="realtime", bag_dir=tmp_path, bag_stamp="X")
    assert p.nodes == ["recorder_node", "wave_spectrum_node", "state_estimator_node",
                       "mpc_node", "plant_node"]
    entry = {n: p.params[n]["ros__parameters"] for n in p.params if n != "/**"}
    assert entry["plant_node"]["sensors"] == "realistic"
    assert entry["state_estimator_node"]["mode"] == "realtime"
    assert entry["state_estimator_node"]["wait_for_nodes"] == ["recorder_node"]
    assert stack.plan("pd_sensors", record=False).nodes == [
        "wave_spectrum_node", "state_estimator_node", "pd_node", "plant_node"]


def test_plan_starts_the_buoy_and_the_predictor_when_the_file_has_them():
    p = stack.plan("realistic", record=False)
    assert p.nodes == ["wave_spectrum_node", "buoy_node", "wave_predictor_node",
                       "state_estimator_node", "mpc_node", "plant_node"]


def test_plan_refuses_two_sources_of_the_forecast(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text(yaml.safe_dump({"wave_predictor_node": {"ros__parameters": {}},
                                 "mpc_node": {"ros__parameters": {}}}))
    with pytest.raises(InputError, match="observed: false"):
        stack.plan("mpc", f)


def test_plan_refuses_an_estimator_without_sensors(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text(yaml.safe_dump({"state_estimator_node": {"ros__parameters": {}}}))
    with pytest.raises(InputError, match="plant_node has sensors off"):
        stack.plan("mpc", f)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"mode": "fast"}, "mode must be one of lockstep, realtime"),
    ({"duration_s": -1.0}, "duration must be >= 0"),
    ({"overrides": {"plant_node": ["mode=realtime"]}}, "expected name:=value"),
])
def test_plan_rejects_bad_input(kwargs, message):
    with pytest.raises(InputError, match=message):
        stack.plan("pd", **kwargs)


class _Recorded:
    """Stand-in for a launch action: keeps its constructor's arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _launch_stubs(monkeypatch) -> None:
    """Minimal ``launch``/``launch_ros`` modules (not on the registry): enough to run
    the launch file's own logic, each action recording what it was given."""
    import types

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context.launch_configurations[self.name]

    mods = {name: types.ModuleType(name) for name in (
        "launch", "launch.actions", "launch.event_handlers", "launch.events",
        "launch.substitutions", "launch_ros", "launch_ros.actions")}
    for name in ("DeclareLaunchArgument", "EmitEvent", "OpaqueFunction",
                 "RegisterEventHandler"):
        setattr(mods["launch.actions"], name, type(name, (_Recorded,), {}))
    mods["launch.event_handlers"].OnProcessExit = type("OnProcessExit", (_Recorded,), {})
    mods["launch.events"].Shutdown = type("Shutdown", (_Recorded,), {})
    mods["launch.substitutions"].LaunchConfiguration = LaunchConfiguration
    mods["launch"].LaunchDescription = type("LaunchDescription", (_Recorded,), {})
    mods["launch_ros.actions"].Node = type("Node", (_Recorded,), {})
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)


def _launch(monkeypatch, **overrides):
    """Run the launch file as ``ros2 launch`` would: its arguments' defaults, then
    ``overrides``; returns (declared defaults, the actions its OpaqueFunction made)."""
    import runpy
    import types

    _launch_stubs(monkeypatch)
    path = REPO / "launch" / "station_keeping.launch.py"
    description = runpy.run_path(str(path))["generate_launch_description"]()
    actions = description.args[0]
    defaults = {a.args[0]: a.kwargs["default_value"] for a in actions
                if type(a).__name__ == "DeclareLaunchArgument"}
    opaque = next(a for a in actions if type(a).__name__ == "OpaqueFunction")
    context = types.SimpleNamespace(launch_configurations={**defaults, **overrides})
    return defaults, opaque.kwargs["function"](context)


def test_launch_file_starts_what_the_plan_says(monkeypatch, tmp_path):
    defaults, actions = _launch(monkeypatch, scenario="pd", duration="30",
                                bag_dir=str(tmp_path), bag_name="run")
    assert set(defaults) == {"scenario", "params_file", "mode", "duration", "record",
                             "bag_dir", "bag_name", "namespace"}
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    expected = stack.plan("pd", duration_s=30.0, bag_dir=tmp_path, bag_name="run")
    assert [n.kwargs["name"] for n in nodes] == expected.nodes
    assert all(n.kwargs["executable"] == n.kwargs["name"] and
               n.kwargs["package"] == "wave_mpc_ros" for n in nodes)
    params = yaml.safe_load(Path(nodes[0].kwargs["parameters"][0]).read_text())
    assert params == expected.file_params()  # one merged params file, the bringup's
    assert params["/**/plant_node"]["ros__parameters"]["duration_s"] == 30.0
    assert all(n.kwargs["namespace"] == "/" and n.kwargs["remappings"] == [] for n in nodes)
    assert Path(nodes[0].kwargs["parameters"][0]) == tmp_path / "run" / "logs" / "params.yaml"
    handler = next(a for a in actions if type(a).__name__ == "RegisterEventHandler")
    assert handler.args[0].kwargs["target_action"] is nodes[-1]  # the plant ends the run
    assert nodes[-1].kwargs["name"] == "plant_node"


@pytest.mark.parametrize(("pushed", "own", "namespace"), [
    ("", "rov2", "/rov2"), ("/fleet", "", "/fleet"), ("/fleet", "rov2", "/fleet/rov2")])
def test_launch_file_runs_the_stack_in_a_namespace(monkeypatch, tmp_path, pushed, own,
                                                   namespace):
    """``namespace:=`` and a ``PushRosNamespace`` around the file join: every node in
    it, its own clock, the bag named by it, as the bringup's plan."""
    overrides = {"scenario": "pd", "bag_dir": str(tmp_path), "namespace": own}
    if pushed:
        overrides["ros_namespace"] = pushed
    _, actions = _launch(monkeypatch, **overrides)
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    expected = stack.plan("pd", bag_dir=tmp_path, namespace=namespace)
    assert all(n.kwargs["namespace"] == namespace for n in nodes)
    assert all(n.kwargs["remappings"] == [("/clock", f"{namespace}/clock")] for n in nodes)
    assert Path(nodes[0].kwargs["parameters"][0]).parts[-3].startswith(
        namespace.strip("/").replace("/", "_") + "_pd_")
    assert [n.kwargs["name"] for n in nodes] == expected.nodes


def test_launch_file_starts_the_estimator_with_sensors(monkeypatch, tmp_path):
    _, actions = _launch(monkeypatch, scenario="mpc_sensors", bag_dir=str(tmp_path),
                         bag_name="run")
    names = [a.kwargs["name"] for a in actions if type(a).__name__ == "Node"]
    assert names == stack.plan("mpc_sensors", bag_dir=tmp_path, bag_name="run").nodes
    assert "state_estimator_node" in names


def test_launch_file_without_recording_and_with_a_bad_scenario(monkeypatch, tmp_path):
    _, actions = _launch(monkeypatch, record="false", bag_dir=str(tmp_path))
    names = [a.kwargs["name"] for a in actions if type(a).__name__ == "Node"]
    assert names == ["wave_spectrum_node", "mpc_node", "plant_node"]
    with pytest.raises(RuntimeError, match="mode must be one of") as err:
        _launch(monkeypatch, mode="fast", bag_dir=str(tmp_path))
    assert err.value.__cause__ is None  # one line in ros2 launch, not a chained traceback


def test_a_crash_loses_only_what_was_written_after_the_last_flush(tmp_path):
    """What a SIGKILLed recorder leaves: every message up to its last flush is kept."""
    from wave_mpc_ros.bag.bags import repair_bag

    writer = BagWriter(tmp_path / "live", chunk_bytes=1 << 20)  # no chunk closes by size
    writer.add_topic("/odom", ODOM, "")
    for k in range(100):
        writer.write("/odom", _odom(k * DT_NS, 0.01 * k), k * DT_NS)
    writer.flush()
    for k in range(100, 107):
        writer.write("/odom", _odom(k * DT_NS, 0.01 * k), k * DT_NS)
    crashed = tmp_path / "crashed"
    crashed.mkdir()
    shutil.copy(writer.file, crashed / "crashed_0.mcap")  # the file as the crash left it
    writer.close()
    report = repair_bag(crashed, tmp_path / "fixed")
    assert report.truncated and report.messages == 100
    stamps = [m.log_time_ns for m in iter_messages(tmp_path / "fixed")]
    assert stamps == [k * DT_NS for k in range(100)]


def test_completeness_statement_is_json_in_custom_data(tmp_path):
    bag = _statement_bag(tmp_path, {"/odom": {"recorded": 1, "sent_before_recording": 0,
                                              "lost": 0}})
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert json.loads(info["custom_data"]["completeness"])["/odom"]["recorded"] == 1


def test_repairing_a_bag_with_nothing_whole_is_an_error(tmp_path):
    from wave_mpc_ros.bag.bags import repair_bag

    data = (REPO / "bags" / "sample" / "sample_0.mcap").read_bytes()
    head = tmp_path / "head.mcap"
    head.write_bytes(data[:300])  # the magic and the header, no whole message
    with pytest.raises(InputError, match="no complete message could be recovered") as err:
        repair_bag(head, tmp_path / "fixed")
    assert "()" not in str(err.value)
    assert not (tmp_path / "fixed").exists()


def test_paper_mode_keeps_its_time_grid_on_a_shorter_run():
    from wave_mpc_ros.core.runs.scenario import make_controller, time_vector

    pd = make_controller("pd", paper_mode=True)
    assert time_vector(pd, True) == (1204, 0.2, 1205)  # the original's 1205 samples
    assert time_vector(pd, True, 30.0) == (150, 0.2, 151)
