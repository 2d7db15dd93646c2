"""The inspection mission against a real hgar-fc (the ``hgar_vehicle`` fixture of the hgar-fc
pytest plugin): a vehicle per test, in lockstep, on free loopback ports."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import inspection
import pytest

SCRIPT = Path(inspection.__file__)


def test_mission_lands_at_the_point_and_drives_home(hgar_vehicle):
    c = hgar_vehicle.client
    steps = inspection.run(c, north_m=3.0, east_m=1.0, altitude_m=2.0)

    names = [s.name for s in steps]
    assert names == ["takeoff", "fly out", "land", "fold", "drive home", "unfold", "disarm"]
    at = {s.name: s.pos_ned_m for s in steps}
    assert math.dist(at["land"][:2], (3.0, 1.0)) < 0.3  # it landed at the inspection point
    assert abs(at["land"][2]) < 0.1  # on the ground, not hovering
    times = [s.vehicle_time_s for s in steps]
    assert times == sorted(times)
    # What the vehicle itself reports at the end: home, unfolded, disarmed. The unfold's state
    # came with its final ACK; the disarm shows in the next HEARTBEAT (1 Hz).
    c.wait_configuration("air", timeout_s=0.5)
    c.wait_disarmed(timeout_s=2.0)
    assert math.dist(c.position_ned_m[:2], (0.0, 0.0)) < 0.3


@pytest.mark.hgar_vehicle(configuration="ground")
def test_command_line_refuses_a_folded_vehicle(hgar_vehicle):
    result = subprocess.run(
        [sys.executable, str(SCRIPT), hgar_vehicle.gcs_url],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 1, result.stdout
    assert "vehicle is in ground configuration" in result.stderr
    assert not hgar_vehicle.client.armed  # the script refused before commanding anything
