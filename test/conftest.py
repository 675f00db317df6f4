"""Shared test helpers: where the reference data lives, small seas."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from wave_mpc_ros.app.entry import blas_environment

# One BLAS thread, as every entry point of the package runs (before numpy loads): on a
# busy 2-core machine a second one only spins against the load (measured: a 42 s test
# took 114 s beside two CPU hogs with one thread, 189 s with two).
blas_environment()

import numpy as np  # noqa: E402 - after the BLAS environment

from wave_mpc_ros.core.runs.paper import table2_sea  # noqa: E402
from wave_mpc_ros.core.sea.waves import SeaState  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "test" / "fixtures"
SHARED_DATA = Path(os.environ.get("WAVE_MPC_SHARED_DATA", REPO.parent / "shared" / "data"))
RESULTS = SHARED_DATA / "wavesmpc-results"


def need_shared(*parts: str) -> Path:
    """Path under ../shared/data, or skip the test with the reason."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference data not present: {path} (set WAVE_MPC_SHARED_DATA)")
    return path


@pytest.fixture(scope="session")
def table2() -> SeaState:
    return table2_sea()


@pytest.fixture
def mono_sea() -> SeaState:
    """One 10 s, 2 m wave in 50 m of water."""
    return SeaState.from_components([10.0], [2.0], [0.3], depth_m=50.0)


def load_fixture(name: str) -> np.ndarray:
    return np.loadtxt(FIXTURES / name, delimiter=",")


# ------------------------------------------------------------------ ROS 2 processes

import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402


def pytest_configure(config: pytest.Config) -> None:
    # One DDS domain per test session, discovery kept on this machine: concurrent
    # sessions (and anything else on the host) never see each other's topics. IDs
    # 1-60, inside ROS's safe 0-101 and apart from the benchmarks' 61-100, each
    # held under a lock for the session (wave_mpc_ros.app.domains).
    from wave_mpc_ros.app.domains import claim_domain

    # an xdist worker claims its own (it inherits its controller's): the graph tests
    # look at every node of their domain
    if "ROS_DOMAIN_ID" not in os.environ or "PYTEST_XDIST_WORKER" in os.environ:
        os.environ["ROS_DOMAIN_ID"] = str(claim_domain(range(1, 61)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # A node process that crashes (one buoy_node segfaulted on SIGINT once, with three
    # suites on the 2 cores) leaves the Python stack of every thread in its log.
    os.environ.setdefault("PYTHONFAULTHANDLER", "1")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    # A test that starts nodes or talks DDS is `ros` whatever its module says, so the
    # quick tier (-m "not ros") never starts one.
    for item in items:
        if {"procs", "probe", "graph_probe"} & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.ros)


class Procs:
    """Start node processes; every one is stopped (SIGINT, then SIGKILL) at teardown."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.items: list[tuple[subprocess.Popen, Path]] = []

    def start(self, module: str, *ros_args: str, args: tuple[str, ...] = ()) -> subprocess.Popen:
        log = self.tmp / f"{module.rsplit('.', 1)[-1]}_{len(self.items)}.log"
        cmd = [sys.executable, "-m", module, *args]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        with open(log, "wb") as fh:
            proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        proc.log = log  # type: ignore[attr-defined]
        self.items.append((proc, log))
        return proc

    def node(self, name: str, *ros_args: str) -> subprocess.Popen:
        return self.start(f"wave_mpc_ros.nodes.{name}", *ros_args)

    @staticmethod
    def stop(proc: subprocess.Popen, timeout: float = 10.0) -> int:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        return proc.returncode

    def close(self) -> None:
        for proc, _ in self.items:
            self.stop(proc)
        assert all(p.poll() is not None for p, _ in self.items), "a process was left behind"


@pytest.fixture
def procs(tmp_path: Path):
    p = Procs(tmp_path)
    yield p
    p.close()


def log_text(proc: subprocess.Popen) -> str:
    return Path(proc.log).read_text(errors="replace")  # type: ignore[attr-defined]


def with_logs(text: str, lines: int = 40) -> str:
    """``text`` (a bringup's output) and the tail of every node log it names: a CI
    failure then shows where a node was (the CI machine's files are gone after)."""
    out = [text]
    for path in dict.fromkeys(re.findall(r"\(log: ([^)]+)\)", text)):
        try:
            tail = Path(path).read_text(errors="replace").splitlines()[-lines:]
        except OSError:
            continue
        out.append(f"--- {path} (last {lines} lines) ---\n" + "\n".join(tail))
    return "\n".join(out)


def wait_until(predicate, timeout: float = 15.0, step: float = 0.05) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(step)
    return False


@pytest.fixture(scope="session")
def probe():
    """An in-process rclpy node (spun by the tests that need it) in the session's domain."""
    rclpy = pytest.importorskip("rclpy")
    rclpy.init()
    node = rclpy.create_node("test_probe")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture
def graph_probe():
    """A node of a DDS participant new for this test (its own rclpy context), for
    graph queries and publishing; not spun.

    The session's probe has met every participant of the session, SIGKILLed ones
    too, and twice in loaded CI runs it did not learn of a new bringup's nodes in
    90 s (of the bringup its graph held two recorder_nodes, no other node); a
    recorder started by a test heard nothing from it in 20 s while its publisher
    had matched. A participant as new as the nodes under test has no such history.
    """
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"test_graph_{os.getpid()}_{time.monotonic_ns()}", context=context)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=context)
