"""MAVLink FTP and the log protocol over UDP with clients nobody on the project wrote
(docs/mavlink.md 3.9-3.11): pymavlink's own FTP client (``pymavlink.mavftp``), a log download
through pymavlink messages, and MAVProxy's ``log list`` / ``log download``. The parameter file is
decoded by pymavlink's decoder and checked against the vehicle's table. These clients keep
wall-clock timers, so the vehicle runs paced; every wait is bounded and nothing asserts on speed.
MAVSDK's ftp / log_files / component_metadata plugins are in test_client_mavsdk.py; MAVProxy's
parameter download through FTP in test_client_mavproxy.py."""

from __future__ import annotations

import importlib.util
import os
import time
from pathlib import Path

import pytest
from pymavlink import mavftp

from hgar_fc.dialect import use_hgar_dialect
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import build_registry
from tests.e2e.test_clients import _Console

pytestmark = pytest.mark.e2e

WALL_TIMEOUT_S = 60.0
EARLIER_LOG = bytes((i * 31) & 0xFF for i in range(4500)) + b"end"
"""An older tlog of the log directory: 4503 bytes, 50 LOG_DATA of 90 and one of 3."""


@pytest.fixture
def vehicle(launch, tmp_path: Path):
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "earlier.tlog").write_bytes(EARLIER_LOG)
    os.utime(logs / "earlier.tlog", (1_700_000_000, 1_700_000_000))
    return launch("--speedup", "2", "--tlog", str(logs / "run.tlog")), logs


def _conn(v):
    mavutil = use_hgar_dialect()
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.gcs_port}", dialect="hgar")
    m.mav.heartbeat_send(
        mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
    )
    assert m.wait_heartbeat(timeout=30) is not None
    return m


def test_pymavlink_mavftp_lists_and_reads_the_vehicle_files(vehicle, tmp_path: Path) -> None:
    v, _ = vehicle
    m = _conn(v)
    ftp = mavftp.MAVFTP(m, v.sysid, 1)
    ret = ftp.cmd_list(["/"])  # waits for the replies itself
    assert ret.error_code == mavftp.FtpError.Success
    assert sorted(e.name for e in ret.directory_listing) == ["@PARAM", "log", "metadata"]
    assert all(e.is_dir for e in ret.directory_listing)
    local = tmp_path / "param.pck"
    ftp.cmd_get(["@PARAM/param.pck?withdefaults=1", str(local)])
    ret = ftp.process_ftp_reply("OpenFileRO", timeout=WALL_TIMEOUT_S)
    assert ret.error_code == mavftp.FtpError.Success
    pdata = mavftp.MAVFTP.ftp_param_decode(local.read_bytes())
    registry = build_registry(LINK_PARAMS)
    assert [n.decode() for n, _, _ in pdata.params] == [d.name for d in registry]
    defaults = {d.name: d.coerce(d.default) for d in registry}  # REAL32: float32 on the wire
    assert {n.decode(): x for n, x, _ in pdata.defaults} == defaults
    m.mav.param_request_read_send(v.sysid, 1, b"EKF_EN", -1)
    echo = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)
    assert echo is not None
    held = {n.decode(): x for n, x, _ in pdata.params}
    assert held["EKF_EN"] == 0  # the suite's --sensors ideal profile, as PARAM_VALUE says
    got = tmp_path / "earlier.tlog"
    ftp.cmd_get(["log/earlier.tlog", str(got)])
    assert ftp.process_ftp_reply("OpenFileRO", timeout=WALL_TIMEOUT_S).error_code == 0
    assert got.read_bytes() == EARLIER_LOG


def _log_data(m, sysid: int, log_id: int, ofs: int, count: int) -> bytes:
    """LOG_REQUEST_DATA and the LOG_DATA answers, reassembled by their offsets."""
    m.mav.log_request_data_send(sysid, 1, log_id, ofs, count)
    chunks: dict[int, bytes] = {}
    end = time.monotonic() + WALL_TIMEOUT_S
    while time.monotonic() < end:
        msg = m.recv_match(type="LOG_DATA", blocking=True, timeout=1.0)
        if msg is None or msg.id != log_id:
            continue
        chunks[msg.ofs] = bytes(msg.data[: msg.count])
        if msg.count < 90 or (count != 0xFFFFFFFF and msg.ofs + msg.count >= ofs + count):
            break
    else:
        raise AssertionError("LOG_DATA never ended")
    out = b"".join(chunks[k] for k in sorted(chunks))
    assert sorted(chunks) == list(range(ofs, ofs + len(out), 90))[: len(chunks)]
    return out


def test_pymavlink_log_list_and_download(vehicle) -> None:
    v, logs = vehicle
    m = _conn(v)
    m.mav.log_request_list_send(v.sysid, 1, 0, 0xFFFF)
    entries = {}
    end = time.monotonic() + WALL_TIMEOUT_S
    while time.monotonic() < end and len(entries) < 2:
        e = m.recv_match(type="LOG_ENTRY", blocking=True, timeout=1.0)
        if e is not None:
            entries[e.id] = e
    assert sorted(entries) == [1, 2] and entries[1].num_logs == 2 == entries[2].last_log_num
    assert (entries[1].size, entries[1].time_utc) == (len(EARLIER_LOG), 1_700_000_000)
    assert _log_data(m, v.sysid, 1, 0, 0xFFFFFFFF) == EARLIER_LOG
    head = _log_data(m, v.sysid, 2, 0, 900)  # the log being written: its first 900 bytes
    assert len(head) == 900
    assert head == (logs / "run.tlog").read_bytes()[:900]
    assert head[8] == 0xFD  # a tlog: 8-byte timestamp, then a MAVLink 2 frame


def test_mavproxy_log_list_and_download(vehicle, tmp_path: Path) -> None:
    if importlib.util.find_spec("MAVProxy") is None:
        pytest.skip("MAVProxy is not installed in this environment")
    v, _ = vehicle
    console = _Console(f"--master=udpout:127.0.0.1:{v.gcs_port}", str(tmp_path))
    try:
        console.expect(rf"Detected vehicle {v.sysid}:1")
        console.send("log list")
        console.expect(rf"Log 1  numLogs 2 lastLog 2 size {len(EARLIER_LOG)}")
        out = tmp_path / "from_mavproxy.tlog"
        console.send(f"log download 1 {out}")
        console.expect(r"Finished downloading .*from_mavproxy.tlog", timeout_s=WALL_TIMEOUT_S)
        assert out.read_bytes() == EARLIER_LOG
    finally:
        console.close()
