"""The header pre-filter of the receive path (issue 10 item 8, docs/mavlink.md 2 "Load"):
frames the vehicle would decode only to ignore are counted from their bytes and never decoded;
frames for the vehicle are decoded and answered; a bad CRC frame is never accepted (so never
logged), whatever its header says."""

from __future__ import annotations

import struct

import pytest

from hgar_fc.firmware.types import GcsHeartbeat
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.prefilter import HeaderFilter, RxClass, field_offsets
from hgar_fc.mavlink.tlog import TlogWriter
from tests.unit.mavlink_helpers import Gcs, of_type, quiet_setup

C = hgar


@pytest.fixture
def decodes(monkeypatch):
    """Counts pymavlink decodes (the endpoint decodes through ``MAVLink.decode``)."""
    calls = []
    real = hgar.MAVLink.decode

    def counting(self, msgbuf):
        calls.append(bytes(msgbuf))
        return real(self, msgbuf)

    monkeypatch.setattr(hgar.MAVLink, "decode", counting)
    return calls


def _frame_v2(msg_id: int, payload: bytes, crc_extra: int, sysid=255, compid=190, seq=0) -> bytes:
    """A MAVLink 2 frame built byte by byte (not by pymavlink's packer)."""
    head = bytes((0xFD, len(payload), 0, 0, seq, sysid, compid)) + struct.pack("<I", msg_id)[:3]
    crc = hgar.x25crc(head[1:] + payload)
    crc.accumulate(bytes((crc_extra,)))
    return head + payload + struct.pack("<H", crc.crc)


def _command_long_payload(target_system: int, target_component: int, command: int) -> bytes:
    # Wire order of COMMAND_LONG (common.xml): param1..7 float, command uint16, target_system,
    # target_component, confirmation uint8; MAVLink 2 trims trailing zero bytes.
    body = struct.pack("<7fHBBB", *([0.0] * 7), command, target_system, target_component, 0)
    return body.rstrip(b"\x00") or b"\x00"


COMMAND_LONG_CRC_EXTRA = 152
"""CRC extra of COMMAND_LONG in common.xml."""


def test_target_offsets_match_the_wire_layout_of_the_spec():
    # COMMAND_LONG: 7 floats (28 bytes) and the uint16 command come first; PARAM_REQUEST_READ:
    # the int16 param_index; MANUAL_CONTROL: four int16 axes and the uint16 buttons.
    assert field_offsets(hgar.MAVLink_command_long_message)["target_system"] == 30
    assert field_offsets(hgar.MAVLink_param_request_read_message)["target_system"] == 2
    assert field_offsets(hgar.MAVLink_manual_control_message)["target"] == 10
    assert field_offsets(hgar.MAVLink_heartbeat_message)["type"] == 4


def test_a_command_for_another_system_is_dropped_without_decode(decodes):
    ep, fw, gcs = quiet_setup()
    frame = _frame_v2(
        C.MAVLINK_MSG_ID_COMMAND_LONG,
        _command_long_payload(2, 1, C.MAV_CMD_COMPONENT_ARM_DISARM),
        COMMAND_LONG_CRC_EXTRA,
    )
    decodes.clear()
    accepted = ep.receive(frame, 1000, "other")
    assert accepted == [frame]  # CRC-valid: a log may hold it
    assert decodes == []
    assert ep.stats.not_decoded[RxClass.OTHER_SYSTEM] == 1
    replies = gcs.decode(ep.pump(1000, "other"))
    assert fw.commands == [] and of_type(replies, "COMMAND_ACK") == []
    assert not ep.is_gcs_link("other")  # a command for someone else is no GCS traffic of ours


@pytest.mark.parametrize("target", [1, 0])
def test_a_command_for_us_or_broadcast_is_decoded_and_answered(decodes, target):
    ep, _fw, gcs = quiet_setup()
    frame = _frame_v2(
        C.MAVLINK_MSG_ID_COMMAND_LONG,
        _command_long_payload(target, 0, C.MAV_CMD_REQUEST_MESSAGE),
        COMMAND_LONG_CRC_EXTRA,
    )
    decodes.clear()
    assert ep.receive(frame, 1000) == [frame]
    assert decodes == [frame]
    acks = of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")
    assert [a.command for a in acks] == [C.MAV_CMD_REQUEST_MESSAGE]
    assert sum(ep.stats.not_decoded.values()) == 0


def test_a_trimmed_payload_reads_a_missing_target_as_broadcast(decodes):
    ep, _fw, gcs = quiet_setup()
    payload = _command_long_payload(0, 0, C.MAV_CMD_REQUEST_MESSAGE)
    assert len(payload) <= 30  # the target bytes were trimmed away
    frame = _frame_v2(C.MAVLINK_MSG_ID_COMMAND_LONG, payload, COMMAND_LONG_CRC_EXTRA)
    decodes.clear()
    ep.receive(frame, 1000)
    assert decodes == [frame]
    assert of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")


def test_heartbeats_of_other_vehicles_are_counted_and_a_gcs_heartbeat_is_handled(decodes):
    ep, fw, gcs = quiet_setup()
    other = Gcs(sysid=42, compid=191).heartbeat(C.MAV_TYPE_ONBOARD_CONTROLLER)
    decodes.clear()
    ep.receive(other, 1000)
    assert decodes == [] and fw.of_type(GcsHeartbeat) == []
    assert ep.stats.not_decoded[RxClass.NOT_GCS_HEARTBEAT] == 1
    ours = gcs.heartbeat()
    ep.receive(ours, 2000)
    assert decodes == [ours] and len(fw.of_type(GcsHeartbeat)) == 1


def test_a_message_without_handler_is_counted_not_decoded(decodes):
    ep, _fw, gcs = quiet_setup()
    frame = gcs.pack(C.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0))
    decodes.clear()
    assert ep.receive(frame, 1000) == [frame]
    assert decodes == [] and ep.stats.not_decoded[RxClass.NO_HANDLER] == 1


def test_mavlink1_frames_are_classified_from_their_own_header():
    mav = hgar.MAVLink(None, 255, 190)
    mav.WIRE_PROTOCOL_VERSION = "1.0"
    flt = HeaderFilter(1, {C.MAVLINK_MSG_ID_PARAM_REQUEST_READ})
    other = hgar.MAVLink_param_request_read_message(2, 1, b"X", -1).pack(mav, force_mavlink1=True)
    ours = hgar.MAVLink_param_request_read_message(1, 1, b"X", -1).pack(mav, force_mavlink1=True)
    assert other[0] == 0xFE
    assert flt.classify(other) is RxClass.OTHER_SYSTEM
    assert flt.classify(ours) is RxClass.HANDLE


def test_a_bad_crc_frame_never_reaches_the_log_whatever_its_header_says(tmp_path):
    ep, _fw, gcs = quiet_setup()
    good = _frame_v2(
        C.MAVLINK_MSG_ID_COMMAND_LONG,
        _command_long_payload(2, 1, C.MAV_CMD_COMPONENT_ARM_DISARM),
        COMMAND_LONG_CRC_EXTRA,
    )
    bad = good[:-1] + bytes(((good[-1] + 1) & 0xFF,))  # for another system, and a bad CRC
    attitude = gcs.pack(C.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0))
    accepted = ep.receive_datagrams([("a", bad), ("a", attitude), ("b", bad + good)], 1000)
    assert sorted(accepted) == sorted([attitude, good])
    assert ep.stats.not_decoded[RxClass.OTHER_SYSTEM] == 1  # the good one only
    with TlogWriter(tmp_path / "x.tlog") as log:
        log.write_frames(accepted, 1)
    data = (tmp_path / "x.tlog").read_bytes()
    assert bad not in data and good in data
