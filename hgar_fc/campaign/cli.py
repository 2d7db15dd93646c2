"""The ``hgar-campaign`` command: ``run`` a campaign spec, ``report`` its results.

Role: the command line of ``hgar_fc.campaign`` (docs/campaigns.md). ``run SPEC`` checks the spec,
then runs it on an embedded LocalCluster (``--workers N``, default one per core) or on an existing
Dask cluster (``--scheduler tcp://HOST:8786``), with a progress bar and an ETA, writing each row as
its run finishes; run the same command again after an interrupt and it resumes. ``report RESULTS``
prints the summary table and writes plots.

Exit codes: 0 every run ok; 1 the campaign finished with failed runs (their errors are in the
results and the report); 2 a bad spec, results file or option (nothing was run); 3 the cluster
could not run the campaign; 130 interrupted (SIGINT or SIGTERM; finished rows are kept).
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from types import FrameType

EXIT_OK = 0
EXIT_RUNS_FAILED = 1
EXIT_USAGE = 2
EXIT_CLUSTER = 3
EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hgar-campaign",
        description="Parameter sweeps and Monte Carlo studies of HGAR simulations, "
        "on this machine or a Dask cluster.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) a campaign spec")
    run.add_argument("spec", type=Path, help="campaign spec (TOML)")
    run.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on an existing Dask cluster, e.g. tcp://HOST:8786 (default: an embedded "
        "LocalCluster on this machine)",
    )
    run.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the embedded cluster (default: one per core)",
    )
    run.add_argument("--out", type=Path, metavar="RESULTS", help="results file (.jsonl)")
    run.add_argument(
        "--restart", action="store_true", help="discard the results file and run everything"
    )
    run.add_argument(
        "--retry-failed", action="store_true", help="run the runs that failed before again"
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument(
        "--dry-run", action="store_true", help="check the spec and list what would run"
    )
    report = sub.add_parser("report", help="summary table and plots of a results file")
    report.add_argument("results", type=Path, help="results file (.jsonl)")
    report.add_argument(
        "--plots",
        type=Path,
        metavar="DIR",
        help="where the PNG plots go (default: RESULTS stem + '_plots' beside the file)",
    )
    report.add_argument("--no-plots", action="store_true", help="only print the table")
    report.add_argument(
        "--metric", action="append", metavar="NAME", help="only this metric (repeatable)"
    )
    return parser


def _interrupt_on_sigterm() -> None:
    def handler(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _dry_run(spec: object) -> int:
    from hgar_fc.campaign.spec import Spec

    assert isinstance(spec, Spec)
    print(f"campaign {spec.name!r}: scenario {spec.scenario}, {len(spec.runs)} runs")
    for axis in spec.axes:
        print(f"  sweep  {axis.key}: {len(axis.values)} values {list(axis.values)}")
    for dist in spec.distributions:
        print(f"  random {dist.key}: {dist.kind.value} {dict(dist.args)}")
    more = " ..." if len(spec.seeds) > 10 else ""
    print(f"  seeds  {len(spec.seeds)}: {list(spec.seeds[:10])}{more}")
    for key, value in spec.fixed.items():
        print(f"  fixed  {key} = {value!r}")
    print(f"  results {spec.results}")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from hgar_fc.campaign.engine import CampaignError, run
    from hgar_fc.campaign.results import ResultsError
    from hgar_fc.campaign.spec import SpecError, load_spec

    if args.workers is not None and args.workers < 1:
        print("hgar-campaign: --workers must be >= 1", file=sys.stderr)
        return EXIT_USAGE
    if args.workers is not None and args.scheduler:
        print(
            "hgar-campaign: --workers is for the embedded cluster, not --scheduler", file=sys.stderr
        )
        return EXIT_USAGE
    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        print(f"hgar-campaign: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.dry_run:
        return _dry_run(spec)
    path = args.out or spec.results
    _interrupt_on_sigterm()
    client = None
    try:
        if args.scheduler:
            from distributed import Client

            try:
                client = Client(args.scheduler, timeout="30s")
            except OSError as exc:
                print(f"hgar-campaign: cannot reach {args.scheduler}: {exc}", file=sys.stderr)
                return EXIT_CLUSTER
        results = run(
            spec,
            client,
            results=path,
            workers=args.workers,
            restart=args.restart,
            retry_failed=args.retry_failed,
            progress=not args.no_progress,
        )
    except KeyboardInterrupt:
        print(
            f"\nhgar-campaign: interrupted; finished runs are in {path}. "
            "Run the same command again to resume.",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except (SpecError, ResultsError) as exc:
        print(f"hgar-campaign: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except CampaignError as exc:
        print(f"hgar-campaign: {exc}", file=sys.stderr)
        return EXIT_CLUSTER
    finally:
        if client is not None:
            client.close()
    failed = len(results.failed)
    print(
        f"hgar-campaign: {len(results.ok)} ok, {failed} failed of {results.total} runs in {path}; "
        f"hgar-campaign report {path}"
    )
    return EXIT_RUNS_FAILED if failed else EXIT_OK


def _report(args: argparse.Namespace) -> int:
    from hgar_fc.campaign import report
    from hgar_fc.campaign.results import Results, ResultsError

    try:
        results = Results.load(args.results)
        print(report.summary(results, args.metric))
    except (ResultsError, ValueError) as exc:
        print(f"hgar-campaign: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.no_plots or not results.ok:
        return EXIT_OK
    out = args.plots or args.results.with_name(args.results.stem + "_plots")
    try:
        files = report.plot(results, out, args.metric)
    except ImportError:
        print(
            "hgar-campaign: plots need matplotlib: pip install 'hgar-fc[plots]' (or --no-plots)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    print(f"\n{len(files)} plots in {out}/")
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "run":
        return _run(args)
    return _report(args)


if __name__ == "__main__":
    sys.exit(main())
