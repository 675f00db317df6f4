"""The bringup's CPU time per node and per step (benchmarks/stack_lockstep.py's table)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

from wave_mpc_ros.app.bringup import _proc_cpu_s, cpu_per_step_ms

BUSY = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.4: pass\n"


def test_cpu_of_this_process_follows_its_process_time():
    before, clock = _proc_cpu_s(os.getpid()), time.process_time()
    while time.process_time() - clock < 0.3:
        pass
    grown, clocked = _proc_cpu_s(os.getpid()) - before, time.process_time() - clock
    # /proc counts in clock ticks (10 ms here): two ticks either side at most
    assert abs(grown - clocked) <= 0.03, (grown, clocked)


def test_cpu_of_a_process_whose_name_holds_a_space_and_a_parenthesis(tmp_path: Path):
    odd = tmp_path / "py ) x"
    odd.symlink_to(sys.executable)
    proc = subprocess.Popen([str(odd), "-c", BUSY + "import sys; sys.stdin.read()"],
                            stdin=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30.0
        while _proc_cpu_s(proc.pid) < 0.4 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert 0.4 <= _proc_cpu_s(proc.pid) < 5.0
    finally:
        proc.communicate(b"")


def test_cpu_of_no_such_process_is_nan():
    assert math.isnan(_proc_cpu_s(2**22 + 12345))  # above any kernel's pid_max


def test_cpu_per_step_is_the_difference_over_the_steps_between():
    got = cpu_per_step_ms((10, {"plant": 1.0, "mpc": 2.0, "gone": 1.0}),
                          (110, {"plant": 1.5, "mpc": 2.0, "gone": float("nan"), "new": 3.0}))
    assert got == {"plant": 5.0, "mpc": 0.0}
    assert cpu_per_step_ms((10, {"plant": 1.0}), (10, {"plant": 2.0})) == {}
