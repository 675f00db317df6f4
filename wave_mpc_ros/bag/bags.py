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

import heapq
import json
import os
import re
import shutil
import struct
import sys
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from mcap import stream_reader as mcap_stream_reader
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from .. import __version__
from ..core.atomic import write_text_atomic
from ..core.constants import TARGET_POSE, TARGET_XZ, ns_from_seconds
from ..core.errors import InputError
from ..core.inputs import MAX_CONFIG_BYTES, read_text, regular_file
from ..core.vehicle.vehicle import TABLE_I, thrusters_to_axis_efforts
from ..core.yamlio import load_yaml
from . import layouts, topics
from .layouts import WAVE_STATE_3D_LABEL, MessageError, odometry_6dof_from

SEPARATOR = "=" * 80
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
DEFAULT_CHUNK_BYTES = 256 * 1024
if TYPE_CHECKING:  # the runs (their plants load numba) only where a run is built
    from ..core.runs.sim3d import SimResult3D
    from ..core.runs.simulation import SimResult

#: What the mcap parser raises on damaged or foreign bytes (it is not only McapError).
PARSE_ERRORS = (McapError, OSError, ValueError, EOFError, struct.error, KeyError, IndexError,
                UnicodeDecodeError, RuntimeError)  # RuntimeError: a damaged LZ4 chunk
#: A bag file is read as a stream of records, never whole: no bound but a sanity one.
MAX_BAG_BYTES = 1 << 40
#: The largest chunk a bag may hold once uncompressed [bytes]: the recorder's are about
#: 1 MB; a decompression bomb declares gigabytes, which the reader would allocate.
MAX_CHUNK_BYTES = 1 << 28
_chunk_data = mcap_stream_reader.get_chunk_data_stream


def _bounded_chunk_data(chunk: Any, validate_crc: bool = False) -> Any:
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise McapError(f"a chunk of {chunk.uncompressed_size / 1e6:.0f} MB uncompressed "
                        f"(more than any bag holds: {MAX_CHUNK_BYTES / 1e6:.0f} MB)")
    return _chunk_data(chunk, validate_crc=validate_crc)


# Every MCAP reader here (the seeking one, the stream one of a repair) decompresses
# through this one function of the library: bounded there, each is.
mcap_stream_reader.get_chunk_data_stream = _bounded_chunk_data


def _not_sparse(file: Path) -> Path:
    """``file`` unless it is mostly holes (a sparse file: a reader would stream zeros
    for as long as it claims to be)."""
    st = file.stat()
    if st.st_size > (1 << 20) and st.st_blocks * 512 < st.st_size // 4:
        raise InputError(f"a sparse file: {st.st_size / 1e9:.3g} GB of which "
                         f"{st.st_blocks * 512 / 1e6:.3g} MB hold data; not a recorded bag",
                         source=file)
    return file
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


@dataclass
class SequenceTally:
    """What one topic's publication sequence numbers say of its recording.

    A DDS writer numbers its samples 1, 2, 3, ...; a gap between two recorded
    numbers is samples lost, numbers below the first recorded one were sent
    before the recorder listened. Several publishers on one topic interleave
    their numbers (not increasing): then loss cannot be told (``checked`` off).
    """

    count: int = 0
    first: int | None = None
    last: int | None = None
    lost: int = 0
    checked: bool = True

    def add(self, sequence: int | None) -> int:
        """Count one message; returns the samples lost just before it."""
        self.count += 1
        if not self.checked:
            return 0
        if not sequence or sequence < 0:  # rmw without sequence numbers
            self.checked = False
            return 0
        if self.last is not None and sequence <= self.last:
            self.checked = False  # several publishers, or one restarted
            return 0
        gap = 0 if self.last is None else sequence - self.last - 1
        self.first = sequence if self.first is None else self.first
        self.last = sequence
        self.lost += gap
        return gap

    def summary(self) -> dict[str, int | None]:
        ok = self.checked and self.first is not None
        return {"recorded": self.count,
                "sent_before_recording": (self.first - 1) if ok else None,  # type: ignore[operator]
                "lost": self.lost if ok else None}


@dataclass
class TopicTally:
    """One topic's recording, told per publisher (DDS writer GID).

    Each publisher numbers its own samples, so a second controller on a topic, or
    one restarted, is checked as well: what it sent before the recorder matched it
    counts as sent before recording. Without GIDs (``None``) the samples of all
    publishers share one :class:`SequenceTally`, which gives up on interleaving.
    """

    publishers: dict[bytes | None, SequenceTally] = field(default_factory=dict)
    shared: bool = False  # several publishers seen: samples without a GID cannot be told
    #: the node each publisher belongs to (fully qualified), once the graph named it
    names: dict[bytes | None, str] = field(default_factory=dict)

    @property
    def count(self) -> int:
        return sum(t.count for t in self.publishers.values())

    def add(self, sequence: int | None, publisher: bytes | None = None) -> tuple[int, int]:
        """Count one message of ``publisher``; returns (samples lost just before it,
        samples its publisher sent before the recorder heard it: non-zero only on a
        publisher's first recorded sample)."""
        tally = self.publishers.get(publisher)
        new = tally is None
        if new:  # (not setdefault: no tally built per message)
            tally = self.publishers[publisher] = SequenceTally()
        if publisher is None and self.shared:
            tally.checked = False
        lost = tally.add(sequence)
        before = (tally.first or 1) - 1 if new and tally.checked else 0
        return lost, before

    def named(self, publisher: bytes | None) -> str:
        """A publisher as the statement names it: its node, else its GID."""
        if publisher in self.names:
            return self.names[publisher]
        return f"(publisher {publisher.hex()})" if publisher else "(no publisher id)"

    def summary(self) -> dict[str, Any]:
        parts = [t.summary() for t in self.publishers.values()]
        ok = bool(parts) and all(p["lost"] is not None for p in parts)
        by: dict[str, dict[str, int | None]] = {}
        for gid, t in self.publishers.items():
            one = t.summary()
            name = self.named(gid)
            if name in by:  # a node's second writer (restarted): summed
                one = {k: None if v is None or by[name][k] is None else v + by[name][k]
                       for k, v in one.items()}
            by[name] = one
        return {"recorded": self.count,
                "sent_before_recording": sum(p["sent_before_recording"] or 0 for p in parts)
                if ok else None,
                "lost": sum(p["lost"] or 0 for p in parts) if ok else None,
                "publishers": len(parts), "by_publisher": dict(by)}


COMPLETENESS_KEY = "completeness"


class BagWriter:
    """Write one rosbag2 MCAP bag folder; ``close()`` finalises it (footer, metadata.yaml)."""

    def __init__(self, folder: str | os.PathLike[str], *,
                 chunk_bytes: int = DEFAULT_CHUNK_BYTES, name: str | None = None) -> None:
        """``name``: the bag's name, which its file is named after (default: the folder's;
        a bag written under a temporary folder name keeps its own)."""
        self.folder = Path(folder)
        self.file = self.folder / f"{name or self.folder.name}_0.mcap"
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

    def metadata(self, completeness: dict[str, dict[str, int | None]] | None = None
                 ) -> dict[str, Any]:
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
            "custom_data": {"writer": f"wave_mpc_ros {__version__}",
                            **({COMPLETENESS_KEY: json.dumps(completeness, sort_keys=True)}
                               if completeness is not None else {})},
            "ros_distro": "kilted",
        }}

    def close(self, completeness: dict[str, dict[str, int | None]] | None = None) -> None:
        """Finish the file; ``completeness`` (per topic: recorded, sent before
        recording, lost) goes into the metadata's ``custom_data``."""
        if self.closed:
            return
        self.closed = True
        meta = yaml.safe_dump(self.metadata(completeness), sort_keys=False)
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


def bag_files(path: str | os.PathLike[str]) -> list[Path]:
    """The .mcap file(s) of a bag: a folder's ``metadata.yaml`` list (several for a
    split bag, as ``ros2 bag record --max-bag-size`` writes), else its one .mcap
    file, or the file itself."""
    p = Path(path)
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.exists():
            info = _bag_info(meta)
            names = info.get("relative_file_paths")
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise InputError("relative_file_paths must be a list of file names", source=meta,
                                 field="relative_file_paths")
            for n in names:  # a bag's files are its own: never one outside its folder
                if Path(n).is_absolute() or ".." in Path(n).parts or not n.strip():
                    raise InputError(f"names a file outside the bag's folder: {n!r}", source=meta,
                                     field="relative_file_paths")
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise InputError(f"lists {twice[0]} more than once", source=meta,
                                 field="relative_file_paths")
            files = [p / n for n in names]
            missing = [f for f in files if not f.exists()]
            if not files or missing:
                raise InputError("metadata.yaml lists no file" if not files else
                                 f"metadata.yaml lists {missing[0].name}, which is missing",
                                 source=meta)
            return [_not_sparse(regular_file(f, what="bag file", limit_bytes=MAX_BAG_BYTES))
                    for f in files]
        found = sorted(p.glob("*.mcap"))
        if len(found) != 1:
            raise InputError(f"expected one .mcap file in the folder (or a metadata.yaml), "
                             f"found {len(found)}", source=p)
        return [_not_sparse(regular_file(found[0], what="bag file", limit_bytes=MAX_BAG_BYTES))]
    if not p.exists():
        raise InputError("no such bag file or folder", source=p)
    return [_not_sparse(regular_file(p, what="bag file", limit_bytes=MAX_BAG_BYTES))]


def bag_file(path: str | os.PathLike[str]) -> Path:
    """The (first) .mcap file of a bag: what error messages name."""
    return bag_files(path)[0]


def bag_completeness(path: str | os.PathLike[str]) -> dict[str, dict[str, int | None]] | None:
    """Per topic {recorded, sent_before_recording, lost} as the recorder stated it in
    ``metadata.yaml`` (None: a bag without that statement, e.g. not ours)."""
    meta = Path(path) / "metadata.yaml"
    if not meta.exists():
        return None
    custom = _bag_info(meta).get("custom_data") or {}
    text = custom.get(COMPLETENESS_KEY) if isinstance(custom, dict) else None
    if not text:
        return None
    try:
        statement = json.loads(text)
    except (TypeError, json.JSONDecodeError) as exc:
        raise InputError(f"unreadable completeness statement ({exc})", source=meta,
                         field=COMPLETENESS_KEY) from None
    counts = ("recorded", "sent_before_recording", "lost", "publishers")
    ok = isinstance(statement, dict) and all(
        isinstance(t, str) and isinstance(v, dict) and all(
            v.get(k) is None or (isinstance(v.get(k), int) and not isinstance(v.get(k), bool)
                                 and v.get(k) >= 0) for k in counts)
        and isinstance(v.get("by_publisher", {}), dict)
        and all(isinstance(x, dict) for x in v.get("by_publisher", {}).values())
        for t, v in statement.items())
    if not ok:
        raise InputError("the completeness statement is not topic -> {recorded, "
                         "sent_before_recording, lost} counts", source=meta,
                         field=COMPLETENESS_KEY)
    return statement


def _bag_info(meta: Path) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` of a bag's metadata.yaml (a one-line error if the
    file is not one)."""
    text = read_text(meta, limit_bytes=MAX_CONFIG_BYTES, what="metadata file")
    try:
        info = load_yaml(text, meta)["rosbag2_bagfile_information"]
    except (KeyError, TypeError) as exc:
        raise InputError(f"not a rosbag2 metadata file ({' '.join(str(exc).split())})",
                         source=meta) from None
    if not isinstance(info, dict):
        raise InputError("not a rosbag2 metadata file", source=meta)
    return info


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
    #: messages on the topic (over every file of a split bag; 0 if the bag has no statistics)
    count: int = 0
    #: the RIHS01 type hash the recorder stated ('' if none)
    type_hash: str = ""


def _definition_fields(text: str, type_name: str) -> dict[str, list[tuple[str, str]]]:
    """A ``ros2msg`` schema text's fields per type: 'pkg/Type' -> [(field type, name)]
    in order, comments, constants and default values left out: what CDR lays out."""
    out: dict[str, list[tuple[str, str]]] = {}
    pkg, name = _split_type(type_name)
    current, fields = f"{pkg}/{name}", []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if line == SEPARATOR:
            continue
        if line.startswith("MSG: "):
            out[current] = fields
            dep = line[5:].strip()
            dpkg, dname = _split_type(dep) if "/" in dep else (pkg, dep)
            current, fields, pkg = f"{dpkg}/{dname}", [], dpkg
            continue
        parts = line.split(None, 1)
        if len(parts) < 2 or "=" in parts[1].split(None, 1)[0] or (
                len(parts[1].split()) > 1 and parts[1].split()[1].startswith("=")):
            continue  # empty, or a constant
        ftype, fname = parts[0], parts[1].split()[0]
        base = re.sub(r"(\[.*\]|<=\d+)+$", "", ftype)
        suffix = ftype[len(base):]
        if base == "Header":
            base = "std_msgs/Header"
        elif base not in PRIMITIVES and "/" not in base:
            base = f"{pkg}/{base}"
        elif base.count("/") == 2:
            base = "/".join(_split_type(base))
        fields.append((base + suffix, fname))
    out[current] = fields
    return out


def definition_difference(recorded: str, type_name: str) -> str:
    """'' if a recorded schema lays a type out as the installed definition does (field
    types and names, nested types included), else what differs, e.g. 'field variance
    (float32) not in the recorded definition'. Comments and constants do not count."""
    try:
        installed = message_definition(type_name)
    except LookupError:
        return ""
    ours, theirs = (_definition_fields(t, type_name) for t in (installed, recorded))
    for t, fields in ours.items():
        rec = theirs.get(t)
        if rec is None or rec == fields:
            continue
        missing = [f"{n} ({ft})" for ft, n in fields if (ft, n) not in rec]
        extra = [f"{n} ({ft})" for ft, n in rec if (ft, n) not in fields]
        what = "; ".join(x for x in (
            f"field(s) {', '.join(missing)} not in the recorded definition" if missing else "",
            f"recorded field(s) {', '.join(extra)} not installed" if extra else "",
            "fields in another order" if not missing and not extra else "") if x)
        return f"{t}: {what}"
    return ""


def bag_topics(path: str | os.PathLike[str]) -> dict[str, BagTopic]:
    """Topics of a bag with their types, offered QoS and schema text."""
    out = {}
    for file in bag_files(path):
        try:
            with open(file, "rb") as fh:
                summary = make_reader(fh, validate_crcs=True).get_summary()
        except PARSE_ERRORS as exc:
            raise InputError(f"not a readable MCAP file ({_why(exc)}){REPAIR_HINT}",
                             source=file) from None
        if summary is None:
            raise InputError(f"MCAP file has no summary{REPAIR_HINT}", source=file)
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        for ch in summary.channels.values():
            schema = summary.schemas.get(ch.schema_id)
            n = counts.get(ch.id, 0)
            known = out.get(ch.topic)
            if known is None:  # the first file's type, QoS and schema stand for the topic
                out[ch.topic] = BagTopic(ch.topic, schema.name if schema else "",
                                         ch.metadata.get("offered_qos_profiles", ""),
                                         schema.data.decode(errors="replace")
                                         if schema else "", n,
                                         ch.metadata.get("topic_type_hash", ""))
            else:
                out[ch.topic] = replace(known, count=known.count + n)
    return out


@dataclass(frozen=True)
class RepairReport:
    folder: Path
    messages: int
    topics: dict[str, int]
    truncated: bool
    detail: str
    #: messages the file's own summary lists (None: no readable summary, as a crashed
    #: recorder leaves it)
    expected: int | None = None
    #: topic -> messages left out because their channel could not be written
    skipped: dict[str, int] = field(default_factory=dict)

    @property
    def short(self) -> bool:
        """Fewer messages recovered than the file's summary lists: damage mid-file,
        not the open chunk of a crash."""
        return self.expected is not None and self.messages < self.expected


def repair_bag(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> RepairReport:
    """Rewrite whatever a broken or unfinished MCAP holds into a finalised bag folder.

    Reads records in file order up to the first damaged or missing one (the open
    chunk of a crashed recorder), keeping schemas, channels (with their QoS
    metadata) and messages; writes ``out/`` with footer, summary and metadata.yaml.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    file = bag_file(path)
    out = Path(out).resolve()
    if out.exists():
        raise InputError("exists already; choose another --out", source=out)
    if file.resolve().is_relative_to(out):
        raise InputError("the repaired bag cannot go around the bag it repairs", source=out)
    # Written under a temporary name, renamed when whole: a failure leaves nothing.
    partial = out.with_name(f".{out.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    writer = BagWriter(partial, name=out.name)
    counts: dict[str, int] = defaultdict(int)
    skipped: dict[str, int] = defaultdict(int)
    unusable: set[int] = set()
    truncated, detail = False, "complete"
    expected = _summary_count(file)
    try:
        with open(file, "rb") as fh:
            try:
                for record in StreamReader(fh, validate_crcs=True).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        ch = channels.get(record.channel_id)
                        if ch is None:
                            continue
                        if ch.id in unusable:
                            skipped[ch.topic] += 1
                            continue
                        sc = schemas.get(ch.schema_id)
                        if ch.topic not in writer.topics:
                            try:  # a channel a bag cannot hold is left out, not the rest
                                writer.add_topic(ch.topic, sc.name if sc else "",
                                                 ch.metadata.get("offered_qos_profiles", ""),
                                                 schema_text=sc.data.decode() if sc else "")
                            except (InputError, ValueError) as exc:
                                unusable.add(ch.id)
                                skipped[ch.topic] += 1
                                detail = f"left out {ch.topic}: {_why(exc)}"
                                continue
                        writer.write(ch.topic, record.data, record.log_time, record.publish_time)
                        counts[ch.topic] += 1
            except PARSE_ERRORS as exc:
                truncated, detail = True, f"stopped at a damaged or missing record: {_why(exc)}"
        writer.close()
        if not counts:
            raise InputError(f"no complete message could be recovered ({detail})", source=file)
        partial.rename(out)
    except OSError as exc:
        raise InputError(f"cannot read ({exc})", source=file) from None
    finally:
        writer.close()
        shutil.rmtree(partial, ignore_errors=True)  # gone once renamed; else what failed
    return RepairReport(out, sum(counts.values()), dict(counts), truncated, detail,
                        expected, dict(skipped))


def _why(exc: BaseException) -> str:
    """An exception's reason for an error line, never empty."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _summary_count(file: Path) -> int | None:
    """The message count a finalised MCAP's summary states (None if it has none)."""
    try:
        with open(file, "rb") as fh:
            summary = make_reader(fh, validate_crcs=True).get_summary()
    except PARSE_ERRORS:
        return None
    stats = summary.statistics if summary is not None else None
    return int(stats.message_count) if stats is not None else None


def iter_messages(path: str | os.PathLike[str],
                  topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Raw messages in log-time order (across the files of a split bag)."""
    wanted = list(topics) if topics is not None else None

    def one(file: Path) -> Iterator[BagMessage]:
        try:
            with open(file, "rb") as fh:
                reader = make_reader(fh, validate_crcs=True)
                for schema, channel, message in reader.iter_messages(topics=wanted,
                                                                     log_time_order=True):
                    yield BagMessage(channel.topic, schema.name if schema else "",
                                     message.log_time, message.data)
        except PARSE_ERRORS as exc:
            raise InputError(f"not a readable MCAP file ({_why(exc)}){REPAIR_HINT}",
                             source=file) from None

    yield from heapq.merge(*(one(f) for f in bag_files(path)), key=lambda m: m.log_time_ns)


def decoded(path: str | os.PathLike[str], names: Iterable[str],
            undecodable: dict[str, int] | None = None) -> dict[str, list[tuple[int, Any]]]:
    """(log time [ns], message) per topic, decoded with the bag's own schemas (no ROS).

    A sample whose bytes are not its type (another node published garbage on the
    topic, and a lossless recorder kept it) is left out and counted per topic in
    ``undecodable``; a bag whose records cannot be read is an InputError."""
    from mcap_ros2.decoder import DecoderFactory

    factory = DecoderFactory()
    out: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    for file in bag_files(path):
        try:
            with open(file, "rb") as fh:
                reader = make_reader(fh, validate_crcs=True)
                decoders: dict[int, Any] = {}
                for schema, channel, message in reader.iter_messages(
                        topics=list(names), log_time_order=True):
                    if channel.id not in decoders:
                        decoders[channel.id] = _decoder(factory, channel, schema)
                    decode = decoders[channel.id]
                    try:
                        ros_msg = decode(message.data)
                    except Exception:
                        if undecodable is not None:
                            undecodable[channel.topic] = undecodable.get(channel.topic, 0) + 1
                        continue
                    out[channel.topic].append((message.log_time, ros_msg))
        except PARSE_ERRORS as exc:
            raise InputError(f"cannot decode the bag ({exc})", source=file) from None
    for rows in out.values():
        rows.sort(key=lambda r: r[0])  # stable: files in order, then log time
    return out


def _decoder(factory: Any, channel: Any, schema: Any) -> Callable[[bytes], Any]:
    """The channel's decoder; one that refuses every sample (counted undecodable) for a
    channel whose schema is missing, empty or not a definition (a hostile bag's)."""
    def refuse(_data: bytes) -> Any:
        raise ValueError("no usable schema")

    if schema is None or not schema.data.strip():
        return refuse
    try:
        decode = factory.decoder_for(channel.message_encoding, schema)
    except Exception:
        return refuse
    return decode if decode is not None else refuse


def run_from_bag(path: str | os.PathLike[str], target_xz: tuple[float, float] = TARGET_XZ,
                 controller: str = "", namespace: str = "") -> SimResult:
    """The closed-loop time series of a recorded run, every part paired by stamp.

    Samples are the true states, one per stamp (a republished stamp counts
    once): ``sim/ground_truth`` when the bag has it (a run off the oracle, whose
    ``odom`` is the estimator's), else ``odom``; ``meta['state_topic']`` says which,
    and with ground truth ``meta['estimate']`` holds the estimator's ``odom`` (K, 4)
    at the same stamps (NaN where it has none).
    Step k's command is the ``sim/applied_command`` stamped t_k
    (what the plant integrated); a bag without that topic (older bags, a real
    vehicle's) takes the k-th ``thrusters/cmd`` in order, and ``meta['pairing']``
    says so. Status rows go by their ``stamp_s``, wave states by their stamp; a
    step with none recorded holds NaN, never another step's values.
    """
    names = {t: topics.qualified(t, namespace) for t in
             (topics.ODOM, topics.GROUND_TRUTH, topics.COMMAND, topics.STATUS,
              topics.WAVE_STATE, topics.APPLIED_COMMAND)}
    found = decoded(path, names.values())
    msgs = {t: [m for _, m in found.get(q, [])] for t, q in names.items()}
    state_topic = topics.GROUND_TRUTH if msgs[topics.GROUND_TRUTH] else topics.ODOM
    if not msgs[state_topic]:
        raise InputError(f"the bag holds no odometry on {names[topics.ODOM]}",
                         source=bag_file(path))
    samples = odometry_by_stamp(msgs[state_topic])
    stamps = sorted(samples)
    n = len(stamps) - 1
    state = np.array([samples[s] for s in stamps])
    applied = by_stamp(msgs[topics.APPLIED_COMMAND], 7)
    if applied:
        pairing = "stamps"
        commands = np.array([applied.get(s, np.full(6, np.nan)) for s in stamps[:n]])
    else:
        pairing = "order"
        cmds = [np.asarray(m.data, dtype=float) for m in msgs[topics.COMMAND]]
        cmds = [c for c in cmds if c.size == 6][:n]
        commands = np.vstack([np.array(cmds).reshape(-1, 6), np.full((n - len(cmds), 6), np.nan)])
    commands = commands.reshape(n, 6)
    status = by_stamp(msgs[topics.STATUS], 7)
    rows = np.array([status.get(s, np.full(6, np.nan)) for s in stamps[:n]]).reshape(n, 6)
    waves = by_stamp(msgs[topics.WAVE_STATE], 6)
    if not waves and msgs[topics.WAVE_STATE]:  # before 0.3: no stamp, one per odometry
        old = [np.asarray(m.data, dtype=float) for m in msgs[topics.WAVE_STATE]]
        waves = {s: w for s, w in zip(stamps, old, strict=False) if w.size == 5}
    wave = np.array([waves.get(s, np.full(5, np.nan)) for s in stamps]).reshape(n + 1, 5)
    efforts = np.full((n, 2), np.nan)
    ok = np.all(np.isfinite(commands), axis=1)
    if np.any(ok):
        efforts[ok] = thrusters_to_axis_efforts(commands[ok], TABLE_I)
    meta: dict[str, Any] = {"bag": str(bag_file(path)), "pairing": pairing,
                            "state_topic": names[state_topic]}
    if state_topic == topics.GROUND_TRUTH:
        est = odometry_by_stamp(msgs[topics.ODOM])
        meta["estimate"] = np.array([est.get(s, np.full(4, np.nan)) for s in stamps])
    from ..core.runs.simulation import SimResult

    return SimResult(
        controller=controller, t_s=np.array(stamps) / 1e9, state=state,
        efforts=efforts, command=commands,
        kinematics=wave[:n, 1:5], eta_m=wave[:, 0],
        solve_time_s=rows[:, 0], cost=rows[:, 1], iterations=rows[:, 2],
        target_xz=target_xz, dt_s=float(np.median(np.diff(stamps))) * 1e-9 if n else 0.0,
        meta=meta,
    )


def by_stamp(rows: Iterable[Any], width: int) -> dict[int, np.ndarray]:
    """stamp [ns] -> the ``width - 1`` values after the stamp of Float64MultiArray rows
    whose first value is their stamp [s] (later fields ignored, shorter rows skipped,
    the first of a stamp kept)."""
    out: dict[int, np.ndarray] = {}
    for m in rows:
        data = np.asarray(m.data, dtype=float)
        if data.size >= width:
            out.setdefault(ns_from_seconds(float(data[0])), data[1:width])
    return out


def run3d_from_bag(path: str | os.PathLike[str], target_pose: Iterable[float] = TARGET_POSE,
                   controller: str = "", namespace: str = "") -> SimResult3D:
    """A recorded run as the 6-DOF closed-loop series (:class:`SimResult3D`): the whole
    pose and twist of each odometry (``sim/ground_truth`` when the bag has it), paired
    by stamp as :func:`run_from_bag` pairs them; ``water`` from a 3-D plant's
    ``sim/wave_state`` (NaN where the bag has none, e.g. a 2-D plant's or a real
    vehicle's); with ground truth, ``meta['estimate']`` the estimator's ``odom`` (K+1,
    12) at the same stamps. Any bag's odometry reads so: a 2-D run is the level
    vehicle on y = 0."""
    names = {t: topics.qualified(t, namespace) for t in
             (topics.ODOM, topics.GROUND_TRUTH, topics.STATUS, topics.WAVE_STATE,
              topics.APPLIED_COMMAND)}
    found = decoded(path, names.values())
    msgs = {t: [m for _, m in found.get(q, [])] for t, q in names.items()}
    state_topic = topics.GROUND_TRUTH if msgs[topics.GROUND_TRUTH] else topics.ODOM

    def poses(topic: str) -> dict[int, np.ndarray]:
        out: dict[int, np.ndarray] = {}
        for m in msgs[topic]:
            ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            if ns not in out:
                try:
                    out[ns] = odometry_6dof_from(m)
                except MessageError as exc:
                    raise InputError(f"{names[topic]} at {ns / 1e9:.3f} s: {exc}",
                                     source=bag_file(path)) from None
        return out

    samples = poses(state_topic)
    if not samples:
        raise InputError(f"the bag holds no odometry on {names[topics.ODOM]}",
                         source=bag_file(path))
    stamps = sorted(samples)
    n = len(stamps) - 1
    applied = by_stamp(msgs[topics.APPLIED_COMMAND], 7)
    status = by_stamp(msgs[topics.STATUS], 4)
    water = by_stamp([m for m in msgs[topics.WAVE_STATE]
                      if m.layout.dim and m.layout.dim[0].label == WAVE_STATE_3D_LABEL], 8)
    row = np.array([status.get(s, np.full(3, np.nan)) for s in stamps[:n]]).reshape(n, 3)
    target = np.asarray(list(target_pose), dtype=float)
    headings = station_headings(msgs[topics.STATUS], stamps[:n])
    if headings is not None and np.any(headings != target[3]):
        target = np.tile(target, (n + 1, 1))
        target[:n, 3] = headings
        target[n, 3] = headings[-1]
    from ..core.runs.sim3d import SimResult3D

    return SimResult3D(
        controller, np.array(stamps) / 1e9, np.array([samples[s] for s in stamps]),
        np.array([applied.get(s, np.full(6, np.nan)) for s in stamps[:n]]).reshape(n, 6),
        np.array([water.get(s, np.full(7, np.nan))[1:] for s in stamps[:n]]).reshape(n, 6),
        row[:, 0], row[:, 1], row[:, 2], target,
        float(np.median(np.diff(stamps))) * 1e-9 if n else 0.0,
        meta={"bag": str(bag_file(path)), "state_topic": names[state_topic],
              "pairing": "stamps", **({"estimate": np.array(
                  [est.get(s, np.full(12, np.nan)) for s in stamps]).reshape(n + 1, 12)}
                  if state_topic == topics.GROUND_TRUTH and (est := poses(topics.ODOM))
                  else {})})


def station_headings(status: list[Any], stamps: list[int]) -> np.ndarray | None:
    """The station heading [rad] each tick kept (the status' ``target_yaw_rad``) at
    ``stamps`` [ns]; None if a stamp has none (a bag from before the field, or a tick
    not recorded): the target is then the caller's."""
    width = layouts.STATUS_FIELDS.index("target_yaw_rad") + 1
    kept = by_stamp(status, width)
    if not stamps or any(s not in kept for s in stamps):
        return None
    return np.array([kept[s][-1] for s in stamps])


def recorded_model(path: str | os.PathLike[str], namespace: str = "") -> str:
    """``3d`` if the bag's plant was the 6-DOF one (its ``sim/wave_state`` in the 3-D
    layout), else ``2d`` (a 2-D plant's, or a bag without the plant's truth)."""
    name = topics.qualified(topics.WAVE_STATE, namespace)
    for _, m in decoded(path, [name]).get(name, [])[:1]:
        if m.layout.dim and m.layout.dim[0].label == WAVE_STATE_3D_LABEL:
            return "3d"
    return "2d"


def odometry_by_stamp(rows: Iterable[Any]) -> dict[int, np.ndarray]:
    """stamp [ns] -> [x, z, vx, vz] of nav_msgs/Odometry messages (first of a stamp)."""
    samples: dict[int, np.ndarray] = {}
    for m in rows:
        ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        p, v = m.pose.pose.position, m.twist.twist.linear
        samples.setdefault(ns, np.array([p.x, p.z, v.x, v.z]))
    return samples


def estimates_from_bag(path: str | os.PathLike[str], namespace: str = ""
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A run off the oracle: (stamps [s] (K,), the estimator's ``odom`` (K, 4), the
    truth ``sim/ground_truth`` (K, 4)) at the stamps both hold."""
    odom, truth = (topics.qualified(t, namespace) for t in (topics.ODOM, topics.GROUND_TRUTH))
    found = decoded(path, [odom, truth])
    est, true = (odometry_by_stamp(m for _, m in found.get(q, [])) for q in (odom, truth))
    if not true:
        raise InputError(f"the bag holds no {truth} (not a run with sensors)",
                         source=bag_file(path))
    stamps = sorted(set(est) & set(true))
    return (np.array(stamps) / 1e9, np.array([est[s] for s in stamps]).reshape(-1, 4),
            np.array([true[s] for s in stamps]).reshape(-1, 4))


@dataclass(frozen=True)
class Completeness:
    """Expected against recorded samples per topic of a bag.

    ``rows``: topic -> (recorded, expected or None when it cannot be told).
    Expected is what the publisher sent (its last sequence number; for the
    plant's own topics its published count). Thruster commands of a publisher the
    bag's plant does not obey or rejected (its ``/diagnostics``) are listed, never owed.
    On the stack's streams
    (:data:`topics.STREAMS`) samples sent before the recorder listened count as
    missing too, since a lockstep run waits for the recorder; on other topics
    (latched ones, ROS's own) only samples lost after the first recorded one.
    """

    rows: dict[str, tuple[int, int | None]]
    problems: list[str]
    #: topic -> {publisher (its node) -> samples recorded}, where the bag states it
    publishers: dict[str, dict[str, int]] = field(default_factory=dict)
    #: a plant's status name -> {publisher -> its thruster commands rejected}
    rejections: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return not self.problems

    def format(self) -> str:
        checked = {t: r for t, r in self.rows.items() if r[1] is not None}
        head = (f"recording: {len(checked)} of {len(self.rows)} topics checked, "
                + ("every sample recorded" if self.complete
                   else f"INCOMPLETE ({len(self.problems)} topic(s))"))
        body = ", ".join(f"{t} {r}/{e}" for t, (r, e) in sorted(checked.items()))
        several = [f"  {t}: {len(by)} publishers: "
                   + ", ".join(f"{who} {n}" for who, n in sorted(by.items()))
                   for t, by in sorted(self.publishers.items())
                   if len(by) > 1 and topics.owed_from_first(t)]
        rejected = [f"  {status}: rejected {sum(by.values())} thruster command(s) from "
                    + ", ".join(f"{who} ({n})" for who, n in sorted(by.items()))
                    for status, by in sorted(self.rejections.items()) if by]
        return "\n".join([head, f"  {body}", *(f"  missing: {p}" for p in self.problems),
                          *several, *rejected])


def completeness(path: str | os.PathLike[str], published: dict[str, int] | None = None,
                 publisher: str | None = None) -> Completeness:
    """Check a bag's own completeness statement, and ``published`` counts per topic
    (e.g. the plant's statistics) against what the bag holds: with ``publisher`` (the
    node those counts are of), against what the bag holds of that node's samples, so
    that another node's on the same topic (an injected sample) is listed, not owed."""
    statement = bag_completeness(path)
    if statement is None:
        raise InputError("the bag states no completeness (not recorded by recorder_node "
                         "0.3 or newer)", source=Path(path) / "metadata.yaml")
    rows: dict[str, tuple[int, int | None]] = {}
    problems = []
    obeyed, rejections = command_authority(path)
    rejected = {who for by in rejections.values() for who in by}
    for topic, s in statement.items():
        recorded, lost, before = s.get("recorded", 0), s.get("lost"), s.get("sent_before_recording")
        foreign = {who: v for who, v in (s.get("by_publisher") or {}).items()
                   if who in rejected or (obeyed and who not in obeyed)}
        if foreign and topic.endswith("/" + topics.COMMAND) and lost is not None \
                and before is not None:
            # Commands the vehicle rejected are not the run's: the bag keeps what it heard
            # of them, and does not owe what it missed (the rogue's, not the controller's).
            lost -= sum(v.get("lost") or 0 for v in foreign.values())
            before -= sum(v.get("sent_before_recording") or 0 for v in foreign.values())
        if not topics.owed_from_first(topic):
            before = 0 if before is not None else None
        expected = None if lost is None or before is None else recorded + lost + before
        if published and topic in published:
            expected = published[topic]
            own = (s.get("by_publisher") or {}).get(publisher or "")
            if own is not None:
                recorded = own.get("recorded") or 0
        rows[topic] = (int(recorded or 0), expected)
        if expected is not None and recorded != expected:
            why = []
            if lost:
                why.append(f"{lost} lost")
            if before:
                why.append(f"{before} sent before the recorder listened")
            problems.append(f"{topic}: {recorded} of {expected} recorded"
                            + (f" ({', '.join(why)})" if why else ""))
    for topic in sorted(set(published or {}) - set(statement)):
        rows[topic] = (0, published[topic])  # type: ignore[index]
        if published[topic]:  # type: ignore[index]
            problems.append(f"{topic}: 0 of {published[topic]} recorded")  # type: ignore[index]
    by = {t: {who: int(v.get("recorded") or 0) for who, v in s["by_publisher"].items()}
          for t, s in statement.items() if isinstance(s.get("by_publisher"), dict)}
    return Completeness(rows, problems, by, rejections)


def command_authority(path: str | os.PathLike[str]
                      ) -> tuple[set[str], dict[str, dict[str, int]]]:
    """What the bag's plants said of their commands, from their thrusters statuses on
    ``/diagnostics`` (one pass): the publishers they obeyed (empty if none says: on the
    commands only their samples are owed; another's never reached the run, heard or
    not), and per status name the commands each other publisher had rejected (the
    last status of each plant)."""
    obeyed: set[str] = set()
    rejections: dict[str, dict[str, int]] = {}
    diag = [t for t in bag_topics(path) if t == topics.DIAGNOSTICS]
    for _, msg in (decoded(path, diag).get(topics.DIAGNOSTICS, []) if diag else []):
        for status in msg.status:
            if not status.name.endswith(topics.THRUSTERS_STATUS):
                continue
            obeyed |= {w for kv in status.values if kv.key == topics.OBEYS_KEY
                       for w in kv.value.split(",") if w}
            rejections[status.name] = {kv.key[len(topics.REJECTED_KEY):]: int(kv.value)
                                       for kv in status.values if kv.key.startswith(
                                           topics.REJECTED_KEY) and kv.value.isdigit()}
    return obeyed, rejections
