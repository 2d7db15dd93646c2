"""A speedup the machine cannot keep is told at once, on the console and in STATUSTEXT, with
the factor achieved (issue 9 item 9). x1000, the largest speedup the command line accepts (10^6
ticks per wall second), is beyond any CPython machine, so the test holds however loaded CI is;
nothing is asserted about the factor's value beyond that it is below what was asked."""

from __future__ import annotations

import re

import pytest

pytestmark = pytest.mark.e2e

PATTERN = re.compile(r"Speedup x1000 not kept: x([0-9.e+]+) achieved")


def test_an_unkept_speedup_is_announced_while_running(launch) -> None:
    v = launch("--speedup", "1000")
    c = v.client()
    # The monitor judges 5 s of wall time, which is 5 x (achieved factor) vehicle seconds: wait
    # in vehicle time long enough for any achievable factor (a hang guard, not a speed bound).
    c.wait_for(lambda c: any(PATTERN.search(t) for t in c.texts()), 3600.0, "pace warning")
    text = next(t for t in c.texts() if PATTERN.search(t))
    achieved = float(PATTERN.search(text).group(1))
    assert 0.0 < achieved < 0.9 * 1000
    assert v.stop() == 0
    assert PATTERN.search(v.stderr), v.stderr


def test_lockstep_has_no_speed_to_keep(launch) -> None:
    v = launch("--lockstep", "--duration", "5")
    v.client(ready_timeout_s=None)
    assert v.wait() == 0
    assert "not kept" not in v.stderr
