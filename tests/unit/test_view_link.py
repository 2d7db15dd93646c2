"""The live link decodes only the frames the viewer uses: datagrams packed as a vehicle sends
them (MAVLink 2, signed, MAVLink 1, garbage), cut by their headers (hgar_view.wire)."""

from __future__ import annotations

import threading

from hgar_view.dialect import hgar
from hgar_view.link import LiveSource
from hgar_view.telemetry import Fleet
from hgar_view.wire import frame_ids, frame_size

HEARTBEAT_PAYLOAD = 9
"""Bytes of HEARTBEAT's payload (common.xml): MAVLink 1 sends it whole."""


def _v1(msg, sysid: int) -> bytes:
    """A MAVLink 1 HEARTBEAT frame (magic 0xFE, 6-byte header, X.25 CRC with the CRC extra)."""
    v2 = msg.pack(hgar.MAVLink(None, sysid, 1))
    payload = v2[10 : 10 + v2[1]].ljust(HEARTBEAT_PAYLOAD, b"\0")
    header = bytes([0xFE, len(payload), 0, sysid, 1, msg.get_msgId()])
    crc = hgar.x25crc(header[1:] + payload)
    crc.accumulate([msg.crc_extra])
    return header + payload + crc.crc.to_bytes(2, "little")


def _pack(*msgs, sysid: int = 1, v1: bool = False, key: bytes | None = None) -> bytes:
    if v1:
        return b"".join(_v1(m, sysid) for m in msgs)
    mav = hgar.MAVLink(None, sysid, 1)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
    return b"".join(m.pack(mav) for m in msgs)


HB = hgar.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)
GPS = hgar.MAVLink_gps_raw_int_message(0, 3, 1, 2, 3, 4, 5, 6, 7, 8)
ATT = hgar.MAVLink_attitude_message(100, 0.1, 0.2, 0.3, 0, 0, 0)
QUAT = hgar.MAVLink_attitude_quaternion_message(100, 1, 0, 0, 0, 0, 0, 0, (0, 0, 0, 0))
LPN = hgar.MAVLink_local_position_ned_message(100, 1.0, 2.0, -3.0, 0, 0, 0)


def _decoded(source: LiveSource, data: bytes) -> list[str]:
    return [m.get_type() for m in source._decode(hgar.MAVLink(None), data)]


def test_headers_give_size_id_and_sender() -> None:
    v2 = _pack(LPN, sysid=7)
    signed = _pack(LPN, sysid=7, key=b"k" * 32)
    v1 = _pack(HB, sysid=9, v1=True)
    # MAVLink 2 cuts trailing zero bytes off the payload: its length is the header's
    assert frame_size(v2, 0) == len(v2) == 12 + v2[1]
    assert frame_size(signed, 0) == len(signed) == 12 + signed[1] + 13
    assert frame_size(v1, 0) == len(v1) == 8 + 9
    assert frame_ids(v2, 0) == (32, 7) and frame_ids(v1, 0) == (0, 9)
    assert frame_size(b"\x00\xfd", 0) == 0 and frame_size(b"\xfd", 0) == 0


def test_only_wanted_frames_are_decoded() -> None:
    source = LiveSource([], Fleet(), threading.Lock())
    try:
        data = _pack(HB, GPS, ATT, LPN)
        assert _decoded(source, data) == ["HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED"]
        assert source.frames_skipped == 1  # GPS_RAW_INT: the viewer reads nothing of it
        # once the vehicle's quaternion is known, ATTITUDE is not decoded any more
        for m in hgar.MAVLink(None).parse_buffer(_pack(HB, QUAT)) or ():
            source.fleet.feed(m, 0.0)
        assert _decoded(source, data) == ["HEARTBEAT", "LOCAL_POSITION_NED"]
        # signed and MAVLink 1 frames are cut by their own lengths; garbage is stepped over
        mixed = _pack(GPS, key=b"k" * 32) + _pack(HB, v1=True) + b"\x01\x02junk" + _pack(LPN)
        assert _decoded(source, mixed) == ["HEARTBEAT", "LOCAL_POSITION_NED"]
        assert source.frames_bad == 1  # the junk, stepped over to the next frame
        # a wanted frame with a bad CRC is dropped; the frames after it still decode
        hb = bytearray(_pack(HB))
        hb[-1] ^= 0xFF
        assert _decoded(source, bytes(hb) + _pack(LPN)) == ["LOCAL_POSITION_NED"]
        assert source.frames_bad == 2
        # a torn last frame is dropped
        assert _decoded(source, _pack(LPN) + _pack(LPN)[:-3]) == ["LOCAL_POSITION_NED"]
        assert source.frames_bad == 3
        decoded = source._decode(hgar.MAVLink(None), _pack(LPN, sysid=7))
        assert (decoded[0].get_srcSystem(), decoded[0].x, decoded[0].z) == (7, 1.0, -3.0)
    finally:
        source.close()
