"""MAVLink 2 signing: outgoing frames signed with stamps from the simulation clock, incoming
unsigned or badly signed frames dropped (HEARTBEAT and RADIO_STATUS excepted), replays refused."""

from __future__ import annotations

import hashlib
import itertools
import struct

from hgar_fc.firmware.types import (
    Arm,
    CancelTransform,
    CommandResult,
    GcsHeartbeat,
    Result,
    Transform,
)
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.signing import SigningConfig
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type

KEY = hashlib.sha256(b"hgar secret").digest()
EPOCH_UNIX_US = 1_767_225_600_000_000  # 2026-01-01 00:00:00 UTC
UNIX_2015_US = 1_420_070_400_000_000
ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM


def _stamp(frame: bytes) -> int:
    low, high = struct.unpack("<IH", frame[-12:-6])
    return low | (high << 32)


def _setup():
    ep, fw = endpoint(signing=SigningConfig(KEY), epoch_unix_us=EPOCH_UNIX_US)
    gcs = Gcs(key=KEY, sign=True)
    gcs.mav.signing.timestamp = (EPOCH_UNIX_US - UNIX_2015_US) // 10
    return ep, fw, gcs


def test_outgoing_frames_are_signed_with_strictly_increasing_sim_time_stamps():
    ep, _fw, gcs = _setup()
    one_hour_us = 3_600_000_000  # far ahead of the wall clock: lockstep faster than real time
    frames = ep.pump(0) + ep.pump(one_hour_us)
    assert all(f[2] & 0x01 for f in frames)
    gcs.decode(frames)  # raises on a bad signature
    stamps = [_stamp(f) for f in frames]
    assert all(b > a for a, b in itertools.pairwise(stamps))
    first_at = (EPOCH_UNIX_US - UNIX_2015_US) // 10
    assert stamps[0] == first_at
    later = [s for f, s in zip(frames, stamps, strict=True) if s >= first_at + one_hour_us // 10]
    assert later  # the second pump's stamps come from t_us, not from the wall clock


def test_signed_command_is_accepted():
    ep, fw, gcs = _setup()
    ep.receive(gcs.command_long(ARM, 1), 1000)
    acks = of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")
    assert [a.result for a in acks] == [hgar.MAV_RESULT_ACCEPTED]
    assert fw.commands == [Arm(force=False)]


def test_unsigned_command_is_dropped_but_unsigned_heartbeat_passes():
    ep, fw, _ = _setup()
    plain = Gcs()
    command, heartbeat = plain.command_long(ARM, 1), plain.heartbeat()
    assert ep.receive(command + heartbeat, 1000) == [heartbeat], "what a log may record"
    acks = of_type(Gcs(key=KEY).decode(ep.pump(1000)), "COMMAND_ACK")
    assert acks == []
    assert fw.commands == [GcsHeartbeat()]
    assert ep.stats.frames_rejected == 1


def test_wrong_key_and_replay_are_dropped():
    ep, fw, gcs = _setup()
    intruder = Gcs(key=hashlib.sha256(b"guess").digest(), sign=True)
    intruder.mav.signing.timestamp = gcs.mav.signing.timestamp + 10**9  # far-future stamp
    ep.receive(intruder.command_long(ARM, 1), 1000)
    genuine = gcs.command_long(ARM, 1)
    ep.receive(genuine, 1000)
    ep.receive(genuine, 2000)  # replayed byte for byte: same stamp
    assert fw.commands == [Arm(force=False)]
    assert ep.stats.frames_rejected == 2  # the intruder and the replay
    # The forged far-future stamp did not lock the genuine stream out.
    ep.receive(gcs.command_long(ARM, 0), 3000)
    assert len(fw.commands) == 2


def test_command_cancel_is_signature_checked_too():
    ep, fw, gcs = _setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    ep.receive(gcs.command_long(hgar.MAV_CMD_HGAR_TRANSFORM, 1), 1000)
    ep.pump(1000)
    ep.receive(Gcs().command_cancel(hgar.MAV_CMD_HGAR_TRANSFORM), 2000)  # unsigned
    assert fw.of_type(CancelTransform) == []
    ep.receive(gcs.command_cancel(hgar.MAV_CMD_HGAR_TRANSFORM), 3000)
    assert fw.of_type(CancelTransform) == [CancelTransform()]
