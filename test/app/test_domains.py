"""Concurrent sessions never share a DDS domain (wave_mpc_ros.app.domains)."""

from __future__ import annotations

import subprocess
import sys

HOLD = ("import sys, time; from wave_mpc_ros.app.domains import claim_domain; "
        "print(claim_domain(range(int(sys.argv[1]), int(sys.argv[1]) + 3)), flush=True); "
        "sys.stdin.read()")


def _holder(first: int) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(first)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, proc.stdout.readline().strip()


def test_side_by_side_claims_get_distinct_ids_and_exit_frees_them():
    first = 900_000  # a private range: never a session's real domain
    holders = [_holder(first) for _ in range(3)]
    try:
        assert sorted(int(d) for _, d in holders) == [first, first + 1, first + 2]
        full = subprocess.run([sys.executable, "-c", HOLD, str(first)], input="",
                              capture_output=True, text=True, timeout=60)
        assert full.returncode != 0 and "is taken on this machine" in full.stderr
        gone, freed = holders.pop()
        gone.communicate("")  # its exit releases the lock
        again, got = _holder(first)
        holders.append((again, got))
        assert got == freed
    finally:
        for proc, _ in holders:
            proc.communicate("")
