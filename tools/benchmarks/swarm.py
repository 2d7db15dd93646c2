"""Benchmark of ``hgar-fc --count N`` at real time: how many vehicles one process keeps in time.

Figures (printed by ``tools/bench.py``, not asserted; issue 16's target in brackets):

* ``swarm_realtime_max`` [>= 50]: the largest N for which ``hgar-fc --count N`` (default streams,
  no client, ``--no-default-targets``) runs ``SWARM_RUN_S`` simulated seconds at real time with
  fewer than ``MAX_OVERRUN_SHARE`` of its ticks overrun (started more than one period late) and
  no slip. Found by doubling N from 1 until a run fails, then bisecting between the last pass
  and the first failure.
* ``swarm_cpu_share_per_vehicle``: process CPU / wall / N of the largest passing run.
* ``swarm_work_realtime_max``: the largest N whose run has fewer than ``MAX_OVERRUN_SHARE`` of
  its ticks late by the swarm's own work (work overruns, docs/performance.md 5.1): what the
  vehicles' cost allows, whatever else the machine runs (the host's overruns left out); the
  same trials, continued where needed.
* ``swarm_capacity_vehicles``: ``CAPACITY_COUNT`` x the lockstep real-time factor of
  ``hgar-fc --count CAPACITY_COUNT --lockstep``: vehicle seconds per wall second, the number of
  vehicles the CPU could keep at real time if nothing else ran. Unlike ``swarm_realtime_max``
  it does not fall to zero when other processes preempt this one (a loaded shared machine).

Each trial is a fresh process, as users run it. ``HGAR_BENCH_SWARM_S`` shortens the runs for a
quick look (the issue's figure is for 60 s).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable
from dataclasses import dataclass

from hgar_fc.app import parse_summary
from hgar_fc.mavlink.transport import PortPlan
from hgar_fc.testing.process import EXIT_WITH_PARENT, hgar_fc_command

SWARM_RUN_S = float(os.environ.get("HGAR_BENCH_SWARM_S", "60"))
MAX_OVERRUN_SHARE = 0.01
FIRST_INSTANCE = 0
COUNT_LIMIT = 255


CAPACITY_COUNT = 10
CAPACITY_RUN_S = 5.0


def _free_first_instance(count: int) -> int:
    for first in range(FIRST_INSTANCE, 255 - count + 1):
        if all(PortPlan.for_instance(first + k).can_bind() for k in range(count)):
            return first
    raise RuntimeError(f"no {count} consecutive free instances")


def _run(count: int, run_s: float, *extra: str) -> str:
    cmd = [*hgar_fc_command(), EXIT_WITH_PARENT]
    first = _free_first_instance(count)
    out = subprocess.run(
        [
            *cmd,
            "--count",
            str(count),
            "--instance",
            str(first),
            "--no-default-targets",
            "--duration",
            str(run_s),
            "--log-level",
            "error",
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=run_s * 50 + 120,
    )
    return out.stdout + out.stderr


@dataclass(frozen=True)
class Trial:
    """One real-time run of ``hgar-fc --count N``, from its exit summary."""

    overrun_share: float
    """Overruns per tick (1.0 when the summary has none to give)."""
    work_overrun_share: float
    """Overruns of the swarm's own work per tick (docs/performance.md 5.1)."""
    cpu_per_vehicle: float
    """Process CPU / wall / N."""


def trial(count: int, run_s: float = SWARM_RUN_S) -> Trial:
    """One real-time run of ``count`` vehicles for ``run_s`` simulated seconds."""
    out = _run(count, run_s)
    try:
        got = parse_summary(out)
    except ValueError:
        raise RuntimeError(f"no summary from hgar-fc --count {count}: {out[-2000:]}") from None
    share = 1.0 if got.overrun_share is None or not got.ticks else got.overrun_share
    work = 1.0 if got.work_overrun_share is None or not got.ticks else got.work_overrun_share
    return Trial(share, work, got.cpu_share / count)


def largest_passing(passes: Callable[[int], bool], limit: int = COUNT_LIMIT) -> int:
    """The largest N in 1..limit for which ``passes(N)`` holds, assuming that a swarm failing
    at N fails beyond it: double from 1 until a failure, then bisect (0 if 1 fails)."""
    passed, failed = 0, 0
    n = 1
    while n <= limit:
        if not passes(n):
            failed = n
            break
        passed = n
        n *= 2
    if failed == 0:
        if passed == limit:
            return passed
        failed = limit + 1
    while failed - passed > 1:
        mid = (passed + failed) // 2
        if passes(mid):
            passed = mid
        else:
            failed = mid
    return passed


def bench_swarm() -> dict[str, float]:
    """The largest real-time swarm, and the largest its own work allows (each trial run once)."""
    trials: dict[int, Trial] = {}

    def run(n: int) -> Trial:
        if n not in trials:
            trials[n] = trial(n)
        return trials[n]

    best = largest_passing(lambda n: run(n).overrun_share < MAX_OVERRUN_SHARE)
    own = largest_passing(lambda n: run(n).work_overrun_share < MAX_OVERRUN_SHARE)
    return {
        "swarm_realtime_max": float(best),
        "swarm_cpu_share_per_vehicle": trials[best].cpu_per_vehicle if best else float("nan"),
        "swarm_work_realtime_max": float(own),
    }


def bench_swarm_capacity() -> dict[str, float]:
    """Vehicle seconds per wall second of a lockstep swarm of CAPACITY_COUNT."""
    out = _run(CAPACITY_COUNT, CAPACITY_RUN_S, "--lockstep")
    try:
        got = parse_summary(out)
    except ValueError:
        raise RuntimeError(f"no summary from the lockstep swarm: {out[-2000:]}") from None
    return {"swarm_capacity_vehicles": CAPACITY_COUNT * got.real_time_factor}


BENCHMARKS = {"swarm": bench_swarm, "swarm_capacity": bench_swarm_capacity}
