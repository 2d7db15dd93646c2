"""Links, instances and time end to end (docs/mavlink.md 2 and 3 "Time"): two vehicles side by side,
every peer a link with its own streams, --out, --speedup 10 vehicle time, the telemetry log."""

from __future__ import annotations

import itertools
import re
import socket

import pytest

from ground_station.client import Client, connect, mavlink
from hgar_fc.dialect import use_hgar_dialect

mavutil = use_hgar_dialect()

pytestmark = pytest.mark.e2e


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_instances_side_by_side(launch) -> None:
    a = launch("--speedup", "4")
    b = launch("--speedup", "4")
    assert a.instance != b.instance
    ca, cb = a.client(), b.client()
    assert (ca.target_system, cb.target_system) == (a.sysid, b.sysid)
    hb = ca.wait_message("HEARTBEAT")
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR and hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
    ca.arm()
    ca.wait_for(lambda c: c.armed, 2.0, "A armed")
    cb.sleep(1.5)
    assert not cb.armed
    assert ca.armed


def test_every_peer_is_a_link_with_its_own_streams(lockstep) -> None:
    first = lockstep.client()
    second = connect(f"udpout:127.0.0.1:{lockstep.api_port}")
    lockstep.clients.append(second)
    n_first, n_second = first.count("ATTITUDE"), second.count("ATTITUDE")
    second.sleep(1.0)
    assert first.count("ATTITUDE") - n_first >= 15  # 20 Hz each, one stream per link
    assert second.count("ATTITUDE") - n_second >= 15
    acks_second = second.count("COMMAND_ACK")
    assert first.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148).accepted
    first.sleep(0.5)
    assert second.count("COMMAND_ACK") == acks_second  # the answer goes to the sender only
    assert first.latest("AUTOPILOT_VERSION") is not None
    assert second.latest("AUTOPILOT_VERSION") is None


def test_out_target_receives_telemetry_before_it_sends_anything(launch) -> None:
    port = _free_udp_port()
    v = launch("--lockstep", "--out", f"127.0.0.1:{port}")
    assert any(f"127.0.0.1:{port}" in line for line in v.banner)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="hgar")
    try:
        msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=10.0)
        assert msg is not None and msg.get_srcSystem() == v.sysid
    finally:
        conn.close()


def test_speedup_10_paces_vehicle_time_and_never_runs_ahead(launch) -> None:
    """How close to x10 a loaded machine gets is a benchmark's figure (tools/bench.py); what holds
    under any load: vehicle time only grows, the run ends after --duration of vehicle time, and a
    paced runner never runs faster than asked."""
    v = launch("--speedup", "10", "--duration", "4")
    c: Client = v.client()
    c.sleep(1.0)
    samples = []
    while c.vehicle_time_s < 3.5:  # the run ends at 4 s of vehicle time
        samples.append(c.vehicle_time_s)
        c.sleep(0.05)
    assert all(b >= a for a, b in itertools.pairwise(samples))
    assert c.time_regressions == 0
    assert v.wait() == 0
    assert "after --duration" in v.summary and "sim 4.000 s" in v.summary, v.summary
    reported = re.search(r"\(x([0-9.]+),", v.summary)
    assert reported is not None and float(reported.group(1)) <= 10.05, v.summary


def test_tlog_is_written_and_readable_by_pymavlink(launch, tmp_path) -> None:
    path = tmp_path / "flight.tlog"
    v = launch("--lockstep", "--duration", "20", "--tlog", str(path))
    c = v.client(ready_timeout_s=None)
    c.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148, timeout_s=1.0)
    assert v.wait() == 0
    assert "after --duration" in v.summary and "sim 20.000 s" in v.summary
    log = mavutil.mavlink_connection(str(path), dialect="hgar")
    counts: dict[str, int] = {}
    stamps = []
    from_gcs = 0
    while (msg := log.recv_match()) is not None:
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
        if msg.get_srcSystem() == v.sysid:
            stamps.append(msg._timestamp)
        else:
            from_gcs += 1
    log.close()
    assert counts["HEARTBEAT"] >= 20 and counts["ATTITUDE"] == pytest.approx(400, abs=2)
    assert counts["HGAR_STATUS"] == pytest.approx(200, abs=2)
    assert stamps == sorted(stamps)
    assert stamps[-1] - stamps[0] == pytest.approx(20.0, abs=0.1)  # vehicle time, not wall
    assert from_gcs >= 1
