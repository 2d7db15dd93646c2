"""Campaign engine benchmark: scaling with workers, per-run overhead, a large campaign vs ideal.

Role: measure and print the figures of the campaign issue's targets (docs/campaigns.md,
"Performance"); nothing here is asserted. Wall-clock timing is the point, so this tool reads
``time.perf_counter``. The clusters are real ``distributed.LocalCluster``s of worker processes on
loopback TCP (run it inside a private network namespace on a shared machine).

Figures:

* ``closed_loop_rtf``: simulated / wall seconds of one in-process hover of ``--duration-s``, the
  speed of one run with no engine at all (the best of ``RTF_REPEATS``);
* ``runs_per_s_1w``, ``runs_per_s_2w``, ``speedup_2w``: the same ``--scaling-runs`` hover runs
  on 1 and on 2 workers (cluster start-up excluded) [target: speedup >= 1.8];
* ``overhead_per_run_s``, ``overhead_pct_of_run``: on 1 worker, wall time per run minus the run's
  own wall time (Simulation built and flown, measured inside the worker): scheduling, transfer and
  writing, against the run's own time [target: <= 5 % of a 10 s hover];
* ``big_wall_s``, ``big_ideal_s``, ``big_ratio``: ``--runs`` runs on ``--workers`` workers against
  total simulated time / (closed_loop_rtf x workers) [target: ratio <= 1.25].

The machine's load average is printed before and after: other processes on the cores make every
figure worse, and the ideal assumes the cores are this benchmark's alone.

Usage: python tools/campaign_bench.py [--runs 400] [--duration-s 10] [--scaling-runs 16] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hgar_fc import Simulation  # noqa: E402
from hgar_fc.campaign import run, spec_from_dict  # noqa: E402

RTF_REPEATS = 2


def hover_spec(runs: int, duration_s: float, out: Path, name: str):
    """``runs`` hover runs that differ by seed (a drawn initial yaw error), results in ``out``."""
    return spec_from_dict(
        {
            "campaign": {"name": name, "seeds": runs, "results": str(out / f"{name}.jsonl")},
            "scenario": {"kind": "hover", "duration_s": duration_s},
            "random": {
                "initial": {
                    "yaw_deg": {"dist": "uniform", "low": -3.0, "high": 3.0},
                }
            },
        }
    )


def closed_loop_rtf(duration_s: float) -> float:
    best = 0.0
    for _ in range(RTF_REPEATS):
        sim = Simulation()
        sim.start_hover(10.0)
        start = time.perf_counter()
        sim.run_for(duration_s)
        best = max(best, duration_s / (time.perf_counter() - start))
    return best


def timed_campaign(spec, workers: int) -> tuple[float, list[dict]]:
    """(wall seconds from the first submission to the last row, rows) on a fresh cluster."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        client.run(lambda: None)  # workers up and answering before the clock starts
        start = time.perf_counter()
        results = run(spec, client, restart=True)
        wall = time.perf_counter() - start
    return wall, results.rows


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=400, help="runs of the large campaign")
    parser.add_argument("--workers", type=int, default=2, help="workers of the large campaign")
    parser.add_argument("--duration-s", type=float, default=10.0, help="hover of each run [s]")
    parser.add_argument("--scaling-runs", type=int, default=16, help="runs of the 1/2-worker pair")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    print(f"load average before: {load()} ({os.cpu_count()} cores)", file=sys.stderr)
    figures: dict[str, float] = {}
    rtf = closed_loop_rtf(args.duration_s)
    figures["closed_loop_rtf"] = rtf
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        scaling = hover_spec(args.scaling_runs, args.duration_s, out, "scaling")
        wall_1, rows_1 = timed_campaign(scaling, 1)
        wall_2, _ = timed_campaign(scaling, 2)
        n = len(scaling.runs)
        figures["runs_per_s_1w"] = n / wall_1
        figures["runs_per_s_2w"] = n / wall_2
        figures["speedup_2w"] = wall_1 / wall_2
        own = statistics.fmean(r["wall_s"] for r in rows_1)
        figures["run_wall_s"] = own
        figures["overhead_per_run_s"] = wall_1 / n - own
        figures["overhead_pct_of_run"] = 100.0 * (wall_1 / n - own) / own
        if args.runs > 0:
            big = hover_spec(args.runs, args.duration_s, out, "big")
            wall, rows = timed_campaign(big, args.workers)
            ideal = sum(r["sim_s"] for r in rows) / (rtf * args.workers)
            figures["big_runs"] = float(len(rows))
            figures["big_wall_s"] = wall
            figures["big_ideal_s"] = ideal
            figures["big_ratio"] = wall / ideal
    print(f"load average after: {load()}", file=sys.stderr)
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f"{key:<{width}}  {value:12.4f}")
    if args.json:
        print(json.dumps(figures, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
