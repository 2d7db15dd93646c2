"""``hgar-fc --count 3`` end to end (issue 16, item 4): three vehicles in one process, vehicle k on
the ports and sysid of ``--instance N+k``, each commanded on its own link without disturbing the
others (docs/connecting.md#several-vehicles)."""

from __future__ import annotations

import pytest

from ground_station.client import connect, mavlink
from hgar_fc.mavlink.transport import API_LOCAL_PORT_BASE, GCS_LOCAL_PORT_BASE

pytestmark = pytest.mark.e2e

COUNT = 3
TAKEOFF_M = 2.5
ALT_TOL_M = 0.15


def test_three_vehicles_one_process_each_commanded_separately(launch) -> None:
    swarm = launch("--lockstep", "--count", str(COUNT))
    n = swarm.instance
    identities = [line for line in swarm.banner if line.startswith("hgar-fc: sysid ")]
    assert [line.split()[2] for line in identities] == [str(n + 1 + k) for k in range(COUNT)]
    gcs_lines = [line for line in swarm.banner if line.startswith("gcs: udp ")]
    api_lines = [line for line in swarm.banner if line.startswith("api: udp ")]
    assert [line.split()[2] for line in gcs_lines] == [
        f"127.0.0.1:{GCS_LOCAL_PORT_BASE + n + k}," for k in range(COUNT)
    ]
    assert [line.split()[2] for line in api_lines] == [
        f"127.0.0.1:{API_LOCAL_PORT_BASE + n + k}," for k in range(COUNT)
    ]
    clients = [connect(f"udpout:127.0.0.1:{GCS_LOCAL_PORT_BASE + n + k}") for k in range(COUNT)]
    swarm.clients.extend(clients)
    assert [c.target_system for c in clients] == [n + 1 + k for k in range(COUNT)]
    flyer, others = clients[1], (clients[0], clients[2])
    for c in clients:
        c.wait_armable()
    start = [c.wait_message("LOCAL_POSITION_NED") for c in others]

    assert flyer.arm().accepted
    assert flyer.takeoff(TAKEOFF_M).accepted
    flyer.wait_altitude(TAKEOFF_M, ALT_TOL_M, timeout_s=20.0)
    flyer.wait_for(lambda c: c.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR, 2.0, "in air")
    flyer.sleep(1.0)

    assert flyer.armed and flyer.altitude_m == pytest.approx(TAKEOFF_M, abs=ALT_TOL_M)
    for c, before in zip(others, start, strict=True):
        assert c.vehicle_time_s >= flyer.vehicle_time_s - 1.0  # same clock, still streaming
        assert not c.armed and c.landed
        now = c.wait_message("LOCAL_POSITION_NED")
        assert abs(now.z) < 0.01 and abs(now.z - before.z) < 0.01
        assert c.latest("HEARTBEAT").get_srcSystem() == c.target_system

    # the second vehicle answers its own link only, and an arm on it leaves the flyer alone
    assert others[1].arm().accepted
    others[1].wait_for(lambda c: c.armed, 2.0, "third vehicle armed")
    assert not others[0].armed
    assert flyer.altitude_m == pytest.approx(TAKEOFF_M, abs=ALT_TOL_M)
    assert others[1].disarm().accepted
    others[1].wait_disarmed(timeout_s=5.0)
    assert flyer.armed
