"""Ask the operating system to wake the paced loop on time: timer slack and a short slice.

Role: the paced runner (``hgar_fc.scheduler``) sleeps until every 1 ms tick; how late the OS
wakes it and runs it is the host's part of a tick's lateness (docs/performance.md 5). Two
Linux settings of the calling thread shorten it, without privileges and without giving the
thread a larger share of the CPU:

* **Timer slack** (``prctl(PR_SET_TIMERSLACK)``): Linux lets the timers of a normal thread
  fire up to 50 us late so that it can batch wake-ups; a loop that wakes once per millisecond
  has nothing to batch, so it asks for ``TIMER_SLACK_NS``.
* **A short scheduler slice** (``sched_setattr`` with ``sched_runtime`` for a SCHED_OTHER
  thread; EEVDF, Linux >= 6.12): the slice a thread asks for sets its virtual deadline. A
  thread that wakes with a short slice preempts a CPU-bound one at once, where with the default
  slice (0.75 ms x (1 + log2 CPUs)) it may wait for that one's slice to end, past its tick. The
  thread's weight (its nice value, its share of the CPU) is kept: it runs sooner, not more.
  ``SLICE_NS`` is the kernel's minimum, 0.1 ms, about one tick's work.

Both are best effort: on another system, an older kernel, an unknown architecture or a thread
with a real-time policy (``chrt``), nothing is changed and ``WakeupTuning`` says so. They apply
to the calling thread (and threads and processes it creates later). The environment variable
``WAKEUP_HINTS_ENV`` set to ``0`` turns both off (for comparisons: tools/bench.py).
"""

from __future__ import annotations

import ctypes
import os
import re
import struct
import sys
from dataclasses import dataclass

TIMER_SLACK_NS = 1_000
"""Timer slack asked for [ns] (Linux default 50,000)."""
SLICE_NS = 100_000
"""Scheduler slice asked for [ns]; Linux clamps a custom slice to 0.1..100 ms."""
WAKEUP_HINTS_ENV = "HGAR_FC_WAKEUP_HINTS"

_PR_SET_TIMERSLACK = 29
_SCHED_OTHER = 0
_SCHED_ATTR = struct.Struct("IIQiIQQQ")
"""struct sched_attr, first version (48 bytes): size, policy, flags, nice, priority, runtime,
deadline, period."""
_SYS_SCHED_SETATTR = {"x86_64": 314, "aarch64": 274, "riscv64": 274, "armv7l": 380, "i686": 351}
_SLICE_KERNEL = (6, 12)
"""The first Linux with custom slices for SCHED_OTHER (older ones ignore ``sched_runtime``)."""


@dataclass(frozen=True)
class WakeupTuning:
    """What was applied to the calling thread."""

    timer_slack_ns: int | None
    """The slack set [ns]; None: not set (unchanged)."""
    slice_ns: int | None
    """The scheduler slice set [ns]; None: not set."""

    def line(self) -> str:
        """``wake-up hints: timer slack 1 us, scheduler slice 0.1 ms`` (or ``none``)."""
        parts = []
        if self.timer_slack_ns is not None:
            parts.append(f"timer slack {self.timer_slack_ns / 1e3:g} us")
        if self.slice_ns is not None:
            parts.append(f"scheduler slice {self.slice_ns / 1e6:g} ms")
        return "wake-up hints: " + (", ".join(parts) if parts else "none")


def tune_current_thread() -> WakeupTuning:
    """Apply both hints to the calling thread where the system has them (module docstring)."""
    if os.environ.get(WAKEUP_HINTS_ENV, "1") == "0" or not sys.platform.startswith("linux"):
        return WakeupTuning(None, None)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
    except OSError:
        return WakeupTuning(None, None)
    return WakeupTuning(_set_timer_slack(libc), _set_slice(libc))


def _set_timer_slack(libc: ctypes.CDLL) -> int | None:
    ok = libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(TIMER_SLACK_NS), 0, 0, 0) == 0
    return TIMER_SLACK_NS if ok else None


def kernel_version(release: str) -> tuple[int, int]:
    """(major, minor) of a ``uname -r`` string such as ``6.18.44-generic``; (0, 0) if unreadable."""
    match = re.match(r"(\d+)\.(\d+)", release)
    return (int(match[1]), int(match[2])) if match else (0, 0)


def _set_slice(libc: ctypes.CDLL) -> int | None:
    uname = os.uname()
    number = _SYS_SCHED_SETATTR.get(uname.machine)
    if number is None or kernel_version(uname.release) < _SLICE_KERNEL:
        return None
    try:
        if os.sched_getscheduler(0) != _SCHED_OTHER:
            return None  # a real-time or batch policy the user chose: leave it
        nice = os.getpriority(os.PRIO_PROCESS, 0)  # this thread's, kept as it is
    except OSError:
        return None
    attr = ctypes.create_string_buffer(
        _SCHED_ATTR.pack(_SCHED_ATTR.size, _SCHED_OTHER, 0, nice, 0, SLICE_NS, 0, 0)
    )
    if libc.syscall(number, 0, attr, 0) != 0:
        return None
    return SLICE_NS
