"""One campaign run on a worker: build the Simulation, fly the scenario, return the result row.

Role: the unit of work the engine ships to a Dask worker (or calls in-process). ``execute`` never
raises for a failure of the run itself: a scenario that raises, or returns something that is not
a flat dict of numbers, booleans and strings, gives a row with ``status = "failed"`` and the error,
so a campaign always goes on. The wall time of the run is measured here, around the run, by the
engine's side of the boundary: nothing inside ``Simulation`` or a scenario reads the clock.

Row columns (docs/campaigns.md, "Results"): ``run_id``, ``index``, ``seed``, ``scenario``, every
input by its spec key, ``status`` ("ok" | "failed"), ``error``, ``wall_s`` [s of wall time],
``sim_s`` [s of vehicle time], ``worker``, then the metrics by name. Non-finite metrics are
written as null. No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Mapping
from enum import StrEnum
from typing import Any

from hgar_fc.campaign.keys import INITIAL_ERRORS, split_inputs
from hgar_fc.campaign.scenarios import Setup, resolve, start_keywords
from hgar_fc.campaign.space import Run
from hgar_fc.simulation import Simulation

ERROR_TRACEBACK_LINES = 12
"""Lines of traceback kept in a failed row (the last ones: where it failed)."""


class Status(StrEnum):
    """Outcome of a run, as written in the ``status`` column."""

    OK = "ok"
    FAILED = "failed"


STANDARD_COLUMNS = (
    "run_id",
    "index",
    "seed",
    "scenario",
    "status",
    "error",
    "wall_s",
    "sim_s",
    "worker",
)
"""Columns every row has besides its inputs and metrics."""


def build_simulation(run: Run) -> tuple[Simulation, Setup]:
    """The run's Simulation and its scenario setup, from the run's inputs and seed."""
    scenario = resolve(run.scenario)
    split = split_inputs(run.inputs)
    keywords = {**split.keywords, **start_keywords(scenario, split.options)}
    params = (
        {**scenario.params(split.options), **split.params} if scenario.builtin else split.params
    )
    sim = Simulation(seed=run.seed, params=params, **keywords)
    # The gain preset is applied after ``params`` in the constructor; set them again so that an
    # explicit gain parameter wins over the preset (a no-op for every other parameter).
    for name, value in params.items():
        sim.set_param(name, value)
    initial = tuple(math.radians(split.initial_deg.get(name, 0.0)) for name in INITIAL_ERRORS)
    return sim, Setup(split.options, initial, run.data, run.seed)  # type: ignore[arg-type]


def _metric(name: str, value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if hasattr(value, "item") and not isinstance(value, (list, tuple, dict)):
        value = value.item()  # numpy scalar
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    raise TypeError(
        f"metric {name!r} is a {type(value).__name__}; metrics are numbers, booleans or strings"
    )


def clean_metrics(metrics: Any, taken: set[str]) -> dict[str, Any]:
    """Metrics as JSON-ready scalars; TypeError for anything else or a name that is taken."""
    if not isinstance(metrics, Mapping):
        raise TypeError(f"a scenario returns a dict of metrics, not {type(metrics).__name__}")
    out = {}
    for name, value in metrics.items():
        if not isinstance(name, str) or not name:
            raise TypeError(f"metric name {name!r} is not a non-empty string")
        if name in taken:
            raise TypeError(f"metric {name!r} has the name of an input or standard column")
        out[name] = _metric(name, value)
    return out


def _error_text(exc: BaseException) -> str:
    lines = traceback.format_exception(exc)
    tail = "".join(lines).rstrip().splitlines()[-ERROR_TRACEBACK_LINES:]
    return f"{type(exc).__name__}: {exc}\n" + "\n".join(tail)


def _head(run: Run) -> dict[str, Any]:
    """The columns that identify a run: its id, index, seed, scenario and inputs."""
    return {
        "run_id": run.run_id,
        "index": run.index,
        "seed": run.seed,
        "scenario": run.scenario,
        **run.inputs,
    }


def execute(run: Run, worker: str = "") -> dict[str, Any]:
    """The result row of ``run`` (never raises for a failure of the run)."""
    row = _head(run)
    start = time.perf_counter()
    sim_s = None
    try:
        sim, setup = build_simulation(run)
        raw = resolve(run.scenario).fly(sim, setup)
        sim_s = sim.state.t_s
        metrics = clean_metrics(raw, set(row) | set(STANDARD_COLUMNS))
        status, error = Status.OK, None
    except Exception as exc:  # a failed run is a result: record it, and the campaign goes on
        metrics, status, error = {}, Status.FAILED, _error_text(exc)
    wall = time.perf_counter() - start
    row.update(status=status.value, error=error, wall_s=wall, sim_s=sim_s, worker=worker, **metrics)
    return row


def failed_row(run: Run, error: str) -> dict[str, Any]:
    """The row of a run that could not be executed at all (its worker died, it was lost)."""
    return {
        **_head(run),
        "status": Status.FAILED.value,
        "error": error,
        "wall_s": None,
        "sim_s": None,
        "worker": "",
    }
