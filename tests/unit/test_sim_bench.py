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
