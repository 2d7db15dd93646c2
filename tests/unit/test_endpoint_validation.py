"""Validation and fairness at the MAVLink edge (issue 10 item 6): plan items and DO_REPOSITION
under the range rules of the commands they mirror, the final MISSION_ACK repeated for a resent
last item, GET_MESSAGE_INTERVAL for ids that MESSAGE_INTERVAL cannot carry, --speedup range."""

from __future__ import annotations

import math

import pytest

from hgar_fc.app import EmulatorConfig
from hgar_fc.firmware.types import Reposition, UploadPlan
from hgar_fc.mavlink.dialect import hgar
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type, quiet_streams, texts
from tests.unit.test_endpoint_missions import REL, _item

NAN = math.nan
AMSL = hgar.MAV_FRAME_GLOBAL_INT


def _upload(ep, gcs, items, t_us=1000):
    """Upload ``items``; returns (MISSION_ACK types, STATUSTEXTs) of the whole exchange."""
    msgs = []
    ep.receive(gcs.pack(hgar.MAVLink_mission_count_message(1, 1, len(items), 0)), t_us)
    msgs += gcs.decode(ep.pump(t_us))
    for it in items:
        ep.receive(gcs.pack(it), t_us)
        msgs += gcs.decode(ep.pump(t_us))
    return [a.type for a in of_type(msgs, "MISSION_ACK")], texts(msgs)


@pytest.mark.parametrize(
    ("item", "ack", "words"),
    [
        (_item(0, hgar.MAV_CMD_NAV_TAKEOFF, z=1e30), hgar.MAV_MISSION_INVALID_PARAM7, "maximum"),
        (_item(0, hgar.MAV_CMD_NAV_TAKEOFF, z=0.2), hgar.MAV_MISSION_INVALID_PARAM7, "minimum"),
        (
            _item(0, hgar.MAV_CMD_NAV_WAYPOINT, ne=(20.0, 0.0), z=-10.0),
            hgar.MAV_MISSION_INVALID_PARAM7,
            "10 m below home",
        ),
        (
            _item(0, hgar.MAV_CMD_NAV_WAYPOINT, ne=(20.0, 0.0), z=120.0),
            hgar.MAV_MISSION_INVALID_PARAM7,
            "maximum 100 m",
        ),
        (
            _item(0, hgar.MAV_CMD_NAV_WAYPOINT, ne=(20_000.0, 0.0), z=10.0),
            hgar.MAV_MISSION_INVALID_PARAM5_X,
            "20 km from home",
        ),
    ],
    ids=["takeoff-1e30", "takeoff-0.2", "wp-below-home", "wp-120m", "wp-20km"],
)
def test_plan_items_out_of_range_are_refused_at_upload(item, ack, words):
    ep, fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    land = _item(1, hgar.MAV_CMD_NAV_LAND, ne=(0.0, 0.0))
    acks, said = _upload(ep, gcs, [item, land])
    assert acks == [ack]
    assert any(t.startswith("Plan item 0 refused:") and words in t for t in said), said
    assert fw.of_type(UploadPlan) == []  # the old plan stays


def test_plan_items_in_range_are_accepted():
    ep, _fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    plan = [
        _item(0, hgar.MAV_CMD_NAV_TAKEOFF, z=100.0),
        _item(1, hgar.MAV_CMD_NAV_WAYPOINT, ne=(9_000.0, 0.0), z=0.0),  # a ground target
        _item(2, hgar.MAV_CMD_NAV_LAND, ne=(0.0, 0.0)),
    ]
    assert _upload(ep, gcs, plan)[0] == [hgar.MAV_MISSION_ACCEPTED]


def test_final_ack_is_repeated_for_a_resent_last_item_until_a_new_transfer():
    ep, _fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    plan = [_item(0, hgar.MAV_CMD_NAV_TAKEOFF, z=10.0), _item(1, hgar.MAV_CMD_NAV_LAND)]
    assert _upload(ep, gcs, plan)[0] == [hgar.MAV_MISSION_ACCEPTED]
    for t_us in (2_000_000, 30_000_000, 600_000_000):  # the client's ACK keeps getting lost
        ep.receive(gcs.pack(plan[1]), t_us)
        acks = of_type(gcs.decode(ep.pump(t_us)), "MISSION_ACK")
        assert [a.type for a in acks] == [hgar.MAV_MISSION_ACCEPTED]
    ep.receive(gcs.pack(hgar.MAVLink_mission_count_message(1, 1, 2, 0)), 700_000_000)
    ep.pump(700_000_000)
    ep.receive(gcs.pack(_item(0, hgar.MAV_CMD_NAV_LAND)), 700_000_001)  # not an old repeat now
    replies = gcs.decode(ep.pump(700_000_001))
    assert of_type(replies, "MISSION_ACK") == []
    assert [r.seq for r in of_type(replies, "MISSION_REQUEST_INT")] == [1]


@pytest.mark.parametrize(
    ("params", "frame", "words"),
    [
        ((NAN, 0, 0, NAN, NAN, NAN, 3.4e38), REL, "maximum 100 m"),
        ((NAN, 0, 0, NAN, NAN, NAN, -1e6), REL, "below home"),
        ((NAN, 0, 0, NAN, 47.397742 + 90.0 * 0.999, 8.545594, 10.0), REL, "km from home"),
        ((NAN, 0, 0, NAN, NAN, NAN, 488.0 + 3.4e38), AMSL, "maximum 100 m"),
    ],
    ids=["alt-3.4e38", "alt-minus-1e6", "10000km", "amsl-3.4e38"],
)
def test_reposition_out_of_range_is_denied_with_a_reason(params, frame, words):
    ep, fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    lat, lon = params[4], params[5]
    x = 0x7FFFFFFF if lat != lat else round(lat * 1e7)
    y = 0x7FFFFFFF if lon != lon else round(lon * 1e7)
    ep.receive(
        gcs.command_int(hgar.MAV_CMD_DO_REPOSITION, frame, *params[:4], x=x, y=y, z=params[6]),
        1000,
    )
    replies = gcs.decode(ep.pump(1000))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_DENIED
    assert any(words in t for t in texts(replies)), texts(replies)
    assert fw.of_type(Reposition) == []


def test_reposition_in_range_reaches_the_firmware():
    ep, fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    unset = 0x7FFFFFFF  # INT32_MAX: latitude/longitude not given
    ep.receive(
        gcs.command_int(hgar.MAV_CMD_DO_REPOSITION, REL, NAN, 0, 0, NAN, unset, unset, 20.0), 1000
    )
    (ack,) = of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_ACCEPTED
    assert fw.of_type(Reposition)[0].altitude_m == pytest.approx(20.0)


@pytest.mark.parametrize("msg_id", [65536, 70000, 0xFFFFFF, 0x1000000])
def test_get_message_interval_of_ids_beyond_16_bits_is_denied_not_lost(msg_id):
    ep, _fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    ep.receive(gcs.command_long(hgar.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id), 1000)
    replies = gcs.decode(ep.pump(1000))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_DENIED
    assert of_type(replies, "MESSAGE_INTERVAL") == []
    assert texts(replies) and ep.stats.handler_errors == 0
    ep.receive(gcs.command_long(hgar.MAV_CMD_GET_MESSAGE_INTERVAL, 33), 2000)
    (interval,) = of_type(gcs.decode(ep.pump(2000)), "MESSAGE_INTERVAL")
    assert interval.message_id == 33


@pytest.mark.parametrize("speedup", [1e-300, 1e-6, 0.0, -1.0, 1e6, math.inf, math.nan])
def test_speedup_outside_its_range_is_refused_with_the_range(speedup):
    with pytest.raises(ValueError, match=r"from 0\.001 to 1000"):
        EmulatorConfig(speedup=speedup)


@pytest.mark.parametrize("speedup", [0.001, 1.0, 1000.0])
def test_speedup_at_the_range_ends_is_accepted(speedup):
    assert EmulatorConfig(speedup=speedup).speedup == speedup
