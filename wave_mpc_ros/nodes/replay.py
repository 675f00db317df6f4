"""Play a rosbag2 MCAP bag back onto live topics with its original timing, losing nothing.

Any rosbag2 MCAP bag: each channel gets a publisher of its recorded type with
the recorded reliability and durability, and the raw CDR bytes are published
unchanged at ``log_time`` offsets divided by ``rate``. Topics whose message type
is not installed, or whose recorded definition lays the message out otherwise
than the installed one (a field added or removed since: its bytes would not
decode), are skipped and reported with what differs.

Nothing a reliable subscriber has not acknowledged is dropped: a reliable
topic's publisher is KEEP_ALL, so a slow reader holds the replay back (DDS flow
control) instead of the writer overwriting what it has not delivered; a
publish refused while the writer's history is full is retried, not lost (the
replay then runs behind the bag's timing, and says by how much). At the end it
waits up to ``ack_timeout_s`` for every reliable subscriber's acknowledgement
and reports, per topic, which subscribers there were and whether they
acknowledged everything (DDS tells that per writer, not per reader).
``clock_hz`` > 0 publishes ``/clock`` from the bag time (and then leaves out a
recorded ``/clock``). Before the first message it waits
(``wait_for_subscribers_s``) until every topic's publisher has matched a
subscriber, since DDS delivers nothing published before a match; every
message published on a topic nobody listened to is counted as unheard.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import InvalidTopicNameException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from ..bag.bags import bag_topics, definition_difference, iter_messages
from ..core.errors import InputError
from ..core.yamlio import load_yaml
from .interfaces import QOS_RELIABLE
from .recorder_node import message_class
from .runtime import node_fqn

#: The deepest publisher queue a recorded QoS profile may ask for.
MAX_QOS_DEPTH = 10_000

#: A publish refused for this long in a row (no subscriber taking anything) gives up
#: on that message, which is then reported as not sent [s, wall].
STALL_S = 30.0


def qos_from_offered(offered: str) -> QoSProfile:
    """A subscriber-compatible publisher QoS from rosbag2's offered_qos_profiles text:
    reliable topics KEEP_ALL (nothing unacknowledged is overwritten), best-effort ones
    the recorded depth (at least 10)."""
    reliability, durability, depth = ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, 10
    try:
        profiles = load_yaml(offered, None) or []
    except InputError:
        profiles = []
    if isinstance(profiles, list) and profiles and isinstance(profiles[0], dict):
        p = profiles[0]
        if p.get("reliability") == ReliabilityPolicy.BEST_EFFORT.value:
            reliability = ReliabilityPolicy.BEST_EFFORT
        if p.get("durability") == DurabilityPolicy.TRANSIENT_LOCAL.value:
            durability = DurabilityPolicy.TRANSIENT_LOCAL
        try:
            depth = max(10, int(p.get("depth") or 0))
        except (TypeError, ValueError):
            depth = 10
        depth = min(depth, MAX_QOS_DEPTH)  # a recorded 2^70 is no queue any DDS keeps
    if reliability == ReliabilityPolicy.RELIABLE:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=depth,
                          reliability=reliability, durability=durability)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability)


@dataclass
class ReplayReport:
    published: Counter = field(default_factory=Counter)
    #: Messages published while the topic had no matched subscriber (nobody got them).
    unheard: Counter = field(default_factory=Counter)
    #: Messages a full writer refused for STALL_S in a row: not sent.
    not_sent: Counter = field(default_factory=Counter)
    skipped: dict[str, str] = field(default_factory=dict)
    #: topic -> (its subscribers' nodes, whether every reliable one acknowledged all)
    acknowledged: dict[str, tuple[list[str], bool]] = field(default_factory=dict)
    #: how far behind the bag's timing the replay ended (flow control held it) [s]
    behind_s: float = 0.0
    loops: int = 0
    wall_s: float = 0.0


def replay(bag: str | Path, *, rate: float = 1.0, loop: bool = False,
           topics: Iterable[str] | None = None, clock_hz: float = 0.0,
           wait_for_subscribers_s: float = 5.0, loops_max: int = 0,
           ack_timeout_s: float = 30.0,
           progress: Callable[[int, int], None] | None = None) -> ReplayReport:
    """Publish the bag's messages; returns what was published, skipped and acknowledged.
    ``progress(done, total)``: messages of the current pass."""
    if not rate > 0:
        raise InputError(f"rate must be > 0, got {rate}", field="--rate")
    info = bag_topics(bag)
    wanted = set(topics) if topics else set(info)
    missing = sorted(wanted - set(info))
    if missing:
        raise InputError(f"not in the bag: {', '.join(missing)} (it has "
                         f"{', '.join(sorted(info))})", source=str(bag), field="--topics")
    if clock_hz > 0:
        wanted.discard("/clock")
    report = ReplayReport()
    rclpy.init()
    node = rclpy.create_node("replay")
    try:
        pubs = {}
        for name in sorted(wanted):
            cls = message_class(info[name].type_name)
            if cls is None:
                report.skipped[name] = f"type {info[name].type_name} is not installed"
                continue
            differs = definition_difference(info[name].schema, info[name].type_name) \
                if info[name].schema else ""
            if differs:
                report.skipped[name] = (f"recorded definition differs from the installed "
                                        f"{info[name].type_name} ({differs}): its messages "
                                        "would not decode")
                continue
            try:
                pubs[name] = node.create_publisher(cls, name, qos_from_offered(info[name].qos))
            except (InvalidTopicNameException, ValueError, TypeError) as exc:  # a hostile bag
                report.skipped[name] = f"cannot be published ({' '.join(str(exc).split())})"
        clock_pub = node.create_publisher(ClockMsg, "/clock", QOS_RELIABLE) if clock_hz else None
        if wait_for_subscribers_s > 0:
            deadline = time.monotonic() + wait_for_subscribers_s
            while time.monotonic() < deadline and not all(
                    p.get_subscription_count() > 0 for p in pubs.values()):
                rclpy.spin_once(node, timeout_sec=0.05)
        start = time.monotonic()
        while True:
            _play_once(node, bag, pubs, clock_pub, rate, clock_hz, report, progress,
                       sum(info[t].count for t in pubs))
            report.loops += 1
            if not loop or (loops_max and report.loops >= loops_max):
                break
        # Reliable subscribers acknowledge what they got: wait for that (one deadline).
        deadline = time.monotonic() + ack_timeout_s
        for name, pub in pubs.items():
            acked = pub.wait_for_all_acked(
                Duration(seconds=max(0.0, deadline - time.monotonic())))
            readers = sorted(node_fqn(i.node_namespace, i.node_name)
                             for i in node.get_subscriptions_info_by_topic(pub.topic_name))
            report.acknowledged[name] = (readers, bool(acked))
        report.wall_s = time.monotonic() - start
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return report


def _publish(pub, data: bytes) -> bool:
    """Publish, retrying while the writer's history is full (a reliable reader behind:
    Fast DDS blocks, then refuses); False if it stayed full for STALL_S."""
    since = time.monotonic()
    while True:
        try:
            pub.publish(data)
            return True
        except _rclpy.RCLError:
            if time.monotonic() - since > STALL_S:
                return False


def _play_once(node, bag, pubs, clock_pub, rate, clock_hz, report, progress, total) -> None:
    from builtin_interfaces.msg import Time

    wall0 = time.monotonic()
    bag0: int | None = None
    next_clock = 0.0
    due = wall0
    for done, msg in enumerate(iter_messages(bag, topics=list(pubs)), start=1):
        if bag0 is None:
            bag0 = msg.log_time_ns
        due = wall0 + (msg.log_time_ns - bag0) * 1e-9 / rate
        while True:
            now = time.monotonic()
            if clock_pub is not None and now >= next_clock:
                bag_ns = bag0 + int((now - wall0) * rate * 1e9)
                clock_pub.publish(ClockMsg(clock=Time(sec=bag_ns // 1_000_000_000,
                                                      nanosec=bag_ns % 1_000_000_000)))
                next_clock = now + 1.0 / clock_hz
            if now >= due:
                break
            wait = due - now
            if clock_pub is not None:
                wait = min(wait, max(0.0, next_clock - now))
            time.sleep(min(wait, 0.05))
        pub = pubs[msg.topic]
        if pub.get_subscription_count() == 0:
            report.unheard[msg.topic] += 1
        if _publish(pub, msg.data):
            report.published[msg.topic] += 1
        else:
            report.not_sent[msg.topic] += 1
        if progress is not None:
            progress(done, total)
    report.behind_s = max(report.behind_s, time.monotonic() - due)
