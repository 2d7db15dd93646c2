"""Telemetry log: byte layout, only CRC-valid frames, a round trip through pymavlink's reader."""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest
from pymavlink.dialects.v10 import common as mav1
from pymavlink.dialects.v20 import common as mav2

from hgar_fc.mavlink.tlog import TlogWriter

EPOCH_US = 1_700_000_000_000_000


def _vehicle() -> mav2.MAVLink:
    return mav2.MAVLink(None, srcSystem=1, srcComponent=1)


def _heartbeat(mav: mav2.MAVLink) -> bytes:
    return bytes(mav2.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav))


def _attitude(mav: mav2.MAVLink, t_ms: int) -> bytes:
    return bytes(mav2.MAVLink_attitude_message(t_ms, 0.1, -0.2, 1.5, 0.0, 0.0, 0.01).pack(mav))


def _signed_gcs_heartbeat() -> bytes:
    gcs = mav2.MAVLink(None, srcSystem=255, srcComponent=190)
    gcs.signing.secret_key = bytes(range(32))
    gcs.signing.link_id = 1
    gcs.signing.timestamp = 5
    gcs.signing.sign_outgoing = True
    return bytes(mav2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(gcs))


def _v1_heartbeat() -> bytes:
    return bytes(mav1.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav1.MAVLink(None, 7, 1)))


@pytest.fixture
def mavutil_v20(monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """mavutil on MAVLink 2 'common', with its global dialect restored afterwards."""
    monkeypatch.setenv("MAVLINK20", "1")
    from pymavlink import mavutil

    saved = (mavutil.mavlink, mavutil.current_dialect)
    yield mavutil
    mavutil.mavlink, mavutil.current_dialect = saved


def _logged(path: Path) -> list[tuple[int, bytes]]:
    """(timestamp, frame) records of a log whose frames are known to be the given ones."""
    data = path.read_bytes()
    out, i = [], 0
    while i < len(data):
        stamp = struct.unpack(">Q", data[i : i + 8])[0]
        size = (12 if data[i + 8] == 0xFD else 8) + data[i + 9]
        if data[i + 8] == 0xFD and data[i + 10] & 0x01:
            size += 13
        out.append((stamp, data[i + 8 : i + 8 + size]))
        i += 8 + size
    return out


def test_only_crc_valid_frames_are_logged_v1_v2_signed(tmp_path: Path) -> None:
    mav = _vehicle()
    hb, att, signed, v1 = (
        _heartbeat(mav),
        _attitude(mav, 10),
        _signed_gcs_heartbeat(),
        _v1_heartbeat(),
    )
    assert (len(hb), len(signed), len(v1)) == (12 + 9, 12 + 9 + 13, 8 + 9)
    corrupted = bytearray(_attitude(mav, 11))
    corrupted[12] ^= 0x40  # a payload bit flipped: the CRC no longer matches
    fake_start = b"\xfd\xff\x00"  # claims a 255-byte frame
    data = b"\x00\x01" + hb + att + b"\x55" + bytes(corrupted) + signed + fake_start + v1 + att[:7]
    path = tmp_path / "mixed.tlog"
    with TlogWriter(path) as log:
        assert log.write(data, EPOCH_US) == 4
        assert log.write(b"", EPOCH_US) == 0
        assert log.write(b"\xfd", EPOCH_US) == 0
        assert log.frames_written == 4
        assert log.bytes_dropped == 2 + 1 + len(corrupted) + len(fake_start) + 7 + 1
    assert _logged(path) == [(EPOCH_US, f) for f in (hb, att, signed, v1)]


def test_file_layout_is_timestamp_then_frame(tmp_path: Path) -> None:
    mav = _vehicle()
    hb, att = _heartbeat(mav), _attitude(mav, 20)
    path = tmp_path / "run.tlog"
    with TlogWriter(path) as log:
        assert log.write(hb + att, EPOCH_US + 1_000) == 2
        assert log.write(b"noise", EPOCH_US + 2_000) == 0
        assert log.frames_written == 2 and log.bytes_dropped == 5
    stamp = struct.pack(">Q", EPOCH_US + 1_000)
    assert path.read_bytes() == stamp + hb + stamp + att
    assert (EPOCH_US + 1_000).to_bytes(8, "big") == stamp


def test_pymavlink_reads_frames_back_with_their_timestamps(
    tmp_path: Path, mavutil_v20: ModuleType
) -> None:
    mavutil = mavutil_v20
    mav = _vehicle()
    written = [
        (EPOCH_US, _heartbeat(mav), "HEARTBEAT", 1),
        (EPOCH_US + 1_000, _attitude(mav, 1), "ATTITUDE", 1),
        (EPOCH_US + 1_000, _attitude(mav, 1), "ATTITUDE", 1),
        (EPOCH_US + 2_500_000, _signed_gcs_heartbeat(), "HEARTBEAT", 255),
        (EPOCH_US + 3_000_000, _v1_heartbeat(), "HEARTBEAT", 7),
    ]
    path = tmp_path / "lockstep.tlog"
    log = TlogWriter(path)
    log.write(written[0][1], written[0][0])
    log.write(written[1][1] + written[2][1], written[1][0])
    for ts, frame, _, _ in written[3:]:
        log.write(frame, ts)
    log.close()

    reader = mavutil.mavlink_connection(str(path), dialect="common")
    got = []
    while (msg := reader.recv_match(blocking=False)) is not None:
        got.append((msg.get_type(), msg._timestamp, msg.get_srcSystem()))
    reader.close()
    assert [(t, s) for t, _, s in got] == [(t, s) for _, _, t, s in written]
    for (_, ts_s, _), (ts_us, _, _, _) in zip(got, written, strict=True):
        assert ts_s == pytest.approx(ts_us / 1e6, abs=1e-6)
    assert got[1][1] - got[0][1] == pytest.approx(0.001, abs=1e-6)


def test_bad_timestamps_are_refused_and_closed_log_ignores_writes(tmp_path: Path) -> None:
    log = TlogWriter(tmp_path / "x.tlog")
    hb = _heartbeat(_vehicle())
    with pytest.raises(ValueError, match="outside"):
        log.write(hb, -1)
    with pytest.raises(ValueError, match="outside"):
        log.write(hb, 1 << 64)
    log.close()
    log.close()
    assert log.write(hb, EPOCH_US) == 0
    log.flush()
    assert (tmp_path / "x.tlog").read_bytes() == b""


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_stops_logging_without_raising() -> None:
    log = TlogWriter("/dev/full")
    hb = _heartbeat(_vehicle())
    for i in range(2000):
        log.write(hb, EPOCH_US + i)
    log.flush()
    assert log.error is not None and "telemetry log stopped" in log.error
    assert log.write(hb, EPOCH_US) == 0
    log.close()
