"""A stream message due on several links in one tick is packed once and restamped per link
(docs/performance.md 2.1): every link's frames are byte for byte what pymavlink packs for that
link at its sequence numbers, and a signed vehicle still signs each link's own frames."""

from __future__ import annotations

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.framing import with_sequence
from tests.unit.mavlink_helpers import Gcs, endpoint
from tests.unit.test_endpoint_signing import _setup as signed_setup

C = hgar


def _fast_streams(ep, gcs: Gcs, link: str) -> None:
    for msg_id in (C.MAVLINK_MSG_ID_ATTITUDE, C.MAVLINK_MSG_ID_HEARTBEAT):
        ep.receive(gcs.command_long(C.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 20_000), 0, link)


def test_restamped_frames_are_what_pymavlink_packs_for_each_link():
    ep, _fw = endpoint()
    gcs = Gcs()
    links = ("a", "b", "c")
    for link in links:
        _fast_streams(ep, gcs, link)
    ep.pump_links(0, links)
    out = dict(ep.pump_links(20_000, links))
    ref = hgar.MAVLink(None, 1, C.MAV_COMP_ID_AUTOPILOT1)
    attitudes = 0
    for link in links:
        frames = out[link]
        assert frames
        for frame in frames:
            msg = gcs.decode([frame])[0]  # CRC checked
            ref.seq = frame[4]
            assert msg.pack(ref) == frame
            attitudes += msg.get_type() == "ATTITUDE"
        seqs = [f[4] for f in frames]
        assert seqs == [(seqs[0] + k) % 256 for k in range(len(seqs))]
    assert attitudes == len(links)


def test_with_sequence_matches_a_fresh_pack_at_every_sequence_number():
    mav = hgar.MAVLink(None, 1, 1)
    msg = C.MAVLink_attitude_message(1234, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0)
    first = msg.pack(mav)
    for seq in (0, 1, 77, 255):
        mav.seq = seq
        assert with_sequence(first, seq) == msg.pack(mav)


def test_a_signed_vehicle_signs_each_links_stream_frames():
    ep, _fw, gcs = signed_setup()
    for link in ("a", "b"):
        _fast_streams(ep, gcs, link)
    ep.pump_links(0, ("a", "b"))
    out = dict(ep.pump_links(20_000, ("a", "b")))
    for link in ("a", "b"):
        assert out[link] and all(f[2] & 1 for f in out[link])
        gcs.decode(out[link])  # signatures verified with the key
