"""The campaign's results file, its runs' rows, the progress bar and the report, without a cluster.

Rows are written one flushed JSON line per run and read back by pandas; a resumed file keeps its
rows, cuts a torn last line and refuses rows of another spec; a run that raises, or returns no
proper metrics, is a failed row; the report's statistics are those of the rows.
"""

from __future__ import annotations

import io
import json
import math
import statistics
from pathlib import Path

import pandas as pd
import pytest

from hgar_fc.campaign import Results, ResultsError, spec_from_dict
from hgar_fc.campaign import report as campaign_report
from hgar_fc.campaign.progress import Progress, format_duration
from hgar_fc.campaign.results import ResultsWriter, meta_path
from hgar_fc.campaign.worker import build_simulation, execute

SCENARIOS = "tests.integration.campaign_scenarios"


def _spec(tmp_path: Path, payloads=(0.0, 0.05, 0.2), seeds: int = 2):
    return spec_from_dict(
        {
            "campaign": {"name": "t", "seeds": seeds, "results": "t.jsonl"},
            "scenario": {"kind": f"{SCENARIOS}:raise_for_payload", "limit_kg": 0.1},
            "sweep": {"payload_kg": list(payloads)},
        },
        base_dir=tmp_path,
    )


def _fake_row(run, **metrics) -> dict:
    return {
        "run_id": run.run_id,
        "index": run.index,
        "seed": run.seed,
        "scenario": run.scenario,
        **run.inputs,
        "status": "ok",
        "error": None,
        "wall_s": 0.1,
        "sim_s": 1.0,
        "worker": "",
        **metrics,
    }


def test_execute_records_a_raising_run_as_failed_and_a_good_one_as_ok(tmp_path) -> None:
    spec = _spec(tmp_path, seeds=1)
    ok, _, failed = (execute(r) for r in spec.runs)
    assert ok["status"] == "ok" and ok["error"] is None
    assert ok["down_m"] == pytest.approx(-10.0, abs=0.01) and ok["sim_s"] > 0.2
    assert ok["wall_s"] > 0.0 and ok["payload_kg"] == 0.0
    assert failed["status"] == "failed" and "down_m" not in failed
    assert failed["error"].startswith("RuntimeError: payload 0.2 above 0.1")
    assert "raise_for_payload" in failed["error"]  # the traceback says where


@pytest.mark.parametrize(
    ("returned", "reason"),
    [
        ("3.0", "not str"),
        ({"xs": [1, 2]}, "metric 'xs' is a list"),
        ({"payload_kg": 1.0}, "name of an input"),
        ({"status": 1.0}, "name of an input or standard column"),
    ],
)
def test_a_run_returning_bad_metrics_is_failed(tmp_path, monkeypatch, returned, reason) -> None:
    from tests.integration import campaign_scenarios

    monkeypatch.setattr(campaign_scenarios, "raise_for_payload", lambda sim, limit_kg: returned)
    from hgar_fc.campaign.scenarios import resolve

    resolve.cache_clear()
    try:
        row = execute(_spec(tmp_path, payloads=(0.0,), seeds=1).runs[0])
    finally:
        resolve.cache_clear()
    assert row["status"] == "failed"
    assert (reason if reason != "not str" else "not str") in row["error"]


def test_non_finite_metrics_are_written_as_null(tmp_path) -> None:
    spec = _spec(tmp_path, payloads=(0.0,), seeds=1)
    writer = ResultsWriter(spec, spec.results)
    writer.append(_fake_row(spec.runs[0], a=math.nan, b=math.inf, c=1.5, d=True))
    writer.close()
    line = json.loads(spec.results.read_text())
    assert (line["a"], line["b"], line["c"], line["d"]) == (None, None, 1.5, True)


def test_rows_are_pandas_readable_and_resumed_exactly_once(tmp_path) -> None:
    spec = _spec(tmp_path)
    writer = ResultsWriter(spec, spec.results)
    for run in spec.runs[:3]:
        assert writer.append(_fake_row(run, m=float(run.index)))
    assert not writer.append(_fake_row(spec.runs[0], m=99.0))  # never twice
    writer.close()
    frame = pd.read_json(spec.results, lines=True)
    assert list(frame["index"]) == [0, 1, 2] and list(frame["m"]) == [0.0, 1.0, 2.0]
    assert {"payload_kg", "scenario.limit_kg", "status", "wall_s"} <= set(frame.columns)
    # a torn last line (killed while writing) is cut; the finished rows are kept
    with spec.results.open("a") as f:
        f.write('{"run_id": "abc", "ind')
    again = ResultsWriter(spec, spec.results)
    assert again.resumed == 3
    assert [r.index for r in again.pending(spec.runs)] == [3, 4, 5]
    again.close()
    assert len(spec.results.read_text().splitlines()) == 3
    meta = json.loads(meta_path(spec.results).read_text())
    assert meta["grid"] == {"payload_kg": [0.0, 0.05, 0.2]} and meta["runs"] == 6


def test_results_of_another_spec_are_refused_not_mixed(tmp_path) -> None:
    spec = _spec(tmp_path)
    writer = ResultsWriter(spec, spec.results)
    writer.append(_fake_row(spec.runs[0]))
    writer.close()
    # a spec that contains this run (a sweep extended by one value) continues the file ...
    longer = _spec(tmp_path, payloads=(0.0, 0.05, 0.2, 0.25))
    assert ResultsWriter(longer, spec.results).resumed == 1
    # ... one that does not is refused
    other = _spec(tmp_path, payloads=(0.1,))
    with pytest.raises(ResultsError, match="not runs of this spec"):
        ResultsWriter(other, spec.results)
    assert ResultsWriter(other, spec.results, restart=True).resumed == 0


def test_retry_failed_drops_the_failed_rows_only(tmp_path) -> None:
    spec = _spec(tmp_path)
    writer = ResultsWriter(spec, spec.results)
    writer.append(_fake_row(spec.runs[0]))
    writer.append({**_fake_row(spec.runs[1]), "status": "failed", "error": "boom"})
    writer.close()
    assert ResultsWriter(spec, spec.results).resumed == 2
    retry = ResultsWriter(spec, spec.results, retry_failed=True)
    assert retry.resumed == 1 and [r.index for r in retry.pending(spec.runs)][:1] == [1]
    retry.close()


def test_a_gain_parameter_wins_over_the_gain_preset(tmp_path) -> None:
    spec = spec_from_dict(
        {"scenario": {"kind": "hover"}, "vehicle": {"gains": "paper", "HGAR_YAW_KP": 0.37}}
    )
    sim, _ = build_simulation(spec.runs[0])
    assert sim.params.get("HGAR_YAW_KP") == pytest.approx(0.37)


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_progress_rate_and_eta_count_only_this_sessions_runs() -> None:
    clock = _Clock()
    out = io.StringIO()
    bar = Progress(total=10, done=4, stream=out, clock=clock, log_every_s=0.0)
    bar.begin()
    clock.t += 20.0
    bar.update()
    clock.t += 20.0
    bar.update(failed=True)
    assert bar.rate() == pytest.approx(2 / 40.0)
    assert bar.eta_s() == pytest.approx(4 / (2 / 40.0))
    line = out.getvalue().splitlines()[-1]
    assert "6/10 runs" in line and "1 failed" in line and "ETA 1:20" in line
    assert format_duration(3725) == "1:02:05"


def test_report_statistics_are_those_of_the_rows(tmp_path) -> None:
    spec = _spec(tmp_path, seeds=3)
    writer = ResultsWriter(spec, spec.results)
    values = {}
    for run in spec.runs:
        x = 0.1 * run.seed + 10.0 * run.inputs["payload_kg"]
        values.setdefault(run.inputs["payload_kg"], []).append(x)
        writer.append(_fake_row(run, x=x, flag=run.seed == 0))
    writer.close()
    results = Results.load(spec.results)
    assert results.metrics == ["x", "flag"] and len(results.ok) == 9
    stats = campaign_report.stats_by_point(results, "x", ["payload_kg"])
    for (payload,), st in stats.items():
        assert st.n == 3
        assert st.mean == pytest.approx(statistics.fmean(values[payload]))
        assert st.std == pytest.approx(statistics.stdev(values[payload]))
        assert (st.min, st.max) == (min(values[payload]), max(values[payload]))
    flag = campaign_report.stats_by_point(results, "flag", ["payload_kg"])
    assert all(st.mean == pytest.approx(1 / 3) for st in flag.values())  # a rate
    text = campaign_report.summary(results)
    assert "9 ok, 0 failed, 0 not run, of 9" in text and "grid: payload_kg" in text
    with pytest.raises(ValueError, match="no metric"):
        campaign_report.summary(results, ["nope"])


def test_report_plots_are_png_files(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    spec = spec_from_dict(
        {
            "campaign": {"seeds": 2, "results": "p.jsonl"},
            "scenario": {"kind": "hover"},
            "sweep": {"payload_kg": [0.0, 0.1], "gains": ["paper", "default"]},
        },
        base_dir=tmp_path,
    )
    writer = ResultsWriter(spec, spec.results)
    for run in spec.runs:
        writer.append(_fake_row(run, station_err_m=run.inputs["payload_kg"] + 0.01 * run.seed))
    writer.close()
    files = campaign_report.plot(Results.load(spec.results), tmp_path / "plots")
    names = sorted(f.name for f in files)
    assert names == [
        "station_err_m_heatmap_payload_kg_gains.png",
        "station_err_m_hist.png",
        "station_err_m_vs_gains.png",
        "station_err_m_vs_payload_kg.png",
    ]
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)


def test_cli_refuses_a_bad_spec_with_exit_2_and_the_key(tmp_path, capsys) -> None:
    from hgar_fc.campaign.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text('[scenario]\nkind = "hover"\n[vehicle]\nSIM_ARM_J_SCL = 9.0\n')
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "[vehicle] SIM_ARM_J_SCL: 9 outside range 0.5..2" in err
    assert main(["run", str(bad), "--workers", "0"]) == 2
