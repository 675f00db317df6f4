"""A DDS domain ID of one's own: runs side by side on this machine never share one.

Test sessions (IDs 1-60) and benchmarks (61-100) each claim an ID by holding an
exclusive lock on ``<tmp>/wave_mpc_ros_domains/<id>.lock`` for their lifetime
(released by the OS when the process exits, even on a crash), so two concurrent
sessions cannot pick the same ID, as ``pid % n`` could. ROS 2 documents 0-101
as the safe range on Linux.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

_held: list[int] = []  # open lock descriptors: closing one frees its ID


def claim_domain(ids: range) -> int:
    """The first free ID of ``ids`` (searched from this pid's place in it), held until
    the process exits; RuntimeError if every ID is taken."""
    folder = Path(tempfile.gettempdir()) / "wave_mpc_ros_domains"
    folder.mkdir(exist_ok=True)
    start = os.getpid() % len(ids)
    for i in range(len(ids)):
        domain = ids[(start + i) % len(ids)]
        fd = os.open(folder / f"{domain}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _held.append(fd)
        return domain
    raise RuntimeError(f"every DDS domain {ids.start}-{ids.stop - 1} is taken on this machine")
