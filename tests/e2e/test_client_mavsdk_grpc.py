"""Client matrix, classic MAVSDK-Python (``mavsdk-grpc`` 4.0.5: asyncio over gRPC to the
``mavsdk_server`` binary its wheel ships): connect, health, telemetry, parameters (a refused set
answered at once), message rates, mission upload/download/progress to finished, arm/takeoff/land
(the mission's own TAKEOFF and LAND items) and offboard velocity. Skipped with the reason when
the package or its server cannot run here. Paced vehicle (x4); bounded waits, no speed asserted."""

from __future__ import annotations

import asyncio
import importlib.util
import socket

import pytest

pytestmark = pytest.mark.e2e

HOME = (47.397742, 8.545594)
DEG_PER_M_LAT = 1.0 / 111_132.0
TIMEOUT_S = 90.0


def _free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _first(stream, check, what: str):
    async def scan():
        async for value in stream:
            if check(value):
                return value
        raise AssertionError(f"{what}: stream ended")

    return await asyncio.wait_for(scan(), TIMEOUT_S)


async def _scenario(udp_port: int, grpc_port: int) -> None:
    from mavsdk_grpc import System
    from mavsdk_grpc.mission import MissionItem, MissionPlan
    from mavsdk_grpc.offboard import VelocityNedYaw
    from mavsdk_grpc.param import ParamError, ParamResult

    drone = System(port=grpc_port)
    await drone.connect(system_address=f"udpin://127.0.0.1:{udp_port}")
    try:
        await _first(drone.core.connection_state(), lambda s: s.is_connected, "connected")
        await _first(
            drone.telemetry.health(),
            lambda h: h.is_global_position_ok and h.is_home_position_ok,
            "health",
        )
        pos = await _first(drone.telemetry.position(), lambda p: True, "position")
        assert pos.latitude_deg == pytest.approx(HOME[0], abs=1e-5)
        await drone.param.set_param_float("MIS_TAKEOFF_ALT", 2.5)
        assert await drone.param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(2.5)
        with pytest.raises(ParamError) as refused:
            await drone.param.set_param_float("MIS_TAKEOFF_ALT", 5000.0)
        assert refused.value._result.result in (
            ParamResult.Result.VALUE_OUT_OF_RANGE,
            ParamResult.Result.WRONG_TYPE,
        )
        await drone.telemetry.set_rate_position(3.0)
        lat, lon = HOME
        north = lat + 4.0 * DEG_PER_M_LAT

        def item(la, lo, alt, action):
            return MissionItem(
                la, lo, alt, 2.0, False, float("nan"), float("nan"),
                MissionItem.CameraAction.NONE, float("nan"), float("nan"), float("nan"),
                float("nan"), float("nan"), action,
            )  # fmt: skip

        plan = MissionPlan(
            [
                item(lat, lon, 2.5, MissionItem.VehicleAction.TAKEOFF),
                item(north, lon, 2.5, MissionItem.VehicleAction.NONE),
                item(north, lon, 0.0, MissionItem.VehicleAction.LAND),
            ]
        )
        await drone.mission.upload_mission(plan)
        down = await drone.mission.download_mission()
        assert len(down.mission_items) == 3
        await drone.action.arm()
        await drone.mission.start_mission()
        await _first(
            drone.mission.mission_progress(), lambda p: p.current == p.total == 3, "finished"
        )
        assert await drone.mission.is_mission_finished()
        await _first(drone.telemetry.in_air(), lambda air: not air, "landed")
        await drone.action.arm()
        await drone.action.takeoff()
        await _first(drone.telemetry.position(), lambda p: p.relative_altitude_m > 2.0, "up")
        await drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
        await drone.offboard.start()
        await drone.offboard.set_velocity_ned(VelocityNedYaw(1.0, 0.0, 0.0, 0.0))
        await _first(
            drone.telemetry.velocity_ned(), lambda v: v.north_m_s > 0.5, "offboard velocity"
        )
        await drone.offboard.stop()
        await drone.action.land()
        await _first(drone.telemetry.in_air(), lambda air: not air, "landed again")
    finally:
        drone._stop_mavsdk_server()


def test_mavsdk_grpc_full_scenario(launch) -> None:
    if importlib.util.find_spec("mavsdk_grpc") is None:
        pytest.skip("mavsdk-grpc (classic MAVSDK-Python) is not installed")
    udp_port = _free_port(socket.SOCK_DGRAM)
    launch("--speedup", "4", "--out", f"127.0.0.1:{udp_port}")
    asyncio.run(_scenario(udp_port, _free_port(socket.SOCK_STREAM)))
