"""The campaign engine: runs a spec's runs on a Dask cluster and records every one of them.

Role: ``run(spec, client=None) -> Results``. Without a client it starts an embedded
``distributed.LocalCluster`` of worker processes, one per core, one thread each (a run is CPU
bound Python: processes, not threads, give parallelism), and closes it at the end. With a client
(``Client("tcp://HOST:8786")``, or ``hgar-campaign run --scheduler``) it uses that cluster, whose
workers need only ``pip install hgar-fc`` of the same version (checked before the first run).

Nothing is lost (docs/campaigns.md, "Nothing lost"):

* each run is a pure function of its inputs and seed (``worker.execute``), so any cluster gives
  the same rows;
* a row is appended and flushed as soon as its run finishes (``results.ResultsWriter``), in
  completion order; ``Results`` sorts them by run index;
* finished runs (failed ones included) are skipped when the same spec runs again;
* a run that raises is a row with ``status = "failed"`` and its error, and the campaign goes on;
* a worker that dies mid-run (killed, out of memory) is replaced by its nanny and the scheduler
  gives the run to another worker; only a run that kills ``allowed-failures`` + 1 workers (Dask's
  setting, 3 by default) is recorded as failed, with ``KilledWorker`` as its error;
* an interrupt (Ctrl-C, SIGTERM) cancels the runs in flight and keeps every finished row.

Runs are submitted in a window of a few per worker thread, so a campaign of any size holds a
bounded number of tasks on the scheduler and an interrupt stops quickly. The engine measures wall
time (progress, ETA); the runs never read the clock. No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from hgar_fc.campaign.progress import Progress
from hgar_fc.campaign.results import Results, ResultsWriter
from hgar_fc.campaign.scenarios import is_custom
from hgar_fc.campaign.space import Run
from hgar_fc.campaign.spec import Spec, load_spec
from hgar_fc.campaign.worker import Status, execute, failed_row
from hgar_fc.version import __version__

if TYPE_CHECKING:
    from distributed import Client, Future

TASKS_PER_THREAD = 4
"""Runs kept submitted per worker thread: enough that no worker waits for the next one."""
MIN_WINDOW = 8
WINDOW_REFRESH_RUNS = 64
"""Re-read the cluster's thread count (workers may join or leave) after this many runs."""
WORKER_WAIT_S = 60.0
"""How long an external cluster may take to have its first worker."""
KEY_PREFIX = "hgar-run-"

RowCallback = Callable[[Mapping[str, Any]], None]


class CampaignError(RuntimeError):
    """The campaign cannot go on (no workers, wrong hgar-fc on a worker, scheduler lost)."""


def default_workers() -> int:
    """Worker processes of the embedded cluster: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _hgar_version() -> str:
    """Run on each worker: the hgar-fc it imports."""
    from hgar_fc.version import __version__ as version

    return version


def _task(run: Run) -> dict[str, Any]:
    """What a worker runs: ``execute`` with the worker's address in the row."""
    from distributed import get_worker

    try:
        address = get_worker().address
    except ValueError:  # not inside a worker (a synchronous test scheduler)
        address = ""
    return execute(run, address)


@contextmanager
def _cluster(client: Client | None, workers: int | None) -> Iterator[Client]:
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        ) as cluster,
        Client(cluster) as local,
    ):
        yield local


def check_workers(client: Client) -> dict[str, str]:
    """{worker address: hgar-fc version}; CampaignError unless every worker has this release."""
    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT_S)
    except TimeoutError:
        raise CampaignError(
            f"no worker joined the scheduler {client.scheduler.address} in {WORKER_WAIT_S:g} s; "
            "start workers with: dask worker SCHEDULER_ADDRESS"
        ) from None
    try:
        versions = client.run(_hgar_version)
    except Exception as exc:  # the worker could not unpickle or import: report which and why
        raise CampaignError(
            f"a worker cannot run hgar-fc ({type(exc).__name__}: {exc}); "
            f"pip install hgar-fc=={__version__} on every worker"
        ) from None
    wrong = {a: v for a, v in versions.items() if v != __version__}
    if wrong:
        raise CampaignError(
            f"workers with another hgar-fc than this {__version__}: {wrong}; runs would differ"
        )
    return versions


def upload_scenario_module(client: Client, spec: Spec) -> Path | None:
    """Send a ``module:function`` scenario's module to the workers if it is a file beside the
    spec rather than an installed package (``Client.upload_file``); returns the file sent."""
    if not is_custom(spec.scenario):
        return None
    found = importlib.util.find_spec(spec.scenario.partition(":")[0])
    origin = Path(found.origin) if found and found.origin else None
    if origin is None or origin.suffix != ".py" or origin.name == "__init__.py":
        return None
    if spec.base_dir not in origin.resolve().parents:
        return None
    client.upload_file(str(origin))
    return origin


def _row_of(future: Future, run: Run) -> dict[str, Any]:
    """The row of a finished future: its result, or a failed row for a run Dask gave up on."""
    from distributed import KilledWorker

    if future.status == "finished":
        return future.result()
    if future.status == "error":
        exc = future.exception()
        if isinstance(exc, KilledWorker):
            return failed_row(run, f"KilledWorker: every worker that ran it died ({exc})")
        return failed_row(run, f"{type(exc).__name__}: {exc}")
    raise CampaignError(
        f"run {run.index} was {future.status} by the cluster (scheduler lost?); "
        "run the campaign again to resume"
    )


def _window(client: Client) -> int:
    threads = sum(client.nthreads().values())
    return max(MIN_WINDOW, TASKS_PER_THREAD * threads)


def execute_runs(
    client: Client,
    runs: Sequence[Run],
    writer: ResultsWriter,
    progress: Progress | None = None,
    on_row: RowCallback | None = None,
) -> None:
    """Run ``runs`` on ``client``'s cluster, writing each row as its run finishes."""
    from distributed import as_completed

    queue = iter(runs)
    in_flight: dict[str, tuple[Future, Run]] = {}
    completed = as_completed()
    window = _window(client)

    def submit_next() -> None:
        run = next(queue, None)
        if run is not None:
            future = client.submit(_task, run, key=KEY_PREFIX + run.run_id)
            in_flight[future.key] = (future, run)
            completed.add(future)

    if progress is not None:
        progress.begin()
    for _ in range(window):
        submit_next()
    try:
        for n, future in enumerate(completed, 1):
            _, run = in_flight.pop(future.key)
            row = _row_of(future, run)
            future.release()
            writer.append(row)
            if progress is not None:
                progress.update(failed=row["status"] == Status.FAILED.value)
            if on_row is not None:
                on_row(row)
            if n % WINDOW_REFRESH_RUNS == 0:
                window = _window(client)
            while len(in_flight) < window:
                before = len(in_flight)
                submit_next()
                if len(in_flight) == before:
                    break
    except BaseException:
        client.cancel([f for f, _ in in_flight.values()])
        raise


def run(
    spec: Spec | str | Path,
    client: Client | None = None,
    *,
    results: str | Path | None = None,
    workers: int | None = None,
    restart: bool = False,
    retry_failed: bool = False,
    progress: bool | TextIO = False,
    on_row: RowCallback | None = None,
) -> Results:
    """Run a campaign and return its results (finished earlier ones included).

    ``spec`` is a ``Spec`` or a TOML file; ``client`` a ``distributed.Client`` (None: an embedded
    LocalCluster of ``workers`` processes, default one per core). ``results`` overrides the
    spec's results file; ``restart`` discards it first; ``retry_failed`` runs failed runs again;
    ``progress`` True draws the bar on stderr (or give a stream); ``on_row(row)`` is called after
    each row is written. Raises SpecError before any run for a bad spec, ResultsError for a
    results file of another spec, CampaignError when the cluster cannot run the campaign.
    """
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    path = Path(results) if results is not None else spec.results
    writer = ResultsWriter(spec, path, restart=restart, retry_failed=retry_failed)
    bar = None
    try:
        pending = writer.pending(spec.runs)
        if progress and pending:
            stream = None if progress is True else progress
            bar = Progress(len(spec.runs), writer.resumed, stream=stream)  # type: ignore[arg-type]
            bar.draw(force=True)
        if pending:
            with _cluster(client, workers) as active:
                check_workers(active)
                upload_scenario_module(active, spec)
                execute_runs(active, pending, writer, bar, on_row)
    finally:
        writer.close()
        if bar is not None:
            bar.close()
    return Results.load(path, run_ids={r.run_id for r in spec.runs})
