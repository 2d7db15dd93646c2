"""The viewer's vehicle state from wire frames: each message packed as the vehicle sends it,
parsed, fed to a Fleet; the fields must be the SI values the frame carries (docs/mavlink.md 5.3,
6.2)."""

from __future__ import annotations

import math

import pytest

from hgar_view.dialect import hgar
from hgar_view.panel import status_markdown, status_rows, texts_markdown
from hgar_view.telemetry import Fleet, px4_mode_name

VEHICLE = (1, 1)
GCS = (255, 190)


def frames(src: tuple[int, int], *msgs: object) -> list[object]:
    """Pack with the sender's ids and parse back, as the viewer receives them."""
    tx = hgar.MAVLink(None, *src)
    rx = hgar.MAVLink(None)
    out = []
    for m in msgs:
        out.extend(rx.parse_buffer(m.pack(tx)) or ())  # type: ignore[attr-defined]
    return out


def heartbeat(mav_type=hgar.MAV_TYPE_QUADROTOR, autopilot=hgar.MAV_AUTOPILOT_PX4, base=0, cm=0):
    return hgar.MAVLink_heartbeat_message(mav_type, autopilot, base, cm, hgar.MAV_STATE_STANDBY, 3)


def hgar_status(t_ms=1500, configuration=1, angles=(1.48, 1.48, 1.48, 1.48), omega=(0, 0, 0, 0)):
    return hgar.MAVLink_hgar_status_message(
        t_ms, configuration, 9, 100, angles, (0.0,) * 4, 0b1111, omega, 0.2, 1, (0.03, 0, 0), 1
    )


def fed(*msgs: object, src=VEHICLE, fleet: Fleet | None = None) -> Fleet:
    fleet = fleet or Fleet()
    for m in frames(src, *msgs):
        fleet.feed(m, 10.0)
    return fleet


def test_a_vehicle_appears_with_its_heartbeat_and_a_gcs_does_not() -> None:
    fleet = fed(heartbeat(hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID), src=GCS)
    assert fleet.tracks == {}
    fleet = fed(hgar_status(), src=(7, 1))  # no heartbeat yet: ignored
    assert fleet.tracks == {}
    fleet = fed(heartbeat(), src=(7, 1))
    assert list(fleet.tracks) == [7]


@pytest.mark.parametrize(
    ("custom_mode", "name"),
    [(196608, "Position"), (131072, "Altitude"), (50593792, "Hold"), (33816576, "Takeoff"),
     (100925440, "Land"), (84148224, "Return"), (67371008, "Mission"), (393216, "Offboard")],
)  # fmt: skip
def test_px4_modes_by_the_wire_table(custom_mode: int, name: str) -> None:
    """The custom_mode words of docs/mavlink.md 4.1."""
    assert px4_mode_name(custom_mode) == name
    base = hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | hgar.MAV_MODE_FLAG_SAFETY_ARMED
    track = fed(heartbeat(base=base, cm=custom_mode)).tracks[1]
    assert track.mode == name and track.armed


def test_hgar_status_fields() -> None:
    track = fed(heartbeat(), hgar_status(omega=(10.0, 20.0, 30.0, 40.0))).tracks[1]
    assert track.configuration_name == "GROUND"
    assert track.transform_phase_name == "DONE"
    assert track.transform_progress_pct == 100
    assert track.arm_angle_rad == pytest.approx((1.48,) * 4, abs=1e-6)
    assert track.rotor_rad_s == pytest.approx((10.0, 20.0, 30.0, 40.0))
    assert track.payload_kg == pytest.approx(0.2)
    assert track.payload_by_source_kg == {1: pytest.approx(0.2)}  # GRIPPER
    assert track.gripper_closed
    assert track.t_boot_s == pytest.approx(1.5)
    assert list(track.plots.hgar_t_s) == [pytest.approx(1.5)]


def test_position_attitude_battery_landed_home() -> None:
    track = fed(
        heartbeat(),
        hgar.MAVLink_local_position_ned_message(2000, 1.0, 2.0, -3.0, 0.3, 0.4, -0.5),
        hgar.MAVLink_attitude_quaternion_message(2000, 0.0, 0.0, 0.0, 1.0, 0, 0, 0, (0,) * 4),
        hgar.MAVLink_battery_status_message(
            0, 0, 0, 0, (24800,) + (65535,) * 9, 250, 100, -1, 87, 0, 0, (0,) * 4, 0, 0
        ),
        hgar.MAVLink_extended_sys_state_message(0, hgar.MAV_LANDED_STATE_IN_AIR),
        hgar.MAVLink_home_position_message(
            473977420, 85455940, 488000, 0.0, 0.0, 0.0, (1, 0, 0, 0), 0, 0, 0, 0
        ),
    ).tracks[1]
    assert track.pos_ned_m == pytest.approx((1.0, 2.0, -3.0))
    assert track.altitude_m == pytest.approx(3.0)
    assert track.ground_speed_m_s == pytest.approx(0.5)
    assert track.climb_m_s == pytest.approx(0.5)
    assert track.q_body_ned == pytest.approx((0.0, 0.0, 0.0, 1.0))
    assert (track.battery_v, track.battery_a, track.battery_pct) == (
        pytest.approx(24.8),
        pytest.approx(2.5),
        87,
    )
    assert track.landed_state_name == "IN_AIR"
    assert track.home is not None and track.home.lat_deg == pytest.approx(47.397742)


def test_euler_attitude_only_without_quaternion() -> None:
    yaw = math.radians(90.0)
    track = fed(heartbeat(), hgar.MAVLink_attitude_message(0, 0.0, 0.0, yaw, 0, 0, 0)).tracks[1]
    assert track.q_body_ned == pytest.approx((math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)))


def test_trail_grows_with_motion_only() -> None:
    msgs = [heartbeat()]
    for k in range(10):
        msgs.append(hgar.MAVLink_local_position_ned_message(k * 100, 0.0, 0.0, 0.0, 0, 0, 0))
    for k in range(5):
        msgs.append(hgar.MAVLink_local_position_ned_message(1000 + k, 0.1 * k, 0.0, 0.0, 0, 0, 0))
    track = fed(*msgs).tracks[1]
    assert len(track.trail_ned_m) == 5  # the rest point once, then 4 moves of 10 cm


def test_statustext_chunks_are_joined() -> None:
    long = "Transform: stage A move, arms 1 and 3 rising to the lock angle now"
    first, rest = long[:50].encode(), long[50:].encode()
    track = fed(
        heartbeat(),
        hgar.MAVLink_statustext_message(6, b"Armed", 0, 0),
        hgar.MAVLink_statustext_message(6, first, 7, 0),
        hgar.MAVLink_statustext_message(6, rest, 7, 1),
    ).tracks[1]
    assert [t.text for t in track.texts] == ["Armed", long]
    assert "INFO: " + long in texts_markdown(track)


def test_mission_item_in_global_frame_is_placed_about_home() -> None:
    fleet = fed(
        heartbeat(),
        hgar.MAVLink_home_position_message(
            473977420, 85455940, 488000, 0.0, 0.0, 0.0, (1, 0, 0, 0), 0, 0, 0, 0
        ),
    )
    # a ground station uploads two items (the tlog holds the uplink)
    fed(
        hgar.MAVLink_mission_count_message(1, 1, 2, 0),
        hgar.MAVLink_mission_item_int_message(
            1, 1, 0, 6, 16, 0, 1, 0, 0, 0, math.nan, 473977420 + 100, 85455940, 2.0, 0
        ),
        hgar.MAVLink_mission_item_int_message(
            1, 1, 1, 1, 16, 0, 1, 0, 0, 0, math.nan, 30000, -20000, -1.5, 0
        ),
        src=GCS,
        fleet=fleet,
    )
    track = fleet.tracks[1]
    (s0, p0), (s1, p1) = track.mission_ned_m()
    north = math.radians(1e-5) * 6378137.0  # 100 degE7 north on the flat earth
    assert (s0, s1) == (0, 1)
    assert p0 == pytest.approx((north, 0.0, -2.0), abs=1e-6)
    assert p1 == pytest.approx((3.0, -2.0, -1.5))  # LOCAL_NED: x, y in metres x 1e4
    fed(hgar.MAVLink_mission_current_message(1, 2, 2, 1), fleet=fleet)
    assert track.target_ned_m() == pytest.approx((3.0, -2.0, -1.5))


def test_streamed_setpoint_from_an_uplink_is_the_target() -> None:
    fleet = fed(heartbeat())
    mask = 0b0000_1111_1111_1000  # position only
    fed(
        hgar.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, hgar.MAV_FRAME_LOCAL_NED, mask, 1.0, 2.0, -2.5, 0, 0, 0, 0, 0, 0, 0, 0
        ),
        src=GCS,
        fleet=fleet,
    )
    assert fleet.tracks[1].target_ned_m() == pytest.approx((1.0, 2.0, -2.5))


def target(mask: int, x: float = 0.0, y: float = 0.0, z: float = 0.0, t_ms: int = 2000):
    """POSITION_TARGET_LOCAL_NED as hgar-fc sends it (ignored fields NaN)."""
    nan = math.nan

    def v(value: float, bit: int) -> float:
        return nan if mask & bit else value

    return hgar.MAVLink_position_target_local_ned_message(
        t_ms, hgar.MAV_FRAME_LOCAL_NED, mask, v(x, 1), v(y, 2), v(z, 4),
        nan, nan, nan, nan, nan, nan, 0.0, nan,
    )  # fmt: skip


HOVER_MASK = 8 | 16 | 32 | 64 | 128 | 256 | 2048  # position and yaw set
IDLE_MASK = 3583  # every field ignored


def test_the_reported_setpoint_is_the_target_not_the_mission_item() -> None:
    fleet = fed(
        heartbeat(),
        hgar.MAVLink_mission_count_message(1, 1, 1, 0),
        hgar.MAVLink_mission_item_int_message(
            1, 1, 0, 1, 16, 0, 1, 0, 0, 0, math.nan, 30000, -20000, -1.5, 0
        ),
        hgar.MAVLink_mission_current_message(0, 1, 2, 1),
    )
    fed(
        hgar.MAVLink_mission_count_message(1, 1, 1, 0),
        hgar.MAVLink_mission_item_int_message(
            1, 1, 0, 1, 16, 0, 1, 0, 0, 0, math.nan, 30000, -20000, -1.5, 0
        ),
        src=GCS,
        fleet=fleet,
    )
    track = fleet.tracks[1]
    assert track.target_ned_m() == pytest.approx((3.0, -2.0, -1.5))  # no report yet: the item
    fed(target(HOVER_MASK, 5.0, 2.0, -12.0), fleet=fleet)
    assert track.target_ned_m() == pytest.approx((5.0, 2.0, -12.0))
    assert track.mission_ned_m() == [(0, pytest.approx((3.0, -2.0, -1.5)))]  # still drawn
    fed(target(IDLE_MASK), fleet=fleet)
    assert track.target_ned_m() is None  # idle: no target, not the mission item
    # a ground point: x, y set, z not -> drawn on the ground, no altitude setpoint
    fed(target(HOVER_MASK | 4, 6.0, -1.0, -3.0), fleet=fleet)
    x, y, z = track.target_ned_m()
    assert (x, y) == pytest.approx((6.0, -1.0)) and math.isnan(z)
    # a velocity target has no point; an uplink setpoint no longer overrides the report
    fed(target(1 | 2 | 4 | 64 | 128 | 256 | 1024), fleet=fleet)
    assert track.target_ned_m() is None
    fed(
        hgar.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, hgar.MAV_FRAME_LOCAL_NED, 0b0000_1111_1111_1000, 1.0, 2.0, -2.5,
            0, 0, 0, 0, 0, 0, 0, 0,
        ),
        src=GCS,
        fleet=fleet,
    )  # fmt: skip
    assert track.target_ned_m() is None


def test_altitude_setpoint_plot_follows_the_reported_target() -> None:
    fleet = fed(heartbeat(), target(HOVER_MASK, 0.0, 0.0, -10.0))
    fed(hgar.MAVLink_local_position_ned_message(2100, 0.0, 0.0, -9.0, 0, 0, 0), fleet=fleet)
    fed(target(IDLE_MASK), fleet=fleet)
    fed(hgar.MAVLink_local_position_ned_message(2200, 0.0, 0.0, -9.5, 0, 0, 0), fleet=fleet)
    plots = fleet.tracks[1].plots
    assert list(plots.alt_m) == pytest.approx([9.0, 9.5])
    assert plots.alt_setpoint_m[0] == pytest.approx(10.0) and math.isnan(plots.alt_setpoint_m[1])


def test_nan_fields_do_not_break_the_panel() -> None:
    track = fed(
        heartbeat(),
        hgar_status(angles=(math.nan,) * 4, omega=(math.inf, 0, 0, 0)),
        hgar.MAVLink_local_position_ned_message(1, math.nan, 0, 0, 0, 0, 0),
    ).tracks[1]
    text = status_markdown(track, alive=True)
    assert "configuration | GROUND" in text
    assert not track.has_position


def test_panel_rows_name_what_a_person_reads() -> None:
    track = fed(heartbeat(), hgar_status(configuration=2, angles=(0.0,) * 4)).tracks[1]
    rows = dict(status_rows(track, alive=False))
    assert rows["configuration"] == "AIR"
    assert rows["vehicle"].endswith("**LOST**")
    assert rows["arm angles"].startswith("0.0 0.0 0.0 0.0 deg")
    assert "measured (gripper) **0.200 kg**" in rows["payload"]


def test_plot_gaps_are_filled_for_uplot() -> None:
    import numpy as np

    from hgar_view.panel import fill_gaps

    nan = math.nan
    got = fill_gaps(np.array([nan, nan, 2.0, nan, 3.0, nan]))
    assert got.tolist() == [2.0, 2.0, 2.0, 2.0, 3.0, 3.0]
    assert fill_gaps(np.array([nan, nan])).tolist() == [0.0, 0.0]
    assert fill_gaps(np.array([1.0, 2.0])).tolist() == [1.0, 2.0]
