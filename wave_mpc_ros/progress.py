"""A small stderr progress bar (no dependency): redraws on a TTY, prints every 10 % otherwise."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """``bar(done, total)`` updates; quiet runs pass ``enabled=False``."""

    def __init__(self, label: str, *, stream: TextIO | None = None, enabled: bool = True,
                 min_interval_s: float = 0.2) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = self.stream.isatty()
        self.start = time.monotonic()
        self.last = 0.0
        self.last_decile = -1
        self.min_interval_s = min_interval_s

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        now = time.monotonic()
        frac = done / total
        elapsed = now - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        if self.tty:
            if done < total and now - self.last < self.min_interval_s:
                return
            self.last = now
            width = 30
            filled = int(width * frac)
            bar = "#" * filled + "-" * (width - filled)
            self.stream.write(f"\r{self.label:<28} [{bar}] {100 * frac:5.1f}%  "
                              f"{elapsed:6.1f}s elapsed, {eta:6.1f}s left ")
            if done >= total:
                self.stream.write("\n")
            self.stream.flush()
        else:
            decile = int(10 * frac)
            if decile != self.last_decile and (decile > self.last_decile):
                self.last_decile = decile
                self.stream.write(f"{self.label}: {100 * frac:.0f}% ({elapsed:.1f}s)\n")
                self.stream.flush()
