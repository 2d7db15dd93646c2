"""The estimator as a client sees it (docs/estimator.md 6): ``hgar-fc`` starts noisy on the
estimator like PX4 SITL, refuses to arm until it has converged, reports the estimate and the
truth (SIM_STATE) and ESTIMATOR_STATUS, and lands on GPS loss. MAVSDK's health follows the
estimator. pymavlink runs in lockstep (vehicle time); MAVSDK paced, as it keeps wall-clock
timeouts."""

from __future__ import annotations

import math
import time

import pytest

from ground_station.client import CommandError, mavlink
from tests.e2e.test_clients import WALL_TIMEOUT_S, _free_udp_port

pytestmark = pytest.mark.e2e

ESTIMATOR_POS_HORIZ_ABS = 16


def test_default_start_is_noisy_on_the_estimator_and_refuses_to_arm_until_ready(launch) -> None:
    v = launch("--lockstep", sensors=None)  # the command's own default
    gcs = v.client()
    assert gcs.get_param("EKF_EN") == 1 and gcs.get_param("SIM_NOISE_EN") == 1
    assert gcs.vehicle_time_s < 0.9
    with pytest.raises(CommandError, match="estimator not ready"):
        gcs.arm()
    gcs.wait_message("SYS_STATUS")
    assert not gcs.armable  # the pre-arm health bit says what the refusal said
    gcs.wait_armable(timeout_s=6.0)
    assert gcs.latest("SYS_STATUS").onboard_control_sensors_health & (
        mavlink.MAV_SYS_STATUS_PREARM_CHECK
    )
    assert gcs.vehicle_time_s <= 6.0  # ready within 5 s, seen at the next 1 Hz SYS_STATUS
    assert gcs.latest("ESTIMATOR_STATUS").flags & ESTIMATOR_POS_HORIZ_ABS
    gcs.arm()
    gcs.wait_for(lambda c: c.armed, 2.0, "armed")


def test_estimate_truth_and_status_go_out_and_gps_loss_lands(launch) -> None:
    v = launch("--lockstep", "--sensors", "noisy")
    gcs = v.client()
    gcs.wait_for(lambda c: c.vehicle_time_s > 4.0, 10.0, "boot")
    gcs.arm()
    gcs.takeoff(4.0)
    gcs.wait_altitude(4.0, 0.3, timeout_s=25.0)
    gcs.sleep(1.0)
    est = gcs.wait_message("LOCAL_POSITION_NED")
    truth = gcs.wait_message("SIM_STATE")
    status = gcs.wait_message("ESTIMATOR_STATUS")
    true_alt = truth.alt - gcs.origin().alt_amsl_m
    assert -est.z == pytest.approx(true_alt, abs=0.3)
    assert -est.z != pytest.approx(true_alt, abs=1e-6)  # an estimate, not the truth
    assert status.flags & ESTIMATOR_POS_HORIZ_ABS
    assert 0.0 <= status.pos_horiz_ratio < 1.0 and 0.0 <= status.vel_ratio < 1.0
    assert 0.0 < status.pos_horiz_accuracy < 1.0
    att = gcs.wait_message("ATTITUDE")
    assert math.degrees(abs(att.roll - truth.roll)) < 2.0

    gps_bit = mavlink.MAV_SYS_STATUS_SENSOR_GPS
    assert gcs.latest("SYS_STATUS").onboard_control_sensors_health & gps_bit
    gcs.set_param("SIM_GPS_FAIL", 1)
    t_fail = gcs.vehicle_time_s
    gcs.wait_mode("Land", timeout_s=2.5)  # heartbeats come at 1 Hz
    failsafe = [t for t in gcs.statustexts if "position estimate lost" in t.text]
    assert failsafe and failsafe[0].vehicle_time_s - t_fail <= 1.0 + 0.05  # + a stream tick
    gcs.wait_for(
        lambda c: not c.latest("SYS_STATUS").onboard_control_sensors_health & gps_bit,
        2.0,
        "GPS health bit cleared",
    )
    gcs.set_param("SIM_GPS_FAIL", 0)
    gcs.wait_for(
        lambda c: c.latest("SYS_STATUS").onboard_control_sensors_health & gps_bit,
        3.0,
        "GPS health back",
    )


def test_mavsdk_health_shows_position_not_ok_until_the_estimator_converges(launch) -> None:
    try:  # the native library may fail to load (LibraryNotFoundError is no ImportError)
        import mavsdk
        from mavsdk.plugins.telemetry import Telemetry
    except Exception as exc:
        pytest.skip(f"MAVSDK-Python cannot be loaded here: {exc!r}")
    port = _free_udp_port()
    # paced at 0.5x: MAVSDK connects within the estimator's first seconds of vehicle time
    launch("--speedup", "0.5", "--sensors", "noisy", "--out", f"127.0.0.1:{port}")
    sdk = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    )
    try:
        assert (
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
        )
        system = sdk.first_autopilot(WALL_TIMEOUT_S)
        assert system is not None
        telemetry = Telemetry(system)
        seen_not_ok = False
        end = time.monotonic() + WALL_TIMEOUT_S
        while not telemetry.health().is_global_position_ok:
            seen_not_ok = True
            assert time.monotonic() < end, "MAVSDK never saw the global position OK"
            time.sleep(0.05)
        assert seen_not_ok, "the position was OK before the estimator could have converged"
        assert telemetry.health().is_local_position_ok
    finally:
        sdk.destroy()
