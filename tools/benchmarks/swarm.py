"""Benchmark of ``hgar-fc --count N`` at real time: how many vehicles one process keeps in time.

Figures (printed by ``tools/bench.py``, not asserted; issue 16's target in brackets):

* ``swarm_realtime_max`` [>= 50]: the largest N for which ``hgar-fc --count N`` (default streams,
  no client, ``--no-default-targets``) runs ``SWARM_RUN_S`` simulated seconds at real time with
  fewer than ``MAX_OVERRUN_SHARE`` of its ticks overrun (started more than one period late) and
  no slip. Found by doubling N from 1 until a run fails, then bisecting between the last pass
  and the first failure.
* ``swarm_cpu_share_per_vehicle``: process CPU / wall / N of the largest passing run.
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
import sys
from pathlib import Path

from hgar_fc.app import parse_summary
from hgar_fc.mavlink.transport import PortPlan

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
    script = Path(sys.executable).parent / "hgar-fc"
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "hgar_fc"]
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


def trial(count: int, run_s: float = SWARM_RUN_S) -> tuple[bool, float, float]:
    """(passed, overrun share, cpu share per vehicle) of one real-time run of ``count``."""
    out = _run(count, run_s)
    try:
        got = parse_summary(out)
    except ValueError:
        raise RuntimeError(f"no summary from hgar-fc --count {count}: {out[-2000:]}") from None
    share = 1.0 if got.overrun_share is None or not got.ticks else got.overrun_share
    return share < MAX_OVERRUN_SHARE, share, got.cpu_share / count


def bench_swarm() -> dict[str, float]:
    """The largest real-time swarm: double, then bisect."""
    passed, failed = 0, 0
    cpu_of: dict[int, float] = {}
    n = 1
    while n <= COUNT_LIMIT:
        ok, _, cpu = trial(n)
        if not ok:
            failed = n
            break
        passed, cpu_of[n] = n, cpu
        n *= 2
    if failed == 0:
        failed = COUNT_LIMIT + 1
    while failed - passed > 1:
        mid = (passed + failed) // 2
        ok, _, cpu = trial(mid)
        if ok:
            passed, cpu_of[mid] = mid, cpu
        else:
            failed = mid
    return {
        "swarm_realtime_max": float(passed),
        "swarm_cpu_share_per_vehicle": cpu_of.get(passed, float("nan")),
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
