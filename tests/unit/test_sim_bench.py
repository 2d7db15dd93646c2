"""tools/bench.py: benchmark discovery, figure merging, JSON on the last line."""

from __future__ import annotations

import json

import pytest

from tools import bench


def test_discover_finds_the_plant_benchmarks() -> None:
    registry = bench.discover()
    assert {"plant_step", "sensors_sample"} <= set(registry)
    assert all(callable(f) for f in registry.values())


def test_run_merges_figures_and_refuses_duplicates() -> None:
    registry = {"a": lambda: {"a_us": 1.0}, "b": lambda: {"b_us": 2.0}, "c": lambda: {"a_us": 3.0}}
    assert bench.run(registry, ["a", "b"]) == {"a_us": 1.0, "b_us": 2.0}
    with pytest.raises(ValueError, match="a_us"):
        bench.run(registry, ["a", "c"])


def test_json_is_one_object_on_the_last_line(monkeypatch, capsys) -> None:
    monkeypatch.setattr(bench, "discover", lambda: {"x": lambda: {"x_us": 1.5, "y_rtf": 20.0}})
    assert bench.main(["--json", "--paths", "this"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    figures = json.loads(last)
    assert figures.pop("kernel_compiled") in (0.0, 1.0)  # which kernel path ran
    assert figures == {"x_us": 1.5, "y_rtf": 20.0}
    assert bench.main(["--paths", "this"]) == 0
    table = capsys.readouterr().out
    assert "x_us" in table and "1.500" in table
    with pytest.raises(SystemExit):
        bench.main(["--only", "nope"])


def test_host_shares_split_wall_time_into_run_wait_and_steal() -> None:
    from tools.benchmarks.timing import HostSample, host_sample, host_shares

    a = HostSample(wall_ns=0, run_ns=100, wait_ns=50, steal_ticks=10, total_ticks=1000)
    b = HostSample(wall_ns=4000, run_ns=1100, wait_ns=1050, steal_ticks=12, total_ticks=1200)
    assert host_shares(a, b) == {"run_frac": 0.25, "run_delay_frac": 0.25, "steal_frac": 0.01}
    assert all(v != v for v in host_shares(None, b).values()), "nan without a sample"
    import os
    import sys

    if sys.platform.startswith("linux"):
        mine = host_sample(os.getpid())
        assert mine is not None and mine.run_ns > 0 and mine.total_ticks > 0


@pytest.mark.parametrize("limit_pass", [0, 1, 2, 3, 37, 50, 254, 255])
def test_the_swarm_search_finds_the_largest_passing_count_once_per_count(limit_pass: int) -> None:
    from tools.benchmarks.swarm import largest_passing

    asked: list[int] = []

    def passes(n: int) -> bool:
        asked.append(n)
        return n <= limit_pass

    assert largest_passing(passes, limit=255) == limit_pass
    assert len(asked) == len(set(asked)), "no count is tried twice"
