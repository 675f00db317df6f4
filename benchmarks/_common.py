"""What every benchmark shares: its own DDS domains, kept apart from the tests'.

ROS 2 documents domain IDs 0-101 as the safe range on Linux (higher IDs can
collide with ephemeral ports). The test suite takes 1-60 (test/conftest.py),
benchmarks 61-100, so a benchmark never sees a test's topics.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
from collections.abc import Iterator

BENCH_DOMAINS = range(61, 101)


def domain_id() -> int:
    """A domain of this benchmark process's own, held until it exits (another
    call claims another: for runs side by side)."""
    from wave_mpc_ros.app.domains import claim_domain

    return claim_domain(BENCH_DOMAINS)


def isolate() -> None:
    """Use this process's benchmark domain, discovery on this machine only."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(domain_id()))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def _spin(stop) -> None:  # type: ignore[no-untyped-def]
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x = (x * 1103515245 + 12345) % 2**31


@contextlib.contextmanager
def cpu_hogs(n: int) -> Iterator[None]:
    """``n`` CPU-bound processes running for the duration of the ``with`` block."""
    stop = mp.Event()
    hogs = [mp.Process(target=_spin, args=(stop,), daemon=True) for _ in range(n)]
    for h in hogs:
        h.start()
    try:
        yield
    finally:
        stop.set()
        for h in hogs:
            h.join(timeout=5)
