"""How fast SIGTERM stops a running ``hgar-fc`` at any speed (issue 10 item 6: within 100 ms).

Figures (printed by ``tools/bench.py``, not asserted), for ``--speedup 0.001``, ``--speedup 1``
and ``--lockstep``, the median of ``REPEATS`` stops:

* ``stop_summary_ms_<mode>``: SIGTERM sent -> the exit summary line read ("hgar-fc stopped
  ..."): the loop noticed the signal, the parameters were saved and the sockets closed;
* ``stop_exit_ms_<mode>``: SIGTERM sent -> the process gone (interpreter teardown included).

The paced runner sleeps until its next tick (1 s at ``--speedup 0.001``); a signal wakes it
through ``signal.set_wakeup_fd`` (docs/mavlink.md 2), so the figures do not grow with the sleep.
"""

from __future__ import annotations

import signal
import statistics
import time

from tools.benchmarks.emulator import _start

REPEATS = 3
MODES = {"0p001": ("--speedup", "0.001"), "1": ("--speedup", "1"), "lockstep": ("--lockstep",)}
RUN_BEFORE_STOP_S = 1.0


def _stop_once(args: tuple[str, ...]) -> tuple[float, float]:
    proc, _ = _start(*args)
    time.sleep(RUN_BEFORE_STOP_S)
    assert proc.stdout is not None
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGTERM)
    summary_s = float("nan")
    for line in proc.stdout:
        if line.startswith("hgar-fc stopped"):
            summary_s = time.perf_counter() - t0
            break
    proc.wait(timeout=60)
    return summary_s * 1e3, (time.perf_counter() - t0) * 1e3


def bench_stop_latency() -> dict[str, float]:
    figures: dict[str, float] = {}
    for name, args in MODES.items():
        runs = [_stop_once(args) for _ in range(REPEATS)]
        figures[f"stop_summary_ms_{name}"] = statistics.median(r[0] for r in runs)
        figures[f"stop_exit_ms_{name}"] = statistics.median(r[1] for r in runs)
    return figures


BENCHMARKS = {"stop_latency": bench_stop_latency}
