"""Campaigns on a real two-worker Dask ``LocalCluster`` (worker processes over loopback TCP).

What the issue asks of the engine, each as a test that fails if it does not hold: a small sweep
gives the same metrics as the same runs done serially in this process; worker count does not
change a result; an interrupted campaign (SIGINT to ``hgar-campaign run``) resumes and every run
is there once; a worker killed by a signal in the middle of a run has that run retried elsewhere;
a run that raises is recorded as failed and the campaign goes on; a bad spec starts no run.

No test depends on the machine's speed: the runs the tests interrupt or kill wait at a gate that
the test opens (``campaign_scenarios.gated_hover``), so "during the campaign" is a known point.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from hgar_fc import Simulation
from hgar_fc.campaign import Results, SpecError, load_spec, run
from hgar_fc.campaign.worker import execute

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
WAIT_S = 120.0
RESTART_WAIT_S = 600.0
"""Hang guards (not speed assumptions): a worker process start imports numpy, scipy and Dask."""
_CLI_WITH_SIGINT = (
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "sys.argv[0] = 'hgar-campaign'; runpy.run_module('hgar_fc.campaign.cli', run_name='__main__')"
)
"""``python -m hgar_fc.campaign.cli`` with SIGINT's Python handler installed whatever the
disposition the test process inherited."""
VOLATILE = ("wall_s", "worker", "pid")
"""Columns that legitimately differ between executions of the same run."""


@pytest.fixture(scope="module")
def client() -> Iterator[distributed.Client]:
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _hover_spec(tmp_path: Path, name: str = "sweep") -> Path:
    return _write(
        tmp_path / f"{name}.toml",
        f"""
[campaign]
name = "{name}"
seeds = 2
results = "{name}.jsonl"
[scenario]
kind = "hover"
duration_s = 0.5
[vehicle]
believed_payload_kg = 0.0
[sweep]
payload_kg = [0.0, 0.25]
gains = ["paper", "default"]
[random]
initial.yaw_deg = {{ dist = "normal", mean = 0.0, std = 2.0, low = -6.0, high = 6.0 }}
""",
    )


def _gated_spec(tmp_path: Path, name: str, runs: int, gated_from_start: int) -> Path:
    markers = tmp_path / f"{name}-markers"
    markers.mkdir()
    return _write(
        tmp_path / f"{name}.toml",
        f"""
[campaign]
name = "{name}"
seeds = {runs}
results = "{name}.jsonl"
[scenario]
kind = "tests.integration.campaign_scenarios:gated_hover"
duration_s = 0.2
marker_dir = "{markers}"
gate = "{tmp_path / (name + ".gate")}"
gated_from_start = {gated_from_start}
""",
    )


def _stable(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in VOLATILE}


def _wait_for(predicate, what: str) -> None:
    deadline = time.monotonic() + WAIT_S  # a hang guard, not a speed assumption
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def test_sweep_on_two_workers_matches_the_same_runs_done_serially(client, tmp_path) -> None:
    spec = load_spec(_hover_spec(tmp_path))
    results = run(spec, client)
    assert len(results) == len(spec.runs) == 8
    assert [r["status"] for r in results.rows] == ["ok"] * 8
    assert len({r["worker"] for r in results.rows}) == 2  # both workers took runs
    serial = [execute(r) for r in spec.runs]
    assert [_stable(r) for r in results.rows] == [_stable(r) for r in serial]
    # and against a Simulation flown here by hand: the unsensed 250 g run's final offset
    row = next(r for r in results.rows if r["payload_kg"] == 0.25 and r["gains"] == "paper")
    sim = Simulation(payload_kg=0.25, believed_payload_kg=0.0, gains="paper", seed=row["seed"])
    sim.start_hover(10.0, (0.0, 0.0, math.radians(row["initial.yaw_deg"])), hold_yaw_rad=0.0)
    north, east, down = sim.run_for(0.5).pos_ned_m
    assert row["station_err_m"] == pytest.approx(math.dist((north, east, down), (0, 0, -10)))
    assert row["station_err_m"] > 0.01  # the payload really pulled it off station (0 g: 1e-10)
    # the file is what pandas reads, one row per run, inputs and metrics as columns
    frame = pd.read_json(results.path, lines=True)
    assert len(frame) == 8 and set(frame["run_id"]) == {r.run_id for r in spec.runs}
    assert {"payload_kg", "gains", "initial.yaw_deg", "station_err_m", "wall_s"} <= set(frame)


def test_a_run_that_raises_is_recorded_and_the_campaign_goes_on(client, tmp_path) -> None:
    spec = _write(
        tmp_path / "raises.toml",
        """
[scenario]
kind = "tests.integration.campaign_scenarios:raise_for_payload"
limit_kg = 0.1
[sweep]
payload_kg = [0.0, 0.05, 0.2, 0.25]
""",
    )
    results = run(spec, client, results=tmp_path / "raises.jsonl")
    assert [r["status"] for r in results.rows] == ["ok", "ok", "failed", "failed"]
    assert "RuntimeError: payload 0.2 above 0.1" in results.rows[2]["error"]
    assert results.rows[1]["down_m"] == pytest.approx(-10.0, abs=0.01)


def test_interrupted_campaign_resumes_with_every_run_once(client, tmp_path) -> None:
    path = _gated_spec(tmp_path, "resume", runs=6, gated_from_start=2)
    results_path = tmp_path / "resume.jsonl"
    address = client.scheduler.address
    # Ctrl-C as a terminal delivers it: a shell that starts this suite in the background hands
    # every child SIGINT ignored (POSIX, job control off), so the CLI starts with it restored
    proc = subprocess.Popen(
        [sys.executable, "-c", _CLI_WITH_SIGINT, "run", str(path), "--scheduler", address],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # the first two runs to start finish (Dask picks which); every later one waits at the gate
        _wait_for(
            lambda: results_path.exists() and len(results_path.read_text().splitlines()) == 2,
            "the first two rows",
        )
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=RESTART_WAIT_S)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "resume" in err
    first = Results.load(results_path)
    assert len({r["seed"] for r in first.rows}) == 2
    (tmp_path / "resume.gate").touch()
    spec = load_spec(path)
    resumed = run(spec, client)
    assert [r["seed"] for r in resumed.rows] == list(range(6))
    assert [r["status"] for r in resumed.rows] == ["ok"] * 6
    lines = results_path.read_text().splitlines()
    assert len(lines) == 6 and len({r["run_id"] for r in resumed.rows}) == 6
    # the rows of the first session were kept, not recomputed
    by_seed = {r["seed"]: r for r in resumed.rows}
    assert [by_seed[r["seed"]] for r in first.rows] == first.rows


def test_worker_killed_mid_run_has_its_run_retried(client, tmp_path) -> None:
    path = _gated_spec(tmp_path, "kill", runs=6, gated_from_start=0)
    markers = tmp_path / "kill-markers"
    killed: list[int] = []

    def kill_one_running_worker() -> None:
        _wait_for(lambda: len(list(markers.iterdir())) >= 2, "two runs in progress")
        victim = sorted(markers.iterdir())[0]
        pid = int(victim.read_text())
        killed.append(int(victim.name.split("-")[1]))  # the seed of the run it was flying
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)
        (tmp_path / "kill.gate").touch()

    killer = threading.Thread(target=kill_one_running_worker)
    killer.start()
    try:
        results = run(load_spec(path), client)
    finally:
        killer.join()
    seed, pid = killed
    assert [r["seed"] for r in results.rows] == list(range(6))
    assert [r["status"] for r in results.rows] == ["ok"] * 6
    assert len(results.path.read_text().splitlines()) == 6
    retried = results.rows[seed]
    assert retried["pid"] != pid  # finished by another process than the one killed


def test_results_do_not_depend_on_the_worker_count(client, tmp_path) -> None:
    spec = load_spec(_hover_spec(tmp_path, "count"))
    client.wait_for_workers(2, timeout=RESTART_WAIT_S)  # a killed worker may still restart
    two = run(spec, client, results=tmp_path / "two.jsonl")
    cluster = client.cluster
    try:
        cluster.scale(1)
        _wait_for(lambda: len(client.scheduler_info()["workers"]) == 1, "one worker")
        one = run(spec, client, results=tmp_path / "one.jsonl")
    finally:
        cluster.scale(2)
        client.wait_for_workers(2, timeout=RESTART_WAIT_S)
    assert len({r["worker"] for r in one.rows}) == 1
    assert [_stable(r) for r in one.rows] == [_stable(r) for r in two.rows]


def test_bad_spec_is_refused_before_any_run(client, tmp_path) -> None:
    out = tmp_path / "never.jsonl"
    bad_key = _write(
        tmp_path / "bad_key.toml",
        '[scenario]\nkind = "hover"\nduraton_s = 1.0\n',
    )
    with pytest.raises(SpecError, match=r"\[scenario\] duraton_s: unknown option"):
        run(bad_key, client, results=out)
    out_of_range = _write(
        tmp_path / "range.toml",
        '[scenario]\nkind = "hover"\n[sweep]\npayload_kg = [0.1, 0.3]\n',
    )
    with pytest.raises(SpecError, match=r"\[sweep\] payload_kg: 0.3 is outside 0..0.25 kg"):
        run(out_of_range, client, results=out)
    assert not out.exists() and not out.with_name("never.meta.json").exists()
