"""Ground-station links (issue 10 item 6): which traffic marks a link as a GCS's, and a parked
link keeps the peer's stream overrides and outgoing sequence until it comes back."""

from __future__ import annotations

from hgar_fc.mavlink.dialect import hgar
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type

ATTITUDE = hgar.MAVLINK_MSG_ID_ATTITUDE


def _interval_us(ep, gcs, link, t_us) -> int:
    ep.receive(gcs.command_long(hgar.MAV_CMD_GET_MESSAGE_INTERVAL, ATTITUDE), t_us, link)
    (reply,) = of_type(gcs.decode(ep.pump(t_us, link)), "MESSAGE_INTERVAL")
    return reply.interval_us


def test_heartbeats_and_timesync_alone_do_not_make_a_ground_station_link():
    ep, _ = endpoint()
    gcs = Gcs()
    ep.receive(gcs.heartbeat(), 1000, "peer")
    ep.receive(gcs.pack(hgar.MAVLink_timesync_message(0, 5)), 2000, "peer")
    assert not ep.is_gcs_link("peer") and ep.take_new_gcs_links() == []
    ep.receive(gcs.pack(hgar.MAVLink_param_request_read_message(1, 1, b"", 0)), 3000, "peer")
    assert ep.is_gcs_link("peer")
    assert ep.take_new_gcs_links() == ["peer"] and ep.take_new_gcs_links() == []


def test_a_parked_link_comes_back_with_its_overrides_and_sequence():
    ep, _ = endpoint()
    gcs = Gcs()
    ep.receive(gcs.command_long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, ATTITUDE, 20_000), 1000, "a")
    ep.pump(1000, "a")
    ep.receive(gcs.command_long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, ATTITUDE, 20_000), 1000, "b")
    ep.pump(1000, "b")
    assert _interval_us(ep, gcs, "a", 2000) == 20_000
    seq_before = ep._links["a"].mav.seq
    ep.remove_link("a", park=True)
    ep.remove_link("b")
    assert "a" not in ep.links()
    ep.pump(3000, "c")  # events and streams go to live links only
    ep.add_link("a", 4000)
    ep.add_link("b", 4000)
    assert ep._links["a"].mav.seq == seq_before  # the peer sees no sequence jump back to 0
    assert _interval_us(ep, gcs, "a", 5000) == 20_000
    default_us = _interval_us(ep, gcs, "b", 5000)
    assert default_us != 20_000  # removed for good: back to the default rate
