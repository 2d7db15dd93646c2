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
from hgar_fc.mavlink.signing import DROP_REASONS, SigningConfig, Verdict
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type, texts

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


def test_a_wrongly_signed_or_replayed_heartbeat_is_dropped_not_let_through_as_unsigned():
    """The unsigned allowance is for peers without the key: a heartbeat signed with another key,
    or a captured signed heartbeat replayed (which would keep a lost GCS "alive"), is dropped."""
    ep, fw, gcs = _setup()
    intruder = Gcs(key=hashlib.sha256(b"guess").digest(), sign=True)
    intruder.mav.signing.timestamp = gcs.mav.signing.timestamp
    assert ep.receive(intruder.heartbeat(), 1000) == []
    genuine = gcs.heartbeat()
    assert ep.receive(genuine, 2000) == [genuine]
    assert ep.receive(genuine, 3000) == []  # the same frame again: replayed
    assert fw.commands == [GcsHeartbeat()]
    by = ep.signing.counters.by_verdict
    assert (by[Verdict.BAD_SIGNATURE], by[Verdict.REPLAYED], by[Verdict.SIGNED]) == (1, 1, 1)


def test_command_cancel_is_signature_checked_too():
    ep, fw, gcs = _setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    ep.receive(gcs.command_long(hgar.MAV_CMD_HGAR_TRANSFORM, 1), 1000)
    ep.pump(1000)
    ep.receive(Gcs().command_cancel(hgar.MAV_CMD_HGAR_TRANSFORM), 2000)  # unsigned
    assert fw.of_type(CancelTransform) == []
    ep.receive(gcs.command_cancel(hgar.MAV_CMD_HGAR_TRANSFORM), 3000)
    assert fw.of_type(CancelTransform) == [CancelTransform()]


# --------------------------------------------------------------- replay state per signing stream


def _armed(fw) -> int:
    return len(fw.of_type(Arm))


def test_signed_arm_replayed_from_another_port_is_dropped_as_replayed():
    ep, fw, gcs = _setup()
    captured = gcs.command_long(ARM, 1)
    ep.receive(captured, 1000, link=("127.0.0.1", 14550))
    assert _armed(fw) == 1
    ep.receive(captured, 2000, link=("127.0.0.1", 40001))  # the attacker's own source port
    ep.receive(captured, 3000, link=("10.0.0.9", 14550))  # another transport link altogether
    assert _armed(fw) == 1
    assert ep.signing.counters.dropped(Verdict.REPLAYED) == 2


def test_replay_is_refused_after_the_transport_link_is_forgotten():
    ep, fw, gcs = _setup()
    captured = gcs.command_long(ARM, 1)
    ep.receive(captured, 1000, link="gcs")
    ep.remove_link("gcs")
    ep.receive(captured, 2000, link="gcs")  # the same peer, re-learned
    ep.receive(captured, 2000, link="other")
    assert _armed(fw) == 1
    assert ep.signing.counters.dropped(Verdict.REPLAYED) == 2


def test_replay_state_is_per_stream_link_id_sysid_compid():
    ep, fw, gcs = _setup()
    other = Gcs(sysid=246, compid=190, key=KEY, sign=True)
    other.mav.signing.timestamp = gcs.mav.signing.timestamp - 100  # older clock, its own stream
    ep.receive(gcs.command_long(ARM, 1), 1000)
    ep.receive(other.command_long(ARM, 1), 1000)
    gcs.mav.signing.link_id = 7  # same GCS, another signing link: a stream of its own
    gcs.mav.signing.timestamp -= 50
    ep.receive(gcs.command_long(ARM, 1), 5_000_000)  # after the command de-duplication window
    assert _armed(fw) == 3
    assert set(ep.signing.streams) == {(0, 255, 190), (0, 246, 190), (7, 255, 190)}


def test_new_stream_may_lag_the_vehicle_clock_by_one_minute_not_more():
    ep, fw, _ = _setup()
    now_ticks = (EPOCH_UNIX_US - UNIX_2015_US) // 10
    fresh = Gcs(sysid=250, key=KEY, sign=True)
    fresh.mav.signing.timestamp = now_ticks - 5_900_000  # 59 s behind: accepted
    stale = Gcs(sysid=251, key=KEY, sign=True)
    stale.mav.signing.timestamp = now_ticks - 6_100_000  # 61 s behind: stale
    ep.receive(fresh.command_long(ARM, 1), 0)
    ep.receive(stale.command_long(ARM, 1), 0)
    assert _armed(fw) == 1
    assert ep.signing.counters.dropped(Verdict.STALE) == 1
    assert (0, 251, 190) not in ep.signing.streams  # a stale frame creates no stream


def test_mavlink1_and_unsigned_frames_are_dropped_as_unsigned():
    ep, fw, _ = _setup()
    arm = hgar.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    frame = arm.pack(Gcs().mav, force_mavlink1=True)
    assert frame[0] == 0xFE
    ep.receive(frame, 1000)
    ep.receive(Gcs().command_long(ARM, 1), 1000)
    assert _armed(fw) == 0
    assert ep.signing.counters.dropped(Verdict.UNSIGNED) == 2


def test_each_drop_reason_is_counted_and_announced_once():
    ep, _fw, gcs = _setup()
    listener = Gcs(key=KEY)
    ep.pump(0)
    intruder = Gcs(key=hashlib.sha256(b"guess").digest(), sign=True)
    intruder.mav.signing.timestamp = gcs.mav.signing.timestamp
    captured = gcs.command_long(ARM, 1)
    ep.receive(captured, 1000)
    for _ in range(3):
        ep.receive(Gcs().command_long(ARM, 1), 1000)
        ep.receive(intruder.command_long(ARM, 1), 1000)
        ep.receive(captured, 1000)
    said = [t for t in texts(listener.decode(ep.pump(1000))) if t.startswith("Signing")]
    assert said == [
        "Signing: dropped unsigned COMMAND_LONG from 255/190",
        "Signing: dropped bad signature COMMAND_LONG from 255/190",
        "Signing: dropped replayed COMMAND_LONG from 255/190",
    ]
    c = ep.signing.counters
    assert [c.dropped(r) for r in DROP_REASONS] == [3, 3, 3, 0]
    assert c.line() == "signing drops: unsigned 3, bad signature 3, replayed 3, stale 0"


# --------------------------------------------------------------- the signing clock


def test_with_a_unix_clock_stamps_follow_it_not_the_vehicle_time():
    """Lockstep / --speedup: vehicle time runs ahead of the wall clock the clients stamp from."""
    wall_us = [EPOCH_UNIX_US + 5_000_000]
    ep, fw = endpoint(
        signing=SigningConfig(KEY), epoch_unix_us=EPOCH_UNIX_US, unix_clock_us=lambda: wall_us[0]
    )
    one_hour_us = 3_600_000_000
    frames = ep.pump(one_hour_us)  # an hour of vehicle time in five wall seconds
    wall_ticks = (wall_us[0] - UNIX_2015_US) // 10
    assert frames and all(wall_ticks <= _stamp(f) < wall_ticks + len(frames) for f in frames)
    # A client joining now stamps from the same wall clock: a new stream, not stale.
    late = Gcs(sysid=250, key=KEY, sign=True)
    late.mav.signing.timestamp = wall_ticks
    ep.receive(late.command_long(ARM, 1), one_hour_us)
    assert _armed(fw) == 1
    wall_us[0] -= 1_000_000  # the wall clock steps back: outgoing stamps never do
    last = _stamp(frames[-1])
    assert all(_stamp(f) > last for f in ep.pump(one_hour_us + 1_000_000))


# --------------------------------------------------------------- SETUP_SIGNING


def _setup_signing(gcs: Gcs, key: bytes, initial: int, target=(1, 1)) -> bytes:
    return gcs.pack(hgar.MAVLink_setup_signing_message(target[0], target[1], key, initial))


def test_setup_signing_signed_with_the_current_key_installs_the_new_key():
    ep, fw, gcs = _setup()
    new_key = hashlib.sha256(b"new secret").digest()
    ep.receive(_setup_signing(gcs, new_key, 0), 1000)
    said = texts(Gcs(key=new_key).decode(ep.pump(1000)))  # raises unless signed with new_key
    assert "Signing key changed by 255/190" in said
    ep.receive(gcs.command_long(ARM, 1), 2000)  # still the old key: refused
    assert _armed(fw) == 0
    assert ep.signing.counters.dropped(Verdict.BAD_SIGNATURE) == 1
    gcs.mav.signing.secret_key = new_key
    ep.receive(gcs.command_long(ARM, 1), 3000)
    assert _armed(fw) == 1


def test_setup_signing_unsigned_is_dropped_and_all_zero_key_refused():
    ep, _fw, gcs = _setup()
    ep.receive(_setup_signing(Gcs(), bytes(range(32)), 0), 1000)  # unsigned: dropped
    assert ep.signing.secret_key == KEY
    ep.receive(_setup_signing(gcs, bytes(32), 0), 1000)
    said = texts(Gcs(key=KEY).decode(ep.pump(1000)))
    assert "SETUP_SIGNING refused: signing cannot be switched off over the link" in said
    assert ep.signing.secret_key == KEY


def test_setup_signing_on_an_unsigned_vehicle_is_ignored():
    ep, fw = endpoint()
    gcs = Gcs()
    ep.receive(_setup_signing(gcs, bytes(range(32)), 0), 1000)
    assert "SETUP_SIGNING ignored: start with --signing-key" in texts(gcs.decode(ep.pump(1000)))
    assert ep.signing is None
    ep.receive(gcs.command_long(ARM, 1), 2000)
    assert _armed(fw) == 1
