"""Client matrix, MAVProxy 1.8.75 (driven through its console, with the dialect registered by
``hgar_fc.mavlink.mavutil_setup``): no spurious fence breach at connect, the parameter download
(through MAVLink FTP), arm, a mode by DO_SET_MODE (PX4 main mode; see docs/connecting.md for its
"mode" quirk), a waypoint upload and download (``wp load`` / ``wp list``), and ``land``
(MAV_CMD_DO_LAND_START). The vehicle runs paced (MAVProxy's timeouts and heartbeats are
wall-clock); waits are bounded, nothing asserts on speed; the parameter-download time is printed
for the record only."""

from __future__ import annotations

import importlib.util
import time

import pytest

from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import build_registry
from tests.e2e.test_clients import _Console

pytestmark = pytest.mark.e2e

# Item 0 is a waypoint at home in the relative frame: a PX4 vehicle flies seq 0 as a plan item, not
# as ArduPilot's home slot, so an item at 0 m AMSL would be refused as 488 m below home.
WPL = """QGC WPL 110
0\t1\t3\t16\t0\t0\t0\t0\t47.397742\t8.545594\t0.0\t1
1\t0\t3\t22\t0\t0\t0\t0\t47.397742\t8.545594\t2.5\t1
2\t0\t3\t16\t0\t0\t0\t0\t47.397778\t8.545594\t2.5\t1
3\t0\t3\t21\t0\t0\t0\t0\t47.397778\t8.545594\t0.0\t1
"""


def test_mavproxy_params_arm_mode_waypoints_and_land(launch, tmp_path) -> None:
    if importlib.util.find_spec("MAVProxy") is None:
        pytest.skip("MAVProxy is not installed in this environment")
    v = launch("--speedup", "1")
    observer = v.client()
    count = len(build_registry(LINK_PARAMS))
    console = _Console(f"--master=udpout:127.0.0.1:{v.gcs_port}", str(tmp_path))
    try:
        console.expect(rf"Detected vehicle {v.sysid}:1")
        t0 = time.monotonic()
        # "(ftp)": the download took the FTP path (@PARAM/param.pck, docs/mavlink.md 3.9), not
        # the PARAM_REQUEST_LIST fallback after MAVProxy's FTP timeout
        received = console.expect(r"Received (\d+) parameters \(ftp\)", timeout_s=90.0)
        print(f"MAVProxy parameter download: {time.monotonic() - t0:.1f} s wall")
        assert int(received.group(1)) == count
        assert not any("fence breach" in line for line in console.seen), console.seen
        console.send("arm throttle")
        console.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED")
        console.send("long DO_SET_MODE 1 3 0")
        console.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED")
        observer.wait_mode("Position", timeout_s=10.0)
        console.send("disarm")
        observer.wait_disarmed(timeout_s=10.0)
        plan = tmp_path / "plan.txt"
        plan.write_text(WPL)
        console.send(f"wp load {plan}")
        console.expect(r"Loaded 4 waypoints from")
        console.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", timeout_s=30.0)
        console.send("wp list")
        console.expect(r"Loaded 4 waypoints in", timeout_s=30.0)
        console.send("arm throttle")
        console.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED")
        console.send("land")
        console.expect(r"COMMAND_ACK: DO_LAND_START: ACCEPTED")
        # the mission continues from its LAND item (seq 3); on the ground it is done at once
        observer.wait_for(lambda c: "Mission complete" in c.texts(), 10.0, "landing item run")
    finally:
        console.close()
