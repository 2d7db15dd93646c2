"""End-to-end fixtures: ``hgar-fc`` as a subprocess on free instance numbers, clients over UDP.

The vehicles are the pytest plugin's (``hgar_fc.testing.process``,
docs/testing.md#ports-no-clash-and-no-qgroundcontrol): each gets its own ``--instance N`` from a
range away from the interactive default 0, probed before the start and retried on a lost bind race,
and runs with ``--no-default-targets``, so test modules, parallel runs and a QGroundControl open on
the same machine never meet a test vehicle. Clients connect with ``udpout:127.0.0.1:<gcs port>``:
the vehicle learns them from their first heartbeat.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ground_station.client import Client
from hgar_fc.testing import process
from hgar_fc.testing.process import INSTANCES, HgarProcess, hgar_fc_command

ROOT = Path(__file__).resolve().parents[2]

__all__ = ["INSTANCES", "ROOT", "VehicleProcess", "hgar_fc_command", "start_vehicle"]


class VehicleProcess(HgarProcess):
    """A test vehicle whose ``client(**options)`` opens one more connected client."""

    def client(self, **options: Any) -> Client:
        return self.connect(**options)


def start_vehicle(*args: str, **kw: Any) -> VehicleProcess:
    """The plugin's ``start_vehicle`` giving a ``VehicleProcess`` (``instance=`` pins N)."""
    v = process.start_vehicle(*args, cls=VehicleProcess, **kw)
    assert isinstance(v, VehicleProcess)
    return v


@pytest.fixture
def vehicles() -> Iterator[list[VehicleProcess]]:
    """Started vehicles are stopped after the test, whatever happened."""
    started: list[VehicleProcess] = []
    yield started
    for v in started:
        with contextlib.suppress(Exception):
            v.stop()


@pytest.fixture
def launch(vehicles: list[VehicleProcess]):
    """``launch(*args)``: start a vehicle (stopped at teardown)."""

    def _launch(*args: str, **kw: Any) -> VehicleProcess:
        v = start_vehicle(*args, **kw)
        vehicles.append(v)
        return v

    return _launch


@pytest.fixture
def lockstep(launch) -> VehicleProcess:
    """A default vehicle (air configuration, on the ground) running in lockstep."""
    return launch("--lockstep")


@pytest.fixture
def gcs(lockstep: VehicleProcess) -> Client:
    """A connected client of the ``lockstep`` vehicle."""
    return lockstep.client()
