"""Scheduler: task rates and order, refusals, lockstep and paced runs, I/O wake-up, statistics.

The paced runner's logic is tested in simulated wall time (``FakeClock``: sleeping advances it, a
task "costs" time by advancing it), so these tests hold on a loaded machine; how fast the real
clock lets it run is measured by tools/bench.py."""

from __future__ import annotations

import math
import select
import signal
import socket

import numpy as np
import pytest

from hgar_fc.scheduler import BASE_RATE_HZ, COST_SAMPLE_EVERY, Scheduler, Task, _Histogram


class FakeClock:
    """Simulated wall time: ``sleep`` advances it; ``work`` is a task spending CPU time;
    ``stall`` is the host not running the loop (wall time passes, CPU time does not)."""

    def __init__(self) -> None:
        self.t_ns = 1_000_000_000
        self.cpu = 0.0
        self.sleeps = 0

    def now_ns(self) -> int:
        return self.t_ns

    def sleep(self, seconds: float) -> None:
        self.sleeps += 1
        self.t_ns += round(seconds * 1e9)

    def cpu_s(self) -> float:
        return self.cpu

    def thread_cpu_ns(self) -> int:
        return round(self.cpu * 1e9)

    def work(self, seconds: float) -> None:
        self.t_ns += round(seconds * 1e9)
        self.cpu += seconds

    def stall(self, seconds: float) -> None:
        self.t_ns += round(seconds * 1e9)


def _counter_tasks(rates: dict[str, int]) -> tuple[list[Task], dict[str, list[int]]]:
    calls: dict[str, list[int]] = {name: [] for name in rates}
    tasks = [Task(name, rate, calls[name].append) for name, rate in rates.items()]
    return tasks, calls


def test_tasks_run_at_their_rates_with_sim_time() -> None:
    rates = {"physics": 1000, "firmware": 500, "streams": 100, "slow": 50, "once": 1}
    tasks, calls = _counter_tasks(rates)
    sched = Scheduler(tasks)
    assert sched.run_lockstep(ticks=2000) == 2000
    for name, rate in rates.items():
        assert len(calls[name]) == 2 * rate, name
        step_us = 1_000_000 // rate
        assert calls[name] == list(range(0, 2_000_000, step_us)), name
    assert sched.t_us == 2_000_000
    assert sched.tick_count == 2000


def test_tasks_run_in_table_order_within_a_tick() -> None:
    order: list[tuple[int, str]] = []
    tasks = [
        Task(name, rate, lambda t, n=name: order.append((t, n)))
        for name, rate in (("io", 1000), ("firmware", 500), ("physics", 1000))
    ]
    sched = Scheduler(tasks)
    for _ in range(3):
        sched.tick()
    assert order == [
        (0, "io"),
        (0, "firmware"),
        (0, "physics"),
        (1000, "io"),
        (1000, "physics"),
        (2000, "io"),
        (2000, "firmware"),
        (2000, "physics"),
    ]


@pytest.mark.parametrize("rate", [300, 3, 7, 2000])
def test_rates_that_do_not_divide_the_base_rate_are_refused(rate: int) -> None:
    with pytest.raises(ValueError, match=rf"divide the base rate 1000 Hz: bad at {rate} Hz"):
        Scheduler([Task("ok", 500, lambda t: None), Task("bad", rate, lambda t: None)])


@pytest.mark.parametrize("rate", [0, -10, 2.5, math.nan, math.inf, True, "100"])
def test_malformed_rates_are_refused(rate: object) -> None:
    with pytest.raises(ValueError, match="rate_hz"):
        Task("t", rate, lambda t: None)  # type: ignore[arg-type]


def test_integral_float_rate_is_accepted_as_int() -> None:
    assert Task("t", 250.0, lambda t: None).rate_hz == 250  # type: ignore[arg-type]


def test_other_bad_configurations_are_refused() -> None:
    noop = Task("a", 100, lambda t: None)
    with pytest.raises(ValueError, match="unique, repeated: a"):
        Scheduler([noop, Task("a", 10, lambda t: None)])
    with pytest.raises(ValueError, match="divide 1000000"):
        Scheduler([], base_rate_hz=3000)
    with pytest.raises(ValueError, match="speedup"):
        Scheduler([noop]).run_paced(0.0, ticks=1)
    with pytest.raises(ValueError, match="speedup"):
        Scheduler([noop]).run_paced(math.nan, ticks=1)
    with pytest.raises(ValueError, match="ticks"):
        Scheduler([noop]).run_lockstep(ticks=-1)


def test_base_rate_is_the_physics_step() -> None:
    sched = Scheduler([])
    assert sched.base_rate_hz == BASE_RATE_HZ == 1000
    assert sched.period_us == 1000


def test_lockstep_runs_exactly_n_ticks_then_resumes() -> None:
    tasks, calls = _counter_tasks({"physics": 1000, "firmware": 500})
    sched = Scheduler(tasks, t0_us=5_000)
    assert sched.run_lockstep(ticks=1234) == 1234
    assert sched.t_us == 5_000 + 1_234_000
    assert len(calls["physics"]) == 1234 and len(calls["firmware"]) == 617
    assert sched.run_lockstep(ticks=0) == 0
    assert sched.run_lockstep(ticks=6) == 6
    assert len(calls["physics"]) == 1240
    assert calls["physics"][-1] == 5_000 + 1_239_000


def test_lockstep_until_predicate_is_checked_before_each_tick() -> None:
    tasks, calls = _counter_tasks({"physics": 1000})
    sched = Scheduler(tasks)
    assert sched.run_lockstep(until=lambda: len(calls["physics"]) >= 50) == 50
    assert sched.run_lockstep(until=lambda: True) == 0
    assert len(calls["physics"]) == 50


def test_stop_from_a_task_ends_the_run_after_that_tick() -> None:
    sched: Scheduler

    def maybe_stop(t_us: int) -> None:
        if t_us == 10_000:
            sched.stop()

    sched = Scheduler([Task("stopper", 1000, maybe_stop)])
    assert sched.run_lockstep() == 11
    assert sched.run_lockstep(ticks=5) == 5, "the stop flag is cleared when the run ends"


def test_stop_before_a_run_ends_it_at_once() -> None:
    sched = Scheduler([Task("noop", 1000, lambda t: None)])
    sched.stop()
    assert sched.run_paced(1.0, ticks=100) == 0
    assert sched.run_lockstep(ticks=3) == 3


def test_stop_from_a_signal_handler() -> None:
    sched: Scheduler

    def raise_at_5ms(t_us: int) -> None:
        if t_us == 5_000:
            signal.raise_signal(signal.SIGUSR1)

    sched = Scheduler([Task("raiser", 1000, raise_at_5ms)])
    previous = signal.signal(signal.SIGUSR1, lambda signum, frame: sched.stop())
    try:
        assert sched.run_paced(1.0, ticks=1000) == 6
    finally:
        signal.signal(signal.SIGUSR1, previous)


def test_a_failing_task_propagates_and_leaves_the_scheduler_usable() -> None:
    def fail_at_3ms(t_us: int) -> None:
        if t_us == 3_000:
            raise RuntimeError("boom")

    after: list[int] = []
    sched = Scheduler([Task("fails", 1000, fail_at_3ms), Task("after", 1000, after.append)])
    with pytest.raises(RuntimeError, match="boom"):
        sched.run_lockstep(ticks=10)
    assert sched.t_us == 4_000, "the failed tick still counts, so time never repeats"
    assert after == [0, 1_000, 2_000]
    assert sched.run_lockstep(ticks=2) == 2
    assert after[-2:] == [4_000, 5_000]


def test_runners_and_tick_refuse_reentry_from_a_task() -> None:
    sched: Scheduler
    errors: list[str] = []

    def reenter(t_us: int) -> None:
        for call in (sched.tick, lambda: sched.run_lockstep(ticks=1)):
            try:
                call()
            except RuntimeError as exc:
                errors.append(str(exc))

    sched = Scheduler([Task("reenter", 1000, reenter)])
    sched.run_lockstep(ticks=1)
    assert len(errors) == 2 and all("running" in e for e in errors)
    assert sched.run_lockstep(ticks=1) == 1


def test_paced_speedup_10_keeps_sim_to_wall_ratio() -> None:
    clock = FakeClock()
    tasks, calls = _counter_tasks({"physics": 1000, "firmware": 500})
    sched = Scheduler(tasks, clock=clock)
    wall0 = clock.now_ns()
    assert sched.run_paced(10.0, ticks=3000) == 3000
    wall_s = (clock.now_ns() - wall0) / 1e9
    assert wall_s == pytest.approx(0.2999, abs=1e-6)  # tick k starts at k * 0.1 ms
    stats = sched.stats()
    assert stats.real_time_factor == pytest.approx(3.0 / wall_s, rel=1e-6)
    assert stats.paced_ticks == 3000 and stats.overruns == 0 and stats.jitter_max_ms == 0.0
    assert len(calls["firmware"]) == 1500


def test_paced_real_time_sleeps_instead_of_spinning() -> None:
    clock = FakeClock()
    sched = Scheduler([Task("noop", 1000, lambda t: None)], clock=clock)
    sched.run_paced(1.0, ticks=100)
    stats = sched.stats()
    assert stats.wall_time_s == pytest.approx(0.099, abs=1e-9)
    assert clock.sleeps == 99, "one sleep per gap between ticks"
    assert stats.cpu_share == 0.0


def test_io_task_runs_in_the_tick_after_data_arrives() -> None:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        rx.bind(("127.0.0.1", 0))
        rx.setblocking(False)
        target = rx.getsockname()
        received: list[tuple[int, bytes]] = []

        def send_at_20ms(t_us: int) -> None:
            if t_us == 20_000:
                tx.sendto(b"command", target)

        def io(t_us: int) -> None:
            while True:
                try:
                    received.append((t_us, rx.recv(2048)))
                except BlockingIOError:
                    return

        def wait(timeout_s: float) -> bool:
            return bool(select.select([rx], [], [], timeout_s)[0])

        tasks = [
            Task("mavlink_io", 10, io, runs_on_io=True),
            Task("sender", 1000, send_at_20ms),
        ]
        sched = Scheduler(tasks)
        assert sched.run_paced(1.0, wait=wait, ticks=60) == 60
        assert received == [(21_000, b"command")], "handled before tick 21, not at the 10 Hz slot"
        stats = sched.stats()
        assert stats.io_wakeups == 1
        assert stats.tasks[0].runs == 1 + 1, "scheduled at t=0, plus the early run"
    finally:
        rx.close()
        tx.close()


def test_overruns_are_counted_for_a_slow_task() -> None:
    clock = FakeClock()
    sched = Scheduler([Task("slow", 1000, lambda t: clock.work(0.003))], clock=clock)
    sched.run_paced(1.0, ticks=10)
    stats = sched.stats()
    assert stats.overruns == 9, "every tick after the first starts > 1 period late"
    assert stats.work_overruns == 9 and stats.host_overruns == 0, "the task's own CPU time"
    assert stats.tick_cpu_p50_ms == pytest.approx(3.0, rel=0.02)
    assert "overruns 9 (own work 9, host 0)" in stats.summary()
    assert stats.slips == 0
    assert stats.jitter_max_ms == pytest.approx(18.0, rel=0.02), "tick 9 starts 9 x 2 ms late"
    assert stats.tasks[0].median_us == pytest.approx(3000.0, rel=0.02)
    assert stats.real_time_factor == pytest.approx(1.0 / 3.0, rel=1e-6)
    assert stats.cpu_share == pytest.approx(1.0)


def test_paced_runner_catches_up_a_short_stall() -> None:
    clock = FakeClock()
    stall = Task("stall", 1000, lambda t: clock.work(0.02) if t == 2_000 else None)
    sched = Scheduler([stall], clock=clock)
    sched.run_paced(1.0, ticks=60)
    stats = sched.stats()
    assert stats.slips == 0
    # The stall ends at 22 ms: ticks 3..20 start more than a period late, tick 21 is on time.
    assert stats.overruns == 18, "the ticks after the stall run back to back until on time"
    assert stats.work_overruns == 18, "the stall was the task's own work"
    assert stats.wall_time_s == pytest.approx(0.059, abs=1e-9), "and the run ends on time"


def test_a_host_stall_makes_host_overruns_not_work_overruns() -> None:
    """The same 20 ms, but the host not running the loop (no CPU time): late ticks, none of them
    the vehicle's."""
    clock = FakeClock()
    stall = Task("stall", 1000, lambda t: clock.stall(0.02) if t == 2_000 else clock.work(1e-4))
    sched = Scheduler([stall], clock=clock)
    sched.run_paced(1.0, ticks=60)
    stats = sched.stats()
    # Tick 3 starts 19 ms late; each tick of 0.1 ms catches up 0.9 ms: 20 ticks > 1 ms late.
    assert stats.overruns == 20 and stats.slips == 0
    assert stats.work_overruns == 0 and stats.host_overruns == 20
    assert stats.tick_cpu_max_ms == pytest.approx(0.1, rel=0.02)
    assert "overruns 20 (own work 0, host 20)" in stats.summary()


def test_own_work_after_a_host_stall_is_told_apart() -> None:
    """A host stall of 5 ms, then ticks whose own work is 1.5 ms each: the catch-up ticks after
    the stall are the host's only while the loop's own cost would have kept them on time."""
    clock = FakeClock()

    def task(t_us: int) -> None:
        if t_us == 10_000:
            clock.stall(0.005)
        elif 20_000 <= t_us < 30_000:
            clock.work(0.0015)

    sched = Scheduler([Task("t", 1000, task)], clock=clock)
    sched.run_paced(1.0, ticks=60)
    stats = sched.stats()
    # Stall in tick 10: ticks 11..13 start 4, 3, 2 ms late (tick 14 exactly 1 ms: on time).
    # Work from tick 20: tick k starts 0.5 * (k - 20) ms late up to tick 30 (5 ms), then ticks
    # 31..33 4, 3, 2 ms: ticks 23..33 are overruns of the vehicle's own work.
    assert stats.overruns == 3 + 11
    assert stats.work_overruns == 11 and stats.host_overruns == 3


def test_a_late_wake_up_is_the_hosts_and_cpu_in_the_wait_is_the_loops() -> None:
    """A wait that returns 1.5 ms after its deadline (the host woke the loop late) makes host
    overruns; I/O runs that burn 2 ms of CPU in the wait make work overruns."""
    clock = FakeClock()
    calls = [0]

    def late_wait(timeout_s: float) -> bool:
        calls[0] += 1
        clock.stall(timeout_s + (1.5e-3 if calls[0] % 10 == 0 else 0.0))
        return False

    sched = Scheduler([Task("noop", 1000, lambda t: None)], clock=clock)
    sched.run_paced(1.0, wait=late_wait, ticks=100)
    first = sched.stats()
    assert first.overruns == 10 and first.work_overruns == 0

    def busy_io(t_us: int) -> None:
        clock.work(2e-3)

    def ready_every_tenth(timeout_s: float) -> bool:
        calls[0] += 1
        if timeout_s > 0 and calls[0] % 10 == 0:
            return True
        clock.stall(timeout_s)
        return False

    sched = Scheduler([Task("io", 1000, busy_io, runs_on_io=True)], clock=clock)
    sched.run_paced(1.0, wait=ready_every_tenth, ticks=100)
    second = sched.stats()
    assert second.overruns > 0 and second.work_overruns == second.overruns


def test_a_speedup_beyond_the_loops_cost_is_all_work_overruns() -> None:
    """At x20 the period is 50 us; a tick costing 100 us of CPU is late by its own cost."""
    clock = FakeClock()
    sched = Scheduler([Task("t", 1000, lambda t: clock.work(1e-4))], clock=clock)
    sched.run_paced(20.0, ticks=200)
    stats = sched.stats()
    assert stats.overruns > 150 and stats.work_overruns == stats.overruns


def test_paced_runner_reanchors_after_a_long_stall() -> None:
    clock = FakeClock()
    stall = Task("stall", 1000, lambda t: clock.work(0.08) if t == 2_000 else None)
    sched = Scheduler([stall], max_lag_s=0.05, clock=clock)
    sched.run_paced(1.0, ticks=20)
    stats = sched.stats()
    assert stats.slips == 1
    assert stats.overruns == 1, "after re-anchoring the ticks are on time again"
    assert stats.work_overruns == 1
    # Re-anchored at 82 ms for tick 3: tick 19 starts 16 ms later.
    assert stats.wall_time_s == pytest.approx(0.082 + 0.016, abs=1e-9)


def test_stats_are_consistent() -> None:
    seen_mid_run: list[float] = []
    sched: Scheduler

    def report(t_us: int) -> None:
        seen_mid_run.append(sched.stats().wall_time_s)

    tasks = [
        Task("physics", 1000, lambda t: None),
        Task("firmware", 500, lambda t: None),
        Task("report", 10, report),
    ]
    clock = FakeClock()
    tasks.append(Task("work", 1000, lambda t: clock.work(1e-5)))
    sched = Scheduler(tasks, clock=clock)
    sched.run_lockstep(ticks=500)
    sched.run_paced(2.0, ticks=200)
    sched.tick()
    s = sched.stats()
    assert s.ticks == 701
    assert s.sim_time_s == pytest.approx(0.701)
    assert s.paced_ticks == 200
    assert s.real_time_factor == pytest.approx(s.sim_time_s / s.wall_time_s)
    # 500 lockstep ticks of 10 us, 200 paced ticks 0.5 ms apart (the last one's 10 us), one tick.
    assert s.wall_time_s == pytest.approx(500e-5 + 0.0995 + 1e-5 + 1e-5, abs=1e-9)
    assert 0.0 < s.cpu_share <= 1.0
    assert 0.0 <= s.jitter_p50_ms <= s.jitter_p99_ms <= s.jitter_max_ms
    assert s.overruns <= s.paced_ticks
    assert [t.runs for t in s.tasks] == [701, 351, 8, 701]
    for t in s.tasks:
        assert 0.0 <= t.median_us <= t.p99_us <= t.max_us
        assert t.total_s <= s.wall_time_s
    assert seen_mid_run == sorted(seen_mid_run) and seen_mid_run[-1] > 0.0
    line = s.summary()
    assert "701 ticks" in line and "jitter" in line and "physics" in line and "\n" not in line

    sched.reset_stats()
    fresh = sched.stats()
    assert fresh.ticks == 0 and fresh.paced_ticks == 0 and fresh.real_time_factor == 0.0
    assert all(t.runs == 0 for t in fresh.tasks)
    assert "jitter" not in fresh.summary()
    assert sched.t_us == 701_000, "resetting statistics keeps the clock"


def test_histogram_quantiles_match_numpy_within_resolution() -> None:
    rng = np.random.default_rng(7)
    samples = rng.lognormal(mean=11.0, sigma=1.5, size=20_000).astype(np.int64)
    h = _Histogram()
    for v in samples.tolist():
        h.add(v)
    assert h.count == samples.size and h.max_value == samples.max()
    for q in (0.01, 0.5, 0.9, 0.99):
        exact = float(np.quantile(samples, q, method="inverted_cdf"))
        assert h.quantile(q) == pytest.approx(exact, rel=0.016), q
    small = _Histogram()
    for v in (5, 1, 3, 2, 4):
        small.add(v)
    assert small.quantile(0.5) == 3.0 and small.quantile(1.0) == 5.0
    assert _Histogram().quantile(0.5) == 0.0


def test_table_description_lists_every_task() -> None:
    sched = Scheduler(
        [Task("physics", 1000, lambda t: None), Task("io", 1000, lambda t: None, True)]
    )
    assert sched.table_description() == [
        "physics: 1000 Hz (every 1 ticks)",
        "io: 1000 Hz (every 1 ticks), also on I/O",
    ]


def test_ready_io_without_an_io_task_does_not_spin() -> None:
    wakeups: list[float] = []

    clock = FakeClock()

    def always_ready(timeout_s: float) -> bool:
        wakeups.append(timeout_s)
        return True

    sched = Scheduler([Task("physics", 1000, lambda t: None)], clock=clock)
    sched.run_paced(1.0, wait=always_ready, ticks=50)
    assert len(wakeups) == 50, "one wait per gap, then a sleep to the tick"
    assert clock.sleeps == 49 and sched.stats().wall_time_s == pytest.approx(0.049, abs=1e-9)


def test_reset_stats_from_a_task_starts_a_new_window_mid_run() -> None:
    sched: Scheduler

    def reset_at_20ms(t_us: int) -> None:
        if t_us == 20_000:
            sched.reset_stats()

    clock = FakeClock()
    sched = Scheduler([Task("reset", 1000, reset_at_20ms)], clock=clock)
    sched.run_paced(4.0, ticks=50)
    s = sched.stats()
    assert s.ticks == 30, "the resetting tick itself completes in the new window"
    assert s.paced_ticks == 29 and s.tasks[0].runs == 29
    assert s.sim_time_s == pytest.approx(0.030)
    assert s.wall_time_s == pytest.approx(29 * 0.25e-3, abs=1e-9), "x4: 0.25 ms a tick"


def test_sampled_task_costs_stand_for_every_run() -> None:
    """Costs are timed on one run in COST_SAMPLE_EVERY; the figures still describe all runs:
    exact run counts, a total that matches the work done, and no aliasing with a period of the
    work inside a task (every 20th run ten times dearer, as a 50 Hz stream in a 1 kHz task)."""
    clock = FakeClock()
    cheap_s, dear_s = 10e-6, 100e-6

    def io(t_us: int) -> None:
        clock.work(dear_s if (t_us // 1000) % 20 == 0 else cheap_s)

    tasks = [
        Task("io", 1000, io),
        Task("firmware", 500, lambda t: clock.work(50e-6)),
        Task("slow", 1, lambda t: clock.work(1e-3)),
    ]
    sched = Scheduler(tasks, clock=clock)
    sched.run_lockstep(ticks=3000)
    io_s, fw_s, slow_s = sched.stats().tasks
    assert [io_s.runs, fw_s.runs, slow_s.runs] == [3000, 1500, 3]
    true_io_s = 150 * dear_s + 2850 * cheap_s
    assert io_s.total_s == pytest.approx(true_io_s, rel=0.05), "every 20th run weighed as often"
    assert io_s.median_us == pytest.approx(10.0, rel=0.02)
    assert io_s.max_us == pytest.approx(100.0, rel=0.02)
    assert fw_s.total_s == pytest.approx(1500 * 50e-6, rel=1e-6)
    assert slow_s.total_s == pytest.approx(3e-3, rel=1e-6), "a slow task is timed on every run"
    # The lockstep wall time is the work: the sampled totals add up to it.
    total = io_s.total_s + fw_s.total_s + slow_s.total_s
    assert total == pytest.approx(sched.stats().wall_time_s, rel=0.05)


def test_task_costs_are_sampled_not_timed_on_every_run() -> None:
    """The point of sampling: a 1 kHz task in a table with a 1 Hz task reads the clock around
    one run in COST_SAMPLE_EVERY, not around every run."""
    reads = 0

    class CountingClock(FakeClock):
        def now_ns(self) -> int:
            nonlocal reads
            reads += 1
            return self.t_ns

    clock = CountingClock()
    sched = Scheduler(
        [Task("fast", 1000, lambda t: None), Task("slow", 1, lambda t: None)], clock=clock
    )
    before = reads
    sched.run_lockstep(ticks=7000)
    per_tick = (reads - before) / 7000
    assert per_tick == pytest.approx(2 / COST_SAMPLE_EVERY, abs=0.01)
    assert sched.stats().tasks[0].runs == 7000


def test_sim_and_wall_s_are_the_times_stats_gives_mid_run_and_after() -> None:
    """The pace monitor's cheap read: the same two times as stats(), inside a task and after."""
    clock = FakeClock()
    seen: list[tuple[tuple[float, float], float, float]] = []
    sched: Scheduler

    def report(t_us: int) -> None:
        s = sched.stats()
        seen.append((sched.sim_and_wall_s(), s.sim_time_s, s.wall_time_s))

    tasks = [Task("work", 1000, lambda t: clock.work(2e-4)), Task("report", 10, report)]
    sched = Scheduler(tasks, clock=clock)
    sched.run_paced(1.0, ticks=350)
    assert len(seen) == 4
    for (sim_s, wall_s), stats_sim_s, stats_wall_s in seen:
        assert sim_s == stats_sim_s and wall_s == stats_wall_s
    assert [sim for (sim, _), _, _ in seen] == [0.0, 0.1, 0.2, 0.3], "ticks before this one"
    end = sched.stats()
    assert sched.sim_and_wall_s() == (end.sim_time_s, end.wall_time_s) == (0.35, end.wall_time_s)
    assert end.wall_time_s == pytest.approx(0.3492, abs=1e-9), "349 periods, then the last tick"


class FakeNet:
    """Datagrams that arrive at given simulated wall times; ``wait`` as a transport's: True at
    once when one is there, else sleeps until the next one or the timeout."""

    def __init__(self, clock: FakeClock, arrivals_ns: list[int]) -> None:
        self.clock = clock
        self.pending = sorted(arrivals_ns)
        self.waits = 0

    def wait(self, timeout_s: float) -> bool:
        self.waits += 1
        now = self.clock.t_ns
        if self.pending and self.pending[0] <= now:
            return True
        deadline = now + round(timeout_s * 1e9)
        if self.pending and self.pending[0] <= deadline:
            self.clock.t_ns = self.pending[0]
            return True
        self.clock.t_ns = deadline
        return False

    def take(self) -> list[int]:
        now = self.clock.t_ns
        got = [a for a in self.pending if a <= now]
        self.pending = self.pending[len(got) :]
        return got


def test_a_flood_costs_two_wake_ups_per_tick_and_reaches_the_same_tick() -> None:
    """Ten datagrams in every 1 ms gap: the first is handled at once, the others at the
    deadline's poll, all before the tick they arrived for (the time of the coming tick), so the
    vehicle sees them when it would have seen them one by one."""
    clock = FakeClock()
    start = clock.t_ns
    arrivals = [start + 50_000 + 1_000_000 * k + 90_000 * i for k in range(50) for i in range(10)]
    net = FakeNet(clock, arrivals)
    handled: list[tuple[int, int]] = []
    io_runs = [0]

    def io(t_us: int) -> None:
        io_runs[0] += 1
        handled.extend((t_us, a) for a in net.take())

    sched = Scheduler([Task("io", 1000, io, runs_on_io=True)], clock=clock)
    sched.run_paced(1.0, wait=net.wait, ticks=50)
    assert len(handled) == 49 * 10, "every datagram of the 49 gaps"
    for t_us, arrival in handled:
        gap = (arrival - start) // 1_000_000  # arrived after tick `gap` started
        assert t_us == (gap + 1) * 1000, "handled with the time of the tick it arrived for"
    stats = sched.stats()
    assert stats.io_wakeups <= 2 * 49, "at most the first datagram and the deadline's poll"
    assert io_runs[0] <= 50 + 2 * 49
    assert net.waits <= 2 * 50


def test_a_lone_command_is_still_handled_at_once() -> None:
    """The batching never delays the first datagram of a gap: it is handled when it arrives."""
    clock = FakeClock()
    start = clock.t_ns
    net = FakeNet(clock, [start + 10_300_000])
    seen_at: list[int] = []

    def io(t_us: int) -> None:
        if net.take():
            seen_at.append(clock.t_ns - start)

    sched = Scheduler([Task("io", 1000, io, runs_on_io=True)], clock=clock)
    sched.run_paced(1.0, wait=net.wait, ticks=20)
    assert seen_at == [10_300_000]
