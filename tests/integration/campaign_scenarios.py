"""``module:function`` scenarios for the campaign tests (imported by the Dask workers too).

``gated_hover`` makes the cluster tests independent of machine speed and of the order in which
Dask hands runs to its workers: a run announces that it has started (a marker file named after
its seed, holding its process id), takes the next start slot (the k-th run to start, whatever its
seed), and from the slot the test gates on waits until the test opens the gate (creates the gate
file) before it finishes. So a test can interrupt a campaign, or kill the worker in the middle of
a run, at a known point.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from hgar_fc import Simulation

GATE_POLL_S = 0.01
GATE_TIMEOUT_S = 120.0


def hover_metrics(sim: Simulation, duration_s: float) -> dict[str, float]:
    """Hover at 10 m for ``duration_s``; the final position (a test computes its own errors)."""
    sim.start_hover(10.0)
    state = sim.run_for(duration_s)
    north, east, down = state.pos_ned_m
    return {"north_m": north, "east_m": east, "down_m": down, "pid": os.getpid()}


def _start_slot(gate: str) -> int:
    """The number of runs of this campaign that started before this one (an exclusively created
    ``<gate>.slot-k`` file per run, so two workers never take the same slot)."""
    k = 0
    while True:
        try:
            os.close(os.open(f"{gate}.slot-{k}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            k += 1
        else:
            return k


def gated_hover(
    sim: Simulation,
    duration_s: float,
    marker_dir: str,
    gate: str,
    gated_from_start: int,
    seed: int,
) -> dict[str, Any]:
    """``hover_metrics``, announcing the start and, for the runs that start as the
    ``gated_from_start``-th or later (counted from 0), waiting for the gate file before returning
    (``seed`` is the run's, given by the engine)."""
    Path(marker_dir, f"started-{seed}-{os.getpid()}").write_text(str(os.getpid()))
    slot = _start_slot(gate)
    metrics = hover_metrics(sim, duration_s)
    if slot >= gated_from_start:
        waited = 0.0
        while not Path(gate).exists():
            time.sleep(GATE_POLL_S)
            waited += GATE_POLL_S
            if waited > GATE_TIMEOUT_S:
                raise TimeoutError("the test never opened the gate")
    return metrics


def raise_for_payload(sim: Simulation, limit_kg: float) -> dict[str, float]:
    """Fail (like a scenario bug) when the true payload is above ``limit_kg``."""
    sim.start_hover(10.0)
    state = sim.run_for(0.2)
    if state.payload_kg > limit_kg:
        raise RuntimeError(f"payload {state.payload_kg:g} above {limit_kg:g}")
    return {"down_m": state.pos_ned_m[2]}
