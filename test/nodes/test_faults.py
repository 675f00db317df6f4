"""Fault injection into real processes (issue #6): what the stack does, what is lost."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from conftest import Procs, log_text, wait_until, with_logs

rclpy = pytest.importorskip("rclpy")
#: Real node processes over DDS: not in the quick tier (scripts/test --quick).
pytestmark = pytest.mark.ros

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from wave_mpc_ros.app.bringup import Child, _teardown_hung  # noqa: E402
from wave_mpc_ros.bag.bags import bag_completeness, bag_topics, decoded, repair_bag, run_from_bag  # noqa: E402
from wave_mpc_ros.core.runs.paper import table2_sea  # noqa: E402
from wave_mpc_ros.nodes import interfaces as itf  # noqa: E402
from wave_mpc_ros.nodes.registry import TEARDOWN_TIMEOUT_LINE  # noqa: E402


class Harness:
    """Publishes odometry / spectra and collects commands and diagnostics, spinning a thread."""

    def __init__(self, probe) -> None:
        self.probe = probe
        self.cmds: list[tuple[float, np.ndarray]] = []
        self.diags: list[tuple[str, dict[str, str]]] = []
        self.pub_odom = probe.create_publisher(Odometry, "/odom", itf.QOS_RELIABLE)
        self.pub_sea = probe.create_publisher(Float64MultiArray, "/wave/spectrum",
                                              itf.QOS_LATCHED)
        self.pub_cmd = probe.create_publisher(Float64MultiArray, "/thrusters/cmd",
                                              itf.QOS_RELIABLE)
        self.subs = [
            probe.create_subscription(Float64MultiArray, "/thrusters/cmd", self._on_cmd,
                                      itf.QOS_RELIABLE),
            probe.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag,
                                      itf.QOS_RELIABLE),
        ]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self.stop.is_set():
            rclpy.spin_once(self.probe, timeout_sec=0.02)

    def _on_cmd(self, msg: Float64MultiArray) -> None:
        self.cmds.append((time.monotonic(), np.asarray(msg.data)))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            self.diags.append((st.message, {kv.key: kv.value for kv in st.values}))

    def odom(self, x: float, z: float = -15.0, stamp: float | None = None) -> None:
        t = time.time() if stamp is None else stamp
        self.pub_odom.publish(itf.state_to_odom(t, np.array([x, z, 0.0, 0.0])))

    def mode(self) -> str | None:
        return self.diags[-1][1].get("mode") if self.diags else None

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        for s in self.subs:
            self.probe.destroy_subscription(s)
        for p in (self.pub_odom, self.pub_sea, self.pub_cmd):
            self.probe.destroy_publisher(p)


@pytest.fixture
def harness(probe):
    h = Harness(probe)
    yield h
    h.close()


def _wait_listening(h: Harness, node: str) -> None:
    assert wait_until(lambda: h.pub_odom.get_subscription_count() > 0
                      and any(i.node_name == node for i in
                              h.probe.get_subscriptions_info_by_topic("/odom")), 20)


def test_the_first_command_waits_for_a_reader_besides_the_recorder(procs, harness, probe):
    from visualization_msgs.msg import MarkerArray

    # The harness's node plays the recorder (named in wait_for_nodes: it reads every
    # output); no plant reads the commands yet.
    extra = [probe.create_subscription(Float64MultiArray, "/controller/status",
                                       lambda _m: None, itf.QOS_RELIABLE),
             probe.create_subscription(MarkerArray, "/controller/markers", lambda _m: None,
                                       itf.QOS_RELIABLE)]
    proc = procs.node("pd_node", "-p", f"wait_for_nodes:=[{probe.get_name()}]")

    def fresh_odometry_then(check):  # fresh odometry: a stale one is answered with zero
        def poll() -> bool:
            harness.odom(1.0)
            time.sleep(0.15)
            return check()
        return poll

    try:
        _wait_listening(harness, "pd_node")
        assert wait_until(fresh_odometry_then(
            lambda: "a reader of /thrusters/cmd" in log_text(proc)), 20), log_text(proc)
        assert not harness.cmds
        plant = rclpy.create_node("late_plant")  # a plant that joins late: now it starts
        sub = plant.create_subscription(Float64MultiArray, "/thrusters/cmd", lambda _m: None,
                                        itf.QOS_RELIABLE)
        try:
            assert wait_until(fresh_odometry_then(lambda: bool(harness.cmds)), 20), \
                log_text(proc)
        finally:
            plant.destroy_subscription(sub)
            plant.destroy_node()
    finally:
        for e in extra:
            probe.destroy_subscription(e)
    assert np.abs(harness.cmds[0][1]).max() > 0.5  # PD's answer to the odometry 1 m off
    assert Procs.stop(proc) == 0


def test_bad_odometry_gives_zero_thrust_then_recovers(procs, harness):
    proc = procs.node("pd_node")
    _wait_listening(harness, "pd_node")
    harness.odom(1.0)
    assert wait_until(lambda: harness.cmds, 10)
    assert np.abs(harness.cmds[-1][1]).max() > 0.5  # 1 m off: PD pushes
    for bad in (math.nan, 80.0):  # NaN, then far out of bounds
        time.sleep(0.25)
        n = len(harness.cmds)
        harness.odom(bad)
        assert wait_until(lambda n=n: len(harness.cmds) > n and harness.mode() == "zero-thrust",
                          10), log_text(proc)
        assert np.all(harness.cmds[-1][1] == 0)
    time.sleep(0.25)
    harness.odom(0.5)
    assert wait_until(lambda: harness.mode() == "normal", 10)
    assert np.abs(harness.cmds[-1][1]).max() > 0
    assert int(harness.diags[-1][1]["rejected_odometry"]) == 2
    assert "recovered" in log_text(proc)
    assert Procs.stop(proc) == 0


def test_stale_odometry_gives_zero_thrust_every_tick(procs, harness):
    proc = procs.node("pd_node", "-p", "max_odom_age_s:=0.5")
    _wait_listening(harness, "pd_node")
    harness.odom(1.0)
    assert wait_until(lambda: harness.mode() == "zero-thrust", 10), log_text(proc)
    start = len(harness.cmds)
    time.sleep(1.0)
    zeros = [c for _, c in harness.cmds[start:]]
    assert len(zeros) >= 4 and all(np.all(c == 0) for c in zeros)  # 5 Hz, none skipped
    harness.odom(1.0)
    assert wait_until(lambda: harness.mode() == "normal", 10)
    assert Procs.stop(proc) == 0


@contextmanager
def _odometry_stream(h: Harness, x: float = 0.3) -> Iterator[None]:
    """Odometry at 5 Hz, ``x`` m off station, while the block runs."""
    stop = threading.Event()

    def stream() -> None:
        while not stop.is_set():
            h.odom(x)
            time.sleep(0.2)

    feeder = threading.Thread(target=stream, daemon=True)
    feeder.start()
    try:
        yield
    finally:
        stop.set()
        feeder.join()


def test_stale_spectrum_falls_back_to_pd_and_recovers(procs, harness):
    proc = procs.node("mpc_node", "-p", "max_spectrum_age_s:=1.0", "-p", "horizon_s:=2.0")
    _wait_listening(harness, "mpc_node")
    harness.pub_sea.publish(itf.spectrum_to_msg(table2_sea()))
    with _odometry_stream(harness):
        assert wait_until(lambda: harness.mode() == "normal", 30), log_text(proc)
        assert wait_until(lambda: harness.mode() == "fallback-pd", 10), log_text(proc)
        assert "wave spectrum is" in harness.diags[-1][0]
        harness.pub_sea.publish(itf.spectrum_to_msg(table2_sea()))
        assert wait_until(lambda: harness.mode() == "normal", 10)
    assert int(harness.diags[-1][1]["fallback_ticks"]) > 0
    assert Procs.stop(proc) == 0


def test_mpc_holds_its_first_command_for_a_late_spectrum(procs, harness):
    proc = procs.node("mpc_node", "-p", "spectrum_wait_s:=30.0", "-p", "horizon_s:=2.0")
    _wait_listening(harness, "mpc_node")
    with _odometry_stream(harness):
        time.sleep(1.5)
        assert not harness.cmds, "commanded before the spectrum came"
        harness.pub_sea.publish(itf.spectrum_to_msg(table2_sea()))
        assert wait_until(lambda: harness.cmds and harness.mode() == "normal", 30), \
            log_text(proc)
    assert int(harness.diags[-1][1]["fallback_ticks"]) == 0
    assert Procs.stop(proc) == 0


def test_mpc_without_a_spectrum_falls_back_to_pd_after_the_wait(procs, harness):
    proc = procs.node("mpc_node", "-p", "spectrum_wait_s:=1.0", "-p", "horizon_s:=2.0")
    _wait_listening(harness, "mpc_node")
    with _odometry_stream(harness):
        assert wait_until(lambda: harness.cmds, 20), log_text(proc)
        assert wait_until(lambda: harness.mode() == "fallback-pd", 10), log_text(proc)
    assert "no wave spectrum yet" in harness.diags[-1][0]
    assert np.abs(harness.cmds[-1][1]).max() > 0  # PD pushes back to station
    assert Procs.stop(proc) == 0


def test_runtime_gain_change_applies_at_the_next_tick(procs, harness, probe):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    proc = procs.node("pd_node")
    _wait_listening(harness, "pd_node")
    harness.odom(-0.1)  # kp_x * 0.1 + kd_x * 0.1 (first step: de = e) = 0.41 with paper gains
    assert wait_until(lambda: harness.cmds, 10)
    before = harness.cmds[-1][1][0]
    client = probe.create_client(SetParameters, "/pd_node/set_parameters")
    try:
        assert client.wait_for_service(timeout_sec=20)
        req = SetParameters.Request(parameters=[Parameter(
            name="kp_x", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                              double_value=5.0))])
        fut = client.call_async(req)
        assert wait_until(fut.done, 20) and fut.result().results[0].successful
    finally:
        probe.destroy_client(client)
    time.sleep(0.25)
    n = len(harness.cmds)
    harness.odom(-0.1)
    assert wait_until(lambda: len(harness.cmds) > n, 10)
    after = harness.cmds[-1][1][0]
    assert before == pytest.approx(0.41, abs=1e-9)
    assert after == pytest.approx(0.5, abs=1e-9)  # 5.0 * 0.1 + 2.7 * 0 (same error)
    assert Procs.stop(proc) == 0


def test_plant_clamps_or_rejects_bad_commands_and_never_crashes(procs, harness, tmp_path):
    stats = tmp_path / "stats.json"
    spectrum = procs.node("wave_spectrum_node")
    plant = procs.node("plant_node", "-p", "mode:=realtime", "-p", "duration_s:=4.0", "-p",
                       "command_timeout_s:=0.5", "-p", f"stats_file:={stats}", "-p",
                       "armed_at_start:=true", "-p",
                       f"command_publishers:=['{harness.probe.get_name()}']")
    got: list[Odometry] = []
    sub = harness.probe.create_subscription(Odometry, "/odom", got.append, itf.QOS_RELIABLE)
    try:
        # The waiting sample reaches a subscriber that joins late (it is sent again for it).
        assert wait_until(lambda: len(got) >= 1, 20), log_text(plant)
        for data in ([0.1] * 5, [3.0, 0, 0, 0, 0, 0], [math.nan] * 6, [0.2] * 6):
            harness.pub_cmd.publish(Float64MultiArray(data=data))
            time.sleep(0.1)
        assert plant.wait(timeout=30) == 0, log_text(plant)
    finally:
        harness.probe.destroy_subscription(sub)
    text = log_text(plant)
    assert "rejected thruster command: expected 6 thruster commands, got 5" in text
    assert "outside [-1, 1]: clamped" in text
    assert "zero thrust" in text  # the command timeout
    s = json.loads(stats.read_text())
    assert s["steps"] == 20 and s["rejected_commands"] == 2
    Procs.stop(spectrum)


def _stack(procs: Procs, tmp_path: Path, *, plant_args: tuple[str, ...] = (),
           rec_args: tuple[str, ...] = ()) -> tuple:
    spectrum = procs.node("wave_spectrum_node", "-p", "use_sim_time:=true")
    recorder = procs.node("recorder_node", "-p", "use_sim_time:=true", "-p",
                          f"output_dir:={tmp_path}", "-p", "bag_name:=run", *rec_args)
    pd = procs.node("pd_node", "-p", "use_sim_time:=true")
    plant = procs.node("plant_node", "-p", "mode:=realtime", "-p", "command_timeout_s:=0.5",
                       "-p", "duration_s:=0.0", "-p", "wait_for_nodes:=['recorder_node']",
                       "-p", "armed_at_start:=true", *plant_args)
    return spectrum, recorder, pd, plant


def test_killing_the_controller_keeps_the_stack_running_and_a_restart_resumes(procs, probe,
                                                                            tmp_path):
    spectrum, recorder, pd, plant = _stack(procs, tmp_path)
    # Wait for control, not for a fixed time: a loaded machine starts nodes slowly.
    assert wait_until(lambda: "started: station keeping" in log_text(pd), 90), log_text(pd)
    time.sleep(4.0)
    pd.kill()  # SIGKILL: no goodbye
    pd.wait()
    time.sleep(2.0)
    assert plant.poll() is None and recorder.poll() is None
    stamps: list[float] = []  # the restarted controller's ticks (sim time), as the probe hears
    thrust: list[float] = []  # stamps of the plant's applied commands with any thrust
    # (KEEP_ALL readers left on the session's probe would buffer every later run)
    subs = [probe.create_subscription(Float64MultiArray, "/controller/status",
                                      lambda m: stamps.append(float(m.data[0])),
                                      itf.QOS_STREAM),
            probe.create_subscription(Float64MultiArray, "/sim/applied_command",
                                      lambda m: thrust.extend(m.data[:1] if any(m.data[1:7])
                                                              else []), itf.QOS_STREAM)]
    try:
        again = procs.node("pd_node", "-p", "use_sim_time:=true")
        assert wait_until(lambda: "started: station keeping" in log_text(again), 90), \
            log_text(again)

        def resumed() -> bool:
            rclpy.spin_once(probe, timeout_sec=0.05)
            # its ticks over 6 s of sim time (the recorder may hear it seconds after the
            # plant and the probe do, see below), and the plant applying its thrust more
            # than 1 s after its first tick, however slowly a loaded machine steps
            return (len(stamps) > 1 and stamps[-1] - stamps[0] >= 6.0
                    and bool(thrust) and thrust[-1] > stamps[0] + 1.0)

        assert wait_until(resumed, 120), (stamps, thrust[-5:])
    finally:
        for sub in subs:
            probe.destroy_subscription(sub)
    for p in (plant, recorder, spectrum):
        assert Procs.stop(p) == 0, log_text(p)
    run = run_from_bag(tmp_path / "run")
    gaps = np.diff(run.t_s)
    assert run.t_s.size > 40 and gaps.max() < 0.25  # the plant never stopped stepping
    assert "zero thrust" in log_text(plant)  # while no controller was there
    # The controller's ticks by their own stamps (sim time): a command's log time is
    # only the recorder's clock when it took it, which lags on a loaded machine.
    status = decoded(tmp_path / "run", ["/controller/status"])["/controller/status"]
    ticks = np.sort([float(m.data[0]) for _, m in status])
    # Sim time advanced through the controller's absence: a plant that paused without
    # commands would show a tick gap of one step, not seconds.
    k = int(np.argmax(np.diff(ticks)))
    gap = ticks[k + 1] - ticks[k]
    assert gap > 1.5, (gap, ticks[0], ticks[-1], run.t_s[0], run.t_s[-1])
    inside = (run.t_s > ticks[k]) & (run.t_s < ticks[k + 1])
    assert inside.sum() >= gap / 0.2 - 2  # stepped every 0.2 s throughout
    # the bag holds the plant applying the restarted controller's thrust (its publisher
    # ran throughout, so nothing of it is missing)
    applied = run.t_s[:-1][np.any(run.command != 0, axis=1)]
    assert np.any(applied > stamps[0] + 1.0), (stamps[0], applied[-5:])
    # The recorder may hear the restarted controller late: DDS delivers a new volatile
    # writer's samples only once matched (seen: its first 2.5 s missing under load). The
    # bag must say so, per publisher, not lose the count to the restart.
    said = bag_completeness(tmp_path / "run")
    for topic in ("/controller/status", "/thrusters/cmd"):
        assert said[topic]["publishers"] == 2 and said[topic]["lost"] == 0, said[topic]
    heard_first = ticks[k + 1]  # the restarted controller's first tick in the bag
    missed = sum(1 for t in stamps if t < heard_first - 1e-6)
    assert said["/controller/status"]["sent_before_recording"] >= missed, (said, stamps[:3],
                                                                         heard_first)
    if said["/controller/status"]["sent_before_recording"]:
        assert "went out before the recorder matched it" in log_text(recorder)


def test_killing_the_recorder_loses_at_most_the_open_chunk(procs, tmp_path):
    spectrum, recorder, pd, plant = _stack(procs, tmp_path, rec_args=("-p",
                                                                      "flush_period_s:=0.5"))
    assert wait_until(lambda: "recording to" in log_text(recorder), 20)
    assert wait_until(lambda: "started: station keeping" in log_text(pd), 90), log_text(pd)
    time.sleep(5.0)
    recorder.kill()
    recorder.wait()
    for p in (plant, pd, spectrum):
        Procs.stop(p)
    with pytest.raises(Exception, match="repair"):
        bag_topics(tmp_path / "run")  # no summary: the CLI points at the repair path
    report = repair_bag(tmp_path / "run", tmp_path / "fixed")
    odom = decoded(tmp_path / "fixed", ["/odom"])["/odom"]
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in odom])
    assert report.truncated  # SIGKILL: no footer, the repair stopped at the open end
    # 5 Hz odometry for >= 5 s of control before the kill; flushed every 0.5 s, so
    # all but the open chunk is kept (the exact bound is test_recording's
    # test_a_crash_loses_only_what_was_written_after_the_last_flush).
    assert stamps.size >= 20 and stamps.max() - stamps.min() > 3.0
    assert np.all(np.diff(stamps) < 0.25)  # what was kept has no holes


def test_a_child_that_does_not_stop_is_asked_where_it_hangs_then_killed(tmp_path):
    from wave_mpc_ros.app.bringup import Child, stop_children

    # a process that ignores SIGINT, as a node stuck in a call would (and answers for its
    # stacks as every node does)
    code = ("import faulthandler, signal, time, sys; signal.signal(signal.SIGINT, "
            "signal.SIG_IGN); faulthandler.register(signal.SIGUSR1, all_threads=True); "
            "print('ready', flush=True)\ndef stuck():\n    time.sleep(600)\nstuck()")
    log = tmp_path / "stuck.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=fh, stderr=subprocess.STDOUT)
    well_log = tmp_path / "well.log"
    with open(well_log, "wb") as fh:  # one that stops on SIGINT (once it is ready for it)
        well = subprocess.Popen([sys.executable, "-c", "import signal, sys, time; "
                                 "signal.signal(signal.SIGINT, lambda *_: sys.exit(0)); "
                                 "print('ready', flush=True); time.sleep(600)"], stdout=fh)
    try:
        assert wait_until(lambda: "ready" in log.read_text()
                          and "ready" in well_log.read_text(), 60)
        children = [Child("stuck_node", proc, log), Child("fine_node", well, well_log)]
        stop_children(children, timeout_s=1.0)
        assert proc.returncode == -signal.SIGKILL and children[0].killed
        assert well.returncode == 0 and not children[1].killed
        text = log.read_text()
        assert "most recent call first" in text and "in stuck" in text, text
    finally:
        for p in (proc, well):
            if p.poll() is None:
                p.kill()
                p.wait()


def test_sigterm_to_the_bringup_stops_every_child_and_finalises_the_bag(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "wave_mpc_ros.app.cli", "bringup", "--scenario", "pd", "--mode",
         "realtime", "--duration", "120", "--bag-dir", str(tmp_path), "--bag-name", "term",
         "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    try:
        assert wait_until(lambda: (tmp_path / "term" / "logs" / "plant_progress.txt").exists(),
                          60)
        time.sleep(2.0)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, out + err
    assert "interrupted" in out and "Traceback" not in err
    assert (tmp_path / "term" / "metadata.yaml").is_file()
    assert "/odom" in bag_topics(tmp_path / "term")
    left = subprocess.run(["pgrep", "-f", str(tmp_path / "term")], capture_output=True,
                          text=True).stdout.split()
    assert left == [], "child processes were left behind"


def test_malformed_params_files_give_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("pd_node:\n  ros__parameters:\n    kp_x: [1, 2\n")
    node = subprocess.run([sys.executable, "-m", "wave_mpc_ros.nodes.pd_node", "--ros-args",
                           "--params-file", str(bad)], capture_output=True, text=True,
                          timeout=60)
    assert node.returncode != 0 and "Traceback" not in node.stderr
    assert "pd_node: error:" in node.stderr
    cli = subprocess.run([sys.executable, "-m", "wave_mpc_ros.app.cli", "bringup", "--params",
                          str(bad), "--bag-dir", str(tmp_path)], capture_output=True, text=True,
                         timeout=60)
    assert cli.returncode == 2 and "invalid YAML" in cli.stderr and str(bad) in cli.stderr
    assert "Traceback" not in cli.stderr


def test_deadline_overruns_are_counted_and_no_tick_is_skipped(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "wave_mpc_ros.app.cli", "bringup", "--scenario", "mpc", "--duration",
         "4", "--bag-dir", str(tmp_path), "--bag-name", "late", "--quiet", "--set",
         "mpc_node:horizon_s:=10.0", "--set", "mpc_node:time_budget_s:=0.0001"],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, with_logs(proc.stdout + proc.stderr)
    run = run_from_bag(tmp_path / "late")
    assert run.state.shape[0] == 21 and np.all(np.isfinite(run.command))  # every tick answered
    diags = decoded(tmp_path / "late", ["/diagnostics"])["/diagnostics"]
    # the controller's own last report (the plant reports on /diagnostics too)
    mine = [s for _, m in diags for s in m.status if s.name.endswith("mpc_node: station keeping")]
    last = {kv.key: kv.value for kv in mine[-1].values}
    assert int(last["overruns"]) >= 15 and int(last["ticks"]) >= 20


def test_a_node_whose_dds_teardown_hangs_while_holding_the_gil_still_exits():
    """Destroying a node's writers once hung in Fast DDS past the bringup's 15 s, and a
    Python-thread bound did not help (a C call that holds the GIL stops every Python
    thread): the node, stuck in a call that holds the GIL, exits after TEARDOWN_S with
    every thread's stack in its stderr, under the line the bringup looks for."""
    script = ("import ctypes\n"
              "from wave_mpc_ros.nodes import runtime\n"
              "runtime.TEARDOWN_S = 1\n"
              "class Stuck:\n"
              "    def destroy_node(self):\n"
              "        ctypes.PyDLL(None).sleep(60)  # libc sleep, the GIL held\n"
              "runtime._bounded_teardown(Stuck())\n"
              "print('not reached')\n")
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1 and "not reached" not in proc.stdout, proc.stdout + proc.stderr
    assert "Timeout (0:00:01)!" in proc.stderr
    assert "in destroy_node" in proc.stderr  # where it was stuck
    assert time.monotonic() - start < 30


@pytest.mark.parametrize(("code", "line", "hung"), [(1, TEARDOWN_TIMEOUT_LINE, True),
                                                    (2, TEARDOWN_TIMEOUT_LINE, False),
                                                    (1, "Traceback (most recent call last):",
                                                     False)])
def test_the_bringup_tells_a_hung_teardown_from_a_failure(tmp_path, code, line, hung):
    """A node whose teardown ran out (exit 1 under faulthandler's line) did its work: the
    bringup warns of it; any other exit 1 or 2 is a failure."""
    log = tmp_path / "node.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-c", f"import sys; print({line!r}, "
                                 f"file=sys.stderr); sys.exit({code})"], stderr=fh)
        proc.wait(timeout=60)
    assert _teardown_hung(Child("plant_node", proc, log)) is hung


def test_what_another_node_publishes_is_refused_counted_and_survived(procs, harness, probe):
    """A second publisher on /clock (a negative time: rclpy's time source raised on it
    and ended every node) and on the spectrum (a sea of million-metre waves, a broken
    layout): the node refuses each sample, keeps its last good input, counts them on
    /diagnostics and goes on answering."""
    from rosgraph_msgs.msg import Clock

    proc = procs.node("mpc_node", "-p", "use_sim_time:=true")
    pub_clock = probe.create_publisher(Clock, "/clock", 10)
    try:
        assert wait_until(lambda: pub_clock.get_subscription_count() > 0
                          and harness.pub_sea.get_subscription_count() > 0, 30), log_text(proc)
        good = Clock()
        good.clock.sec = 100
        pub_clock.publish(good)
        sea = table2_sea()
        absurd = itf.spectrum_to_msg(sea.with_(height_m=sea.height_m * 1e6))
        broken = itf.spectrum_to_msg(sea)
        broken.layout.data_offset = 0
        bad_clock = Clock()
        bad_clock.clock.sec = -5

        def refused() -> dict[str, str]:
            found = [v for msg, v in harness.diags if msg.endswith("input samples refused")]
            return found[-1] if found else {}

        def lands(topic: str, pub, msg) -> None:
            # One sample at a time (/clock is best-effort of depth 1, rclpy's, and the
            # spectrum latched of depth 1: a burst may reach the node as its last sample),
            # sent again until counted: a writer may match before the node's reader has
            # matched it back, and best-effort drops what is sent meanwhile.
            before = int(refused().get(topic, "0"))

            def counted() -> bool:
                pub.publish(msg)
                return int(refused().get(topic, "0")) > before

            assert wait_until(counted, 20, step=0.5), (topic, refused(), log_text(proc))

        for _ in range(2):
            lands("/clock", pub_clock, bad_clock)
            lands(itf.TOPIC_SPECTRUM, harness.pub_sea, absurd)
            lands(itf.TOPIC_SPECTRUM, harness.pub_sea, broken)
        # A second publisher of valid times: the first one heard owns the clock.
        intruder = rclpy.create_node("clock_intruder")
        pub_other = intruder.create_publisher(Clock, "/clock", 10)
        try:
            assert wait_until(lambda: pub_other.get_subscription_count() > 0, 20)
            later = Clock()
            later.clock.sec = 100_000
            lands("/clock", pub_other, later)
        finally:
            intruder.destroy_publisher(pub_other)
            intruder.destroy_node()
        assert proc.poll() is None, log_text(proc)
        text = log_text(proc)
        assert "refused sample 1 on /clock" in text and "Traceback" not in text
        assert "a sample from a second publisher of the clock" in text
        assert "beyond any real sea" in text  # the sea's refusal says why
        harness.pub_sea.publish(itf.spectrum_to_msg(sea))  # a good sea is still taken
        assert wait_until(lambda: "solver primed on the sea" in log_text(proc), 20), \
            log_text(proc)
    finally:
        probe.destroy_publisher(pub_clock)
    assert Procs.stop(proc) == 0
