"""Testing against hgar-fc: a pytest plugin and the subprocess vehicle it starts.

``pip install hgar-fc`` registers this module as a pytest plugin (entry point ``pytest11``
``hgar_fc``); a project's tests then ask for the ``hgar_vehicle`` (an ``hgar-fc`` subprocess on
free loopback ports with a connected ``ground_station.client.Client``) or ``hgar_sim`` (an
in-process ``hgar_fc.Simulation``) fixture. docs/testing.md is the guide; the plugin's hooks and
fixtures are in ``hgar_fc.testing.plugin``, the process in ``hgar_fc.testing.process``.
"""

from __future__ import annotations

from hgar_fc.testing.plugin import (
    VehiclePool,
    VehicleRequest,
    hgar_sim,
    hgar_vehicle,
    hgar_vehicle_pool,
    pytest_addoption,
    pytest_configure,
    pytest_runtest_makereport,
)
from hgar_fc.testing.process import (
    HgarProcess,
    HgarVehicle,
    VehicleStartError,
    hgar_fc_command,
    start_vehicle,
)

__all__ = [
    "HgarProcess",
    "HgarVehicle",
    "VehiclePool",
    "VehicleRequest",
    "VehicleStartError",
    "hgar_fc_command",
    "hgar_sim",
    "hgar_vehicle",
    "hgar_vehicle_pool",
    "pytest_addoption",
    "pytest_configure",
    "pytest_runtest_makereport",
    "start_vehicle",
]
