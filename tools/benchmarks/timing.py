"""Shared timing helpers for the benchmark modules: median of batches of a repeated call, and
what the host did to a vehicle process (its wait for a core, the hypervisor's steal)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


def median_us_per_call(
    batch: Callable[[int], None], calls_per_batch: int, batches: int = 7, warmup: int = 1000
) -> tuple[float, float]:
    """(median, minimum) microseconds per call over ``batches`` runs of ``batch(calls)``.

    ``batch(n)`` must perform the measured operation ``n`` times; the median of several batches
    is robust to a batch disturbed by another process.
    """
    batch(warmup)
    per_call = []
    for _ in range(batches):
        t0 = time.perf_counter_ns()
        batch(calls_per_batch)
        per_call.append((time.perf_counter_ns() - t0) / calls_per_batch / 1e3)
    return statistics.median(per_call), min(per_call)


@dataclass(frozen=True)
class HostSample:
    """Counters of a process's main thread and of the machine at one instant (Linux /proc)."""

    wall_ns: int
    run_ns: int
    """CPU time the thread ran [ns] (/proc/PID/schedstat, field 1)."""
    wait_ns: int
    """Time the thread was runnable but waited for a core [ns] (schedstat field 2, run_delay)."""
    steal_ticks: int
    """Time the hypervisor ran something else on the machine's CPUs [USER_HZ] (/proc/stat)."""
    total_ticks: int


def host_sample(pid: int) -> HostSample | None:
    """A ``HostSample`` of process ``pid`` (its main thread: the vehicle's loop), or None where
    /proc does not have the counters."""
    try:
        with open(f"/proc/{pid}/schedstat") as f:
            run_ns, wait_ns = (int(v) for v in f.read().split()[:2])
        with open("/proc/stat") as f:
            cpu = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    steal = cpu[7] if len(cpu) > 7 else 0
    return HostSample(time.perf_counter_ns(), run_ns, wait_ns, steal, sum(cpu[:8]))


def host_shares(a: HostSample | None, b: HostSample | None) -> dict[str, float]:
    """Between two samples: ``run_frac`` (the thread's CPU / wall), ``run_delay_frac`` (its
    wait for a core / wall: the runqueue part of a late tick) and ``steal_frac`` (the machine's
    CPU time taken by the hypervisor / all CPU time); nan without samples."""
    if a is None or b is None or b.wall_ns <= a.wall_ns:
        nan = float("nan")
        return {"run_frac": nan, "run_delay_frac": nan, "steal_frac": nan}
    wall = b.wall_ns - a.wall_ns
    total = b.total_ticks - a.total_ticks
    return {
        "run_frac": (b.run_ns - a.run_ns) / wall,
        "run_delay_frac": (b.wait_ns - a.wait_ns) / wall,
        "steal_frac": (b.steal_ticks - a.steal_ticks) / total if total else float("nan"),
    }
