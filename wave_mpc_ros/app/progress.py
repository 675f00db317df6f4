"""A small stderr progress bar (no dependency): redraws on a TTY; otherwise a line
every 10 % and at least every ``heartbeat_s`` (a background beat keeps slow work
from going silent), nothing at all for work shorter than ``quiet_below_s``."""

from __future__ import annotations

import math
import sys
import threading
import time
from typing import TextIO


def _duration(seconds: float) -> str:
    """'4.2 s', '42 s', '3 min 05 s', '1 h 02 min'."""
    if not math.isfinite(seconds):
        return "?"
    s = round(seconds)
    if s < 60:
        return f"{seconds:.1f} s" if seconds < 10 else f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class ProgressBar:
    """``bar(done, total)`` updates; quiet runs pass ``enabled=False``."""

    def __init__(self, label: str, *, stream: TextIO | None = None, enabled: bool = True,
                 min_interval_s: float = 0.2, heartbeat_s: float = 15.0,
                 quiet_below_s: float = 2.0) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = self.stream.isatty()
        self.start = time.monotonic()
        self.last = 0.0
        self.last_line = self.start
        self.last_decile = 0
        self.printed = self.finished = False
        self.state: tuple[int, int] | None = None
        self.min_interval_s = min_interval_s
        self.heartbeat_s = heartbeat_s
        self.quiet_below_s = quiet_below_s
        self._lock = threading.Lock()
        self._stop = threading.Event()
        if enabled:
            threading.Thread(target=self._beat, daemon=True, name="progress").start()

    def _beat(self) -> None:
        period = self.min_interval_s * 5 if self.tty else self.heartbeat_s
        while not self._stop.wait(period):
            if self.state is not None:
                self(*self.state, beat=True)

    def close(self) -> None:
        """Stop the background beat (also stopped when the work completes)."""
        self._stop.set()

    def __call__(self, done: float, total: float, *, beat: bool = False) -> None:
        if not self.enabled or total <= 0:
            return
        with self._lock:
            if self.finished:
                return
            self.state = (done, total)
            now = time.monotonic()
            frac = min(1.0, done / total)
            elapsed = now - self.start
            eta = elapsed / frac - elapsed if frac > 0 else float("nan")
            if done >= total:
                self.finished = True
                self._stop.set()
            if elapsed < self.quiet_below_s and not self.printed:
                return  # short work: no progress at all
            if self.tty:
                if not self.finished and now - self.last < self.min_interval_s:
                    return
                self.last = now
                self.printed = True
                width = 30
                filled = int(width * frac)
                bar = "#" * filled + "-" * (width - filled)
                self.stream.write(f"\r{self.label:<28} [{bar}] {100 * frac:5.1f}%  "
                                  f"{_duration(elapsed)} elapsed, ~{_duration(eta)} left ")
                if self.finished:
                    self.stream.write("\n")
                self.stream.flush()
                return
            decile = int(10 * frac)
            if not (decile > self.last_decile or self.finished
                    or now - self.last_line >= self.heartbeat_s):
                return
            self.last_decile = max(decile, self.last_decile)
            self.last_line = now
            self.printed = True
            tail = (f"done in {_duration(elapsed)}" if self.finished else
                    f"{_duration(elapsed)} elapsed, ~{_duration(eta)} left"
                    + (", still working" if beat else ""))
            self.stream.write(f"{self.label}: {100 * frac:.0f}% ({tail})\n")
            self.stream.flush()
