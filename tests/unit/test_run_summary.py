"""The exit summary line and its one parser (``RunSummary.line`` / ``parse_summary``): the
benchmarks and users' scripts read the figures back, so every figure must survive the trip."""

from __future__ import annotations

import pytest

from hgar_fc.app import RunSummary, parse_summary
from hgar_fc.mavlink.endpoint import EndpointStats
from hgar_fc.mavlink.rx_budget import BudgetCounters


def _paced(**overrides: object) -> RunSummary:
    fields: dict[str, object] = dict(
        sim_time_s=12.345,
        wall_time_s=12.5,
        real_time_factor=0.9876,
        cpu_share=0.0925,
        jitter_p50_ms=0.071,
        jitter_p99_ms=2.5,
        jitter_max_ms=14.25,
        paced_ticks=12345,
        overruns=321,
        slips=0,
        frames_in=17,
        frames_out=4321,
        datagrams_in=17,
        datagrams_out=2000,
        commands_executed=3,
        command_repeats=1,
        work_overruns=7,
        tick_cpu_p50_ms=0.082,
        tick_cpu_p99_ms=0.31,
        tick_cpu_max_ms=5.5,
        io_wakeups=99,
    )
    fields.update(overrides)
    return RunSummary(**fields)  # type: ignore[arg-type]


def test_a_paced_summary_reads_back_figure_for_figure() -> None:
    s = _paced(kernel_drops=12)
    line = s.line()
    assert "overruns 321 (own work 7, host 314)" in line, "the host's share is printed too"
    got = parse_summary(f"banner\nhgar-fc stopped after --duration: {line}\n")
    assert got.sim_time_s == 12.345 and got.wall_time_s == 12.5
    assert got.real_time_factor == 0.99 and got.cpu_share == pytest.approx(0.092)
    assert (got.jitter_p50_ms, got.jitter_p99_ms, got.jitter_max_ms) == (0.071, 2.5, 14.25)
    assert (got.overruns, got.work_overruns) == (321, 7)
    assert (got.tick_cpu_p50_ms, got.tick_cpu_p99_ms, got.tick_cpu_max_ms) == (0.082, 0.31, 5.5)
    assert (got.frames_in, got.frames_out, got.commands_executed, got.command_repeats) == (
        17,
        4321,
        3,
        1,
    )
    assert got.io_wakeups == 99
    assert got.kernel_drops == 12 and got.rx_not_decoded is None
    assert got.ticks == 12345
    assert got.overrun_share == pytest.approx(321 / 12345)
    assert got.work_overrun_share == pytest.approx(7 / 12345)


def test_the_receive_counters_read_back_from_the_endpoints_own_line() -> None:
    stats = EndpointStats()
    reasons = list(stats.not_decoded)
    for i, reason in enumerate(reasons):
        stats.not_decoded[reason] = 10 * (i + 1)
    rx = stats.rx_line(BudgetCounters(deferred=5, dropped=6))
    got = parse_summary(_paced(rx=rx, signing="signing drops: unsigned 1").line())
    assert got.rx_not_decoded is not None
    assert sum(got.rx_not_decoded.values()) == sum(10 * (i + 1) for i in range(len(reasons)))
    assert (got.rx_deferred, got.rx_dropped) == (5, 6)


def test_a_lockstep_summary_has_no_pacing_figures() -> None:
    got = parse_summary(_paced(paced_ticks=0).line())
    assert got.overruns is None and got.jitter_p99_ms is None and got.overrun_share is None
    assert got.real_time_factor == 0.99 and got.frames_out == 4321


def test_the_last_summary_of_several_is_read_and_a_missing_one_is_an_error() -> None:
    first = _paced(overruns=1, work_overruns=0).line()
    last = _paced(overruns=2, work_overruns=2).line()
    assert parse_summary(f"{first}\n{last}\n").overruns == 2
    with pytest.raises(ValueError, match="no hgar-fc exit summary"):
        parse_summary("hgar-fc: running; Ctrl-C (SIGINT) or SIGTERM stops it\n")


def test_a_summary_without_the_work_split_still_gives_the_overruns() -> None:
    """Lines of earlier versions ("overruns N," with nothing after): scripts keep working."""
    line = _paced().line().replace(" (own work 7, host 314), cpu per tick p50/p99/max", "")
    line = line.replace(" 0.082/0.310/5.500 ms, io wakeups 99", "")
    got = parse_summary(line)
    assert got.overruns == 321 and got.work_overruns is None and got.tick_cpu_p50_ms is None
