"""Client matrix, MAVSDK native (``mavsdk`` 4.1.0, libcmavsdk; no mavsdk_server): parameters
(including a refused set answered at once), message rates with a non-integer interval, and a
mission uploaded, downloaded and flown until ``is_mission_finished``. Connect, health, telemetry,
arm/takeoff/land are in test_clients.py. MAVSDK keeps wall-clock timeouts and heartbeats, so the
vehicle runs paced (x4) here; every wait below is bounded and nothing asserts on speed."""

from __future__ import annotations

import time

import pytest

from tests.e2e.test_clients import _free_udp_port

pytestmark = pytest.mark.e2e

WALL_TIMEOUT_S = 60.0
HOME = (47.397742, 8.545594)
DEG_PER_M_LAT = 1.0 / 111_132.0


def _until(check, what: str, timeout_s: float = WALL_TIMEOUT_S) -> None:
    end = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < end, f"MAVSDK: {what} not seen"
        time.sleep(0.05)


@pytest.fixture
def system(launch):
    try:
        import mavsdk
    except Exception as exc:  # the native library may fail to load (not an ImportError)
        pytest.skip(f"MAVSDK-Python cannot be loaded here: {exc!r}")
    port = _free_udp_port()
    launch("--speedup", "4", "--out", f"127.0.0.1:{port}")
    sdk = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    )
    try:
        assert (
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
        )
        sys_ = sdk.first_autopilot(WALL_TIMEOUT_S)
        assert sys_ is not None
        yield sys_
    finally:
        sdk.destroy()


def test_mavsdk_params_and_a_refused_set_answered_at_once(system) -> None:
    from mavsdk.plugins.param import Param, ParamError, ParamResult

    param = Param(system)
    param.set_param_float("MIS_TAKEOFF_ALT", 3.5)
    assert param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(3.5)
    with pytest.raises(ParamError) as refused:
        param.set_param_float("MIS_TAKEOFF_ALT", 5000.0)
    # PARAM_ERROR names the reason; without it MAVSDK retries to a TIMEOUT (the result says
    # which: no wall-clock bound is needed to tell "answered at once" from "timed out")
    assert refused.value.result == ParamResult.VALUE_OUT_OF_RANGE
    with pytest.raises(ParamError) as unknown:
        param.set_param_float("NO_SUCH_PARAM", 1.0)
    assert unknown.value.result in (ParamResult.DOES_NOT_EXIST, ParamResult.WRONG_TYPE)
    assert param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(3.5)


def test_mavsdk_message_rates_with_a_non_integer_interval(system) -> None:
    from mavsdk.plugins.telemetry import Telemetry

    telemetry = Telemetry(system)
    telemetry.set_rate_position(3.0)  # 333333.34 us: refused before issue 9, rounded now
    telemetry.set_rate_attitude_euler(7.0)


def test_mavsdk_mission_upload_download_progress_to_finished(system) -> None:
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    _until(telemetry.health_all_ok, "health_all_ok")
    lat, lon = HOME
    plan = MissionPlan(
        [
            MissionItem(lat, lon, 2.5, vehicle_action=MissionItem.VehicleAction.TAKEOFF),
            MissionItem(lat + 4.0 * DEG_PER_M_LAT, lon, 2.5, speed_m_s=2.0, is_fly_through=False),
            MissionItem(
                lat + 4.0 * DEG_PER_M_LAT, lon, 0.0, vehicle_action=MissionItem.VehicleAction.LAND
            ),
        ]
    )
    mission.upload_mission(plan)
    down = mission.download_mission()
    assert len(down.mission_items) == len(plan.mission_items)
    assert down.mission_items[1].latitude_deg == pytest.approx(lat + 4.0 * DEG_PER_M_LAT, abs=1e-6)
    assert not mission.is_mission_finished()
    action.arm()
    _until(telemetry.armed, "armed")
    mission.start_mission()
    _until(mission.is_mission_finished, "is_mission_finished", 120.0)
    progress = mission.mission_progress()
    assert progress.current == progress.total == len(plan.mission_items)
    _until(lambda: not telemetry.in_air(), "landed")
