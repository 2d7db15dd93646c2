"""Mission protocol over the endpoint for mission, fence and rally plans: upload, download,
timeouts and retries, atomicity, resends, errors, clear, set current, events."""

from __future__ import annotations

import math
import struct

import pytest

from hgar_fc.firmware.types import (
    CommandResult,
    MissionCurrentChanged,
    MissionItemKind,
    MissionItemReached,
    MissionType,
    Result,
    SetMissionCurrent,
    UploadPlan,
)
from hgar_fc.mavlink.dialect import hgar
from tests.unit.mavlink_helpers import (
    ORIGIN,
    of_type,
    quiet_setup,
    texts,
)

R_E = 6_378_137.0
REL = hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
TIMEOUT_US = 1_500_000


def _e7(north_m: float, east_m: float) -> tuple[int, int]:
    lat = ORIGIN.lat_deg + math.degrees(north_m / R_E)
    lon = ORIGIN.lon_deg + math.degrees(east_m / (R_E * math.cos(math.radians(ORIGIN.lat_deg))))
    return round(lat * 1e7), round(lon * 1e7)


def _item(seq, command, frame=REL, p=(0.0, 0.0, 0.0, 0.0), ne=(0.0, 0.0), z=0.0, mtype=0):
    x, y = _e7(*ne) if frame != hgar.MAV_FRAME_MISSION else (0, 0)
    return hgar.MAVLink_mission_item_int_message(
        1, 1, seq, frame, command, 0, 1, *p, x, y, z, mtype
    )


PLANS = {
    MissionType.MISSION: [
        _item(0, hgar.MAV_CMD_NAV_TAKEOFF, z=10.0),
        _item(1, hgar.MAV_CMD_NAV_WAYPOINT, ne=(100.0, 0.0), z=10.0, p=(2.0, 0.0, 0.0, 90.0)),
        _item(2, hgar.MAV_CMD_HGAR_SET_PAYLOAD, frame=hgar.MAV_FRAME_MISSION, p=(0.2, 0, 0, 0)),
        _item(3, hgar.MAV_CMD_NAV_LAND, ne=(100.0, 50.0)),
    ],
    MissionType.FENCE: [
        _item(i, hgar.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, p=(4, 0, 0, 0), ne=ne, mtype=1)
        for i, ne in enumerate([(-50, -50), (-50, 50), (50, 50), (50, -50)])
    ],
    MissionType.RALLY: [
        _item(0, hgar.MAV_CMD_NAV_RALLY_POINT, ne=(20.0, 20.0), z=15.0, mtype=2),
        _item(1, hgar.MAV_CMD_NAV_RALLY_POINT, ne=(-20.0, 20.0), z=15.0, mtype=2),
    ],
}

EXPECTED_KINDS = {
    MissionType.MISSION: [
        MissionItemKind.TAKEOFF,
        MissionItemKind.WAYPOINT,
        MissionItemKind.SET_PAYLOAD,
        MissionItemKind.LAND,
    ],
    MissionType.FENCE: [MissionItemKind.FENCE_POLYGON_INCLUSION] * 4,
    MissionType.RALLY: [MissionItemKind.RALLY_POINT] * 2,
}


def _talk(ep, gcs, msg, t_us):
    ep.receive(gcs.pack(msg), t_us)
    return gcs.decode(ep.pump(t_us))


def _upload(ep, gcs, mtype, items, t0=1000):
    """Run the client side of an upload; returns (requested seqs, final ack)."""
    requested = []
    replies = _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, len(items), mtype), t0)
    t = t0
    while True:
        reqs = of_type(replies, "MISSION_REQUEST_INT")
        acks = of_type(replies, "MISSION_ACK")
        if acks:
            return requested, acks[0]
        (req,) = reqs
        assert req.mission_type == mtype and (req.target_system, req.target_component) == (
            255,
            190,
        )
        requested.append(req.seq)
        t += 10_000
        replies = _talk(ep, gcs, items[req.seq], t)


def _download(ep, gcs, mtype, t0=5_000_000, request=hgar.MAVLink_mission_request_int_message):
    replies = _talk(ep, gcs, hgar.MAVLink_mission_request_list_message(1, 1, mtype), t0)
    (count,) = of_type(replies, "MISSION_COUNT")
    items = []
    for seq in range(count.count):
        (item,) = of_type(
            _talk(ep, gcs, request(1, 1, seq, mtype), t0 + 1000 * (seq + 1)), "MISSION_ITEM_INT"
        )
        items.append(item)
    _talk(ep, gcs, hgar.MAVLink_mission_ack_message(1, 1, 0, mtype), t0 + 100_000)
    return items


FIELDS = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")  # fmt: skip


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _same(got, sent) -> bool:
    """A downloaded item equals the uploaded one, field by field, as float32 on the wire."""
    for f in FIELDS:
        a, b = getattr(got, f), getattr(sent, f)
        if isinstance(b, float):
            if not (a == _f32(b) or (math.isnan(a) and math.isnan(b))):
                return False
        elif a != b:
            return False
    return True


@pytest.mark.parametrize("mtype", list(MissionType))
def test_upload_then_download_returns_what_was_uploaded(mtype):
    ep, fw, gcs = quiet_setup()
    items = PLANS[mtype]
    requested, ack = _upload(ep, gcs, int(mtype), items)
    assert requested == list(range(len(items)))
    assert (ack.type, ack.mission_type) == (hgar.MAV_MISSION_ACCEPTED, int(mtype))
    (plan,) = fw.of_type(UploadPlan)
    assert plan.mission_type is mtype
    assert [i.kind for i in plan.items] == EXPECTED_KINDS[mtype]
    down = _download(ep, gcs, int(mtype))
    assert len(down) == len(items)
    assert all(_same(a, b) for a, b in zip(down, items, strict=True))


def test_uploaded_positions_are_ned_metres():
    ep, fw, gcs = quiet_setup()
    _upload(ep, gcs, 0, PLANS[MissionType.MISSION])
    (plan,) = fw.of_type(UploadPlan)
    wp = plan.items[1]
    assert wp.pos_ned_m == pytest.approx((100.0, 0.0, -10.0), abs=0.02)
    assert wp.value == 2.0 and wp.yaw_rad == pytest.approx(math.pi / 2)
    assert plan.items[2].value == pytest.approx(0.2)


def _as_float(item):
    """The MISSION_ITEM (float x, y) a float-protocol client such as dronekit sends for ``item``."""
    scale = 1e7 if item.frame in (REL, hgar.MAV_FRAME_GLOBAL_INT) else 1.0
    return hgar.MAVLink_mission_item_message(
        1, 1, item.seq, item.frame, item.command, 0, item.autocontinue,
        item.param1, item.param2, item.param3, item.param4,
        item.x / scale, item.y / scale, item.z, item.mission_type,
    )  # fmt: skip


def _float_upload(ep, gcs, items, t0):
    """Client side of a float upload: answers only MISSION_REQUEST; returns (requests seen, ack)."""
    seen = []
    replies = _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, len(items), 0), t0)
    t = t0
    while t < t0 + 10 * TIMEOUT_US:
        seen += [(m.get_type(), m.seq) for m in replies if m.get_type().startswith("MISSION_REQ")]
        acks = of_type(replies, "MISSION_ACK")
        if acks:
            return seen, acks[0]
        t += 10_000
        reqs = of_type(replies, "MISSION_REQUEST")
        replies = (
            _talk(ep, gcs, _as_float(items[reqs[0].seq]), t) if reqs else gcs.decode(ep.pump(t))
        )
    raise AssertionError(f"no MISSION_ACK; requests {seen}")


def test_deprecated_mission_request_is_answered_with_float_items():
    """MISSION_REQUEST -> MISSION_ITEM with x, y in float degrees, as PX4 answers (issue 9)."""
    ep, _fw, gcs = quiet_setup()
    sent = PLANS[MissionType.MISSION]
    _upload(ep, gcs, 0, sent)
    replies = _talk(ep, gcs, hgar.MAVLink_mission_request_list_message(1, 1, 0), 5_000_000)
    assert of_type(replies, "MISSION_COUNT")[0].count == len(sent)
    for seq, want in enumerate(sent):
        replies = _talk(ep, gcs, hgar.MAVLink_mission_request_message(1, 1, seq, 0), 5_001_000)
        assert of_type(replies, "MISSION_ITEM_INT") == []
        (got,) = of_type(replies, "MISSION_ITEM")
        assert (got.seq, got.frame, got.command) == (want.seq, want.frame, want.command)
        assert [got.param1, got.param2, got.param3, got.param4] == [
            _f32(v) for v in (want.param1, want.param2, want.param3, want.param4)
        ]
        scale = 1e7 if want.frame == REL else 1.0
        assert (got.x, got.y) == (_f32(want.x / scale), _f32(want.y / scale))  # float32 deg
        assert got.z == _f32(want.z)


def test_float_upload_by_a_client_that_never_spoke_is_requested_in_its_flavour():
    """dronekit answers only MISSION_REQUEST: after one unanswered MISSION_REQUEST_INT the
    vehicle asks again with MISSION_REQUEST, then keeps to it; the plan is the _INT plan."""
    ep, fw, gcs = quiet_setup()
    sent = PLANS[MissionType.MISSION]
    seen, ack = _float_upload(ep, gcs, sent, 1000)
    assert ack.type == hgar.MAV_MISSION_ACCEPTED
    assert seen[0] == ("MISSION_REQUEST_INT", 0)
    assert seen[1:] == [("MISSION_REQUEST", i) for i in range(len(sent))]
    (plan,) = fw.of_type(UploadPlan)
    assert [i.kind for i in plan.items] == EXPECTED_KINDS[MissionType.MISSION]
    down = _download(ep, gcs, 0, 20_000_000)
    for got, want in zip(down, sent, strict=True):
        assert (got.command, got.frame) == (want.command, want.frame)
        scale = 1e7 if want.frame == REL else 1.0
        # what the float protocol can carry: float32 degrees (~5e-6 deg here), back in degE7
        assert (got.x, got.y) == (
            round(_f32(want.x / scale) * scale),
            round(_f32(want.y / scale) * scale),
        )


def test_a_float_client_that_downloaded_is_asked_with_mission_request_at_once():
    ep, _fw, gcs = quiet_setup()
    _talk(ep, gcs, hgar.MAVLink_mission_request_list_message(1, 1, 0), 1000)
    _talk(ep, gcs, hgar.MAVLink_mission_request_message(1, 1, 0, 0), 2000)  # no items: refused
    seen, ack = _float_upload(ep, gcs, PLANS[MissionType.MISSION], 3000)
    assert ack.type == hgar.MAV_MISSION_ACCEPTED
    assert [kind for kind, _ in seen] == ["MISSION_REQUEST"] * len(PLANS[MissionType.MISSION])


def test_float_item_with_non_finite_position_is_refused():
    ep, fw, gcs = quiet_setup()
    _talk(ep, gcs, hgar.MAVLink_mission_request_message(1, 1, 0, 0), 500)  # speaks float
    _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 1, 0), 1000)
    bad = _as_float(PLANS[MissionType.MISSION][1])
    bad.x = math.nan
    replies = _talk(ep, gcs, bad, 2000)
    (ack,) = of_type(replies, "MISSION_ACK")
    assert ack.type == hgar.MAV_MISSION_INVALID_PARAM5_X
    assert fw.of_type(UploadPlan) == []
    assert any("refused" in t for t in texts(replies))


def _silent_after_first_item(ep, gcs, rtt_us, t0=1_000_000, until_us=6_000_000):
    """Count of 3, item 0 answered ``rtt_us`` after its request, then silence; returns the
    re-requests of item 1 as (t, seq) and the ACKs, pumped every 1 ms."""
    _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 3, 0), t0)
    _talk(ep, gcs, PLANS[MissionType.MISSION][0], t0 + rtt_us)
    requests, acks = [], []
    for t in range(t0 + rtt_us + 1000, t0 + rtt_us + until_us, 1000):
        replies = gcs.decode(ep.pump(t))
        requests += [(t - t0 - rtt_us, m.seq) for m in of_type(replies, "MISSION_REQUEST_INT")]
        acks += [(t - t0 - rtt_us, m.type) for m in of_type(replies, "MISSION_ACK")]
    return requests, acks


@pytest.mark.parametrize(
    ("rtt_us", "rto_us"),
    # RFC 6298 after one sample r: srtt = r, rttvar = r / 2, rto = 3 r, clamped to 100..250 ms.
    [(10_000, 100_000), (50_000, 150_000), (70_000, 210_000), (200_000, 250_000)],
)
def test_missing_item_is_re_requested_after_the_measured_timeout_within_px4_bounds(rtt_us, rto_us):
    ep, _fw, gcs = quiet_setup()
    requests, _ = _silent_after_first_item(ep, gcs, rtt_us, until_us=2_000_000)
    assert {seq for _, seq in requests} == {1}
    times = [t for t, _ in requests]
    assert times[:4] == [rto_us * k for k in range(1, 5)]


def test_silent_upload_ends_cancelled_5_s_after_the_last_item_and_keeps_the_old_plan():
    ep, fw, gcs = quiet_setup()
    old = PLANS[MissionType.MISSION][:2]
    _upload(ep, gcs, 0, old)
    fw.commands.clear()
    requests, acks = _silent_after_first_item(ep, gcs, 10_000)
    assert acks == [(5_000_000, hgar.MAV_MISSION_OPERATION_CANCELLED)]
    assert [t for t, _ in requests] == [100_000 * k for k in range(1, 50)]
    assert fw.of_type(UploadPlan) == []
    assert all(_same(a, b) for a, b in zip(_download(ep, gcs, 0, 30_000_000), old, strict=True))


def test_before_any_round_trip_the_first_request_is_repeated_after_250_ms():
    ep, _fw, gcs = quiet_setup()
    _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 2, 0), 1000)
    seen = []
    for t in range(2000, 1000 + 600_000, 1000):
        seen += [(t - 1000, m.get_type()) for m in gcs.decode(ep.pump(t))]
    # The other flavour every time, for a float-only client (docs/mavlink.md 3.4).
    assert seen == [(250_000, "MISSION_REQUEST"), (500_000, "MISSION_REQUEST_INT")]


def test_stray_copies_are_ignored_and_a_resent_last_item_gets_the_final_ack_again():
    ep, fw, gcs = quiet_setup()
    items = PLANS[MissionType.RALLY]
    _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 2, 2), 1000)
    first = of_type(_talk(ep, gcs, items[0], 2000), "MISSION_REQUEST_INT")
    assert [m.seq for m in first] == [1]
    # A duplicate of item 0 (or the client's resend after our request was lost) is not answered
    # at once: answering every copy would keep a duplicate echoing (PX4 ignores it too) ...
    assert _talk(ep, gcs, items[0], 3000) == []
    # ... the timer asks again: 1 ms round trip -> 100 ms (the lower bound).
    later = [gcs.decode(ep.pump(t)) for t in range(3000, 110_000, 1000)]
    assert [(i, m.seq) for i, r in enumerate(later) for m in r] == [(99, 1)]
    ack1 = of_type(_talk(ep, gcs, items[1], 120_000), "MISSION_ACK")
    ack2 = of_type(_talk(ep, gcs, items[1], 60_000_000), "MISSION_ACK")  # our ACK lost, late
    assert [a.type for a in ack1] == [a.type for a in ack2] == [hgar.MAV_MISSION_ACCEPTED]
    assert len(fw.of_type(UploadPlan)) == 1


@pytest.mark.parametrize(
    ("bad", "expected"),
    [
        (_item(1, hgar.MAV_CMD_DO_DIGICAM_CONTROL, frame=hgar.MAV_FRAME_MISSION),
         hgar.MAV_MISSION_UNSUPPORTED),
        (_item(1, hgar.MAV_CMD_NAV_WAYPOINT, frame=hgar.MAV_FRAME_BODY_FRD, z=5.0),
         hgar.MAV_MISSION_UNSUPPORTED_FRAME),
        (_item(1, hgar.MAV_CMD_NAV_RALLY_POINT, ne=(1.0, 1.0)), hgar.MAV_MISSION_UNSUPPORTED),
    ],
)  # fmt: skip
def test_unsupported_item_aborts_with_its_error_and_keeps_the_old_plan(bad, expected):
    ep, fw, gcs = quiet_setup()
    _upload(ep, gcs, 0, PLANS[MissionType.MISSION])
    fw.commands.clear()
    _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 2, 0), 2_000_000)
    _talk(ep, gcs, PLANS[MissionType.MISSION][0], 2_010_000)
    replies = _talk(ep, gcs, bad, 2_020_000)
    (ack,) = of_type(replies, "MISSION_ACK")
    assert ack.type == expected
    assert texts(replies)
    assert fw.of_type(UploadPlan) == []
    assert len(_download(ep, gcs, 0, 3_000_000)) == 4


def test_plan_refused_by_the_firmware_is_denied_with_its_reason():
    ep, fw, gcs = quiet_setup()
    fw.results[UploadPlan] = CommandResult(Result.DENIED, "Plan refused: armed in mission")
    _, ack = _upload(ep, gcs, 0, PLANS[MissionType.MISSION][:1])
    assert ack.type == hgar.MAV_MISSION_DENIED
    assert _download(ep, gcs, 0) == []


def test_count_zero_and_clear_all_clear_plans():
    ep, fw, gcs = quiet_setup()
    replies = _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 0, 1), 1000)
    assert of_type(replies, "MISSION_ACK")[0].type == hgar.MAV_MISSION_ACCEPTED
    replies = _talk(ep, gcs, hgar.MAVLink_mission_clear_all_message(1, 1, 255), 2000)
    assert of_type(replies, "MISSION_ACK")[0].type == hgar.MAV_MISSION_ACCEPTED
    cleared = [(c.mission_type, c.items) for c in fw.of_type(UploadPlan)]
    assert cleared == [
        (MissionType.FENCE, ()),
        (MissionType.MISSION, ()),
        (MissionType.FENCE, ()),
        (MissionType.RALLY, ()),
    ]


def test_errors_for_bad_requests():
    ep, _fw, gcs = quiet_setup()
    bad_type = _talk(ep, gcs, hgar.MAVLink_mission_count_message(1, 1, 2, 7), 1000)
    assert of_type(bad_type, "MISSION_ACK")[0].type == hgar.MAV_MISSION_UNSUPPORTED
    too_far = _talk(ep, gcs, hgar.MAVLink_mission_request_int_message(1, 1, 3, 0), 2000)
    assert of_type(too_far, "MISSION_ACK")[0].type == hgar.MAV_MISSION_INVALID_SEQUENCE


def test_set_current_and_mission_events():
    ep, fw, gcs = quiet_setup()
    replies = _talk(ep, gcs, hgar.MAVLink_mission_set_current_message(1, 1, 2), 1000)
    assert fw.commands == [SetMissionCurrent(2)]
    assert len(of_type(replies, "MISSION_CURRENT")) == 1
    fw.events += [MissionItemReached(1), MissionCurrentChanged(2)]
    replies = gcs.decode(ep.pump(2000))
    assert [m.seq for m in of_type(replies, "MISSION_ITEM_REACHED")] == [1]
    assert [m.seq for m in of_type(replies, "MISSION_CURRENT")] == [2]
