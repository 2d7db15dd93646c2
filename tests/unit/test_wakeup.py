"""Wake-up hints of the paced loop (``hgar_fc.wakeup``): what they set, on this thread only,
keeping its nice value; read back from the kernel. Whether they make ticks start sooner is a
wall-clock question for tools/bench.py (docs/performance.md 5)."""

from __future__ import annotations

import ctypes
import os
import sys
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from hgar_fc import wakeup
from hgar_fc.wakeup import SLICE_NS, TIMER_SLACK_NS, WAKEUP_HINTS_ENV, kernel_version

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux settings")
_PR_GET_TIMERSLACK = 30


def _in_thread(fn: Callable[[], object]) -> object:
    """Run ``fn`` in a new thread (the hints change the calling thread; keep pytest's as it is)."""
    out: list[object] = []
    t = threading.Thread(target=lambda: out.append(fn()))
    t.start()
    t.join()
    return out[0]


def _timer_slack_ns() -> int:
    return ctypes.CDLL(None).prctl(_PR_GET_TIMERSLACK, 0, 0, 0, 0)


def _slice_ns() -> int | None:
    """This thread's EEVDF slice from /proc (kernels with scheduler debug output only)."""
    path = Path("/proc/thread-self/sched")
    if not path.exists():
        return None
    for line in path.read_text().splitlines():
        if line.startswith("se.slice"):
            return int(line.split(":")[1])
    return None


@linux
def test_the_hints_set_the_timer_slack_and_slice_of_the_calling_thread_only() -> None:
    slack_before = _timer_slack_ns()

    def tuned() -> tuple[wakeup.WakeupTuning, int, int | None]:
        return wakeup.tune_current_thread(), _timer_slack_ns(), _slice_ns()

    tuning, slack, slice_ns = _in_thread(tuned)  # type: ignore[misc]
    assert tuning.timer_slack_ns == TIMER_SLACK_NS and slack == TIMER_SLACK_NS
    if tuning.slice_ns is not None:
        assert tuning.slice_ns == SLICE_NS
        assert slice_ns in (None, SLICE_NS), "the kernel holds the slice asked for"
        assert "scheduler slice 0.1 ms" in tuning.line()
    assert _timer_slack_ns() == slack_before, "the test's own thread is untouched"


@linux
def test_the_slice_keeps_the_threads_nice_value() -> None:
    """sched_setattr sets the nice value too: the hint passes the thread's own, so a vehicle
    started with ``nice -n 5`` keeps its lower priority (even when run by root)."""

    def niced() -> int:
        os.setpriority(os.PRIO_PROCESS, 0, 7)  # this thread (raising nice needs no privilege)
        wakeup.tune_current_thread()
        return os.getpriority(os.PRIO_PROCESS, 0)

    before_nice = os.getpriority(os.PRIO_PROCESS, 0)
    assert _in_thread(niced) == 7
    assert os.getpriority(os.PRIO_PROCESS, 0) == before_nice


@linux
def test_the_environment_variable_turns_the_hints_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(WAKEUP_HINTS_ENV, "0")

    def tuned() -> tuple[wakeup.WakeupTuning, int]:
        return wakeup.tune_current_thread(), _timer_slack_ns()

    tuning, slack = _in_thread(tuned)  # type: ignore[misc]
    assert tuning == wakeup.WakeupTuning(None, None)
    assert tuning.line() == "wake-up hints: none"
    assert slack == _timer_slack_ns(), "a new thread inherits the unchanged slack"


def test_kernel_versions_are_read_from_uname_release_strings() -> None:
    assert kernel_version("6.18.44-fc-v2836") == (6, 18)
    assert kernel_version("6.12.0") == (6, 12) >= wakeup._SLICE_KERNEL
    assert kernel_version("5.15.0-91-generic") == (5, 15) < wakeup._SLICE_KERNEL
    assert kernel_version("6.1-rc2") == (6, 1), "not 6.12: the minor number ends at the dash"
    assert kernel_version("garbage") == (0, 0)
