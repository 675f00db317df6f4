"""The progress bar: silent for short work, never silent for long, labelled times."""

from __future__ import annotations

import io
import time

from wave_mpc_ros.app.progress import ProgressBar, _duration


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def _bar(monkeypatch, **kw):
    clock = Clock()
    monkeypatch.setattr(time, "monotonic", clock)
    out = io.StringIO()
    bar = ProgressBar("work", stream=out, **kw)
    bar.close()  # no background beat: these tests drive the clock themselves
    return bar, out, clock


def test_short_work_prints_nothing(monkeypatch):
    bar, out, clock = _bar(monkeypatch)
    for k in range(1, 11):
        clock.now += 0.02
        bar(k, 10)
    assert out.getvalue() == ""


def test_long_work_prints_deciles_heartbeats_and_one_done_line(monkeypatch):
    bar, out, clock = _bar(monkeypatch, heartbeat_s=15.0)
    clock.now += 5.0
    bar(1, 10)           # 10 %, 5 s in
    clock.now += 40.0
    bar(1, 10)           # no new decile, but 40 s of silence: a heartbeat line
    clock.now += 1.0
    bar(1, 10)           # too soon for another
    clock.now += 1.0
    bar(10, 10)
    bar(10, 10)          # finished once
    lines = out.getvalue().splitlines()
    assert lines == ["work: 10% (5.0 s elapsed, ~45 s left)",
                     "work: 10% (45 s elapsed, ~6 min 45 s left)",
                     "work: 100% (done in 47 s)"]


def test_durations_say_their_unit():
    assert [_duration(x) for x in (4.24, 42.0, 185.0, 3720.0)] == [
        "4.2 s", "42 s", "3 min 05 s", "1 h 02 min"]


def test_the_background_beat_speaks_while_the_work_is_silent():
    out = io.StringIO()
    bar = ProgressBar("slow", stream=out, heartbeat_s=0.1, quiet_below_s=0.0)
    bar(1, 10)
    deadline = time.monotonic() + 30
    while "still working" not in out.getvalue() and time.monotonic() < deadline:
        time.sleep(0.05)
    bar(10, 10)
    assert "still working" in out.getvalue()
    assert out.getvalue().splitlines()[-1].startswith("slow: 100% (done in")
