"""The telemetry log's recording rule (``TrafficRecorder``): one telemetry copy, every reply."""

from __future__ import annotations

from hgar_fc.mavlink import streams
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.tlog import TlogWriter
from hgar_fc.mavlink.traffic_log import TrafficRecorder


def _frames(mav, *msgs) -> list[bytes]:
    return [bytes(m.pack(mav)) for m in msgs]


def _logged(path) -> list[str]:
    data = path.read_bytes()
    mav = hgar.MAVLink(None)
    out, i = [], 0
    while i < len(data):
        i += 8
        size = 12 + data[i + 1]
        out.append(mav.decode(bytearray(data[i : i + size])).get_type())
        i += size
    return out


def test_replies_are_logged_once_and_client_telemetry_not_at_all(tmp_path) -> None:
    path = tmp_path / "t.tlog"
    writer = TlogWriter(path)
    rec = TrafficRecorder(writer, streams.STREAMED_IDS)
    log_mav, a, b = (hgar.MAVLink(None, 1, 1) for _ in range(3))  # one sequence per link
    att = hgar.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    event = hgar.MAVLink_statustext_message(6, b"Mission complete", 0, 0)
    ack = hgar.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190)
    refusal = hgar.MAVLink_statustext_message(4, b"Arming denied", 0, 0)
    rec.begin_tick()
    rec.received(
        _frames(hgar.MAVLink(None, 255, 190), hgar.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)),
        1,
    )
    rec.sent(_frames(log_mav, att, event), True, 1)
    rec.sent(_frames(a, att, event, ack, refusal), False, 1)  # att streamed, event fanned out
    rec.sent(_frames(b, att, event), False, 1)
    rec.begin_tick()
    rec.sent(_frames(a, event), False, 2)  # a new tick: the same text again is a new event
    writer.close()
    assert _logged(path) == [
        "HEARTBEAT", "ATTITUDE", "STATUSTEXT", "COMMAND_ACK", "STATUSTEXT", "STATUSTEXT",
    ]  # fmt: skip
