"""Speed honesty (issue 9 item 9): the pace monitor on synthetic (sim, wall) time series."""

from __future__ import annotations

import pytest

from hgar_fc.pace import PaceMonitor, PaceNotice


def _feed(monitor: PaceMonitor, factors: list[float], step_wall_s: float = 0.5) -> list:
    """Feed cumulative times of a run whose factor over each wall step is ``factors[i]``."""
    sim = wall = 0.0
    out = [monitor.update(sim, wall)]
    for f in factors:
        sim += f * step_wall_s
        wall += step_wall_s
        out.append(monitor.update(sim, wall))
    return [n for n in out if n is not None]


def test_a_run_on_pace_says_nothing() -> None:
    assert _feed(PaceMonitor(10.0, window_s=2.0), [10.0] * 40 + [9.5] * 20) == []


def test_falling_behind_is_told_once_with_the_factor_achieved_then_the_recovery() -> None:
    notices = _feed(PaceMonitor(10.0, window_s=2.0), [10.0] * 8 + [6.0] * 20 + [10.0] * 8)
    assert [n.kept for n in notices] == [False, True]
    assert notices[0].achieved == pytest.approx(6.0)
    assert notices[0].text == "Speedup x10 not kept: x6 achieved"
    assert notices[1].text == "Speedup x10 kept again"


def test_a_further_fall_is_told_again_but_a_wobble_is_not() -> None:
    notices = _feed(PaceMonitor(4.0, window_s=2.0), [3.0] * 8 + [2.8, 3.1] * 8 + [2.0] * 8)
    assert [round(n.achieved, 2) for n in notices] == [3.0, 2.0]


def test_notices_fit_one_statustext() -> None:
    worst = PaceNotice(False, 12345.678, 0.00123)
    assert len(worst.text) <= 50


def test_the_factor_is_measured_over_the_window_not_since_start() -> None:
    """A slow minute at the start does not hide a later recovery, nor the reverse."""
    notices = _feed(PaceMonitor(2.0, window_s=2.0), [0.5] * 8 + [2.0] * 240)
    assert [n.kept for n in notices] == [False, True]
