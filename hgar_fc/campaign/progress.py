"""A progress bar with an ETA for campaigns, on a terminal or in a log.

Role: show runs done (resumed ones included), failed, the rate and the time left. The rate counts
only the runs finished in this session (resumed runs took no time now), so the ETA is
remaining runs / (runs finished / wall time since the first submission). On a terminal the bar is
redrawn in place at most ``min_interval_s`` apart; elsewhere (a CI log, a file) a line is printed
every ``log_every_s``. The clock is passed in (wall time; this is the engine's side).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

BAR_WIDTH = 28


def format_duration(seconds: float) -> str:
    """h:mm:ss or m:ss."""
    s = max(0, round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Counts finished runs and draws the bar; ``update`` after each run, ``close`` at the end."""

    def __init__(
        self,
        total: int,
        done: int = 0,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
        min_interval_s: float = 0.1,
        log_every_s: float = 30.0,
        label: str = "runs",
    ) -> None:
        self.total = total
        self.resumed = done
        self.finished = 0
        self.failed = 0
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.start = clock()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = min_interval_s if self.tty else log_every_s
        self.label = label
        self._last = -float("inf")
        self._drawn: tuple[int, int] | None = None

    def begin(self) -> None:
        """Start the rate clock: the first run is submitted now (start-up is not run time)."""
        self.start = self.clock()

    @property
    def done(self) -> int:
        return self.resumed + self.finished

    def rate(self) -> float | None:
        """Runs per second of wall time in this session (None before the first)."""
        elapsed = self.clock() - self.start
        return self.finished / elapsed if self.finished and elapsed > 0 else None

    def eta_s(self) -> float | None:
        rate = self.rate()
        return (self.total - self.done) / rate if rate else None

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        filled = round(BAR_WIDTH * frac)
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        rate = self.rate()
        eta = self.eta_s()
        parts = [
            f"[{bar}] {self.done}/{self.total} {self.label} {100 * frac:3.0f}%",
            f"{self.failed} failed" if self.failed else "",
            f"{rate:.2f}/s" if rate else "",
            f"elapsed {format_duration(self.clock() - self.start)}",
            f"ETA {format_duration(eta)}" if eta is not None else "ETA --:--",
        ]
        return "  ".join(p for p in parts if p)

    def update(self, failed: bool = False) -> None:
        self.finished += 1
        self.failed += int(failed)
        self.draw()

    def draw(self, force: bool = False) -> None:
        now = self.clock()
        state = (self.done, self.failed)
        if not self.tty and state == self._drawn and self.done == self.total:
            return  # a log gets the final line once
        if not force and now - self._last < self.interval and self.done < self.total:
            return
        self._last = now
        self._drawn = state
        if self.tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        self.draw(force=True)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
