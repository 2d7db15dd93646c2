"""The example scripts and the ``hgar-gcs`` command against a running vehicle (CI runs them):
each is a subprocess, as a user would start it, and must exit 0 having reached every step."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ground_station.client import mavlink
from tests.e2e.conftest import ROOT

pytestmark = pytest.mark.e2e

SCRIPTS = ROOT / "ground_station" / "scripts"


def _gcs_command() -> list[str]:
    script = Path(sys.executable).parent / "hgar-gcs"
    return [str(script)] if script.exists() else [sys.executable, "-m", "ground_station.cli"]


def _run(cmd: list[str], timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s, check=False
    )


@pytest.mark.parametrize("script", ["fly_and_land.py", "fold_and_drive.py"])
def test_example_script_runs_to_the_end(lockstep, script) -> None:
    result = _run([sys.executable, str(SCRIPTS / script), "--instance", str(lockstep.instance)])
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1].endswith("landed and disarmed")


def test_hgar_gcs_verbs(lockstep) -> None:
    def gcs(*args: str) -> subprocess.CompletedProcess[str]:
        return _run([*_gcs_command(), "--instance", str(lockstep.instance), *args], 60.0)

    status = gcs("status")
    assert status.returncode == 0, status.stderr
    assert status.stdout.startswith(f"sysid {lockstep.sysid}: disarmed, mode Hold")
    assert gcs("param", "set", "MIS_TAKEOFF_ALT", "2.75").stdout.strip() == "MIS_TAKEOFF_ALT 2.75"
    assert gcs("param", "get", "MIS_TAKEOFF_ALT").stdout.strip() == "MIS_TAKEOFF_ALT 2.75"
    listing = gcs("param", "list").stdout.splitlines()
    assert any(line.split() == ["MIS_TAKEOFF_ALT", "2.75"] for line in listing)
    refused = gcs("takeoff", "2")
    assert refused.returncode == 1 and "not armed" in refused.stderr
    assert gcs("arm").returncode == 0
    flying = gcs("takeoff", "--wait")
    assert flying.returncode == 0 and flying.stdout.startswith("at 2.")
    denied = gcs("transform", "ground")
    assert denied.returncode == 1 and "land first" in denied.stderr
    assert gcs("land", "--wait").stdout.strip() == "landed and disarmed"
    assert gcs("payload", "0.1").returncode == 0
    assert gcs("payload", "0.3").returncode == 1
    assert "mode Hold" in gcs("status").stdout  # auto-disarm left Land, which forbids arming
    assert gcs("arm").returncode == 0
    folded = gcs("transform", "ground")
    assert folded.returncode == 0 and "-> ACCEPTED" in folded.stdout
    assert gcs("status").stdout.split("configuration ")[1].startswith("ground")
    assert gcs("param", "set").returncode == 2


def _plan_item(command: int, frame: int, params: list[float | None]) -> dict:
    return {
        "type": "SimpleItem",
        "command": command,
        "frame": frame,
        "params": params,
        "autoContinue": True,
    }


def test_hgar_gcs_uploads_and_starts_qgc_plan_and_wpl_files(lockstep, tmp_path) -> None:
    client = lockstep.client()
    origin = client.origin()
    north_deg = 5.0 / 6_378_137.0 * 180.0 / 3.141592653589793
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    plan = {
        "fileType": "Plan",
        "mission": {
            "items": [
                _plan_item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, [0, 0, 0, None, 0, 0, 2.0]),
                _plan_item(
                    mavlink.MAV_CMD_NAV_WAYPOINT,
                    rel,
                    [0, 0, 0, None, origin.lat_deg + north_deg, origin.lon_deg, 2.0],
                ),
                _plan_item(mavlink.MAV_CMD_NAV_LAND, rel, [0, 0, 0, None, 0, 0, 0]),
            ]
        },
    }
    path = tmp_path / "hop.plan"
    path.write_text(json.dumps(plan))
    gcs = [*_gcs_command(), "--instance", str(lockstep.instance)]
    assert _run([*gcs, "arm"]).returncode == 0
    uploaded = _run([*gcs, "mission", "upload", str(path), "--start"])
    assert uploaded.stdout.strip() == "3 items uploaded, mission started", uploaded.stderr
    client.wait_for(lambda c: "Mission complete" in c.texts(), 60.0, "mission complete")
    assert client.items_reached == [0, 1, 2]
    assert client.position_ned_m[0] == pytest.approx(5.0, abs=0.2)

    wpl = tmp_path / "bad.waypoints"
    wpl.write_text("QGC WPL 110\n0\t0\t3\t16\t0\t0\t0\t0\t47.0\t8.0\t5\t1\n0\t0\t3\t9999\n")
    broken = _run([*gcs, "mission", "upload", str(wpl)])
    assert broken.returncode == 1 and "line 3" in broken.stderr
    wpl.write_text("QGC WPL 110\n0\t0\t3\t99\t0\t0\t0\t0\t47.0\t8.0\t5\t1\n")
    refused = _run([*gcs, "mission", "upload", str(wpl)])
    assert refused.returncode == 1 and "MAV_MISSION_RESULT" in refused.stderr
