"""Simulation clock, task table and runners: the loop that drives plant, firmware and MAVLink I/O.

Role: the only module that decides *when* things run. Tasks are registered once, in one table
(ArduCopter ``scheduler_tasks[]`` style), each with a rate that divides the base rate; a tick runs
the tasks due at that tick in table order, then advances the simulation clock by one base period.
Nothing below the scheduler reads the wall clock: every task gets the simulation time ``t_us``.

Time (docs/model.md 4.5): fixed step, base rate 1000 Hz (the plant's RK4 step dt = 1 ms); the
firmware
runs at 500 Hz; slower tasks at any divisor of the base rate. ``t_us`` is an integer count of
microseconds, so long runs do not drift.

Runners:
  * lockstep: as fast as possible, for N ticks, until a predicate holds, or until stopped;
  * paced: tick k starts at wall time ``start + k * period / speedup`` (speedup 1.0 = real time).
    Between ticks the runner sleeps by waiting on an I/O readiness callable (for example
    ``UdpTransport.wait``); when it reports data, the tasks flagged ``runs_on_io`` run at once, at
    the time of the coming tick, so a command is handled within the tick it arrives in. After
    that first early run the rest of the gap is slept (when at most ``IO_BATCH_MAX_NS``) and the
    readiness callable polled once more at the deadline, whose I/O run has the same time: what
    arrives later in the gap reaches the same tick in vehicle time as at once, and a flood of
    datagrams costs two wake-ups per tick, not one per datagram (only its ACKs' wall latency
    grows, by less than a period).
  * ``stop()`` only sets a flag, so it is safe to call from a signal handler.

The wall clock is injected (``WallClock``; ``SYSTEM_CLOCK`` by default), so the pacing logic is
tested in simulated wall time; how fast the real clock lets it run is a benchmark's question
(tools/bench.py), not a test's.

Statistics (``stats()``): tick-start jitter (actual minus ideal wall time) p50/p99/max, overruns
(ticks that started more than one wall period late), of them the *work overruns* (below), slips
(the runner fell more than ``max_lag_s`` behind and re-anchored its timeline instead of racing to
catch up), the loop's CPU time per tick p50/p99/max, per-task cost median/p99/max, wall and
simulated time, real-time factor, CPU share (process time / wall time).

Whose overrun (docs/performance.md 5). A paced tick can start late because the loop's own work
(its tasks, the I/O runs and the waits' system calls) took longer than the period, or because the
host did not run the loop when it was due: a late wake-up, a wait for a core behind other
processes, a stall of the virtual machine. The runner reads the thread's CPU time at every tick
start, ``c_k`` = the CPU time the loop used since the previous tick start, and keeps the lateness
the loop would have on a host that ran it whenever it was runnable and woke it exactly on time::

    own_k = max(0, own_(k-1) + c_k - period)

(a tick starts at its ideal time, or when the previous tick's CPU time is spent if that is
later). A *work overrun* is an overrun for which ``own_k`` alone exceeds the period: the vehicle
would have been late on any host. Since a thread cannot use more CPU time than wall time passes,
``own_k`` never exceeds the measured lateness, so the work overruns are a subset of the overruns;
the others are the host's. The thread CPU clock is a system call (about 1 us), read once per
paced tick only: lockstep does not read it.
Percentiles come from log-bucketed histograms (1.6 % resolution), so memory stays bounded on
runs of any length. Every tick's lateness is recorded; a task's cost is sampled, one run in
``COST_SAMPLE_EVERY`` (every run of a task that runs fewer times per hyperperiod), because two
clock reads and a histogram update per task and tick cost as much as a fast task itself
(docs/performance.md 5). ``sim_and_wall_s()`` gives the two times alone, without the percentiles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

BASE_RATE_HZ = 1000
"""Physics rate: RK4 with dt = 1 ms (docs/model.md 4.5); every task rate must divide it."""

DEFAULT_MAX_LAG_S = 0.1
"""Paced runs further behind than this re-anchor rather than run a burst of catch-up ticks."""

IO_BATCH_MAX_NS = 1_000_000
"""A paced gap's I/O after its first early run is left to the deadline's poll only when at
most this much wall time [ns] remains (a plain sleep, which ``stop()`` does not end: slow
``--speedup`` runs keep waking on every datagram)."""

COST_SAMPLE_EVERY = 7
"""A task's cost is timed on one run in this many. Prime, so that the sampled runs do not alias
with the periods of the work inside a task (streams every 20 or 100 ticks, a 50 Hz loop every 10
firmware runs): each phase of such a period is sampled as often as it occurs."""

_US_PER_S = 1_000_000
_NS_PER_US = 1_000
_NS_PER_S = 1_000_000_000


class WallClock(Protocol):
    """The wall clock the paced runner and the statistics read (injectable, so that tests of the
    pacing logic run in simulated wall time and hold on a loaded machine)."""

    def now_ns(self) -> int: ...

    def sleep(self, seconds: float) -> None: ...

    def cpu_s(self) -> float:
        """CPU time of the process [s] (the CPU share)."""
        ...

    def thread_cpu_ns(self) -> int:
        """CPU time of the calling thread, the loop's [ns] (the work overruns)."""
        ...


class SystemClock:
    """The real wall clock: ``time.perf_counter_ns``, ``time.sleep``, ``time.process_time``,
    ``time.thread_time_ns`` (the builtins themselves: no Python-level call in the hot loop)."""

    now_ns = staticmethod(time.perf_counter_ns)
    sleep = staticmethod(time.sleep)
    cpu_s = staticmethod(time.process_time)
    thread_cpu_ns = staticmethod(time.thread_time_ns)


SYSTEM_CLOCK = SystemClock()


@dataclass(frozen=True, slots=True)
class Task:
    """One row of the task table: ``run(t_us)`` is called ``rate_hz`` times per simulated second."""

    name: str
    """Short identifier used in statistics and start-up output."""
    rate_hz: int
    """Calls per simulated second; must divide the scheduler's base rate."""
    run: Callable[[int], None]
    """Called with the simulation time of the tick [us]."""
    runs_on_io: bool = False
    """Also run between ticks, as soon as the paced runner's I/O readiness callable reports data."""

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a task needs a non-empty name")
        rate = self.rate_hz
        if isinstance(rate, bool) or not isinstance(rate, int | float):
            raise ValueError(f"task {self.name!r}: rate_hz must be a number, got {rate!r}")
        if not math.isfinite(rate) or rate <= 0 or rate != int(rate):
            raise ValueError(f"task {self.name!r}: rate_hz must be a positive integer, got {rate}")
        object.__setattr__(self, "rate_hz", int(rate))


@dataclass(frozen=True, slots=True)
class TaskStats:
    """Cost of one task over the statistics window."""

    name: str
    rate_hz: int
    runs: int
    """Scheduled runs plus early I/O runs."""
    median_us: float
    """Median wall time of one run [us], over the sampled runs (``COST_SAMPLE_EVERY``)."""
    p99_us: float
    max_us: float
    total_s: float
    """Wall time spent in the task [s]: the sampled runs' mean times ``runs``."""


@dataclass(frozen=True, slots=True)
class SchedulerStats:
    """Timing of the scheduler since construction or the last ``reset_stats()``."""

    ticks: int
    sim_time_s: float
    """Simulated time covered by those ticks [s]."""
    wall_time_s: float
    """Wall time spent inside runners and ``tick()`` calls [s]."""
    real_time_factor: float
    """sim_time_s / wall_time_s (0.0 before any wall time has elapsed)."""
    cpu_share: float
    """Process CPU time / wall time over the same windows (1.0 = one core busy)."""
    paced_ticks: int
    """Ticks that had an ideal wall start time; the jitter and overrun sample count."""
    jitter_p50_ms: float
    """Tick start lateness, median [ms] (0.0 when paced_ticks == 0)."""
    jitter_p99_ms: float
    jitter_max_ms: float
    overruns: int
    """Paced ticks that started more than one wall period late."""
    work_overruns: int
    """Of the overruns, those the loop's own CPU time explains (module docstring): late on any
    host. ``overruns - work_overruns`` (``host_overruns``) are the host's."""
    tick_cpu_p50_ms: float
    """CPU time of the loop thread per paced tick (its tasks, I/O runs and waits), median [ms]."""
    tick_cpu_p99_ms: float
    tick_cpu_max_ms: float
    slips: int
    """Times the paced runner re-anchored its timeline after falling behind by max_lag_s."""
    io_wakeups: int
    """Times the I/O readiness callable reported data between ticks."""
    tasks: tuple[TaskStats, ...]

    @property
    def host_overruns(self) -> int:
        """Overruns the loop's own work does not explain: the host ran or woke it late."""
        return self.overruns - self.work_overruns

    def summary(self) -> str:
        """One line for logs: times, factor, CPU, jitter, overruns and per-task cost."""
        parts = [
            f"{self.ticks} ticks, sim {self.sim_time_s:.3f} s in {self.wall_time_s:.3f} s wall "
            f"(x{self.real_time_factor:.2f}), cpu {100.0 * self.cpu_share:.0f}%"
        ]
        if self.paced_ticks:
            parts.append(
                f"jitter p50/p99/max {self.jitter_p50_ms:.3f}/{self.jitter_p99_ms:.3f}/"
                f"{self.jitter_max_ms:.3f} ms, overruns {self.overruns} (own work "
                f"{self.work_overruns}, host {self.host_overruns}), slips {self.slips}, cpu per "
                f"tick p50/p99/max {self.tick_cpu_p50_ms:.3f}/{self.tick_cpu_p99_ms:.3f}/"
                f"{self.tick_cpu_max_ms:.3f} ms"
            )
        if self.io_wakeups:
            parts.append(f"io wakeups {self.io_wakeups}")
        costs = " ".join(f"{t.name} {t.median_us:.1f}/{t.p99_us:.1f}us" for t in self.tasks)
        if costs:
            parts.append(f"cost p50/p99: {costs}")
        return "; ".join(parts)


_SUB_BITS = 6
_DIRECT = 1 << (_SUB_BITS + 1)
_N_BUCKETS = (64 - _SUB_BITS) << _SUB_BITS


class _Histogram:
    """Non-negative integer samples in log buckets: values below 128 exact, above within 1.6 %."""

    __slots__ = ("buckets", "count", "max_value", "min_value", "total")

    def __init__(self) -> None:
        self.buckets = [0] * _N_BUCKETS
        self.count = 0
        self.total = 0
        self.max_value = 0
        self.min_value = 0

    def add(self, v: int) -> None:
        if v < 0:
            v = 0
        if v < _DIRECT:
            idx = v
        else:
            shift = v.bit_length() - _SUB_BITS - 1
            idx = (shift << _SUB_BITS) + (v >> shift)
            if idx >= _N_BUCKETS:
                idx = _N_BUCKETS - 1
        self.buckets[idx] += 1
        if self.count == 0 or v < self.min_value:
            self.min_value = v
        if v > self.max_value:
            self.max_value = v
        self.count += 1
        self.total += v

    def quantile(self, q: float) -> float:
        """Value below which a fraction q of the samples lie (bucket centre, within min..max)."""
        if self.count == 0:
            return 0.0
        rank = max(1, math.ceil(q * self.count))
        seen = 0
        idx = 0
        for n in self.buckets:
            seen += n
            if seen >= rank:
                break
            idx += 1
        if idx < _DIRECT:
            centre = float(idx)
        else:
            shift = (idx >> _SUB_BITS) - 1
            low = (idx - (shift << _SUB_BITS)) << shift
            centre = low + ((1 << shift) - 1) / 2.0
        return min(max(centre, float(self.min_value)), float(self.max_value))


def _sampled(run_index: int, runs_per_hyperperiod: int) -> bool:
    """Whether a task's run of this index in the hyperperiod is timed (module docstring)."""
    return runs_per_hyperperiod < COST_SAMPLE_EVERY or run_index % COST_SAMPLE_EVERY == 0


def _task_stats(task: Task, runs: int, h: _Histogram) -> TaskStats:
    mean_ns = h.total / h.count if h.count else 0.0
    return TaskStats(
        name=task.name,
        rate_hz=task.rate_hz,
        runs=runs,
        median_us=h.quantile(0.5) / _NS_PER_US,
        p99_us=h.quantile(0.99) / _NS_PER_US,
        max_us=h.max_value / _NS_PER_US,
        total_s=mean_ns * runs / _NS_PER_S,
    )


class Scheduler:
    """The simulation clock and the task table, with lockstep and paced runners."""

    def __init__(
        self,
        tasks: Sequence[Task],
        *,
        base_rate_hz: int = BASE_RATE_HZ,
        t0_us: int = 0,
        max_lag_s: float = DEFAULT_MAX_LAG_S,
        clock: WallClock = SYSTEM_CLOCK,
    ) -> None:
        if isinstance(base_rate_hz, bool) or not isinstance(base_rate_hz, int):
            raise ValueError(f"base_rate_hz must be an integer, got {base_rate_hz!r}")
        if base_rate_hz <= 0 or _US_PER_S % base_rate_hz:
            raise ValueError(
                f"base rate {base_rate_hz} Hz must be positive and divide 1000000 "
                "so that the tick period is a whole number of microseconds"
            )
        if not (math.isfinite(max_lag_s) and max_lag_s > 0.0):
            raise ValueError(f"max_lag_s must be positive, got {max_lag_s}")
        names = [t.name for t in tasks]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"task names must be unique, repeated: {', '.join(duplicates)}")
        bad = [t for t in tasks if base_rate_hz % t.rate_hz]
        if bad:
            listing = ", ".join(f"{t.name} at {t.rate_hz} Hz" for t in bad)
            raise ValueError(
                f"every task rate must divide the base rate {base_rate_hz} Hz: {listing} does not"
            )
        self._tasks = tuple(tasks)
        self._clock = clock
        self._now_ns = clock.now_ns
        self._base_rate_hz = base_rate_hz
        self._period_us = _US_PER_S // base_rate_hz
        self._t_us = int(t0_us)
        self._tick = 0
        self._max_lag_ns = int(max_lag_s * _NS_PER_S)
        self._stop_requested = False
        self._running = False
        self._in_tick = False
        divisors = [base_rate_hz // t.rate_hz for t in self._tasks]
        self._divisors = tuple(divisors)
        hyper = math.lcm(*divisors) if divisors else 1
        self._hyper = hyper
        # Per phase of the hyperperiod, the runs in table order; a phase with a sampled run keeps
        # (index, run) pairs, index -1 for a run that is not timed (module docstring). The pairs
        # are shared between phases: a swarm's table has a thousand phases of hundreds of runs.
        # Built task by task, over the phases each task runs at (a swarm's table is hundreds of
        # tasks, most of them at 1-10 Hz), in table order within each phase.
        marked: list[list[tuple[int, Callable[[int], None]]]] = [[] for _ in range(hyper)]
        any_timed = [False] * hyper
        for i, (t, d) in enumerate(zip(self._tasks, divisors, strict=True)):
            timed_pair, plain_pair = (i, t.run), (-1, t.run)
            runs_per_hyperperiod = hyper // d
            for run_index, phase in enumerate(range(0, hyper, d)):
                if _sampled(run_index, runs_per_hyperperiod):
                    marked[phase].append(timed_pair)
                    any_timed[phase] = True
                else:
                    marked[phase].append(plain_pair)
        timed = [tuple(due) for due in marked]
        plain = [
            None if any_timed[phase] else tuple(run for _, run in due)
            for phase, due in enumerate(timed)
        ]
        self._plain = tuple(plain)
        self._timed = tuple(timed)
        self._io_runs = tuple((i, t.run) for i, t in enumerate(self._tasks) if t.runs_on_io)
        self.reset_stats()

    @property
    def t_us(self) -> int:
        """Simulation time of the next tick [us]."""
        return self._t_us

    @property
    def tick_count(self) -> int:
        """Ticks run since construction."""
        return self._tick

    @property
    def period_us(self) -> int:
        """Base tick period [us]."""
        return self._period_us

    @property
    def base_rate_hz(self) -> int:
        return self._base_rate_hz

    @property
    def tasks(self) -> tuple[Task, ...]:
        return self._tasks

    def table_description(self) -> list[str]:
        """One line per task, in run order, for start-up output."""
        return [
            f"{t.name}: {t.rate_hz} Hz (every {self._base_rate_hz // t.rate_hz} ticks)"
            + (", also on I/O" if t.runs_on_io else "")
            for t in self._tasks
        ]

    def stop(self) -> None:
        """Ask the running runner to return after its current tick (or the next runner at once).

        Only sets a flag: safe from a signal handler and from inside a task.
        """
        self._stop_requested = True

    def reset_stats(self) -> None:
        """Start a new statistics window (clock and tick count are kept)."""
        self._cost = [_Histogram() for _ in self._tasks]
        self._io_counts = [0] * len(self._tasks)
        # A run belongs to the window it started in: a reset from a task leaves that tick's
        # runs to the old window (its tick still counts in the new one, as it ends there).
        self._runs_tick0 = self._tick + 1 if self._in_tick else self._tick
        self._jitter = _Histogram()
        self._stats_ticks = 0
        self._overruns = 0
        self._work_overruns = 0
        self._tick_cpu = _Histogram()
        self._slips = 0
        self._io_wakeups = 0
        self._wall_ns = 0
        self._cpu_s = 0.0
        self._segment_wall0 = self._now_ns()
        self._segment_cpu0 = self._clock.cpu_s()

    def tick(self) -> None:
        """Run the tasks due now in table order, then advance the clock by one period."""
        if self._running:
            raise RuntimeError("tick() called while a runner is running (from a task?)")
        wall0 = self._now_ns()
        cpu0 = self._clock.cpu_s()
        try:
            self._run_tick()
        finally:
            self._wall_ns += self._now_ns() - wall0
            self._cpu_s += self._clock.cpu_s() - cpu0

    def run_lockstep(
        self, *, ticks: int | None = None, until: Callable[[], bool] | None = None
    ) -> int:
        """Run as fast as possible for ``ticks`` ticks, until ``until()`` is true, or until stopped.

        ``until`` is checked before every tick. Returns the number of ticks run.
        """
        limit = self._check_limit(ticks)
        self._begin()
        n = 0
        run_tick = self._run_tick
        try:
            while n < limit and not self._stop_requested and not (until is not None and until()):
                run_tick()
                n += 1
        finally:
            self._end()
        return n

    def run_paced(
        self,
        speedup: float = 1.0,
        *,
        wait: Callable[[float], bool] | None = None,
        ticks: int | None = None,
        until: Callable[[], bool] | None = None,
    ) -> int:
        """Run at ``speedup`` times real time, waiting on ``wait(timeout_s)`` between ticks.

        ``wait`` returns True when I/O is ready; the ``runs_on_io`` tasks then run at once (with the
        time of the coming tick) and the wait resumes until the tick is due. Without ``wait`` the
        runner sleeps. Limits as for ``run_lockstep``. Returns the number of ticks run.
        """
        if isinstance(speedup, bool) or not isinstance(speedup, int | float):
            raise ValueError(f"speedup must be a number, got {speedup!r}")
        if not (math.isfinite(speedup) and speedup > 0.0):
            raise ValueError(f"speedup must be a positive finite number, got {speedup}")
        limit = self._check_limit(ticks)
        period_ns = self._period_us * _NS_PER_US / speedup
        max_lag_ns = self._max_lag_ns
        clock = self._now_ns
        thread_cpu_ns = self._clock.thread_cpu_ns
        sleep = self._clock.sleep
        io_runs = self._io_runs
        run_tick = self._run_tick
        self._begin()
        n = 0
        k = 0
        # The lateness the loop's own CPU time alone would give the tick (module docstring).
        own_late_ns = 0.0
        anchor_ns = clock()
        cpu_ns = thread_cpu_ns()
        try:
            while n < limit and not self._stop_requested and not (until is not None and until()):
                ideal_ns = anchor_ns + int(k * period_ns)
                now_ns = clock()
                # Wait at least once per gap, even when late, so I/O is never left for a tick.
                io_ran = False
                while True:
                    remaining_ns = ideal_ns - now_ns
                    if wait is None:
                        if remaining_ns > 0:
                            sleep(remaining_ns / _NS_PER_S)
                    elif io_ran and 0 < remaining_ns <= IO_BATCH_MAX_NS:
                        # Data after this gap's I/O run waits for the poll at the deadline:
                        # the same tick, the same vehicle time, two wake-ups a tick under a
                        # flood instead of one per datagram (module docstring).
                        sleep(remaining_ns / _NS_PER_S)
                        io_ran = False
                        now_ns = clock()
                        continue
                    elif wait(remaining_ns / _NS_PER_S if remaining_ns > 0 else 0.0):
                        self._io_wakeups += 1
                        if io_runs:
                            self._run_io(io_runs)
                            io_ran = True
                        elif remaining_ns > 0:
                            # Nobody drains the data early: sleep rather than spin on it.
                            sleep(remaining_ns / _NS_PER_S)
                    now_ns = clock()
                    if now_ns >= ideal_ns or self._stop_requested:
                        break
                if self._stop_requested:
                    break
                previous_cpu_ns, cpu_ns = cpu_ns, thread_cpu_ns()
                used_ns = cpu_ns - previous_cpu_ns
                self._tick_cpu.add(used_ns)
                own_late_ns += used_ns - period_ns
                if own_late_ns < 0.0:
                    own_late_ns = 0.0
                late_ns = now_ns - ideal_ns
                self._jitter.add(late_ns)
                if late_ns > period_ns:
                    self._overruns += 1
                    if own_late_ns > period_ns:
                        self._work_overruns += 1
                    if late_ns > max_lag_ns:
                        self._slips += 1
                        anchor_ns = now_ns - int(k * period_ns)
                        own_late_ns = 0.0
                run_tick()
                n += 1
                k += 1
        finally:
            self._end()
        return n

    def sim_and_wall_s(self) -> tuple[float, float]:
        """Simulated and wall time of the current window [s], as ``stats()`` gives them, without
        the percentiles (cheap enough for a task)."""
        wall_ns = self._wall_ns
        if self._running:
            wall_ns += self._now_ns() - self._segment_wall0
        return self._stats_ticks * self._period_us / _US_PER_S, wall_ns / _NS_PER_S

    def stats(self) -> SchedulerStats:
        """Statistics of the current window; valid mid-run (for example from a slow task)."""
        sim_s, wall_s = self.sim_and_wall_s()
        cpu_s = self._cpu_s
        if self._running:
            cpu_s += self._clock.cpu_s() - self._segment_cpu0
        jitter = self._jitter
        tasks = tuple(
            _task_stats(t, self._runs(i), h)
            for i, (t, h) in enumerate(zip(self._tasks, self._cost, strict=True))
        )
        return SchedulerStats(
            ticks=self._stats_ticks,
            sim_time_s=sim_s,
            wall_time_s=wall_s,
            real_time_factor=sim_s / wall_s if wall_s > 0.0 else 0.0,
            cpu_share=cpu_s / wall_s if wall_s > 0.0 else 0.0,
            paced_ticks=jitter.count,
            jitter_p50_ms=jitter.quantile(0.5) / 1e6,
            jitter_p99_ms=jitter.quantile(0.99) / 1e6,
            jitter_max_ms=jitter.max_value / 1e6,
            overruns=self._overruns,
            work_overruns=self._work_overruns,
            tick_cpu_p50_ms=self._tick_cpu.quantile(0.5) / 1e6,
            tick_cpu_p99_ms=self._tick_cpu.quantile(0.99) / 1e6,
            tick_cpu_max_ms=self._tick_cpu.max_value / 1e6,
            slips=self._slips,
            io_wakeups=self._io_wakeups,
            tasks=tasks,
        )

    def _runs(self, i: int) -> int:
        """Runs of task i in the window: its scheduled ticks (counted, not tallied per tick)
        plus its early I/O runs."""
        d = self._divisors[i]
        end = self._tick
        start = self._runs_tick0
        if end < start:  # reset by a task of the tick still running
            return self._io_counts[i]
        return (end + d - 1) // d - (start + d - 1) // d + self._io_counts[i]

    def _run_tick(self) -> None:
        t_us = self._t_us
        phase = self._tick % self._hyper
        self._in_tick = True
        try:
            runs = self._plain[phase]
            if runs is not None:
                for run in runs:
                    run(t_us)
            else:
                clock = self._now_ns
                cost = self._cost
                for i, run in self._timed[phase]:
                    if i < 0:
                        run(t_us)
                    else:
                        t0 = clock()
                        run(t_us)
                        cost[i].add(clock() - t0)
        finally:
            self._in_tick = False
            self._t_us = t_us + self._period_us
            self._tick += 1
            self._stats_ticks += 1

    def _run_io(self, io_runs: tuple[tuple[int, Callable[[int], None]], ...]) -> None:
        clock = self._now_ns
        cost = self._cost
        counts = self._io_counts
        t_us = self._t_us
        for i, run in io_runs:
            t0 = clock()
            run(t_us)
            cost[i].add(clock() - t0)
            counts[i] += 1

    @staticmethod
    def _check_limit(ticks: int | None) -> float:
        if ticks is None:
            return math.inf
        if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 0:
            raise ValueError(f"ticks must be a non-negative integer or None, got {ticks!r}")
        return ticks

    def _begin(self) -> None:
        if self._running:
            raise RuntimeError("the scheduler is already running (a runner was called from a task)")
        self._running = True
        self._segment_wall0 = self._now_ns()
        self._segment_cpu0 = self._clock.cpu_s()

    def _end(self) -> None:
        self._wall_ns += self._now_ns() - self._segment_wall0
        self._cpu_s += self._clock.cpu_s() - self._segment_cpu0
        self._running = False
        self._stop_requested = False
