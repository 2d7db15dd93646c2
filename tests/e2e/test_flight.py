"""Flight over MAVLink, end to end (docs/mavlink.md 4): arm, takeoff (NaN -> MIS_TAKEOFF_ALT, QGC's
AMSL param7), DO_CHANGE_ALTITUDE, DO_REPOSITION, Offboard SET_POSITION_TARGET_LOCAL_NED, land and
auto-disarm after COM_DISARM_LAND. Every wait is in vehicle time; the vehicle runs in lockstep."""

from __future__ import annotations

import math

import pytest

from ground_station.client import mavlink

pytestmark = pytest.mark.e2e

ALT_TOL_M = 0.1


def test_takeoff_nan_climbs_to_mis_takeoff_alt_then_lands_and_disarms(gcs) -> None:
    gcs.set_param("MIS_TAKEOFF_ALT", 3.5)
    delay_s = gcs.get_param("COM_DISARM_LAND")
    gcs.arm()
    gcs.wait_for(lambda c: c.armed, 2.0, "armed heartbeat")
    gcs.takeoff(None)  # NaN in param7, as MAVSDK sends it
    gcs.wait_altitude(3.5, ALT_TOL_M, timeout_s=20.0)
    gcs.wait_mode("Hold", timeout_s=10.0)
    gcs.wait_for(lambda c: c.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR, 2.0, "in air")
    gcs.sleep(2.0)
    assert gcs.altitude_m == pytest.approx(3.5, abs=ALT_TOL_M)
    gcs.land()
    gcs.wait_for(lambda c: c.landed, 30.0, "landed")
    landed_at = gcs.vehicle_time_s
    assert gcs.armed
    gcs.wait_disarmed(timeout_s=delay_s + 5.0)
    waited = gcs.vehicle_time_s - landed_at
    assert delay_s - 0.2 <= waited <= delay_s + 1.5
    assert "Disarmed after landing" in " ".join(gcs.texts())
    assert gcs.time_regressions == 0


def test_takeoff_with_amsl_altitude_as_qgc_sends_it(gcs) -> None:
    home_amsl_m = gcs.home_amsl_m()
    gcs.arm()
    ack = gcs.command_long(
        mavlink.MAV_CMD_NAV_TAKEOFF, math.nan, 0, 0, math.nan, math.nan, math.nan, home_amsl_m + 4.0
    )
    assert ack.accepted
    gcs.wait_altitude(4.0, ALT_TOL_M, timeout_s=20.0)
    gcs.wait_mode("Hold", timeout_s=10.0)
    gcs.sleep(1.0)
    gp = gcs.latest("GLOBAL_POSITION_INT")
    assert gp.relative_alt / 1000.0 == pytest.approx(4.0, abs=ALT_TOL_M)
    assert gp.alt / 1000.0 == pytest.approx(home_amsl_m + 4.0, abs=ALT_TOL_M)
    assert -gcs.position_ned_m[2] == pytest.approx(4.0, abs=ALT_TOL_M)


def test_altitude_by_change_altitude_reposition_and_offboard(gcs) -> None:
    gcs.arm()
    gcs.takeoff(2.0)
    gcs.wait_altitude(2.0, ALT_TOL_M, timeout_s=20.0)
    gcs.wait_mode("Hold", timeout_s=10.0)

    gcs.set_altitude(5.0)
    gcs.wait_altitude(5.0, ALT_TOL_M, timeout_s=20.0)
    gcs.sleep(1.0)
    assert gcs.altitude_m == pytest.approx(5.0, abs=ALT_TOL_M)

    gcs.goto(3.0, -2.0, 3.0)
    gcs.wait_for(lambda c: math.dist(c.position_ned_m, (3.0, -2.0, -3.0)) < 0.1, 30.0, "reposition")
    gcs.sleep(1.0)
    assert gcs.position_ned_m == pytest.approx((3.0, -2.0, -3.0), abs=0.1)

    gcs.stream_setpoint(pos_ned_m=(1.0, 1.0, -2.5), yaw_rad=0.0)
    gcs.set_mode("Offboard")
    gcs.wait_mode("Offboard", timeout_s=2.0)
    gcs.wait_for(
        lambda c: math.dist(c.position_ned_m, (1.0, 1.0, -2.5)) < 0.1, 30.0, "offboard target"
    )
    gcs.sleep(1.0)
    assert gcs.mode == "Offboard"
    assert gcs.position_ned_m == pytest.approx((1.0, 1.0, -2.5), abs=0.1)

    gcs.stream_setpoint()  # stop streaming: Offboard falls back to Hold where it is
    gcs.wait_mode("Hold", timeout_s=5.0)
    gcs.sleep(1.0)
    assert gcs.position_ned_m == pytest.approx((1.0, 1.0, -2.5), abs=0.15)
