"""Shared timing helper for the benchmark modules: median of batches of a repeated call."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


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
