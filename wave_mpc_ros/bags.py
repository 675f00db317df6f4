"""rosbag2-compatible MCAP bags without a ROS runtime: write, read, turn a run into arrays.

A bag is a folder ``<name>/`` holding ``<name>_0.mcap`` and ``metadata.yaml``,
as ``ros2 bag record -s mcap`` writes it: profile ``ros2``, one schema per type
with encoding ``ros2msg`` and the full message definition (the type's ``.msg``
text followed by each dependency after an empty line, a line of 80 ``=`` and
``MSG: pkg/Type``, byte for byte as rosbag2 writes it),
CDR message data, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, and the rosbag2 metadata both as ``metadata.yaml`` and as
an MCAP metadata record named ``rosbag2``. Chunks are LZ4-compressed and each
finished chunk is flushed to the OS, so a crash loses at most the open chunk.
"""

from __future__ import annotations

import json
import os
import re
import struct
import sys
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from . import __version__, topics
from .core.atomic import write_text_atomic
from .core.constants import TARGET_XZ
from .core.errors import InputError
from .core.simulation import SimResult
from .core.vehicle import TABLE_I, thrusters_to_axis_efforts

SEPARATOR = "=" * 80
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
DEFAULT_CHUNK_BYTES = 256 * 1024
#: What the mcap parser raises on damaged or foreign bytes (it is not only McapError).
PARSE_ERRORS = (McapError, OSError, ValueError, EOFError, struct.error, KeyError, IndexError,
                UnicodeDecodeError)
REPAIR_HINT = "; if its recording was cut short, `wave-mpc bag repair` recovers what it holds"


# ------------------------------------------------------------------ definitions


def _prefixes() -> list[Path]:
    out = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    out.append(Path(sys.prefix))
    return out


def _interface_file(pkg: str, name: str, suffix: str) -> Path | None:
    for prefix in _prefixes():
        path = prefix / "share" / pkg / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    return None


def _split_type(type_name: str) -> tuple[str, str]:
    """'std_msgs/msg/Header' or 'std_msgs/Header' -> ('std_msgs', 'Header')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a message type name: {type_name!r}")


def _dependencies(text: str, pkg: str) -> list[str]:
    """Non-primitive field types of a .msg text, as 'pkg/Type', in order."""
    deps = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]
        if "=" in line.split(None, 1)[-1] and token in PRIMITIVES:
            continue  # constant
        base = re.sub(r"\[.*\]$", "", token)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        if base == "Header":
            base = "std_msgs/Header"
        elif "/" not in base:
            base = f"{pkg}/{base}"
        dep_pkg, dep_name = _split_type(base)
        deps.append(f"{dep_pkg}/{dep_name}")
    return deps


def _with_newline(text: str) -> str:
    return text if text.endswith("\n") else text + "\n"


@cache
def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema text of a type (with its dependencies), from the .msg files."""
    pkg, name = _split_type(type_name)
    root = _interface_file(pkg, name, ".msg")
    if root is None:
        raise LookupError(f"no .msg file for {type_name} under {', '.join(map(str, _prefixes()))}")
    text = root.read_text()
    parts = [_with_newline(text)]
    seen = {f"{pkg}/{name}"}
    stack = list(reversed(_dependencies(text, pkg)))
    while stack:
        dep = stack.pop()
        if dep in seen:
            continue
        seen.add(dep)
        dpkg, dname = _split_type(dep)
        path = _interface_file(dpkg, dname, ".msg")
        if path is None:
            raise LookupError(f"no .msg file for {dep} (needed by {type_name})")
        dtext = path.read_text()
        parts.append(f"\n{SEPARATOR}\nMSG: {dep}\n{_with_newline(dtext)}")
        stack.extend(reversed(_dependencies(dtext, dpkg)))
    return "".join(parts)


@cache
def type_hash(type_name: str) -> str:
    """RIHS01 type hash from the installed type description, '' if unknown."""
    pkg, name = _split_type(type_name)
    path = _interface_file(pkg, name, ".json")
    if path is None:
        return ""
    try:
        hashes = json.loads(path.read_text()).get("type_hashes", [])
    except (OSError, ValueError):
        return ""
    full = f"{pkg}/msg/{name}"
    return next((h["hash_string"] for h in hashes if h.get("type_name") == full), "")


# ------------------------------------------------------------------ writing


def default_bag_name(prefix: str = "run") -> str:
    """A timestamped bag folder name, ``run_YYYYmmdd_HHMMSS`` (UTC)."""
    return f"{prefix}_{datetime.now(UTC).strftime('%Y%m%d_%H%M%S')}"


@dataclass
class _Topic:
    channel_id: int
    type_name: str
    qos: str
    count: int = 0


class BagWriter:
    """Write one rosbag2 MCAP bag folder; ``close()`` finalises it (footer, metadata.yaml)."""

    def __init__(self, folder: str | os.PathLike[str], *,
                 chunk_bytes: int = DEFAULT_CHUNK_BYTES) -> None:
        self.folder = Path(folder)
        self.file = self.folder / f"{self.folder.name}_0.mcap"
        if (self.folder / "metadata.yaml").exists() or any(self.folder.glob("*.mcap")):
            raise FileExistsError(f"bag folder {self.folder} already holds a bag")
        self.folder.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.file, "wb")  # noqa: SIM115 - closed in close()
        self._writer = Writer(self._fh, chunk_size=chunk_bytes, compression=CompressionType.LZ4)
        self._writer.start(profile="ros2", library=f"wave_mpc_ros {__version__}")
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self.closed = False

    @property
    def topics(self) -> dict[str, str]:
        return {name: t.type_name for name, t in self._topics.items()}

    def add_topic(self, topic: str, type_name: str, offered_qos_profiles: str = "",
                  schema_text: str | None = None) -> None:
        """Register a topic (idempotent); ``type_name`` like 'std_msgs/msg/String'.

        The schema is the installed type's definition unless ``schema_text`` is given.
        """
        if topic in self._topics:
            return
        if type_name not in self._schemas:
            text = schema_text if schema_text is not None else message_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=text.encode())
        metadata = {"offered_qos_profiles": offered_qos_profiles}
        digest = type_hash(type_name)
        if digest:
            metadata["topic_type_hash"] = digest
        channel = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata=metadata)
        self._topics[topic] = _Topic(channel, type_name, offered_qos_profiles)

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        t = self._topics[topic]
        self._writer.add_message(channel_id=t.channel_id, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns if publish_time_ns is None
                                 else publish_time_ns, sequence=t.count)
        t.count += 1
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns,
                                                                        log_time_ns)
        self._end_ns = max(self._end_ns, log_time_ns)

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS (what a crash keeps)."""
        self._writer.flush()

    def metadata(self) -> dict[str, Any]:
        start = self._start_ns or 0
        duration = max(0, self._end_ns - start)
        count = sum(t.count for t in self._topics.values())
        return {"rosbag2_bagfile_information": {
            "version": 8,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": name, "type": t.type_name,
                                    "serialization_format": "cdr",
                                    "offered_qos_profiles": t.qos,
                                    "type_description_hash": type_hash(t.type_name)},
                 "message_count": t.count}
                for name, t in self._topics.items()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file.name],
            "files": [{"path": self.file.name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration},
                       "message_count": count}],
            "custom_data": {"writer": f"wave_mpc_ros {__version__}"},
            "ros_distro": "kilted",
        }}

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        meta = yaml.safe_dump(self.metadata(), sort_keys=False)
        self._writer.add_metadata("rosbag2", {"serialized_metadata": meta})
        self._writer.finish()
        self._fh.close()
        write_text_atomic(self.folder / "metadata.yaml", meta)


def qos_profiles_yaml(profiles: Iterable[dict[str, int]]) -> str:
    """rosbag2's ``offered_qos_profiles`` string from {history, depth, reliability, durability}."""
    entries = []
    for p in profiles:
        entries.append({
            "history": int(p.get("history", 3)), "depth": int(p.get("depth", 0)),
            "reliability": int(p.get("reliability", 1)), "durability": int(p.get("durability", 2)),
            "deadline": {"sec": 9223372036, "nsec": 854775807},
            "lifespan": {"sec": 9223372036, "nsec": 854775807},
            "liveliness": int(p.get("liveliness", 1)),
            "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
            "avoid_ros_namespace_conventions": False,
        })
    return yaml.safe_dump(entries, sort_keys=False).rstrip("\n")


# ------------------------------------------------------------------ reading


def bag_file(path: str | os.PathLike[str]) -> Path:
    """The .mcap file of a bag folder (via metadata.yaml) or the file itself."""
    p = Path(path)
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.is_file():
            try:
                info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
                files = info["relative_file_paths"]
            except (yaml.YAMLError, KeyError, TypeError) as exc:
                raise InputError(f"not a rosbag2 metadata file ({exc})", source=meta) from None
            if len(files) != 1:
                raise InputError(f"split bags are not supported ({len(files)} files)",
                                 source=meta)
            return p / files[0]
        found = sorted(p.glob("*.mcap"))
        if len(found) != 1:
            raise InputError(f"expected one .mcap file in the folder, found {len(found)}",
                             source=p)
        return found[0]
    if not p.is_file():
        raise InputError("no such bag file or folder", source=p)
    return p


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type_name: str
    log_time_ns: int
    data: bytes


@dataclass(frozen=True)
class BagTopic:
    name: str
    type_name: str
    qos: str
    schema: str


def bag_topics(path: str | os.PathLike[str]) -> dict[str, BagTopic]:
    """Topics of a bag with their types, offered QoS and schema text."""
    file = bag_file(path)
    try:
        with open(file, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except PARSE_ERRORS as exc:
        raise InputError(f"not a readable MCAP file ({exc}){REPAIR_HINT}", source=file) from None
    if summary is None:
        raise InputError(f"MCAP file has no summary{REPAIR_HINT}", source=file)
    out = {}
    for ch in summary.channels.values():
        schema = summary.schemas.get(ch.schema_id)
        out[ch.topic] = BagTopic(ch.topic, schema.name if schema else "",
                                 ch.metadata.get("offered_qos_profiles", ""),
                                 schema.data.decode(errors="replace") if schema else "")
    return out


@dataclass(frozen=True)
class RepairReport:
    folder: Path
    messages: int
    topics: dict[str, int]
    truncated: bool
    detail: str


def repair_bag(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> RepairReport:
    """Rewrite whatever a broken or unfinished MCAP holds into a finalised bag folder.

    Reads records in file order up to the first damaged or missing one (the open
    chunk of a crashed recorder), keeping schemas, channels (with their QoS
    metadata) and messages; writes ``out/`` with footer, summary and metadata.yaml.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    file = bag_file(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    writer = BagWriter(out)
    counts: dict[str, int] = defaultdict(int)
    truncated, detail = False, "complete"
    try:
        with open(file, "rb") as fh:
            try:
                for record in StreamReader(fh).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        ch = channels.get(record.channel_id)
                        if ch is None:
                            continue
                        sc = schemas.get(ch.schema_id)
                        if ch.topic not in writer.topics:
                            writer.add_topic(ch.topic, sc.name if sc else "",
                                             ch.metadata.get("offered_qos_profiles", ""),
                                             schema_text=sc.data.decode() if sc else "")
                        writer.write(ch.topic, record.data, record.log_time, record.publish_time)
                        counts[ch.topic] += 1
            except PARSE_ERRORS as exc:
                truncated, detail = True, f"stopped at a damaged or missing record ({exc})"
    except OSError as exc:
        raise InputError(f"cannot read ({exc})", source=file) from None
    finally:
        writer.close()
    return RepairReport(writer.folder, sum(counts.values()), dict(counts), truncated, detail)


def iter_messages(path: str | os.PathLike[str],
                  topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Raw messages in log-time order."""
    file = bag_file(path)
    wanted = set(topics) if topics is not None else None
    try:
        with open(file, "rb") as fh:
            reader = make_reader(fh)
            for schema, channel, message in reader.iter_messages(
                    topics=list(wanted) if wanted is not None else None, log_time_order=True):
                yield BagMessage(channel.topic, schema.name if schema else "", message.log_time,
                                 message.data)
    except PARSE_ERRORS as exc:
        raise InputError(f"not a readable MCAP file ({exc}){REPAIR_HINT}", source=file) from None


def decoded(path: str | os.PathLike[str],
            names: Iterable[str]) -> dict[str, list[tuple[int, Any]]]:
    """(log time [ns], message) per topic, decoded with the bag's own schemas (no ROS)."""
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    file = bag_file(path)
    try:
        with open(file, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, channel, message, ros_msg in reader.iter_decoded_messages(
                    topics=list(names), log_time_order=True):
                out[channel.topic].append((message.log_time, ros_msg))
    except PARSE_ERRORS as exc:
        raise InputError(f"cannot decode the bag ({exc})", source=file) from None
    return out


def run_from_bag(path: str | os.PathLike[str], target_xz: tuple[float, float] = TARGET_XZ,
                 controller: str = "", namespace: str = "") -> SimResult:
    """The closed-loop time series of a recorded run (odom, commands, status, wave state).

    Samples are the odometry messages (duplicates of a stamp dropped); the k-th
    command and status belong to the k-th control tick.
    """
    names = {t: topics.qualified(t, namespace) for t in
             (topics.ODOM, topics.COMMAND, topics.STATUS, topics.WAVE_STATE)}
    found = decoded(path, names.values())
    msgs = {t: [m for _, m in found.get(q, [])] for t, q in names.items()}
    odom = msgs[topics.ODOM]
    if not odom:
        raise InputError(f"the bag holds no odometry on {names[topics.ODOM]}",
                         source=bag_file(path))
    samples: dict[int, np.ndarray] = {}
    waves: dict[int, np.ndarray] = {}
    wave_msgs = msgs[topics.WAVE_STATE]
    for i, m in enumerate(odom):
        ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        p, v = m.pose.pose.position, m.twist.twist.linear
        samples.setdefault(ns, np.array([p.x, p.z, v.x, v.z]))
        if i < len(wave_msgs):
            waves.setdefault(ns, np.asarray(wave_msgs[i].data, dtype=float))
    stamps = sorted(samples)
    n = len(stamps) - 1
    state = np.array([samples[s] for s in stamps])
    commands = np.array([np.asarray(m.data, dtype=float) for m in msgs[topics.COMMAND]])
    commands = commands.reshape(-1, 6)[:n] if commands.size else np.zeros((0, 6))
    status = np.array([np.asarray(m.data, dtype=float) for m in
                       msgs[topics.STATUS]]).reshape(-1, 7)[:n]
    k = min(n, commands.shape[0])
    wave = np.array([waves.get(s, np.full(5, np.nan)) for s in stamps])
    pad = np.full(n - status.shape[0], np.nan)
    return SimResult(
        controller=controller, t_s=np.array(stamps) / 1e9, state=state,
        efforts=np.vstack([thrusters_to_axis_efforts(commands[:k], TABLE_I),
                           np.full((n - k, 2), np.nan)]),
        command=np.vstack([commands[:k], np.full((n - k, 6), np.nan)]),
        kinematics=wave[:n, 1:5], eta_m=wave[:, 0],
        solve_time_s=np.concatenate([status[:, 1], pad]),
        cost=np.concatenate([status[:, 2], pad]),
        iterations=np.concatenate([status[:, 3], pad]),
        target_xz=target_xz, dt_s=float(np.median(np.diff(stamps))) * 1e-9 if n else 0.0,
        meta={"bag": str(bag_file(path))},
    )
