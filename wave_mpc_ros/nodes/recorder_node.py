"""recorder_node: record every topic of the run to a rosbag2 MCAP bag (see :mod:`bags`).

Subscribes at once to the stack's documented topics (with their documented
QoS), so a run is recorded from its first message, and discovers every other
topic continually, subscribing to each (raw CDR, no deserialisation) with a
QoS every publisher can serve: reliable and transient-local only when all
publishers offer it, so latched topics are recorded from their first message.
Streams are subscribed KEEP_ALL, so a slow recorder holds its publishers back
(DDS flow control) instead of losing samples. Each message's publication
sequence number is checked per publisher (its GID): a gap is logged at once as
an error, a stream's publisher first heard after its first sample (one started
mid-run, such as a restarted controller, which DDS delivers only once matched)
as a warning, and the bag's ``metadata.yaml`` states per topic how many samples were
recorded, sent before the recorder listened, and lost, summed over publishers
(``custom_data: completeness``), with the samples of each publisher by its
node's name (``by_publisher``: a second publisher of the commands shows there).

A recorder records its own vehicle: the topics in its namespace (every sample,
whoever sent it), and on every other topic (``/diagnostics``, ``/rosout``,
``/parameter_events``, ...) the samples of the nodes in its namespace only, so
stacks in several namespaces of one domain each get a bag of their own. A
sample whose publisher the graph cannot name yet waits for it up to
``UNNAMED_WAIT_S``, then is recorded (kept rather than lost). In the root
namespace the same rule holds with ``/``. Log times are the
node clock (sim time under ``use_sim_time``). Finished chunks are flushed every
``flush_period_s`` of wall time; SIGINT/SIGTERM close the bag cleanly (footer,
summary, ``metadata.yaml``).
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import MessageInfo

from ..bag import topics as stack_topics
from ..bag.bags import (
    DEFAULT_CHUNK_BYTES,
    BagWriter,
    TopicTally,
    default_bag_name,
    qos_profiles_yaml,
)
from .interfaces import documented_topics
from .interfaces import type_name as msg_type_name
from .params import ParameterError, declare_float, declare_int, declare_string, declare_strings
from .runtime import PublisherNames, StackNode, main_for, publisher_gid

#: Longest wait for the graph to name a sample's publisher on a topic outside the
#: recorder's namespace before it is recorded all the same [s, wall].
UNNAMED_WAIT_S = 5.0
#: At the close, how long the graph may take to name what is still held [s, wall].
FINAL_NAME_WAIT_S = 2.0
#: How often a topic with only other vehicles' publishers is looked at again [s, wall].
FOREIGN_RECHECK_S = 2.0


def message_class(type_name: str) -> type | None:
    """The Python class of 'pkg/msg/Type', or None if that package is not installed."""
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        return None


def _keep_all(qos: QoSProfile) -> QoSProfile:
    """``qos`` with KEEP_ALL history: the recorder wants every sample, not the latest.

    Latched topics too: a depth-1 reader keeps only the newest untaken sample, so a
    republish arriving while the recorder is busy replaced the one before it (seen
    under load: 240 of 241 spectra). Durability is kept (late joiners still get the
    last sample)."""
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=max(qos.depth, 1),
                      reliability=qos.reliability, durability=qos.durability)


class RecorderNode(StackNode):
    drains_on_stop = True  # a stop must not lose what DDS has delivered but we have not taken
    batch_s = 0.005  # a lockstep step's samples in one or two wake-ups (KEEP_ALL holds them)

    def __init__(self) -> None:
        super().__init__("recorder_node")
        out_dir = declare_string(self, "output_dir", "bags", "folder the bag folder goes in")
        name = declare_string(self, "bag_name", "", "bag folder name ('' = run_<UTC time>)")
        self.only = set(declare_strings(self, "topics", [], "topics to record (empty = all)"))
        self.exclude = set(declare_strings(self, "exclude", [], "topics never recorded"))
        chunk = declare_int(self, "chunk_bytes", DEFAULT_CHUNK_BYTES, 1024, 64 * 1024 * 1024,
                            "uncompressed chunk size [bytes]")
        flush = declare_float(self, "flush_period_s", 1.0, 0.05, 600.0,
                              "wall time between forced chunk flushes [s]", read_only=True)
        discovery = declare_float(self, "discovery_period_s", 0.2, 0.02, 60.0,
                                  "wall time between topic discoveries [s]", read_only=True)
        self.folder = Path(out_dir) / (name or default_bag_name())
        try:
            self.writer = BagWriter(self.folder, chunk_bytes=chunk)
        except (FileExistsError, OSError) as exc:
            raise ParameterError(f"parameter bag_name: {exc}") from None
        self.subscribed: set[str] = set()
        self.tallies: dict[str, TopicTally] = {}
        self.unknown: set[str] = set()
        self.names = PublisherNames(self)
        ns = self.get_namespace()
        #: topics whose every sample is ours: under our namespace (not the root's)
        self.own_prefix = "" if ns == "/" else ns + "/"
        #: samples outside our namespace whose publisher is not named yet, per publisher in
        #: arrival order: GID -> [(arrival, topic, data, log time, sequence)]
        self.unnamed: dict[bytes, list[tuple[float, str, bytes, int, int | None]]] = {}
        self.tallied: dict[str, tuple[TopicTally, bool]] = {}
        self.foreign: dict[str, float] = {}  # another vehicle's topics: when last looked at
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(discovery, self._discover, clock=steady)
        self.create_timer(discovery, self._name_pending, clock=steady)
        self.create_timer(flush, self.writer.flush, clock=steady)
        self.get_logger().info(f"recording to {self.writer.file}")
        self._subscribe_documented()
        self._discover()

    def _subscribe_documented(self) -> None:
        for rel, (cls, qos) in documented_topics().items():
            if not self._wanted(self.resolve_topic_name(rel)):
                continue
            name = msg_type_name(cls)
            offered = qos_profiles_yaml([{"history": qos.history.value, "depth": qos.depth,
                                          "reliability": qos.reliability.value,
                                          "durability": qos.durability.value}])
            # Recorded under the name it resolves to (a vehicle's /clock is remapped).
            topic = self.resolve_topic_name(rel)
            self.writer.add_topic(topic, name, offered)
            self.create_draining_subscription(
                cls, rel, self._recorder_for(topic, own=not rel.startswith("/")
                                             or self._own(topic)),
                _keep_all(qos), raw=True, with_info=True)
            self.subscribed.add(topic)

    def _own(self, topic: str) -> bool:
        """Whether every sample of ``topic`` is this vehicle's (it is in our namespace)."""
        return bool(self.own_prefix) and topic.startswith(self.own_prefix)

    def _ours(self, topic: str, gid: bytes | None, fresh: bool = False) -> bool | None:
        """Whether a sample outside our namespace is from one of our nodes (None: its
        publisher is not named yet; ``fresh``: ask the graph now)."""
        try:
            name = self.names.name(topic, gid, fresh=fresh)
        except Exception:  # closing: the context may be gone
            name = None
        if name is None:
            return None if gid is not None else True
        return name.rsplit("/", 1)[0] + "/" == (self.own_prefix or "/")

    def _name_pending(self, final: bool = False) -> None:
        """Decide the held samples of each publisher once the graph names it (or it has
        waited ``UNNAMED_WAIT_S``, or ``final``), in their order of arrival."""
        now = time.monotonic()
        deadline = now + FINAL_NAME_WAIT_S
        for gid, items in list(self.unnamed.items()):
            since, topic = items[0][0], items[0][1]
            ours = self._ours(topic, gid, fresh=final)
            # The last decision waits a moment for the graph (the middleware's threads
            # fill it, no spin needed): another vehicle's node that started in the run's
            # last second was kept as ours, unnamed, in 2 of 5 two-vehicle runs.
            while final and ours is None and time.monotonic() < deadline:
                time.sleep(0.05)
                ours = self._ours(topic, gid, fresh=True)
            if ours is None and now - since < UNNAMED_WAIT_S and not final:
                continue
            del self.unnamed[gid]
            if ours is not False and not self.writer.closed:  # kept rather than lost
                for _, t, data, log_ns, sequence in items:
                    self._write(t, data, log_ns, gid, sequence)

    def _wanted(self, topic: str) -> bool:
        return topic not in self.exclude and (not self.only or topic in self.only)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscribed or topic in self.unknown or not self._wanted(topic):
                continue
            if time.monotonic() - self.foreign.get(topic, -FOREIGN_RECHECK_S) < FOREIGN_RECHECK_S:
                continue
            type_name = types[0]
            cls = message_class(type_name)
            if cls is None:
                self.unknown.add(topic)
                self.get_logger().warning(f"not recording {topic}: type {type_name} unknown")
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            own = self._own(topic)
            if not own and not any(i.node_namespace.rstrip("/") + "/" == (self.own_prefix or "/")
                                   for i in infos):
                self.foreign[topic] = time.monotonic()  # another vehicle's, for now
                continue
            profiles = [i.qos_profile for i in infos]
            reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
            latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_ALL, depth=1000,
                reliability=ReliabilityPolicy.RELIABLE if reliable
                else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                else DurabilityPolicy.VOLATILE)
            offered = qos_profiles_yaml(
                {"history": p.history.value, "depth": p.depth,
                 "reliability": p.reliability.value, "durability": p.durability.value,
                 "liveliness": p.liveliness.value} for p in profiles)
            try:
                self.writer.add_topic(topic, type_name, offered)
            except LookupError as exc:
                self.unknown.add(topic)
                self.get_logger().warning(f"not recording {topic}: {exc}")
                continue
            self.create_draining_subscription(cls, topic, self._recorder_for(topic, own=own),
                                              qos, raw=True, with_info=True)
            self.tallies[topic].shared = len(infos) > 1
            self.subscribed.add(topic)

    def _recorder_for(self, topic: str, own: bool):
        """The callback of one topic: ``own``: every sample is ours; else only those of
        our nodes (:meth:`_ours`)."""
        tally = self.tallies.setdefault(topic, TopicTally())
        owed = stack_topics.owed_from_first(topic)
        self.tallied[topic] = (tally, owed)

        def record(data: bytes, info: MessageInfo) -> None:
            if self.writer.closed:
                return
            gid = publisher_gid(info)
            log_ns = self.get_clock().now().nanoseconds
            if not own:
                # behind its own held samples, a publisher's next one waits too (order)
                ours = None if gid in self.unnamed else self._ours(topic, gid)
                if ours is None:
                    self.unnamed.setdefault(gid, []).append(  # type: ignore[arg-type]
                        (time.monotonic(), topic, data, log_ns,
                         info.get("publication_sequence_number")))
                    return
                if not ours:
                    return
            self._write(topic, data, log_ns, gid, info.get("publication_sequence_number"))

        return record

    def _write(self, topic: str, data: bytes, log_ns: int, gid: bytes | None,
               sequence: int | None = None) -> None:
        tally, owed = self.tallied[topic]
        self.writer.write(topic, data, log_ns)
        if gid not in tally.names:
            name = self.names.name(topic, gid)
            if name is not None:
                tally.names[gid] = name
        lost, before = tally.add(sequence, gid)
        if lost:
            self.get_logger().error(f"{topic}: {lost} sample(s) lost before this one "
                                    f"(publisher sequence {sequence})")
        if before and owed:
            # DDS delivers a volatile writer's samples only once it is matched; a
            # publisher that appears mid-run (a restarted controller) can be heard
            # late by the recorder on a loaded machine (seen: 2.5 s)
            self.get_logger().warning(
                f"{topic}: a publisher's first {before} sample(s) went out before the "
                "recorder matched it: not in the bag (metadata.yaml counts them)")

    def activity(self) -> int:
        return sum(t.count for t in self.tallies.values())

    def close(self) -> None:
        self._name_pending(final=True)
        self.writer.close(completeness={t: c.summary() for t, c in self.tallies.items()})
        print(f"recorder_node: bag closed: {self.folder}", flush=True)


main = main_for(RecorderNode)

if __name__ == "__main__":
    main()
