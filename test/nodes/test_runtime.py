"""nodes.runtime in one process: draining subscriptions and the executor each node spins in."""

from __future__ import annotations

import os
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from wave_mpc_ros.nodes import interfaces as itf  # noqa: E402
from wave_mpc_ros.nodes.params import ParameterError  # noqa: E402
from wave_mpc_ros.nodes.runtime import EXECUTOR_ENV, StackNode, make_executor  # noqa: E402


@pytest.fixture
def node():
    """A StackNode of its own context (a participant new for this test), not spun."""
    context = rclpy.Context()
    rclpy.init(context=context)
    n = StackNode(f"test_runtime_{os.getpid()}_{time.monotonic_ns()}", context=context)
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("executor_kind", ["single", "events"])
def test_a_draining_subscription_hands_over_bursts_longer_than_its_limit_whole_and_in_order(
        node, executor_kind):
    topic = f"drain_{os.getpid()}_{time.monotonic_ns()}"
    values: list[float] = []
    sequences: list[int] = []
    node.create_draining_subscription(Float64MultiArray, topic,
                                      lambda msg: values.append(msg.data[0]),
                                      itf.QOS_STREAM, limit=7)
    node.create_draining_subscription(
        Float64MultiArray, topic,
        lambda data, info: sequences.append(info["publication_sequence_number"]),
        itf.QOS_STREAM, raw=True, with_info=True, limit=7)
    pub = node.create_publisher(Float64MultiArray, topic, itf.QOS_STREAM)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    for i in range(100):  # queued before anyone spins: bursts of 7 per wake-up
        pub.publish(Float64MultiArray(data=[float(i)]))
    if executor_kind == "events":
        executor = make_executor(node)  # the with-info one is a waitable: no fallback
        assert not isinstance(executor, SingleThreadedExecutor)
    else:
        executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    while (len(values) < 100 or len(sequences) < 100) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    executor.remove_node(node)
    assert values == [float(i) for i in range(100)]
    assert len(sequences) == 100
    assert sequences == list(range(sequences[0], sequences[0] + 100))


def test_nodes_spin_in_the_events_executor_unless_a_callback_takes_message_info(
        node, monkeypatch):
    from rclpy.experimental import EventsExecutor

    events = type(EventsExecutor(context=node.context))
    node.create_subscription(Float64MultiArray, "plain", lambda msg: None, itf.QOS_STREAM)
    assert isinstance(make_executor(node), events)
    monkeypatch.setenv(EXECUTOR_ENV, "single")
    assert isinstance(make_executor(node), SingleThreadedExecutor)
    monkeypatch.setenv(EXECUTOR_ENV, "fast")
    with pytest.raises(ParameterError, match=EXECUTOR_ENV):
        make_executor(node)
    monkeypatch.delenv(EXECUTOR_ENV)
    node.create_draining_subscription(Float64MultiArray, "drained_with_info",
                                      lambda msg, info: None, itf.QOS_STREAM, with_info=True)
    assert isinstance(make_executor(node), events)
    node.create_subscription(Float64MultiArray, "with_info", lambda msg, info: None,
                             itf.QOS_STREAM)
    assert isinstance(make_executor(node), SingleThreadedExecutor)


def test_a_with_info_subscription_is_in_the_graph_under_its_resolved_name_and_goes_with_its_node(
        node):
    sub = node.create_draining_subscription(Float64MultiArray, "odom", lambda m, i: None,
                                            itf.QOS_STREAM, with_info=True)
    assert sub.topic_name == "/odom"
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not node.get_subscriptions_info_by_topic("/odom"):
        time.sleep(0.05)
    assert [i.node_name for i in node.get_subscriptions_info_by_topic("/odom")] == \
        [node.get_name()]
    assert sub in list(node.waitables)
    node.destroy_node()  # the fixture's second destroy_node is a no-op
    assert sub not in list(node.waitables)
