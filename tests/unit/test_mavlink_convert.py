"""Wire units both ways (docs/model.md 1.4), PX4 mode words, MISSION_ITEM_INT <-> MissionItem."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.firmware.plans import ALLOWED_KINDS
from hgar_fc.firmware.types import (
    Configuration,
    GeoOrigin,
    MissionItem,
    MissionItemKind,
    MissionType,
    ModeId,
)
from hgar_fc.mavlink import convert as cv
from hgar_fc.mavlink.convert import MissionRefusal, MissionResult, Refusal
from hgar_fc.mavlink.dialect import hgar as mav

ZURICH = GeoOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
EQUATOR = GeoOrigin(lat_deg=0.0, lon_deg=0.0, alt_amsl_m=0.0)
SIXTY = GeoOrigin(lat_deg=60.0, lon_deg=10.0, alt_amsl_m=100.0)
R_E = 6_378_137.0
K = MissionItemKind
MT = MissionType

F_GLOBAL, F_LOCAL, F_MISSION, F_REL, F_GLOBAL_INT, F_REL_INT = 0, 1, 2, 3, 5, 6  # MAV_FRAME
CMD = {  # MAV_CMD ids from common.xml, and the dialect's HGAR ids
    "WAYPOINT": 16, "LOITER_TIME": 19, "RTL": 20, "LAND": 21, "TAKEOFF": 22, "DELAY": 93,
    "CHANGE_SPEED": 178, "GRIPPER": 211, "FENCE_INC": 5001, "FENCE_EXC": 5002,
    "CIRCLE_INC": 5003, "CIRCLE_EXC": 5004, "RALLY": 5100, "TRANSFORM": 31050, "PAYLOAD": 31051,
}  # fmt: skip

small_m = st.floats(-5000.0, 5000.0, allow_nan=False)
any_float = st.floats(allow_nan=True, allow_infinity=True, width=32)
any_i32 = st.integers(-(2**31), 2**31 - 1)


# ----------------------------------------------------------------------------- position


def test_flat_earth_closed_forms() -> None:
    # 1 mrad of arc north is 6378.137 m; at the equator 1e-3 deg east is 111.3195 m.
    assert cv.ned_to_lat_lon_e7(R_E * 1e-3, 0.0, EQUATOR) == (round(math.degrees(1e-3) * 1e7), 0)
    assert cv.ned_to_lat_lon_e7(0.0, 111.3195, EQUATOR) == (0, 10000)
    # at 60 deg N a degree of longitude is half as long: 1 km east = 0.0179663 deg.
    lat, lon = cv.ned_to_lat_lon_e7(0.0, 1000.0, SIXTY)
    assert lat == 600_000_000 and abs(lon - 100_179_663) <= 1


def test_altitudes() -> None:
    assert cv.alt_amsl_mm(-10.5, ZURICH) == 498_500
    assert cv.relative_alt_mm(-10.5) == 10_500
    assert cv.alt_amsl_m(-10.5, ZURICH) == 498.5
    assert cv.amsl_m_to_down_m(498.5, ZURICH) == -10.5
    assert cv.relative_alt_m_to_down_m(10.5) == -10.5
    assert cv.alt_amsl_mm(math.nan, ZURICH) == cv.INT32_MAX


@settings(max_examples=200, deadline=None)
@given(small_m, small_m)
def test_ned_lat_lon_round_trip(north: float, east: float) -> None:
    lat_e7, lon_e7 = cv.ned_to_lat_lon_e7(north, east, ZURICH)
    n2, e2 = cv.lat_lon_e7_to_ned(lat_e7, lon_e7, ZURICH)
    # one degE7 step is 1.1 cm of latitude and 0.75 cm of longitude here
    assert abs(n2 - north) <= 0.0056 and abs(e2 - east) <= 0.0038
    assert cv.ned_to_lat_lon_e7(n2, e2, ZURICH) == (lat_e7, lon_e7)
    lat, lon = cv.ned_to_lat_lon_deg(north, east, ZURICH)
    assert cv.lat_lon_deg_to_ned(lat, lon, ZURICH) == pytest.approx((north, east), abs=1e-6)


def test_velocity_units() -> None:
    assert cv.m_s_to_cm_s(1.234) == 123 and cv.m_s_to_cm_s(-0.5) == -50
    assert cv.m_s_to_cm_s(400.0) == 32767 and cv.m_s_to_cm_s(-400.0) == -32768
    assert cv.m_s_to_cm_s(math.nan) == 0
    assert cv.m_s_to_cm_s_u16(3.21) == 321 and cv.m_s_to_cm_s_u16(math.nan) == 65535
    assert cv.cm_s_to_m_s(123) == pytest.approx(1.23)
    assert cv.m_to_cm_u16(0.85) == 85 and cv.m_to_cm_u16(-1.0) == 0
    assert cv.m_to_cm_u16(1e6) == 65535 and cv.m_to_mm(1.2345) == 1234


# ----------------------------------------------------------------------------- angles


def test_heading_cdeg() -> None:
    assert cv.heading_cdeg(0.0) == 0
    assert cv.heading_cdeg(-math.pi / 2) == 27000
    assert cv.heading_cdeg(math.radians(359.996)) == 0  # rounds to 36000, wraps
    assert cv.heading_cdeg(0.1234) == 707  # 7.0703 deg
    assert cv.heading_cdeg(math.nan) == 65535 and cv.heading_cdeg(math.inf) == 65535
    assert cv.heading_deg(-math.pi / 2) == 270


@given(st.floats(-1e4, 1e4))
def test_headings_are_in_range(angle: float) -> None:
    assert 0 <= cv.heading_cdeg(angle) < 36000
    assert 0 <= cv.heading_deg(angle) < 360


def test_angle_units() -> None:
    assert cv.rad_to_deg(math.pi) == pytest.approx(180.0)
    assert cv.deg_to_rad(90.0) == pytest.approx(math.pi / 2)
    assert cv.rad_to_cdeg(-math.pi) == -18000
    assert cv.cdeg_to_rad(9000) == pytest.approx(math.pi / 2)
    assert cv.deg_to_e7(47.397742) == 473977420 and cv.e7_to_deg(85455940) == 8.545594


# ----------------------------------------------------------------------------- rotors, battery


def test_rotor_rpm_is_the_model_rad_s_in_rev_per_min() -> None:
    assert cv.rotor_rad_s_to_rpm(2 * math.pi) == 60
    # docs/model.md 3.4: omega_max 141.3 rad/s = 1349 rpm
    assert cv.rotor_rad_s_to_rpm(141.3) == 1349
    assert cv.rotor_rad_s_to_rpm(math.nan) == 0


def test_battery_units() -> None:
    assert cv.volts_to_mv(16.8) == 16800 and cv.volts_to_mv(math.nan) == 65535
    assert cv.volts_to_mv(100.0) == 65534  # 65535 would mean "not provided"
    assert cv.amps_to_ca(12.5) == 1250 and cv.amps_to_ca(math.nan) == -1
    assert cv.ah_to_mah(1.2345) == 1234 and cv.ah_to_mah(math.nan) == -1
    assert cv.remaining_percent(0.456) == 46 and cv.remaining_percent(1.2) == 100
    assert cv.remaining_percent(-0.1) == 0 and cv.remaining_percent(math.nan) == -1
    assert cv.celsius_to_cdegc(25.37) == 2537 and cv.celsius_to_cdegc(math.nan) == 32767
    assert cv.pa_to_hpa(101325.0) == pytest.approx(1013.25)


def test_time_and_arm_bits() -> None:
    assert cv.time_boot_ms(1_234_567) == 1234
    assert cv.time_boot_ms((2**32 + 5) * 1000) == 5
    assert cv.us_to_ns(7) == 7000 and cv.ns_to_us(7999) == 7
    assert cv.arm_lock_bits((True, False, True, False)) == 0b0101
    for bits in range(16):
        assert cv.arm_lock_bits(cv.arm_locked_from_bits(bits)) == bits


# ----------------------------------------------------------------------------- modes

# (main, sub) from PX4 px4_custom_mode.h: ALTCTL 2, POSCTL 3, AUTO 4, OFFBOARD 6; AUTO sub
# TAKEOFF 2, LOITER 3, MISSION 4, RTL 5, LAND 6. pymavlink's own PX4 names for the same words.
PX4 = {
    ModeId.POSITION: (3, 0, "POSCTL"), ModeId.ALTITUDE: (2, 0, "ALTCTL"),
    ModeId.HOLD: (4, 3, "LOITER"), ModeId.TAKEOFF: (4, 2, "TAKEOFF"), ModeId.LAND: (4, 6, "LAND"),
    ModeId.RETURN: (4, 5, "RTL"), ModeId.MISSION: (4, 4, "MISSION"),
    ModeId.OFFBOARD: (6, 0, "OFFBOARD"),
}  # fmt: skip
# MAV_MODE_FLAG: CUSTOM 1, AUTO 4, GUIDED 8, STABILIZE 16, MANUAL_INPUT 64, SAFETY_ARMED 128; the
# sets PX4's get_mavlink_navigation_mode uses. MAV_STANDARD_MODE as PX4 standard_modes.hpp.
BASE = {ModeId.POSITION: 1 | 64 | 16 | 8, ModeId.ALTITUDE: 1 | 64 | 16}
STANDARD = {
    ModeId.POSITION: 1, ModeId.ALTITUDE: 4, ModeId.HOLD: 0, ModeId.TAKEOFF: 8, ModeId.LAND: 7,
    ModeId.RETURN: 5, ModeId.MISSION: 6, ModeId.OFFBOARD: 0,
}  # fmt: skip


@pytest.mark.parametrize("mode", list(ModeId))
def test_custom_mode_words(mode: ModeId) -> None:
    from pymavlink import mavutil

    main, sub, px4_name = PX4[mode]
    word = cv.custom_mode_of(mode)
    assert word == main * 65536 + sub * 16777216
    assert cv.px4_main_sub(word) == (main, sub)
    assert mavutil.interpret_px4_mode(cv.base_mode(mode, False), word) == px4_name
    assert mavutil.px4_map[px4_name][1:] == (main, sub)
    assert cv.mode_from_custom_mode(word) is mode
    assert cv.mode_from_px4(float(main), float(sub)) is mode
    assert cv.mode_from_set_mode(cv.base_mode(mode, True), word) is mode
    assert cv.mode_from_do_set_mode(1.0, float(main), float(sub)) is mode
    assert cv.standard_mode_of(mode) == STANDARD[mode]
    if STANDARD[mode]:
        assert cv.mode_from_standard_mode(float(STANDARD[mode])) is mode


@pytest.mark.parametrize("mode", list(ModeId))
def test_base_mode_flags(mode: ModeId) -> None:
    expected = BASE.get(mode, 1 | 4 | 16 | 8)
    assert cv.base_mode(mode, armed=False) == expected
    assert cv.base_mode(mode, armed=True) == expected | 128


def test_mode_table_fits_available_modes() -> None:
    assert [w.mode for w in cv.MODE_TABLE] == list(ModeId)
    assert len({w.custom_mode for w in cv.MODE_TABLE}) == len(cv.MODE_TABLE)
    assert all(0 < len(w.name) <= 34 and w.name.isascii() for w in cv.MODE_TABLE)
    assert cv.mode_name(ModeId.RETURN) == "Return"


def test_non_auto_sub_mode_is_ignored_like_px4() -> None:
    assert cv.mode_from_px4(3.0, 7.0) is ModeId.POSITION
    assert cv.mode_from_do_set_mode(1.0, 4.0, math.nan) == Refusal(
        "PX4 mode AUTO/sub 0 is not supported by HGAR"
    )


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: cv.mode_from_custom_mode(cv.px4_custom_mode(1)), "MANUAL"),
        (lambda: cv.mode_from_custom_mode(cv.px4_custom_mode(4, 1)), "AUTO/READY"),
        (lambda: cv.mode_from_custom_mode(cv.px4_custom_mode(99)), "main 99"),
        (lambda: cv.mode_from_set_mode(0, cv.px4_custom_mode(3)), "custom mode"),
        (lambda: cv.mode_from_set_mode(1, math.nan), "uint32"),
        (lambda: cv.mode_from_do_set_mode(math.nan, 3.0, 0.0), "base mode"),
        (lambda: cv.mode_from_do_set_mode(216.0, 3.0, 0.0), "PX4 modes"),
        (lambda: cv.mode_from_px4(3.5, 0.0), "integer"),
        (lambda: cv.mode_from_standard_mode(2.0), "standard mode 2"),
        (lambda: cv.mode_from_standard_mode(-1.0), "integer"),
    ],
)
def test_unsupported_modes_are_refused_with_a_reason(call, needle: str) -> None:
    result = call()
    assert isinstance(result, Refusal) and needle in result.reason


def test_mav_state() -> None:
    assert cv.mav_state(armed=False, failsafe_active=False) == 3  # STANDBY
    assert cv.mav_state(armed=False, failsafe_active=True) == 3
    assert cv.mav_state(armed=True, failsafe_active=False) == 4  # ACTIVE
    assert cv.mav_state(armed=True, failsafe_active=True) == 5  # CRITICAL


def test_transform_target() -> None:
    assert cv.transform_target(1.0) is Configuration.GROUND
    assert cv.transform_target(2.0) is Configuration.AIR
    assert isinstance(cv.transform_target(3.0), Refusal)
    assert isinstance(cv.transform_target(math.nan), Refusal)


# ----------------------------------------------------------------------------- missions


def _wire(command: str, *params: float, frame: int = F_MISSION, x: int = 0, y: int = 0,
          z: float = 0.0, mission_type: int = MT.MISSION, seq: int = 0):  # fmt: skip
    p = (*params, 0.0, 0.0, 0.0, 0.0)[:4]
    return cv.mission_item_from_wire(
        seq, frame, CMD[command], *p, x, y, z, ZURICH, mission_type=mission_type
    )


def test_mission_results_equal_mav_mission_result() -> None:
    # MAV_MISSION_RESULT in common.xml
    assert MissionResult.ACCEPTED == 0 and MissionResult.UNSUPPORTED_FRAME == 2
    assert MissionResult.UNSUPPORTED == 3 and MissionResult.INVALID_PARAM1 == 6
    assert MissionResult.INVALID_PARAM5_X == 10 and MissionResult.INVALID_PARAM7 == 12


def test_every_kind_has_a_command() -> None:
    assert set(cv.MISSION_COMMANDS) == set(MissionItemKind)
    assert cv.MISSION_COMMANDS[K.TRANSFORM] == 31050 and cv.MISSION_COMMANDS[K.WAYPOINT] == 16


def test_waypoint_global_relative_alt() -> None:
    lat, lon = cv.ned_to_lat_lon_e7(120.0, -35.0, ZURICH)
    item = _wire("WAYPOINT", 5.0, 0.5, 0.0, 90.0, frame=F_REL_INT, x=lat, y=lon, z=10.0, seq=4)
    assert isinstance(item, MissionItem)
    assert item.kind is K.WAYPOINT and item.seq == 4 and item.value == 5.0
    assert item.pos_ned_m == pytest.approx((120.0, -35.0, -10.0), abs=0.006)
    assert item.yaw_rad == pytest.approx(math.pi / 2)
    back = cv.mission_item_to_wire(item, ZURICH)
    assert (back.frame, back.command, back.seq, back.x, back.y) == (F_REL_INT, 16, 4, lat, lon)
    assert (back.z, back.param1, back.param4, back.autocontinue) == (10.0, 5.0, 90.0, 1)
    assert back.mission_type == MT.MISSION


@pytest.mark.parametrize(
    ("frame", "z", "down"), [(F_GLOBAL, 498.0, -10.0), (F_GLOBAL_INT, 478.0, 10.0),
                             (F_REL, 3.0, -3.0), (F_REL_INT, 3.0, -3.0)]
)  # fmt: skip
def test_global_frames_altitude_reference(frame: int, z: float, down: float) -> None:
    lat, lon = cv.ned_to_lat_lon_e7(0.0, 0.0, ZURICH)
    item = _wire("WAYPOINT", frame=frame, x=lat, y=lon, z=z)
    assert item.pos_ned_m[2] == pytest.approx(down)


def test_local_ned_frame_scales_xy_by_1e4() -> None:
    item = _wire("WAYPOINT", frame=F_LOCAL, x=12345, y=-20000, z=-4.0)
    assert item.pos_ned_m == pytest.approx((1.2345, -2.0, -4.0))


@pytest.mark.parametrize(
    ("args", "kwargs", "result", "needle"),
    [
        (("WAYPOINT",), {"frame": F_MISSION, "x": 1, "y": 1}, MissionResult.UNSUPPORTED_FRAME,
         "MISSION"),
        (("WAYPOINT",), {"frame": 10, "x": 1, "y": 1}, MissionResult.UNSUPPORTED_FRAME,
         "TERRAIN"),
        (("RTL",), {"frame": 4}, MissionResult.UNSUPPORTED_FRAME, "LOCAL_ENU"),
        (("WAYPOINT",), {"frame": F_REL, "x": 0, "y": 0}, MissionResult.INVALID_PARAM5_X,
         "needs a position"),
        (("WAYPOINT",), {"frame": F_REL, "x": 910_000_000, "y": 1}, MissionResult.INVALID_PARAM5_X,
         "latitude"),
        (("WAYPOINT",), {"frame": F_REL, "x": 1, "y": 1_810_000_000},
         MissionResult.INVALID_PARAM6_Y, "longitude"),
        (("WAYPOINT",), {"frame": F_REL, "x": 1, "y": 1, "z": math.nan},
         MissionResult.INVALID_PARAM7, "altitude"),
        (("WAYPOINT", -1.0), {"frame": F_REL, "x": 1, "y": 1}, MissionResult.INVALID_PARAM1,
         "hold"),
        (("TRANSFORM", 3.0), {}, MissionResult.INVALID_PARAM1, "transform target"),
        (("PAYLOAD", math.inf), {}, MissionResult.INVALID_PARAM1, "payload"),
        (("GRIPPER", 1.0, 2.0), {}, MissionResult.INVALID_PARAM2, "gripper action"),
        (("CHANGE_SPEED", 1.0, -1.0), {}, MissionResult.INVALID_PARAM2, "speed"),
        (("CHANGE_SPEED", 2.0, 3.0), {}, MissionResult.INVALID_PARAM1, "speed type"),
        (("DELAY", -1.0), {}, MissionResult.INVALID_PARAM1, "time-of-day"),
        (("LOITER_TIME", math.nan), {"frame": F_REL}, MissionResult.INVALID_PARAM1, "loiter"),
        (("FENCE_INC", 2.0), {"frame": F_GLOBAL, "x": 1, "y": 1, "mission_type": MT.FENCE},
         MissionResult.INVALID_PARAM1, "vertex count"),
        (("CIRCLE_EXC", 0.0), {"frame": F_GLOBAL, "x": 1, "y": 1, "mission_type": MT.FENCE},
         MissionResult.INVALID_PARAM1, "radius"),
        (("FENCE_INC", 4.0), {"frame": F_GLOBAL, "x": 1, "y": 1}, MissionResult.UNSUPPORTED,
         "mission plan"),
        (("WAYPOINT",), {"frame": F_REL, "x": 1, "y": 1, "mission_type": MT.RALLY},
         MissionResult.UNSUPPORTED, "rally plan"),
    ],
)  # fmt: skip
def test_bad_items_are_refused_with_the_right_result(args, kwargs, result, needle) -> None:
    refusal = _wire(*args, **kwargs)
    assert isinstance(refusal, MissionRefusal)
    assert refusal.result is result and needle in refusal.reason


def test_unsupported_command_names_itself() -> None:
    refusal = cv.mission_item_from_wire(0, F_REL, 17, 0, 0, 0, 0, 1, 1, 5.0, ZURICH)
    assert refusal == MissionRefusal(
        MissionResult.UNSUPPORTED, "MAV_CMD_NAV_LOITER_UNLIM is not supported in plans"
    )
    assert (
        "command 65000"
        in cv.mission_item_from_wire(0, 2, 65000, 0, 0, 0, 0, 0, 0, 0, ZURICH).reason
    )


def test_optional_positions() -> None:
    land = _wire("LAND", 0.0, 0.0, 0.0, math.nan, frame=F_REL, x=0, y=0, z=0.0)
    assert land.kind is K.LAND and land.pos_ned_m is None and land.yaw_rad is None
    land_wire = cv.mission_item_to_wire(land, ZURICH)
    assert (land_wire.frame, land_wire.x, land_wire.y) == (F_REL_INT, 0, 0)
    takeoff = _wire("TAKEOFF", 0.0, 0.0, 0.0, math.nan, frame=F_REL, z=15.0)
    assert takeoff.pos_ned_m == (0.0, 0.0, -15.0)  # altitude kept, horizontal = home
    default_alt = _wire("TAKEOFF", frame=F_REL, z=math.nan)
    assert default_alt.pos_ned_m is None  # MIS_TAKEOFF_ALT
    assert math.isnan(cv.mission_item_to_wire(default_alt, ZURICH).z)
    loiter = _wire("LOITER_TIME", 30.0, frame=F_REL_INT, x=cv.INT32_MAX, y=cv.INT32_MAX, z=5.0)
    assert loiter.pos_ned_m is None and loiter.value == 30.0


def test_fence_vertex_ignores_altitude() -> None:
    lat, lon = cv.ned_to_lat_lon_e7(50.0, 50.0, ZURICH)
    vertex = _wire("FENCE_INC", 4.0, frame=F_GLOBAL, x=lat, y=lon, z=0.0, mission_type=MT.FENCE)
    assert vertex.vertex_count == 4 and vertex.pos_ned_m[2] == 0.0
    assert vertex.pos_ned_m[:2] == pytest.approx((50.0, 50.0), abs=0.006)


def test_mission_type_wire_value() -> None:
    rally = _wire("RALLY", frame=F_REL, x=1, y=1, z=8.0, mission_type=MT.RALLY)
    assert cv.mission_item_to_wire(rally, ZURICH).mission_type == MT.RALLY


def _items() -> list[MissionItem]:
    p = (30.0, -12.0, -6.0)
    return [
        MissionItem(0, K.WAYPOINT, p, value=2.0, yaw_rad=-1.0),
        MissionItem(1, K.WAYPOINT, p, value=0.0, yaw_rad=None, autocontinue=False),
        MissionItem(2, K.TAKEOFF, (0.0, 0.0, -5.0), yaw_rad=0.5),
        MissionItem(3, K.LAND, p),
        MissionItem(4, K.LAND, None),
        MissionItem(5, K.RETURN_TO_LAUNCH),
        MissionItem(6, K.LOITER_TIME, p, value=12.0),
        MissionItem(7, K.DELAY, value=3.5),
        MissionItem(8, K.CHANGE_SPEED, value=1.5),
        MissionItem(9, K.GRIPPER, value=1.0),
        MissionItem(10, K.GRIPPER, value=0.0),
        MissionItem(11, K.TRANSFORM, value=float(Configuration.GROUND)),
        MissionItem(12, K.SET_PAYLOAD, value=0.2),
        MissionItem(0, K.FENCE_POLYGON_INCLUSION, (10.0, 10.0, 0.0), vertex_count=3),
        MissionItem(1, K.FENCE_POLYGON_EXCLUSION, (-10.0, 10.0, 0.0), vertex_count=5),
        MissionItem(2, K.FENCE_CIRCLE_INCLUSION, (0.0, 0.0, 0.0), value=150.0),
        MissionItem(3, K.FENCE_CIRCLE_EXCLUSION, (40.0, 0.0, 0.0), value=7.5),
        MissionItem(0, K.RALLY_POINT, (-20.0, 5.0, -15.0)),
    ]


@pytest.mark.parametrize("item", _items(), ids=lambda i: f"{i.kind.name}-{i.seq}")
def test_item_round_trip(item: MissionItem) -> None:
    wire = cv.mission_item_to_wire(item, ZURICH)
    back = cv.mission_item_from_wire(
        wire.seq, wire.frame, wire.command, wire.param1, wire.param2, wire.param3, wire.param4,
        wire.x, wire.y, wire.z, ZURICH, autocontinue=wire.autocontinue,
        mission_type=wire.mission_type,
    )  # fmt: skip
    assert isinstance(back, MissionItem), back
    assert (back.seq, back.kind, back.value, back.vertex_count, back.autocontinue) == (
        item.seq, item.kind, pytest.approx(item.value), item.vertex_count, item.autocontinue
    )  # fmt: skip
    if item.pos_ned_m is None:
        assert back.pos_ned_m is None
    else:
        assert back.pos_ned_m == pytest.approx(item.pos_ned_m, abs=0.006)
    assert (back.yaw_rad is None) == (item.yaw_rad is None)
    if item.yaw_rad is not None:
        assert back.yaw_rad == pytest.approx(item.yaw_rad)
    assert item.kind in ALLOWED_KINDS[MT(wire.mission_type)]


@settings(max_examples=300, deadline=None)
@given(
    frame=st.integers(0, 20),
    command=st.sampled_from([*CMD.values(), 17, 0, 65535]),
    params=st.tuples(any_float, any_float, any_float, any_float),
    x=any_i32,
    y=any_i32,
    z=any_float,
    mission_type=st.integers(0, 3),
)
def test_any_wire_input_gives_an_item_or_a_reason(frame, command, params, x, y, z, mission_type):
    out = cv.mission_item_from_wire(
        0, frame, command, *params, x, y, z, ZURICH, mission_type=mission_type
    )
    if isinstance(out, MissionRefusal):
        assert out.reason and out.result is not MissionResult.ACCEPTED
        return
    # what is accepted is storable: the firmware plan store needs finite numbers
    assert math.isfinite(out.value)
    assert out.pos_ned_m is None or all(math.isfinite(v) for v in out.pos_ned_m)
    assert out.kind in ALLOWED_KINDS[MT(mission_type)]


def test_percent_and_manual_axis() -> None:
    assert cv.percent(0.424) == 42 and cv.percent(1.7) == 100
    assert cv.percent(-0.2) == 0 and cv.percent(math.nan) == 0
    assert cv.manual_axis_to_unit(500, 0.0) == 0.5
    assert cv.manual_axis_to_unit(-2000, 0.0) == -1.0
    assert cv.manual_axis_to_unit(cv.INT16_MAX, 0.5) == 0.5


@pytest.mark.parametrize(
    ("frame", "x", "y", "wire"),
    [
        (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, 47.3977432, 8.5455938, (473977432, 85455938)),
        (mav.MAV_FRAME_GLOBAL, -33.5, 151.25, (-335000000, 1512500000)),
        (mav.MAV_FRAME_LOCAL_NED, 12.3456, -0.5, (123456, -5000)),
        (mav.MAV_FRAME_MISSION, 3.0, -2.0, (3, -2)),
    ],
)
def test_float_mission_xy_converts_both_ways(frame, x, y, wire):
    """MISSION_ITEM x, y (degrees / metres / params 5, 6) <-> MISSION_ITEM_INT x, y."""
    assert cv.wire_xy_from_float(frame, x, y) == wire
    assert cv.float_xy_of_wire(frame, *wire) == pytest.approx((x, y), abs=1e-9)


@pytest.mark.parametrize(
    ("x", "y", "result"),
    [
        (math.nan, 0.0, MissionResult.INVALID_PARAM5_X),
        (0.0, math.inf, MissionResult.INVALID_PARAM6_Y),
        (1e9, 0.0, MissionResult.INVALID_PARAM5_X),
    ],
)
def test_float_mission_xy_refusals(x, y, result):
    refusal = cv.wire_xy_from_float(mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, x, y)
    assert isinstance(refusal, MissionRefusal) and refusal.result is result
