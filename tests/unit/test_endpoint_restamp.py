"""A stream message due on several links in one tick is packed once and restamped per link
(docs/performance.md 2.1): every link's frames are byte for byte what pymavlink packs for that
link at its sequence numbers, and a signed vehicle still signs each link's own frames."""

from __future__ import annotations

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.framing import restamp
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


def test_restamp_matches_fresh_packs_from_any_sequence_number_across_the_wrap():
    mav = hgar.MAVLink(None, 1, 1)
    msgs = [
        C.MAVLink_attitude_message(1234, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0),
        C.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3),
        C.MAVLink_statustext_message(6, b"hello", 0, 0),
    ]
    first = [m.pack(mav) for m in msgs]
    for seq in (0, 1, 77, 254, 255):
        fresh = []
        for k, m in enumerate(msgs):  # numbered seq, seq + 1, ... modulo 256
            mav.seq = (seq + k) % 256
            fresh.append(m.pack(mav))
        assert restamp(first, seq) == fresh


def test_a_signed_vehicle_signs_each_links_stream_frames():
    ep, _fw, gcs = signed_setup()
    for link in ("a", "b"):
        _fast_streams(ep, gcs, link)
    ep.pump_links(0, ("a", "b"))
    out = dict(ep.pump_links(20_000, ("a", "b")))
    for link in ("a", "b"):
        assert out[link] and all(f[2] & 1 for f in out[link])
        gcs.decode(out[link])  # signatures verified with the key
