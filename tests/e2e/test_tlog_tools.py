"""The telemetry log tells the whole exchange, and pymavlink's log tools read it by name through
``python -m hgar_fc.mavlink.mavutil_setup TOOL`` (issue 9 item 8): mavlogdump.py, mavmission.py
and MAVExplorer.py, run as subprocesses exactly as docs/connecting.md gives the command."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest
from pymavlink import mavutil

from ground_station.client import CommandError, mavlink, waypoint

pytestmark = pytest.mark.e2e

TOOL = [sys.executable, "-m", "hgar_fc.mavlink.mavutil_setup"]


@pytest.fixture(scope="module")
def flight_log(tmp_path_factory) -> tuple:
    """A lockstep run with a client that is answered and refused: (tlog path, vehicle sysid)."""
    from tests.e2e.conftest import start_vehicle

    path = tmp_path_factory.mktemp("tlog") / "flight.tlog"
    v = start_vehicle("--lockstep", "--duration", "12", "--tlog", str(path))
    try:
        c = v.client()
        c.upload_mission([waypoint(5.0, 0.0, 3.0), waypoint(5.0, 5.0, 3.0)])
        with pytest.raises(CommandError):
            c.set_param("MIS_TAKEOFF_ALT", 5000.0)  # out of range: refused
        assert c.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148).accepted
        c.close()
        assert v.wait(60.0) == 0
    finally:
        v.stop()
    return path, v.sysid


def _messages(path) -> list:
    log = mavutil.mavlink_connection(str(path), dialect="hgar")
    out = []
    while (m := log.recv_match()) is not None:
        out.append(m)
    log.close()
    return out


def test_tlog_records_replies_and_refusals_both_ways(flight_log) -> None:
    path, sysid = flight_log
    msgs = _messages(path)
    mine = [m for m in msgs if m.get_srcSystem() == sysid]
    theirs = [m for m in msgs if m.get_srcSystem() != sysid]
    kinds = {m.get_type() for m in mine}
    assert {"COMMAND_ACK", "MISSION_ACK", "MISSION_REQUEST_INT", "PARAM_VALUE"} <= kinds
    assert {"PARAM_ERROR", "AUTOPILOT_VERSION", "HGAR_STATUS", "ESC_STATUS"} <= kinds
    assert any("MIS_TAKEOFF_ALT" in m.text for m in mine if m.get_type() == "STATUSTEXT")
    sent = {m.get_type() for m in theirs}
    assert {"HEARTBEAT", "MISSION_COUNT", "MISSION_ITEM_INT", "PARAM_SET", "COMMAND_LONG"} <= sent
    stamps = [m._timestamp for m in mine]
    assert stamps == sorted(stamps)


def _tool(*args: str) -> str:
    run = subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_mavlogdump_names_the_dialect_messages(flight_log) -> None:
    path, _ = flight_log
    out = _tool("mavlogdump.py", "--types", "HGAR_STATUS,ESC_STATUS,CURRENT_MODE", str(path))
    for name in ("HGAR_STATUS", "ESC_STATUS", "CURRENT_MODE"):
        assert f"{name} {{" in out, name
    assert "UNKNOWN_" not in out


def test_mavmission_extracts_the_uploaded_plan(flight_log, tmp_path) -> None:
    path, _ = flight_log
    out_file = tmp_path / "mission.txt"
    _tool("mavmission", "--output", str(out_file), str(path))
    rows = [ln.split("\t") for ln in out_file.read_text().splitlines()[1:]]
    assert [int(r[3]) for r in rows] == [mavlink.MAV_CMD_NAV_WAYPOINT] * 2
    assert all(float(r[10]) == pytest.approx(3.0) for r in rows)


def test_mavexplorer_loads_the_log_by_name(flight_log) -> None:
    if importlib.util.find_spec("wx") is None:
        pytest.skip("MAVExplorer.py imports wxPython, which is not installed here")
    path, _ = flight_log
    run = subprocess.run(
        [*TOOL, "MAVExplorer.py", str(path)],
        input="graph HGAR_STATUS.payload\nexit\n",
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "HGAR_STATUS" in run.stdout + run.stderr
    assert "UNKNOWN_44700" not in run.stdout + run.stderr


def test_an_unknown_tool_is_a_clear_error() -> None:
    run = subprocess.run([*TOOL, "no_such_tool"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "no such pymavlink or MAVProxy tool" in run.stderr
