"""Receive path of the endpoint: framing, resynchronisation, addressing, MAVLink 2 output.

Malformed input (garbage, truncated frames, bad CRC, NaN/inf fields) must be dropped without losing
the next good frame and without raising out of ``receive``.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.firmware.types import Arm, OffboardSetpoint
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import EndpointConfig
from hgar_fc.mavlink.framing import is_whole_frame, split_frames
from tests.unit.mavlink_helpers import Gcs, endpoint, exchange, of_type, quiet_setup

ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM


def _acks(msgs):
    return of_type(msgs, "COMMAND_ACK")


def test_garbage_before_a_frame_is_skipped_and_the_frame_handled():
    ep, fw, gcs = quiet_setup()
    garbage = bytes(range(0, 200, 3)) + b"\xfd\x05"  # includes a fake start marker
    replies = exchange(ep, gcs, [garbage + gcs.command_long(ARM, 1)], 1000)
    assert [a.command for a in _acks(replies)] == [ARM]
    assert fw.commands == [Arm(force=False)]
    assert ep.stats.bytes_skipped >= len(garbage) - 2
    assert ep.stats.handler_errors == 0


def test_truncated_frame_then_good_frame_in_one_datagram():
    ep, fw, gcs = quiet_setup()
    cut = gcs.command_long(ARM, 0)[:20]
    replies = exchange(ep, gcs, [cut + gcs.command_long(ARM, 1)], 1000)
    assert len(_acks(replies)) == 1
    assert fw.commands == [Arm(force=False)]


def test_truncated_frame_at_datagram_end_does_not_eat_the_next_datagram():
    ep, fw, gcs = quiet_setup()
    ep.receive(gcs.command_long(ARM, 0)[:-5], 1000)
    replies = exchange(ep, gcs, [gcs.command_long(ARM, 1)], 2000)
    assert len(_acks(replies)) == 1
    assert fw.commands == [Arm(force=False)]


def test_bad_crc_is_dropped_and_the_following_frame_is_not():
    ep, fw, gcs = quiet_setup()
    bad = bytearray(gcs.command_long(ARM, 0))
    bad[-3] ^= 0x40  # inside the payload: the CRC no longer matches
    replies = exchange(ep, gcs, [bytes(bad) + gcs.command_long(ARM, 1)], 1000)
    assert fw.commands == [Arm(force=False)]
    assert len(_acks(replies)) == 1


def test_byte_at_a_time_delivery_still_decodes():
    ep, fw, gcs = quiet_setup()
    data = gcs.command_long(ARM, 1) + gcs.command_long(ARM, 1, confirmation=1)
    for i in range(len(data)):
        ep.receive(data[i : i + 1], 1000)
    replies = gcs.decode(ep.pump(1000))
    # The second copy is a resend (same params): answered, not executed again.
    assert len(_acks(replies)) == 2
    assert fw.commands == [Arm(force=False)]


def test_frames_for_another_system_are_ignored_and_broadcast_is_answered():
    ep, fw, gcs = quiet_setup()
    other = gcs.command_long(ARM, 1, target=(2, 1))
    other_comp = gcs.command_long(ARM, 1, target=(1, 50))
    broadcast = gcs.command_long(ARM, 1, target=(0, 0))
    replies = exchange(ep, gcs, [other, other_comp, broadcast], 1000)
    assert len(_acks(replies)) == 1
    assert fw.commands == [Arm(force=False)]


def test_non_finite_fields_never_raise():
    ep, fw, gcs = quiet_setup()
    inf_cmd = gcs.command_long(ARM, math.inf, math.nan)
    target = gcs.pack(
        hgar.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, hgar.MAV_FRAME_LOCAL_NED, 0, math.nan, math.inf, 1.0, *([math.nan] * 8)
        )
    )
    replies = exchange(ep, gcs, [inf_cmd, target], 1000)
    (ack,) = _acks(replies)
    assert ack.result == hgar.MAV_RESULT_DENIED
    (sp,) = fw.of_type(OffboardSetpoint)
    assert sp.pos_ned_m is None and sp.vel_ned_m_s is None and sp.yaw_rad is None
    assert ep.stats.handler_errors == 0


def test_every_emitted_frame_is_mavlink2():
    ep, _fw = endpoint()
    frames = ep.pump(0)
    assert frames and all(f[0] == 0xFD for f in frames)


def test_fake_header_claiming_a_long_frame_does_not_stall_later_frames():
    ep, _fw, gcs = quiet_setup()
    ep.receive(b"\xfd\xff\x00\x00\x00\x01\x01\x00\x00\x00", 1000)  # "255-byte frame"
    replies = exchange(ep, gcs, [gcs.command_long(ARM, 1)], 2000)
    assert len(_acks(replies)) == 1


def test_split_frames_reports_consumed_and_leaves_incomplete_tail():
    gcs = Gcs()
    good = gcs.command_long(ARM, 1)
    buf = bytearray(b"\x00\x01" + good + good[:7])
    frames, consumed, skipped = split_frames(buf)
    assert frames == [good]
    assert skipped == 2
    assert consumed == 2 + len(good)


@settings(max_examples=150, deadline=None)
@given(noise=st.binary(max_size=300))
def test_random_noise_never_raises_and_never_hides_the_next_frame(noise):
    ep, fw, gcs = quiet_setup()
    ep.receive(noise, 1000)
    # Whatever the noise left in the buffer (a fake header claiming up to 280 bytes included),
    # every clean frame that follows is decoded in the same tick.
    frames = [gcs.command_long(ARM, 1, confirmation=i) for i in range(3)]
    for f in frames:
        ep.receive(f, 2000)
    replies = gcs.decode(ep.pump(2000))
    assert len(_acks(replies)) == 3
    assert fw.commands[:1] == [Arm(force=False)]
    assert ep.stats.handler_errors == 0


_WHOLE_FRAMES = {
    "v2": Gcs().command_long(ARM, 1),
    "v1": hgar.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(
        hgar.MAVLink(None, 255, 190), force_mavlink1=True
    ),
    "signed": Gcs(key=b"k" * 32, sign=True).command_long(ARM, 1),
}


@settings(max_examples=300, deadline=None)
@given(
    which=st.sampled_from(["v2", "v1", "signed"]),
    cut=st.integers(min_value=0, max_value=8),
    flip=st.one_of(st.none(), st.integers(min_value=0, max_value=60)),
    before=st.binary(max_size=4),
    after=st.binary(max_size=4),
)
def test_the_whole_frame_shortcut_agrees_with_the_framer(which, cut, flip, before, after):
    """``is_whole_frame`` (the receive path's shortcut) is true exactly when the framer cuts
    the datagram into that one frame, consuming everything and skipping nothing."""
    frame = bytearray(_WHOLE_FRAMES[which])
    if cut:
        del frame[-cut:]
    if flip is not None and flip < len(frame):
        frame[flip] ^= 0x5A
    data = bytes(before + frame + after)
    if not data:
        return
    frames, consumed, skipped = split_frames(bytearray(data))
    assert is_whole_frame(data) == (frames == [data] and consumed == len(data) and not skipped)


def test_links_are_independent_and_removable():
    ep, _fw = endpoint()
    a, b = Gcs(), Gcs(sysid=254)
    ep.receive(a.command_long(ARM, 1), 0, "a")
    ep.add_link("b")
    out = ep.pump_all(0)
    assert set(out) == {"a", "b"}
    acks_a = of_type(a.decode(out["a"]), "COMMAND_ACK")
    acks_b = of_type(b.decode(out["b"]), "COMMAND_ACK")
    assert (len(acks_a), len(acks_b)) == (1, 0)  # the reply goes to the asking link only
    assert [f[4] for f in out["a"]][:3] == [0, 1, 2]  # each link numbers its own frames
    assert [f[4] for f in out["b"]][:3] == [0, 1, 2]
    ep.remove_link("b")
    assert ep.links() == ("a",)
    assert set(ep.pump_all(1_000_000)) == {"a"}


def test_config_warns_about_identities_clients_mistake():
    assert EndpointConfig().warnings() == []
    assert len(EndpointConfig(sysid=255).warnings()) == 1
    assert len(EndpointConfig(sysid=245, compid=2).warnings()) == 2
    with pytest.raises(ValueError):
        EndpointConfig(sysid=0)
