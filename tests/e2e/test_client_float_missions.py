"""Client matrix, the float mission protocol as dronekit 2.9.2 speaks it, through pymavlink's
``mavutil`` (dronekit itself does not import on Python 3.10+, it uses
``collections.MutableMapping``):
download with MISSION_REQUEST_LIST / MISSION_REQUEST -> MISSION_ITEM (float degrees), then
upload with MISSION_COUNT answered only on MISSION_REQUEST with MISSION_ITEM -- before and after
any download, since dronekit's ``commands.upload()`` may come first."""

from __future__ import annotations

import struct

import pytest

from hgar_fc.mavlink.mavutil_setup import use_hgar_dialect

pytestmark = pytest.mark.e2e

HOME = (47.397742, 8.545594)


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _conn(v):
    mavutil = use_hgar_dialect()
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.gcs_port}", source_system=250)
    m.mav.heartbeat_send(6, 8, 0, 0, 0)
    assert m.wait_heartbeat(timeout=30) is not None
    return m


def _items(m):
    lat, lon = HOME
    mk = m.mav.mission_item_encode
    return [
        mk(m.target_system, 1, 0, 3, 22, 0, 1, 0, 0, 0, 0, lat, lon, 2.5),
        mk(m.target_system, 1, 1, 3, 16, 0, 1, 0, 0, 0, 0, lat + 4e-5, lon, 2.5),
        mk(m.target_system, 1, 2, 3, 21, 0, 1, 0, 0, 0, 0, lat + 4e-5, lon, 0.0),
    ]


def _upload(m, items) -> int:
    m.mav.mission_count_send(m.target_system, 1, len(items))
    while True:
        msg = m.recv_match(type=["MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=20)
        assert msg is not None, "no MISSION_REQUEST / MISSION_ACK"
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        m.mav.send(items[msg.seq])


def _download(m) -> list:
    m.mav.mission_request_list_send(m.target_system, 1)
    count = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=10)
    got = []
    for seq in range(count.count):
        m.mav.mission_request_send(m.target_system, 1, seq)
        got.append(m.recv_match(type="MISSION_ITEM", blocking=True, timeout=10))
    m.mav.mission_ack_send(m.target_system, 1, 0)
    return got


def test_dronekit_style_upload_first_then_download(launch) -> None:
    v = launch("--lockstep")
    m = _conn(v)
    try:
        items = _items(m)
        assert _upload(m, items) == 0  # MAV_MISSION_ACCEPTED, after one unanswered _INT request
        got = _download(m)
        assert [g.command for g in got] == [22, 16, 21]
        for g, sent in zip(got, items, strict=True):
            # what the float protocol carries: float32 degrees, through degE7 and back
            assert (g.x, g.y, g.z) == (_f32(sent.x), _f32(sent.y), _f32(sent.z))
        assert _upload(m, items[:2]) == 0  # now known as a float client: asked at once
        assert [g.command for g in _download(m)] == [22, 16]
    finally:
        m.close()
