"""The impairment proxy's channel (tools/impair.py): each fate against its closed-form rate,
seeded and per direction. No sockets here; the relay itself is tested in tests/e2e."""

from __future__ import annotations

import itertools
import math

import pytest

from tools.impair import Channel, Impairment, build_parser

N = 40_000


def _fates(imp: Impairment, seed: int = 7, name: str = "up", n: int = N) -> list[tuple]:
    ch = Channel(imp, seed, name)
    return [ch.fate() for _ in range(n)]


def _within(count: int, n: int, p: float, sigmas: float = 5.0) -> bool:
    return abs(count - n * p) <= sigmas * math.sqrt(n * p * (1.0 - p))


def test_same_seed_same_fates_and_directions_are_independent():
    imp = Impairment(loss=0.3, duplicate=0.1, reorder=0.2, jitter_s=0.01)
    assert _fates(imp, n=500) == _fates(imp, n=500)
    assert _fates(imp, n=500) != _fates(imp, name="down", n=500)
    assert _fates(imp, n=500) != _fates(imp, seed=8, n=500)


@pytest.mark.parametrize("loss", [0.0, 0.2, 0.3, 1.0])
def test_loss_rate(loss):
    lost = sum(1 for f in _fates(Impairment(loss=loss)) if not f)
    assert _within(lost, N, loss)


def test_duplication_and_reordering_rates_among_the_datagrams_that_pass():
    imp = Impairment(loss=0.3, duplicate=0.1, reorder=0.25, reorder_s=0.03, delay_s=0.002)
    passed = [f for f in _fates(imp) if f]
    assert _within(len(passed), N, 0.7)
    twice = sum(1 for f in passed if len(f) == 2)
    assert _within(twice, len(passed), 0.1)
    copies = [d for f in passed for d in f]
    held = sum(1 for d in copies if d == pytest.approx(0.032))
    assert _within(held, len(copies), 0.25)
    assert all(d in (pytest.approx(0.002), pytest.approx(0.032)) for d in copies)


def test_jitter_is_uniform_over_its_span():
    delays = [f[0] for f in _fates(Impairment(delay_s=0.01, jitter_s=0.02))]
    assert min(delays) >= 0.01 and max(delays) <= 0.03
    mean = sum(delays) / len(delays)
    assert abs(mean - 0.02) < 5 * 0.02 / math.sqrt(12 * len(delays))


def test_bursts_lose_burst_len_datagrams_on_average():
    burst, length = 0.01, 8.0
    fates = _fates(Impairment(burst=burst, burst_len=length), n=200_000)
    runs = [len(list(g)) for lost, g in itertools.groupby(fates, key=lambda f: not f) if lost]
    mean = sum(runs) / len(runs)
    # Runs of length 1 + Geometric(p = 1/L) failures: mean L, variance (1 - p) / p^2.
    p = 1.0 / length
    assert abs(mean - length) <= 5 * math.sqrt((1 - p) / p**2 / len(runs))
    # Each good datagram starts a burst with probability `burst`: a share burst*L/(1+burst*(L-1)).
    share = burst * length / (1 + burst * (length - 1))
    assert _within(sum(runs), len(fates), share, sigmas=8)


def test_options_take_one_value_or_up_and_down():
    args = build_parser().parse_args(["--vehicle", "127.0.0.1:18570", "--loss", "0.1,0.3"])
    assert args.loss == (0.1, 0.3)
    assert build_parser().parse_args(["--duplicate", "0.05"]).duplicate == (0.05, 0.05)
    with pytest.raises(ValueError):
        Impairment(loss=1.5)
