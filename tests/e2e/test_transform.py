"""The HGAR part end to end (docs/mavlink.md 5): fold with IN_PROGRESS acks of rising progress and a
final ACCEPTED, drive with Offboard velocity setpoints, unfold, fly; a mission with transform
items. Vehicle in lockstep; every wait in vehicle time."""

from __future__ import annotations

import math

import pytest

from ground_station.client import (
    CANCELLED,
    FAILED,
    IN_PROGRESS,
    land_item,
    mavlink,
    takeoff_item,
    transform_item,
    waypoint,
)
from hgar_fc.airframe import ARM

pytestmark = pytest.mark.e2e

FOLDED_DEG = math.degrees(ARM.beta_lock_rad)


def _check_fold_acks(ack) -> None:
    assert ack.accepted
    assert len(ack.in_progress) >= 3, ack  # about 2 Hz over a transformation of seconds
    assert list(ack.in_progress) == sorted(ack.in_progress)
    assert ack.in_progress[-1] > ack.in_progress[0]
    assert all(0 <= p <= 100 for p in ack.in_progress)


def test_fold_drive_unfold_fly(gcs) -> None:
    gcs.arm()
    fold = gcs.transform("ground")
    _check_fold_acks(fold)
    gcs.wait_configuration("ground", timeout_s=2.0)
    status = gcs.wait_message("HGAR_STATUS")
    assert status.arm_angle == pytest.approx([ARM.beta_lock_rad] * 4, abs=math.radians(1.0))
    assert status.arm_lock == 0b1111
    gcs.sleep(1.1)  # the 2 Hz NAMED_VALUE_FLOAT mirrors
    named = gcs.named_values
    for i in range(1, 5):
        assert named[f"ARM{i}"] == pytest.approx(FOLDED_DEG, abs=1.0)
    assert any("ground" in t.lower() or "fold" in t.lower() for t in gcs.texts())

    gcs.stream_setpoint(vel_ned_m_s=(0.3, 0.0, 0.0))
    gcs.set_mode("Offboard")
    start_n = gcs.position_ned_m[0]
    gcs.wait_for(lambda c: c.position_ned_m[0] - start_n > 1.5, 20.0, "drive 1.5 m north")
    assert gcs.landed and gcs.altitude_m == pytest.approx(0.0, abs=0.05)
    assert abs(gcs.position_ned_m[1]) < 0.1
    gcs.stream_setpoint()
    gcs.wait_mode("Hold", timeout_s=5.0)
    gcs.wait_for(lambda c: math.hypot(*c.velocity_ned_m_s[:2]) < 0.01, 10.0, "stopped")
    gcs.sleep(0.5)

    unfold = gcs.transform("air")
    _check_fold_acks(unfold)
    gcs.wait_configuration("air", timeout_s=2.0)
    here = gcs.position_ned_m
    gcs.takeoff(2.0)
    gcs.wait_altitude(2.0, 0.1, timeout_s=20.0)
    gcs.wait_mode("Hold")
    gcs.sleep(1.0)
    assert gcs.position_ned_m[:2] == pytest.approx(here[:2], abs=0.1)


def test_cancel_returns_to_the_start_configuration(gcs) -> None:
    gcs.arm()
    first = gcs.command_long(mavlink.MAV_CMD_HGAR_TRANSFORM, mavlink.HGAR_CONFIGURATION_GROUND)
    assert first.result == IN_PROGRESS
    gcs.wait_for(lambda c: c.configuration == "to_ground", 2.0, "transforming")
    gcs.sleep(0.5)
    before = gcs.count("COMMAND_ACK")
    gcs.cancel_transform()

    def final_ack(c) -> bool:
        ack = c.latest("COMMAND_ACK")
        return c.count("COMMAND_ACK") > before and ack.result != IN_PROGRESS

    gcs.wait_for(final_ack, 30.0, "the transform's final ACK")
    final = gcs.latest("COMMAND_ACK")
    assert final.command == mavlink.MAV_CMD_HGAR_TRANSFORM
    assert final.result in (CANCELLED, FAILED)
    # the state it promised came just before it (docs/architecture.md 3)
    assert gcs.configuration == "air"
    assert gcs.armed
    status = gcs.wait_message("HGAR_STATUS")
    assert status.arm_angle == pytest.approx([0.0] * 4, abs=math.radians(1.0))


def test_mission_with_transform_items(gcs) -> None:
    plan = [
        transform_item("ground"),
        waypoint(2.0, 0.0, 0.0),
        transform_item("air"),
        takeoff_item(2.0),
        waypoint(6.0, 0.0, 2.0),
        land_item(),
        transform_item("ground"),
    ]
    assert gcs.upload_mission(plan) == mavlink.MAV_MISSION_ACCEPTED
    gcs.arm()
    gcs.start_mission()
    max_altitude = 0.0

    def done(c) -> bool:
        nonlocal max_altitude
        max_altitude = max(max_altitude, c.altitude_m)
        return "Mission complete" in c.texts()

    gcs.wait_for(done, 150.0, "mission complete")
    reached = gcs.items_reached
    assert reached == list(range(len(plan)))
    assert max_altitude == pytest.approx(2.0, abs=0.15)
    gcs.wait_configuration("ground", timeout_s=0.5)  # HGAR_STATUS comes at 10 Hz
    assert gcs.landed and gcs.armed
    assert gcs.position_ned_m[:2] == pytest.approx((6.0, 0.0), abs=0.2)
