"""Process entry point shared by every node: init, one-line errors, spin, clean shutdown."""

from __future__ import annotations

import difflib
import faulthandler
import functools
import inspect
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import (
    InvalidHandle,
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
)
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.task import Future
from rclpy.time_source import TimeSource
from rclpy.type_support import check_is_valid_msg_type
from rclpy.waitable import NumberOfEntities, Waitable

from ..core.errors import InputError
from ..core.paths import config_path
from ..core.sea.waves import SeaState
from .interfaces import (
    QOS_STREAM,
    TOPIC_DIAGNOSTICS,
    TOPIC_SPECTRUM_TRUTH,
    MessageError,
    msg_to_spectrum,
)
from .params import ParameterError
from .registry import STACKS_SIGNAL, TEARDOWN_S

#: What a ``/diagnostics`` status of the stack names as its hardware.
HARDWARE_ID = "vLBV300"

#: Names the executor nodes spin in: ``events`` (default; see :func:`make_executor`)
#: or ``single`` (rclpy's SingleThreadedExecutor for every node).
EXECUTOR_ENV = "WAVE_MPC_EXECUTOR"

#: A spin that took this much more wall than CPU time waited [s] (``batch_s``).
BLOCKED_S = 1e-3

#: Most samples one wake-up of a draining subscription handles (then the executor
#: serves the node's other entities before the rest).
DRAIN_LIMIT = 256

#: Refusals are reported on ``/diagnostics`` at most this often [s, wall time].
REFUSALS_PERIOD_S = 1.0

STARTUP_ERRORS = (InvalidParameterValueException, InvalidParameterTypeException,
                  ParameterException, ParameterError, InputError)


def node_fqn(namespace: str, name: str) -> str:
    """``/ns/name`` from a graph entry's namespace and name (``/name`` in the root)."""
    return f"{namespace.rstrip('/')}/{name}"


#: The node name the graph gives an endpoint whose node it has not heard of yet (rmw).
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


def publisher_gid(info: object) -> bytes | None:
    """The sending writer's GID of a sample's ``MessageInfo``; None when the rmw gives
    none (all zero)."""
    gid = info.get("publisher_gid") if isinstance(info, dict) else None
    data = bytes(gid.get("data", b"")) if isinstance(gid, dict) else b""
    return data if any(data) else None


class PublisherNames:
    """Who sent a sample: a writer's DDS GID -> its node's fully qualified name.

    The graph learns a writer's node a moment after the writer itself (rmw's
    discovery info), so a GID not yet known is asked again at the next sample;
    None until then.
    """

    def __init__(self, node: Node, retry_s: float = 0.2) -> None:
        self.node, self.retry_s = node, retry_s
        self.names: dict[bytes, str] = {}
        self.asked: dict[bytes, float] = {}  # GID -> when the graph last lacked it

    def name(self, topic: str, gid: bytes | None, fresh: bool = False) -> str | None:
        """The node of ``gid`` (None: not known yet); ``fresh`` asks the graph again now
        rather than at most every ``retry_s``."""
        if gid is None:
            return None
        known = self.names.get(gid)
        now = time.monotonic()
        if known is None and (fresh or now - self.asked.get(gid, -math.inf) >= self.retry_s):
            self.asked[gid] = now
            for i in self.node.get_publishers_info_by_topic(topic):
                if i.node_name and i.node_name != UNKNOWN_NODE:
                    self.names[bytes(i.endpoint_gid)] = node_fqn(i.node_namespace, i.node_name)
            known = self.names.get(gid)
        return known


class StartupWait:
    """A start-up wait of up to ``limit_s`` of wall time, counted from the first time
    the node asks (when it is otherwise ready), not from the node's start: a node
    slow to start on a loaded machine (its solver compiled and primed) had spent
    its 5 s on that, then ran the first ticks without the latched spectrum."""

    def __init__(self, limit_s: float) -> None:
        self.limit_s = limit_s
        self.since: float | None = None

    def waiting(self) -> bool:
        now = time.monotonic()
        if self.since is None:
            self.since = now
        return now - self.since < self.limit_s


class Newcomers:
    """Readers of one publisher that joined since its last message (a restarted node).

    A reliable, KEEP_ALL message reaches every reader matched when it was sent; one
    that (re)starts later missed it and, in lockstep, would wait for it forever.
    ``sent()`` notes who got the message; ``joined(now)`` (checked at most every
    ``period_s`` of ``now``'s clock) tells whether anyone new reads since, so the
    node sends it again to them only, never to everyone (a repeat puts one stamp
    twice in the bag).
    """

    def __init__(self, node: Node, publisher: Publisher, period_s: float = 1.0) -> None:
        self.node, self.publisher, self.period_s = node, publisher, period_s
        self.readers: set[bytes] = set()
        self.checked = -math.inf
        #: a reader was in the graph but not matched when the message went out: it
        #: may have missed it, and will not show as new (the buoy missed the plant's
        #: first clock so, then the run's first step waited for the command timeout)
        self.unsure = False

    def _now_readers(self) -> set[bytes]:
        return {bytes(i.endpoint_gid) for i in
                self.node.get_subscriptions_info_by_topic(self.publisher.topic_name)}

    def sent(self, now: float) -> None:
        self.readers, self.checked = self._now_readers(), now
        self.unsure = self.publisher.get_subscription_count() < len(self.readers)

    def joined(self, now: float) -> bool:
        if now - self.checked < self.period_s:
            return False
        self.checked = now
        readers = self._now_readers()
        if self.publisher.get_subscription_count() < len(readers):
            return False  # one is in the graph but not matched yet: a repeat would miss it
        new = bool(readers - self.readers) or self.unsure
        self.readers, self.unsure = readers, False
        return new


class InfoSubscription(Waitable[list[tuple[Any, Any]]]):
    """A subscription whose callback takes the ``MessageInfo`` too (the sender's GID
    and sequence number), as a :class:`~rclpy.waitable.Waitable` of its own: rclpy's
    EventsExecutor fails on a subscription callback that takes one (Kilted: "SystemError:
    null argument to internal routine") but serves waitables, so a node that needs
    the info (the plant, the recorder) still spins in it. Each wake-up takes every
    sample queued, up to ``limit``, in arrival order. The QoS event handlers are
    rclpy's own (an incompatible publisher is logged as for ``create_subscription``).
    Not in ``node.subscriptions``: ``node.destroy_node()`` of a :class:`StackNode`
    destroys it."""

    def __init__(self, node: Node, msg_type: type, topic: str,
                 callback: Callable[[Any, Any], None], qos: QoSProfile, *, raw: bool = False,
                 limit: int = DRAIN_LIMIT) -> None:
        super().__init__(node.default_callback_group)
        check_is_valid_msg_type(msg_type)
        try:
            with node.handle:
                self.handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                                  qos.get_c_qos_profile())
        except ValueError:
            node._validate_topic_or_service_name(topic)  # the message rclpy gives
            raise
        self.node, self.msg_type, self.raw, self.limit = node, msg_type, raw, limit
        self.callback = callback
        self.index = 0
        self.event_handlers = SubscriptionEventCallbacks().create_event_handlers(
            node.default_callback_group, self.handle, topic)
        node.add_waitable(self)
        for handler in self.event_handlers:
            node.add_waitable(handler)

    @property
    def topic_name(self) -> str:
        """The topic's fully qualified name (remaps applied)."""
        with self.handle:
            return self.handle.get_topic_name()

    def __enter__(self) -> None:
        self.handle.__enter__()

    def __exit__(self, *exc: object) -> None:
        self.handle.__exit__(*exc)

    def get_num_entities(self) -> NumberOfEntities:
        return NumberOfEntities(num_subs=1)

    def add_to_wait_set(self, wait_set: Any) -> None:
        self.index = wait_set.add_subscription(self.handle)

    def is_ready(self, wait_set: Any) -> bool:
        return wait_set.is_ready("subscription", self.index)

    def take_data(self) -> list[tuple[Any, Any]]:
        taken = []
        try:
            with self.handle:
                for _ in range(self.limit):
                    try:
                        sample = self.handle.take_message(self.msg_type, self.raw)
                    except (InvalidHandle, KeyboardInterrupt):
                        raise
                    except Exception as exc:  # bytes that are not this type
                        refuse = getattr(self.node, "refuse", None)
                        if refuse is None:
                            raise
                        refuse(self.topic_name, exc)
                        continue
                    if sample is None:
                        break
                    taken.append(sample)
        except InvalidHandle:
            pass  # destroyed (the node is closing)
        return taken

    async def execute(self, taken_data: list[tuple[Any, Any]]) -> None:
        for msg, info in taken_data:
            self.callback(msg, info)

    def destroy(self) -> None:
        """Remove it from its node and release its rcl subscription."""
        for waitable in (self, *self.event_handlers):
            if waitable in self.node.waitables:
                self.node.remove_waitable(waitable)
        for handler in self.event_handlers:
            handler.destroy()
        self.handle.destroy_when_not_in_use()


class StackNode(Node):
    """A node of the stack: ``close()`` runs on every exit path; ``done`` ends the spin.

    A class with ``drains_on_stop = True`` (the recorder), on SIGINT/SIGTERM, keeps
    spinning until nothing more arrives (``activity()`` stops changing), so what
    publishers had delivered before the stop is still handled, and only then closes.
    """

    drains_on_stop = False
    #: > 0: after a wait that blocked, sleep this long [s] before the next one, so that
    #: a burst of samples over many topics (a lockstep step's) is taken in one or two
    #: wake-ups of the SingleThreadedExecutor, not one per sample; for a node off the
    #: control loop's critical path (the recorder), whose samples queue meanwhile
    batch_s = 0.0

    def __init__(self, name: str, **kwargs: object) -> None:
        #: Samples refused by topic (:meth:`refuse`); set before rclpy's own subscriptions.
        self.refused: dict[str, int] = {}
        self._refusals_pub: Publisher | None = None
        self._refusals_sent: dict[str, int] = {}
        self._refusal_kinds: set[tuple[str, str]] = set()
        super().__init__(name, **kwargs)  # type: ignore[arg-type]
        self.done: Future[int] = Future()
        self.exit_code = 0

    def create_subscription(self, msg_type: Any, topic: str, callback: Callable[..., Any],
                            qos_profile: QoSProfile | int, **kwargs: Any) -> Subscription:
        """rclpy's, with the callback guarded: whatever one sample makes it raise is
        refused (:meth:`refuse`), never the node's end. rclpy's own ``/clock``
        subscription comes through here too (its time source raised on a negative
        time and ended every node of the stack), and takes the clock of one
        publisher only (:meth:`_clock_of_its_owner`)."""
        if isinstance(getattr(callback, "__self__", None), TimeSource):
            qos = qos_profile if isinstance(qos_profile, QoSProfile) else \
                QoSProfile(depth=qos_profile)
            sub = InfoSubscription(self, msg_type, topic, callback, qos)
            sub.callback = self._clock_of_its_owner(sub, callback)
            return sub  # type: ignore[return-value]
        return super().create_subscription(msg_type, topic, self.guarded(topic, callback),
                                           qos_profile, **kwargs)

    def destroy_subscription(self, subscription: Any) -> bool:
        if isinstance(subscription, InfoSubscription):  # the clock's (use_sim_time off)
            subscription.destroy()
            return True
        return super().destroy_subscription(subscription)

    def _clock_of_its_owner(self, sub: InfoSubscription, set_time: Callable[[Any], None]
                            ) -> Callable[[Any, Any], None]:
        """The time source's callback, for one publisher's samples: the first heard
        owns the clock (a lockstep plant, a replay); another's are refused and
        counted (a second publisher's times moved every node's time, the run's
        result with it), until the owner has left the graph (a restarted plant:
        the next publisher heard owns it then)."""
        owner: list[bytes | None] = [None]
        topic = sub.topic_name  # remapped (a vehicle's own clock in a namespace)
        set_time = self.guarded(topic, set_time)

        def on_clock(msg: Any, info: Any) -> None:
            gid = publisher_gid(info)
            if owner[0] is None or gid == owner[0]:
                owner[0] = gid
                set_time(msg)
                return
            alive = {bytes(i.endpoint_gid) for i in self.get_publishers_info_by_topic(topic)}
            if owner[0] not in alive:
                self.get_logger().info(f"{topic}: its publisher changed (the last one left)")
                owner[0] = gid
                set_time(msg)
                return
            self.refuse(topic, "a sample from a second publisher of the clock (the first "
                        "one heard owns it)")

        return self.guarded(topic, on_clock)

    def guarded(self, topic: str, callback: Callable[..., Any]) -> Callable[..., Any]:
        """``callback`` that refuses (:meth:`refuse`) a sample it raises on."""
        if getattr(callback, "_refuses_for", None) is self:
            return callback

        @functools.wraps(callback)  # the signature rclpy inspects is the callback's
        def guarded(*args: Any) -> Any:
            try:
                return callback(*args)
            except (KeyboardInterrupt, InvalidHandle):
                raise
            except Exception as exc:
                self.refuse(topic, exc)
                return None

        guarded._refuses_for = self  # type: ignore[attr-defined]
        return guarded

    def refuse(self, topic: str, reason: object) -> None:
        """Refuse one input sample of ``topic``: the node keeps its last good input,
        logs the first refusal of each kind per topic (and the 10th, 100th, ...), counts
        it on ``/diagnostics`` (a WARN status "refused input", a count per topic, at
        most every :data:`REFUSALS_PERIOD_S`)."""
        n = self.refused[topic] = self.refused.get(topic, 0) + 1
        kind = (topic, type(reason).__name__ if isinstance(reason, BaseException)
                else str(reason))
        first = kind not in self._refusal_kinds
        self._refusal_kinds.add(kind)
        if first or math.log10(n).is_integer():
            self.get_logger().warning(f"refused sample {n} on {topic}: "
                                      f"{' '.join(str(reason).split())[:300]} (the last good "
                                      "input is kept; counted on /diagnostics)")
        if self._refusals_pub is None:
            try:
                self._refusals_pub = self.create_publisher(DiagnosticArray,
                                                           TOPIC_DIAGNOSTICS, QOS_STREAM)
                self.create_timer(REFUSALS_PERIOD_S, self._report_refusals,
                                  clock=Clock(clock_type=ClockType.STEADY_TIME))
            except Exception:  # pragma: no cover - a node closing: the log line stands
                return
            self._report_refusals()

    def _report_refusals(self) -> None:
        if self._refusals_pub is None or self.refused == self._refusals_sent:
            return
        self._refusals_sent = dict(self.refused)
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(
            level=DiagnosticStatus.WARN, name=self.status_name("refused input"),
            message=f"{sum(self.refused.values())} input samples refused",
            hardware_id=self.hardware_id(),
            values=[KeyValue(key=t, value=str(n)) for t, n in sorted(self.refused.items())])]
        self._refusals_pub.publish(msg)

    def finish(self, code: int = 0) -> None:
        """Stop spinning and exit the process with ``code``."""
        self.exit_code = code
        if not self.done.done():
            self.done.set_result(code)

    def close(self) -> None:
        """Release resources (files); must not need a live ROS context."""

    def create_draining_subscription(
            self, msg_type: type, topic: str, callback: Callable[..., None],
            qos: QoSProfile, *, raw: bool = False, with_info: bool = False,
            limit: int = DRAIN_LIMIT) -> Subscription | InfoSubscription:
        """``create_subscription`` whose wake-up handles every sample already queued
        (up to ``limit``), not just one; ``callback(msg)``, or ``callback(msg, info)``
        with ``with_info`` (the ``MessageInfo`` dict): then an :class:`InfoSubscription`.

        rclpy's SingleThreadedExecutor takes one sample per subscription per wake-up
        and rebuilds its whole wait set each time (every timer, service and QoS event
        handler of the node, in Python): a lockstep step's burst of 20 IMU samples cost
        20 of those. Arrival order within the topic is kept; a topic's burst is handled
        before the next topic's (what a node must not depend on anyway).
        """
        callback = self.guarded(topic, callback)  # one bad sample does not end the burst
        if with_info:
            return InfoSubscription(self, msg_type, topic, callback, qos, raw=raw, limit=limit)
        sub: Subscription | None = None

        def take_all(msg: Any) -> None:
            assert sub is not None
            for i in range(limit):
                if i:  # the executor took the first; the next only if it will be handled
                    try:
                        with sub.handle:
                            taken = sub.handle.take_message(sub.msg_type, sub.raw)
                    except InvalidHandle:
                        return  # destroyed by the callback (the node is closing)
                    if taken is None:
                        return
                    msg = taken[0]
                callback(msg)

        sub = self.create_subscription(msg_type, topic, take_all, qos, raw=raw)
        return sub

    def destroy_node(self) -> None:
        for waitable in list(self.waitables):
            if isinstance(waitable, InfoSubscription):
                waitable.destroy()
        super().destroy_node()

    def check_overrides(self) -> None:
        """Reject a parameter given to this node that it does not declare (a typo
        such as ``horizon:=3`` for ``horizon_s`` would otherwise be ignored)."""
        unknown = sorted(n for n in self._parameter_overrides
                         if n not in self._parameters and not n.startswith("qos_overrides."))
        if unknown:
            hints = []
            for name in unknown:
                close = difflib.get_close_matches(name, list(self._parameters), n=1)
                hints.append(f"{name}" + (f" (did you mean {close[0]}?)" if close else ""))
            raise ParameterError(f"{self.get_name()} has no parameter {', '.join(hints)}; "
                                 "`wave-mpc describe NODE` lists them")

    def true_sea(self, msg: object) -> SeaState | None:
        """The true sea of a ``wave/spectrum/truth`` message, or None (refused) if bad."""
        try:
            return msg_to_spectrum(msg, "truth")
        except MessageError as exc:
            self.refuse(TOPIC_SPECTRUM_TRUTH, exc)
            return None

    def activity(self) -> int:
        """A counter that grows with every message handled (for the drain)."""
        return 0

    def qualified_node(self, name: str) -> str:
        """A node name as a fully qualified one: absolute as given, relative in this
        node's namespace (``recorder_node`` in ``/rov1`` is ``/rov1/recorder_node``)."""
        return name if name.startswith("/") else node_fqn(self.get_namespace(), name)

    def status_name(self, what: str) -> str:
        """A ``/diagnostics`` status name: this node's fully qualified name and ``what``,
        so the reports of two vehicles in one domain are told apart."""
        return f"{self.get_fully_qualified_name()}: {what}"

    def hardware_id(self) -> str:
        """The vehicle a status is of: the vLBV300, and its namespace if it has one."""
        ns = self.get_namespace()
        return HARDWARE_ID if ns == "/" else f"{HARDWARE_ID} {ns}"

    def outputs_ready(self, publishers: Sequence[Publisher], nodes: Sequence[str]) -> list[str]:
        """What still keeps ``publishers`` from reaching ``nodes``: [] when ready.

        Ready means each named node (fully qualified, :meth:`qualified_node`: a
        ``recorder_node`` of another namespace does not count) subscribes to every
        publisher's topic (the graph) and every subscriber the graph knows of has
        matched the publisher (DDS), so nothing published from now on is lost to a
        late match.
        """
        missing = []
        wanted = [self.qualified_node(n) for n in nodes]
        for pub in publishers:
            infos = self.get_subscriptions_info_by_topic(pub.topic_name)
            names = {node_fqn(i.node_namespace, i.node_name) for i in infos}
            missing += [f"{n} on {pub.topic_name}" for n in wanted if n not in names]
            if pub.get_subscription_count() < len(infos):
                missing.append(f"a match on {pub.topic_name}")
        return missing


def resolve_file(value: str, subdir: str = "") -> Path:
    """A user path: absolute, relative to the working directory, or a shipped config file."""
    path = Path(os.path.expanduser(value))
    if path.is_absolute() or path.exists():
        return path
    for candidate in (value, f"{subdir}/{value}" if subdir else None):
        if candidate:
            try:
                return config_path(candidate)
            except FileNotFoundError:
                pass
    return path  # let the reader report "no such file" on the user's own path


def run_node(factory: Callable[[], StackNode], args: Sequence[str] | None = None) -> int:
    """Run one node in this process until SIGINT/SIGTERM or ``node.finish()``; exit code.

    A stop signal during start-up interrupts it (not a draining node's: see
    ``drains_on_stop``); once the node spins, the first stop signal ends the spin
    between callbacks (then ``close()``), a second one interrupts whatever runs.
    rclpy's own signal handling is off: it shuts the context down from its signal
    thread while a callback may run, the suspect of a stop that hung once in CI (not
    reproduced here); this way the shutdown runs on the main thread, in order.
    """
    prog = Path(sys.argv[0]).stem  # 'plant_node' for the console script and for -m
    # A supervisor about to kill us for not stopping asks first where we are stuck.
    faulthandler.register(STACKS_SIGNAL, all_threads=True)
    stop = threading.Event()
    drains = bool(getattr(factory, "drains_on_stop", False))
    # A first signal does not interrupt a node that drains (the recorder): stopped while
    # starting, it still starts, drains and closes (its bag is written).
    _on_stop_signals(stop if drains else None)
    try:
        rclpy.init(args=list(args) if args is not None else None,
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    node: StackNode | None = None
    refused: int | None = None  # the exit code of a node that refused to start
    try:
        # Created inside the try: a SIGINT during start-up still shuts down cleanly.
        node = factory()
        node.check_overrides()
        _on_stop_signals(stop)
        _spin(node, stop, drain=drains)
    except STARTUP_ERRORS as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        refused = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()  # files first: what the node owes is written whatever DDS does
        # DDS teardown, bounded: a writer's destruction once hung a node past the
        # bringup's 15 s (in Fast DDS's delete, CI, both cores busy).
        # (stopped during start-up, before a node existed: a clean stop)
        code = refused if refused is not None else node.exit_code if node is not None else 0
        _bounded_teardown(node)
    return code


def _bounded_teardown(node: StackNode | None) -> None:
    """Destroy ``node`` and shut the context down; if that takes more than
    :data:`~.registry.TEARDOWN_S`, write every thread's stack to stderr and exit 1.

    The watchdog is faulthandler's C thread: a Python thread cannot run while a stuck
    call holds the GIL, as a C extension's may (with a Python-thread bound here the
    predictor was still killed 15 s after SIGINT in CI). The node's files are closed
    before this."""
    faulthandler.dump_traceback_later(TEARDOWN_S, exit=True)
    try:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        faulthandler.cancel_dump_traceback_later()


def _on_stop_signals(stop: threading.Event | None) -> None:
    """SIGINT/SIGTERM set ``stop`` (a second one, or any with None, raises KeyboardInterrupt)."""

    def handler(signum: int, _frame: object) -> None:
        if stop is None or stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def _takes_info(callback: Callable[..., object]) -> bool:
    """Whether a subscription callback takes a ``MessageInfo`` too (as rclpy tells it)."""
    try:
        inspect.signature(callback).bind(object())
    except TypeError:
        return True
    return False


def make_executor(node: Node) -> Executor:
    """rclpy's EventsExecutor, unless the node has a subscription whose callback takes
    a ``MessageInfo`` (Kilted's fails on those: "SystemError: null argument to
    internal routine") or :data:`EXECUTOR_ENV` is ``single``: then the
    SingleThreadedExecutor.

    The EventsExecutor dispatches in C++; the SingleThreadedExecutor rebuilds its
    wait set in Python at every wake-up, every timer, service and QoS event handler
    of the node, which was most of a lockstep estimator's CPU time
    (``benchmarks/stack_lockstep.py``)."""
    choice = os.environ.get(EXECUTOR_ENV, "events")
    if choice not in ("events", "single"):
        raise ParameterError(f"{EXECUTOR_ENV}={choice!r}: use events or single")
    if choice == "events" and not any(_takes_info(s.callback) for s in node.subscriptions):
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # an rclpy before Kilted's
            pass
        else:
            return EventsExecutor(context=node.context)
    return SingleThreadedExecutor(context=node.context)


def _spin(node: StackNode, stop: threading.Event, drain: bool, quiet_s: float = 0.5,
          limit_s: float = 10.0) -> None:
    """Spin until ``node.done`` or ``stop``; with ``drain``, then until ``quiet_s`` pass with
    no message handled (at most ``limit_s``). Every wait is short so that a stop signal's
    Python handler runs (it cannot while rcl waits). A node with ``batch_s`` sleeps that
    long after each wait that blocked (see :attr:`StackNode.batch_s`)."""
    executor = make_executor(node)
    executor.add_node(node)
    while not stop.is_set() and not node.done.done():
        wall, cpu = time.monotonic(), time.thread_time()
        executor.spin_once(timeout_sec=0.1)
        if node.batch_s and (time.monotonic() - wall) - (time.thread_time() - cpu) > BLOCKED_S:
            time.sleep(node.batch_s)
    if drain:
        last, quiet_since = node.activity(), time.monotonic()
        deadline = time.monotonic() + limit_s
        while time.monotonic() - quiet_since < quiet_s and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if node.activity() != last:
                last, quiet_since = node.activity(), time.monotonic()
    executor.remove_node(node)


def main_for(factory: Callable[[], StackNode]) -> Callable[[], None]:
    """A console-script ``main`` for a node class."""

    def main() -> None:
        sys.exit(run_node(factory))

    return main
