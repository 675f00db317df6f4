"""What every benchmark shares: its own DDS domains, kept apart from the tests'.

ROS 2 documents domain IDs 0-101 as the safe range on Linux (higher IDs can
collide with ephemeral ports). The test suite takes 1-60 (test/conftest.py),
benchmarks 61-100, so a benchmark never sees a test's topics.
"""

from __future__ import annotations

import os

BENCH_DOMAINS = range(61, 101)


def domain_id(offset: int = 0) -> int:
    """A domain for this benchmark process (``offset`` for runs side by side)."""
    return BENCH_DOMAINS[(os.getpid() + offset) % len(BENCH_DOMAINS)]


def isolate() -> None:
    """Use this process's benchmark domain, discovery on this machine only."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(domain_id()))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
