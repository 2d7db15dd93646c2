"""Telemetry over the endpoint: default rates of docs/mavlink.md 6 measured in the emitted stream,
message intervals, REQUEST_MESSAGE, identity, standard modes, field contents, events, time."""

from __future__ import annotations

import math
from collections import Counter

import pytest

from hgar_fc.firmware.types import Health, LandedState, ModeId, Severity, StatusEvent
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.heartbeat import AUTOPILOTS
from tests.unit.mavlink_helpers import ORIGIN, Gcs, endpoint, of_type, quiet_streams, texts

R_E = 6_378_137.0

DEFAULT_HZ = {  # docs/mavlink.md 6, plus the 1 Hz mirrors of section 5 and MISSION_CURRENT
    "HEARTBEAT": 1,
    "SYS_STATUS": 1,
    "EXTENDED_SYS_STATE": 1,
    "ATTITUDE": 20,
    "ATTITUDE_QUATERNION": 20,
    "LOCAL_POSITION_NED": 10,
    "GLOBAL_POSITION_INT": 10,
    "GPS_RAW_INT": 5,
    "VFR_HUD": 4,
    "BATTERY_STATUS": 1,
    "HOME_POSITION": 0.5,
    "ESC_STATUS": 5,
    "HGAR_STATUS": 10,
    "SYSTEM_TIME": 1,
    "CURRENT_MODE": 0.5,
    "NAMED_VALUE_FLOAT": 10,  # ARM1..ARM4 and PAYLOAD, 2 Hz each (PLD_EST needs >= 2 Hz)
    "MISSION_CURRENT": 1,
}


def _run(ep, gcs, t0_us, seconds, link="default", step_us=1000):
    msgs = []
    for t in range(t0_us, t0_us + round(seconds * 1e6), step_us):
        msgs += gcs.decode(ep.pump(t, link))
    return msgs


def _count(msgs, name):
    return len(of_type(msgs, name))


def _first(msgs, name):
    return of_type(msgs, name)[0]


def test_default_rates_are_honoured_exactly():
    ep, _ = endpoint()
    msgs = _run(ep, Gcs(), 0, 10.0)
    counts = Counter(m.get_type() for m in msgs)
    assert {k: counts[k] for k in DEFAULT_HZ} == {k: round(v * 10) for k, v in DEFAULT_HZ.items()}


def _interval(gcs, msg_id, interval_us):
    return gcs.command_long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)


def _get_interval(ep, gcs, msg_id, t_us):
    ep.receive(gcs.command_long(hgar.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id), t_us)
    replies = gcs.decode(ep.pump(t_us))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_ACCEPTED
    (mi,) = of_type(replies, "MESSAGE_INTERVAL")
    assert mi.message_id == msg_id
    return mi.interval_us


def test_set_get_interval_off_and_default():
    ep, _ = endpoint()
    gcs = Gcs()
    att = hgar.MAVLINK_MSG_ID_ATTITUDE
    assert _get_interval(ep, gcs, att, 0) == 50_000
    # the link was created at 0: asked at 1 ms, the stream sends at once, then on the link's
    # grid, 100, 200, ... 2000 ms (docs/mavlink.md 3.5)
    ep.receive(_interval(gcs, att, 100_000), 1000)
    assert _count(_run(ep, gcs, 1000, 2.0), "ATTITUDE") == 1 + 20
    assert _get_interval(ep, gcs, att, 2_001_000) == 100_000
    ep.receive(_interval(gcs, att, -1), 2_002_000)
    assert _count(_run(ep, gcs, 2_002_000, 1.0), "ATTITUDE") == 0
    assert _get_interval(ep, gcs, att, 3_003_000) == -1
    ep.receive(_interval(gcs, att, 0), 3_004_000)  # at once, then 3.05, 3.10, ... 4.00 s
    assert _count(_run(ep, gcs, 3_004_000, 1.0), "ATTITUDE") == 1 + 20
    assert _get_interval(ep, gcs, att, 4_005_000) == 50_000
    assert _get_interval(ep, gcs, 9999, 4_006_000) == 0  # not available


def test_set_interval_refusals():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    for frame in (_interval(gcs, 9999, 100_000), _interval(gcs, 30, -5), _interval(gcs, 30, -0.5)):
        ep.receive(frame, 1000)
    acks = of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")
    assert [a.result for a in acks] == [hgar.MAV_RESULT_DENIED] * 3


@pytest.mark.parametrize(
    ("sent_us", "held_us"),
    [(1e6 / 3.0, 333_333), (1e6 / 7.0, 142_857), (2.5e5 + 0.5, 250_001), (0.4, 1), (-1.0, -1)],
)
def test_set_interval_rounds_a_non_integer_interval(sent_us, held_us):
    """MAVSDK's set_rate_position(3.0) sends 333333.34 us (float32): accepted and rounded to
    the nearest microsecond, as PX4 does (issue 9 item 2)."""
    ep, _ = endpoint()
    gcs = Gcs()
    pos = hgar.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    ep.receive(_interval(gcs, pos, sent_us), 1000)
    (ack,) = of_type(gcs.decode(ep.pump(1000)), "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_ACCEPTED
    assert _get_interval(ep, gcs, pos, 2000) == held_us


def test_any_producible_message_can_be_streamed():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    ep.receive(_interval(gcs, hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 500_000), 1000)
    # at once (1 ms), then on the link's grid: 0.5, 1.0, ... 3.0 s
    assert _count(_run(ep, gcs, 1000, 3.0), "AUTOPILOT_VERSION") == 1 + 6


def test_streams_asked_for_in_different_ticks_leave_together():
    """docs/mavlink.md 3.5: a stream asked for sends at once, then on its link's grid (multiples
    of its interval since the link was created), so three 50 Hz streams asked for in three
    ticks leave in the same ticks from their second message on, and one pumped late skips the
    points it missed instead of catching up."""
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)  # creates the link at 0
    names = {
        1_000: "ATTITUDE",
        7_000: "LOCAL_POSITION_NED",
        13_000: "VFR_HUD",
    }
    sent_at: dict[str, list[int]] = {n: [] for n in names.values()}
    for t in range(1_000, 200_001, 1_000):
        for asked_at, name in names.items():
            if t == asked_at:
                msg_id = getattr(hgar, f"MAVLINK_MSG_ID_{name}")
                ep.receive(_interval(gcs, msg_id, 20_000), t)
        for m in gcs.decode(ep.pump(t)):
            if m.get_type() in sent_at:
                sent_at[m.get_type()].append(t)
    grid = list(range(20_000, 200_001, 20_000))
    assert sent_at == {name: [asked_at, *grid] for asked_at, name in names.items()}
    # pumped late: nothing between 200 and 265 ms, then one message, back on the grid at 280
    late = [
        t
        for t in (265_000, *range(266_000, 300_001, 1_000))
        for m in gcs.decode(ep.pump(t))
        if m.get_type() == "ATTITUDE"
    ]
    assert late == [265_000, 280_000, 300_000]


def test_intervals_are_per_link():
    ep, _ = endpoint()
    a, b = Gcs(), Gcs(sysid=254)
    ep.receive(_interval(a, hgar.MAVLINK_MSG_ID_ATTITUDE, -1), 0, "a")
    ep.add_link("b")
    msgs_a, msgs_b = [], []
    for t in range(0, 1_000_000, 1000):
        msgs_a += a.decode(ep.pump(t, "a"))
        msgs_b += b.decode(ep.pump(t, "b"))
    assert (_count(msgs_a, "ATTITUDE"), _count(msgs_b, "ATTITUDE")) == (0, 20)


def _request(ep, gcs, msg_id, index=0.0, t_us=1000):
    ep.receive(gcs.command_long(hgar.MAV_CMD_REQUEST_MESSAGE, msg_id, index), t_us)
    return gcs.decode(ep.pump(t_us))


def test_autopilot_version_is_honest_and_px4_acceptable():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    replies = _request(ep, gcs, hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert [m.get_type() for m in replies] == ["COMMAND_ACK", "AUTOPILOT_VERSION"]
    av = replies[1]
    for cap in (
        hgar.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        hgar.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        hgar.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        hgar.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
        hgar.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
        hgar.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT,
        hgar.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
        hgar.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
        hgar.MAV_PROTOCOL_CAPABILITY_FTP,
    ):
        assert av.capabilities & cap
    for absent in (hgar.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT,
                   hgar.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST):  # fmt: skip
        assert not av.capabilities & absent
    major, minor, patch = (
        (av.flight_sw_version >> 24) & 0xFF,
        (av.flight_sw_version >> 16) & 0xFF,
        (av.flight_sw_version >> 8) & 0xFF,
    )
    assert (major, minor, patch) >= (1, 4, 1)  # QGC's PX4 plugin minimum
    assert bytes(av.flight_custom_version).rstrip(b"\0") == b"0.1.0"
    assert av.uid != 0
    other, _ = endpoint()
    again = _request(other, gcs, hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert of_type(again, "AUTOPILOT_VERSION")[0].uid == av.uid  # stable across runs


@pytest.mark.parametrize(
    ("command", "expected"),
    [
        (hgar.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, "AUTOPILOT_VERSION"),
        (hgar.MAV_CMD_REQUEST_PROTOCOL_VERSION, "PROTOCOL_VERSION"),
        (hgar.MAV_CMD_GET_HOME_POSITION, "HOME_POSITION"),
    ],
)
def test_legacy_request_commands(command, expected):
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    ep.receive(gcs.command_long(command, 1), 1000)
    assert [m.get_type() for m in gcs.decode(ep.pump(1000))] == ["COMMAND_ACK", expected]


def test_protocol_version_and_home_on_request():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    pv = _first(_request(ep, gcs, 300), "PROTOCOL_VERSION")
    assert (pv.version, pv.min_version, pv.max_version) == (200, 200, 200)
    home = _first(_request(ep, gcs, hgar.MAVLINK_MSG_ID_HOME_POSITION), "HOME_POSITION")
    assert (home.latitude, home.longitude) == (
        round(ORIGIN.lat_deg * 1e7),
        round(ORIGIN.lon_deg * 1e7),
    )
    assert home.altitude == 488_000
    (ack,) = of_type(_request(ep, gcs, 4321), "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_DENIED


def test_available_modes_all_and_by_index():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    every = of_type(_request(ep, gcs, hgar.MAVLINK_MSG_ID_AVAILABLE_MODES, 0), "AVAILABLE_MODES")
    assert [m.mode_index for m in every] == list(range(1, 9))
    assert {m.number_modes for m in every} == {8}
    names = {m.mode_name: m for m in every}
    assert set(names) == {"Position", "Altitude", "Hold", "Takeoff", "Land", "Return",
                          "Mission", "Offboard"}  # fmt: skip
    assert names["Mission"].custom_mode == (4 << 16) | (4 << 24)
    assert names["Position"].standard_mode == hgar.MAV_STANDARD_MODE_POSITION_HOLD
    (third,) = of_type(_request(ep, gcs, hgar.MAVLINK_MSG_ID_AVAILABLE_MODES, 3), "AVAILABLE_MODES")
    assert third.mode_index == 3 and third.mode_name == every[2].mode_name
    (ack,) = of_type(_request(ep, gcs, hgar.MAVLINK_MSG_ID_AVAILABLE_MODES, 9), "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_DENIED


def test_heartbeat_identity_and_state():
    ep, fw = endpoint()
    gcs = Gcs()
    hb = _first(gcs.decode(ep.pump(0)), "HEARTBEAT")
    assert (hb.type, hb.autopilot, hb.mavlink_version) == (
        hgar.MAV_TYPE_QUADROTOR,
        hgar.MAV_AUTOPILOT_PX4,
        3,
    )
    assert hb.custom_mode == 3 << 16  # POSCTL
    assert hb.base_mode & hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & hgar.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == hgar.MAV_STATE_STANDBY
    fw.snap = fw.snap._replace(armed=True, mode=ModeId.HOLD)
    hb = _first(gcs.decode(ep.pump(1_000_000)), "HEARTBEAT")
    assert hb.base_mode & hgar.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO/LOITER
    assert (hb.type, hb.system_status) == (hgar.MAV_TYPE_QUADROTOR, hgar.MAV_STATE_ACTIVE)
    generic, _ = endpoint(autopilot=AUTOPILOTS["generic"])
    assert _first(gcs.decode(generic.pump(0)), "HEARTBEAT").autopilot == hgar.MAV_AUTOPILOT_GENERIC


def test_field_contents_follow_model_1_4():
    ep, fw = endpoint(epoch_unix_us=1_767_225_600_000_000)
    fw.snap = fw.snap._replace(euler_rad=(0.05, -0.02, 4.0))
    t = 2_345_000
    msgs = gcs_msgs = Gcs().decode(ep.pump(t))
    att = _first(msgs, "ATTITUDE")
    assert att.time_boot_ms == 2345
    assert att.yaw == pytest.approx(4.0 - 2 * math.pi, abs=1e-6)
    gpi = _first(gcs_msgs, "GLOBAL_POSITION_INT")
    lat = ORIGIN.lat_deg + math.degrees(10.0 / R_E)
    lon = ORIGIN.lon_deg + math.degrees(5.0 / (R_E * math.cos(math.radians(ORIGIN.lat_deg))))
    assert (gpi.lat, gpi.lon) == (round(lat * 1e7), round(lon * 1e7))
    assert (gpi.alt, gpi.relative_alt) == (491_000, 3_000)
    assert (gpi.vx, gpi.vy, gpi.vz) == (100, -50, -20)
    assert gpi.hdg == round(100 * math.degrees(4.0)) % 36000
    lpn = _first(msgs, "LOCAL_POSITION_NED")
    assert (lpn.x, lpn.y, lpn.z) == pytest.approx((10.0, 5.0, -3.0))
    gps = _first(msgs, "GPS_RAW_INT")
    assert (gps.time_usec, gps.fix_type, gps.satellites_visible) == (t, 3, 12)
    assert (gps.lat, gps.alt, gps.vel) == (473_978_000, 491_000, round(100 * math.hypot(1, 0.5)))
    sys_status = _first(msgs, "SYS_STATUS")
    assert (sys_status.voltage_battery, sys_status.current_battery) == (24_600, 1250)
    assert sys_status.battery_remaining == 87
    bat = _first(msgs, "BATTERY_STATUS")
    assert bat.voltages[0] == 24_600 and set(bat.voltages[1:]) == {65535}
    assert (bat.current_consumed, bat.charge_state) == (300, hgar.MAV_BATTERY_CHARGE_STATE_OK)
    esc = _first(msgs, "ESC_STATUS")
    assert esc.rpm == [round(w * 60 / (2 * math.pi)) for w in (100, 101, 102, 103)]
    hs = _first(msgs, "HGAR_STATUS")
    assert (hs.configuration, hs.arm_lock) == (hgar.HGAR_CONFIGURATION_AIR, 0b1011)
    assert hs.payload == pytest.approx(0.1)
    nvf = {m.name: m.value for m in of_type(msgs, "NAMED_VALUE_FLOAT")}
    expected_deg = [math.degrees(a) for a in (0.0, 0.1, 0.2, 0.3)]
    assert [nvf[f"ARM{i}"] for i in range(1, 5)] == pytest.approx(expected_deg, abs=1e-4)
    assert nvf["PAYLOAD"] == pytest.approx(0.1)
    vfr = _first(msgs, "VFR_HUD")
    assert (vfr.heading, vfr.throttle) == (round(math.degrees(4.0)), 50)
    assert (vfr.alt, vfr.climb) == pytest.approx((491.0, 0.2))
    st = _first(msgs, "SYSTEM_TIME")
    assert (st.time_unix_usec, st.time_boot_ms) == (1_767_225_600_000_000 + t, 2345)
    mc = _first(msgs, "MISSION_CURRENT")
    assert (mc.total, mc.mission_state) == (65535, hgar.MISSION_STATE_NO_MISSION)
    cm = _first(msgs, "CURRENT_MODE")
    assert (cm.standard_mode, cm.custom_mode) == (hgar.MAV_STANDARD_MODE_POSITION_HOLD, 3 << 16)


def test_health_bits():
    ep, fw = endpoint()
    fw.snap = fw.snap._replace(health=Health(gps_unhealthy=True, battery_low=True), prearm_ok=False)
    msgs = Gcs().decode(ep.pump(0))
    s = _first(msgs, "SYS_STATUS")
    for bit in (hgar.MAV_SYS_STATUS_SENSOR_GPS, hgar.MAV_SYS_STATUS_PREARM_CHECK):
        assert s.onboard_control_sensors_present & bit
        assert s.onboard_control_sensors_enabled & bit
        assert not s.onboard_control_sensors_health & bit
    assert s.onboard_control_sensors_health & hgar.MAV_SYS_STATUS_SENSOR_3D_GYRO
    assert _first(msgs, "BATTERY_STATUS").charge_state == hgar.MAV_BATTERY_CHARGE_STATE_LOW


def test_extended_sys_state_is_also_sent_on_change():
    ep, fw = endpoint()
    gcs = Gcs()
    _run(ep, gcs, 0, 0.3)
    fw.snap = fw.snap._replace(landed_state=LandedState.IN_AIR)
    seen = [
        (t, m.landed_state)
        for t in range(300_000, 1_000_000, 1000)
        for m in of_type(gcs.decode(ep.pump(t)), "EXTENDED_SYS_STATE")
    ]
    assert seen[0][1] == hgar.MAV_LANDED_STATE_IN_AIR
    assert seen[0][0] - 300_000 <= 50_000  # with the next 20 Hz stream, not a second later


def test_status_events_fan_out_and_long_texts_are_chunked():
    ep, fw = endpoint()
    a, b = Gcs(), Gcs(sysid=254)
    quiet_streams(ep, a, link="a")
    quiet_streams(ep, b, link="b")
    long_text = "Transform phase MOVE: arms 1 and 3 following the quintic to 85 deg in 2 s"
    fw.events.append(StatusEvent(Severity.NOTICE, long_text))
    got_a = a.decode(ep.pump(1000, "a"))
    got_b = b.decode(ep.pump(1000, "b"))
    assert texts(got_a) == texts(got_b) == [long_text]
    chunks = of_type(got_a, "STATUSTEXT")
    assert len(chunks) == 2 and chunks[0].id != 0 and [c.chunk_seq for c in chunks] == [0, 1]
    assert {c.severity for c in chunks} == {hgar.MAV_SEVERITY_NOTICE}


def test_timesync_answers_requests_only():
    ep, _ = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    ep.receive(gcs.pack(hgar.MAVLink_timesync_message(0, 123_456_789)), 5_000_000)
    ep.receive(gcs.pack(hgar.MAVLink_timesync_message(42, 1)), 5_000_000)  # a reply: ignored
    (ts,) = of_type(gcs.decode(ep.pump(5_000_000)), "TIMESYNC")
    assert (ts.tc1, ts.ts1) == (5_000_000_000, 123_456_789)


def test_legacy_request_data_stream_is_tolerated():
    ep, _ = endpoint()
    gcs = Gcs()
    ep.receive(gcs.pack(hgar.MAVLink_request_data_stream_message(1, 1, 0, 4, 1)), 0)
    ep.receive(gcs.command_long(hgar.MAV_CMD_COMPONENT_ARM_DISARM, 1), 0)
    msgs = _run(ep, gcs, 0, 1.0)
    assert _count(msgs, "ATTITUDE") == 20  # rates are per message here, as in PX4
    assert len(of_type(msgs, "COMMAND_ACK")) == 1
    assert ep.stats.handler_errors == 0


def test_pump_at_1khz_snapshots_only_when_due():
    """What keeps the 1 kHz pump cheap: the snapshot is taken only at due instants (the cost
    itself is a benchmark figure, tools/bench.py, not a timed test)."""
    ep, fw = endpoint()
    for t in range(0, 10_000 * 1000, 1000):
        ep.pump(t)
    # 20 distinct due instants per second with the default table (all rates divide 20 Hz).
    assert fw.snapshot_calls <= 10 * 20 + 1


@pytest.mark.parametrize(
    ("count", "active", "finished", "state"),
    [
        (0, False, False, hgar.MISSION_STATE_NO_MISSION),
        (4, False, False, hgar.MISSION_STATE_NOT_STARTED),
        (4, True, False, hgar.MISSION_STATE_ACTIVE),
        (4, False, True, hgar.MISSION_STATE_COMPLETE),
    ],
)
def test_mission_current_state(count, active, finished, state):
    """MAVSDK's is_mission_finished is true only on COMPLETE (issue 9 item 1)."""
    ep, fw = endpoint()
    fw.snap = fw.snap._replace(
        mission_count=count,
        mission_current_seq=3 if count else 0,
        mission_active=active,
        mission_finished=finished,
    )
    mc = _first(Gcs().decode(ep.pump(0)), "MISSION_CURRENT")
    assert mc.mission_state == state
    assert mc.total == (count if count else 65535)


def test_no_fence_is_reported_and_none_is_breached():
    """MAVProxy says "fence breach" when the GEOFENCE health bit is clear (issue 9 item 5)."""
    ep, _ = endpoint()
    s = _first(Gcs().decode(ep.pump(0)), "SYS_STATUS")
    fence = hgar.MAV_SYS_STATUS_GEOFENCE
    assert not s.onboard_control_sensors_present & fence
    assert not s.onboard_control_sensors_enabled & fence
    assert s.onboard_control_sensors_health & fence
