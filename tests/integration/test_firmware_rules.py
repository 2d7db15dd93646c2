"""Firmware rules through the facade: mode entry refusals per configuration, transform and takeoff
permissions, cancel, payload and gripper, failsafes and auto-disarm."""

from __future__ import annotations

import math

import pytest

from hgar_fc import CommandRefusedError, Simulation
from hgar_fc.firmware.types import (
    Arm,
    CancelTransform,
    Configuration,
    Disarm,
    DriveTo,
    GcsHeartbeat,
    Gripper,
    LongCommandFinished,
    ManualControl,
    ModeId,
    OffboardSetpoint,
    PayloadSource,
    Result,
    SetMode,
    StatusEvent,
    Takeoff,
    Transform,
)

# (mode, configuration, armed, expected result, reason fragment); None = accepted
MODE_ENTRY = [
    (ModeId.POSITION, "air", False, Result.ACCEPTED, None),
    (ModeId.POSITION, "ground", False, Result.ACCEPTED, None),
    (ModeId.ALTITUDE, "air", False, Result.ACCEPTED, None),
    (ModeId.ALTITUDE, "ground", False, Result.DENIED, "not available in ground configuration"),
    (ModeId.HOLD, "air", False, Result.ACCEPTED, None),
    (ModeId.HOLD, "ground", False, Result.ACCEPTED, None),
    (ModeId.TAKEOFF, "air", True, Result.ACCEPTED, None),
    (ModeId.TAKEOFF, "air", False, Result.DENIED, "needs the vehicle armed"),
    (ModeId.TAKEOFF, "ground", True, Result.DENIED, "not available in ground configuration"),
    (ModeId.LAND, "air", False, Result.ACCEPTED, None),
    (ModeId.LAND, "ground", False, Result.ACCEPTED, None),
    (ModeId.RETURN, "air", False, Result.ACCEPTED, None),
    (ModeId.RETURN, "ground", False, Result.ACCEPTED, None),
    (ModeId.MISSION, "air", False, Result.DENIED, "no mission uploaded"),
    (ModeId.MISSION, "ground", False, Result.DENIED, "no mission uploaded"),
    (ModeId.OFFBOARD, "air", False, Result.DENIED, "no offboard setpoints"),
    (ModeId.OFFBOARD, "ground", False, Result.DENIED, "no offboard setpoints"),
]


@pytest.mark.parametrize(
    ("mode", "config", "armed", "result", "reason"),
    MODE_ENTRY,
    ids=[f"{m.name}-{c}-{'armed' if a else 'disarmed'}" for m, c, a, _, _ in MODE_ENTRY],
)
def test_mode_entry_in_each_configuration(mode, config, armed, result, reason) -> None:
    sim = Simulation(configuration=config)
    if armed:
        sim.arm()
    answer = sim.firmware.handle_command(SetMode(mode))
    assert answer.result is result
    if reason is None:
        assert sim.firmware.status.mode is mode
    else:
        assert reason in answer.reason and sim.firmware.status.mode is ModeId.HOLD


@pytest.mark.parametrize("mode", [m for m in ModeId if m is not ModeId.HOLD])
def test_every_mode_change_waits_while_transforming(mode) -> None:
    sim = Simulation()
    sim.arm()
    sim.command(Transform(Configuration.GROUND))
    sim.run_for(0.3)
    answer = sim.firmware.handle_command(SetMode(mode))
    assert answer.result is Result.TEMPORARILY_REJECTED
    assert "transformation in progress" in answer.reason


def test_offboard_accepted_with_fresh_setpoints_and_falls_back_to_hold() -> None:
    sim = Simulation(configuration="ground")
    sim.arm()
    sim.command(OffboardSetpoint(forward_speed_m_s=0.3))
    assert sim.command(SetMode(ModeId.OFFBOARD)).result is Result.ACCEPTED
    sim.run_for(0.5)
    assert sim.state.mode == "Offboard"
    sim.run_for(1.0)  # no new setpoint for > COM_OF_LOSS_T
    assert sim.state.mode == "Hold"


def _fold_started(sim: Simulation) -> None:
    sim.arm()
    assert sim.command(Transform(Configuration.GROUND)).result is Result.IN_PROGRESS


def test_transform_refused_in_the_air() -> None:
    sim = Simulation()
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(3.0)
    answer = sim.firmware.handle_command(Transform(Configuration.GROUND))
    assert answer.result is Result.DENIED and "flying" in answer.reason


def test_transform_refused_while_disarmed() -> None:
    sim = Simulation()
    answer = sim.firmware.handle_command(Transform(Configuration.GROUND))
    assert answer.result is Result.DENIED and "disarmed" in answer.reason


def test_transform_refused_while_moving_then_accepted_at_rest() -> None:
    sim = Simulation(configuration="ground")
    sim.arm()
    sim.command(DriveTo(3.0, 0.0))
    sim.run_for(1.5)
    answer = sim.firmware.handle_command(Transform(Configuration.AIR))
    assert answer.result is Result.TEMPORARILY_REJECTED and "moving" in answer.reason
    sim.run_until(lambda s: sim.firmware.status.drive_reached_target is not None, timeout_s=10.0)
    sim.run_for(1.0)
    assert sim.firmware.handle_command(Transform(Configuration.AIR)).result is Result.IN_PROGRESS


def test_a_parked_vehicle_on_noisy_odometry_is_at_rest_and_transforms() -> None:
    """The default (noisy) vehicle, armed and parked: one raw odometry sample in about eleven is
    above HGAR_STILL_R (encoder noise), which once refused a transformation at random; the
    at-rest test reads the low-passed odometry, which stays below it on every tick."""
    sim = Simulation(sensors="noisy", seed=5)
    sim.run_until(lambda s: sim.firmware.status.estimator_ready, timeout_s=10.0)
    sim.arm()
    still_r = sim.params["HGAR_STILL_R"]
    raw_over = 0
    ticks = 2500
    for _ in range(ticks):
        sim.run_for(0.002)
        status = sim.firmware.status
        raw_over += abs(status.estimate.ground_yaw_rate_rad_s) >= still_r
        assert abs(status.rest_yaw_rate_rad_s) < 0.5 * still_r
        assert abs(status.rest_ground_speed_m_s) < 0.5 * sim.params["HGAR_STILL_V"]
    assert raw_over > 0.02 * ticks  # the noise is really there
    answer = sim.firmware.handle_command(Transform(Configuration.GROUND))
    assert answer.result is Result.IN_PROGRESS, answer.reason


def test_transform_refused_with_the_manipulator_out() -> None:
    sim = Simulation(params={"SIM_MANIP_FAULT": 1})
    sim.arm()
    answer = sim.firmware.handle_command(Transform(Configuration.GROUND))
    assert answer.result is Result.DENIED and "manipulator" in answer.reason


@pytest.mark.parametrize("start", ["ground", "transforming"])
def test_takeoff_refused_while_folded_or_transforming(start) -> None:
    if start == "ground":
        sim = Simulation(configuration="ground")
        sim.arm()
        expected, fragment = Result.DENIED, "ground configuration"
    else:
        sim = Simulation()
        _fold_started(sim)
        sim.run_for(0.5)
        expected, fragment = Result.TEMPORARILY_REJECTED, "transformation in progress"
    answer = sim.firmware.handle_command(Takeoff(2.0))
    assert answer.result is expected and fragment in answer.reason
    assert sim.state.landed


def test_cancel_mid_fold_returns_to_flight_configuration() -> None:
    sim = Simulation(log_rate_hz=100)
    _fold_started(sim)
    sim.run_for(1.5)  # stage A is moving
    assert 0.1 < max(sim.state.arm_angle_rad) < math.radians(80)
    assert sim.command(CancelTransform()).result is Result.ACCEPTED
    finished = None
    for _ in range(100):
        sim.run_for(0.1)
        done = [e for e in sim.events() if isinstance(e, LongCommandFinished)]
        if done:
            finished = done[0]
            break
    assert finished is not None and finished.result is Result.CANCELLED
    state = sim.state
    assert state.configuration == "air"
    assert max(abs(a) for a in state.arm_angle_rad) < math.radians(0.5)
    assert sim.firmware.handle_command(Takeoff(2.0)).result is Result.ACCEPTED


def test_disarm_refused_mid_transformation_and_in_flight() -> None:
    sim = Simulation()
    _fold_started(sim)
    sim.run_for(0.5)
    answer = sim.firmware.handle_command(Disarm())
    assert answer.result is Result.DENIED and "transformation" in answer.reason
    flying = Simulation()
    flying.arm()
    flying.takeoff(2.0)
    flying.run_for(3.0)
    with pytest.raises(CommandRefusedError, match="flying"):
        flying.disarm()


def test_payload_command_rebuilds_the_mixer_and_out_of_range_is_denied() -> None:
    sim = Simulation(payload_kg=0.25, believed_payload_kg=0.0)
    sim.start_hover(5.0)
    sim.run_for(2.0)
    drifted = sim.state.pos_ned_m[0]
    sim.set_payload(0.25)
    assert sim.state.believed_payload_kg == pytest.approx(0.25)
    with pytest.raises(CommandRefusedError, match=r"0\.\.0\.25 kg"):
        sim.set_payload(0.3)
    sim.run_for(20.0)
    # with the payload known, the CG offset is balanced: the vehicle stops drifting forward
    north_rate = abs(sim.log.vel_ned_m_s[-1, 0])
    assert north_rate < 0.01 and drifted > 0.0


def test_gripper_grab_measures_the_payload_on_the_ground_only() -> None:
    sim = Simulation(payload_kg=0.12, believed_payload_kg=0.0, configuration="ground")
    assert sim.command(Gripper(grab=False)).result is Result.ACCEPTED
    sim.run_for(0.1)
    assert sim.state.payload_kg == 0.0 and sim.state.believed_payload_kg == 0.0
    sim.command(Gripper(grab=True))
    sim.run_for(0.5)
    state = sim.state
    assert state.payload_kg == pytest.approx(0.12, abs=1e-6)
    assert state.believed_payload_kg == pytest.approx(0.12, abs=1e-3)
    assert sim.firmware.status.payload.source is PayloadSource.GRIPPER
    air = Simulation()
    air.arm()
    air.takeoff(2.0)
    air.run_for(3.0)
    answer = air.firmware.handle_command(Gripper(grab=False))
    assert answer.result is Result.DENIED and "ground" in answer.reason


def test_gcs_link_loss_triggers_the_configured_failsafe() -> None:
    sim = Simulation(params={"NAV_DLL_ACT": 2, "COM_DL_LOSS_T": 2})
    sim.command(GcsHeartbeat())
    sim.arm()
    sim.takeoff(3.0)
    for _ in range(16):  # heartbeats keep the link up during the climb
        sim.run_for(0.5)
        sim.command(GcsHeartbeat())
    assert sim.state.mode == "Hold"
    sim.run_for(3.0)
    assert sim.state.mode == "Return"
    texts = [e.text for e in sim.events() if isinstance(e, StatusEvent)]
    assert any("Failsafe: GCS link lost, return" in t for t in texts)


def test_battery_critical_on_the_ground_stops_and_holds() -> None:
    sim = Simulation(configuration="ground", params={"SIM_BAT_SOC0": 0.05})
    answer = sim.firmware.handle_command(Arm())
    assert answer.result is Result.DENIED and "battery critical" in answer.reason
    forced = Simulation(configuration="ground", params={"SIM_BAT_SOC0": 0.05})
    forced.arm(force=True)
    forced.drive_to(5.0, 0.0)
    forced.run_for(1.0)
    assert forced.state.mode == "Hold"
    assert abs(forced.state.vel_ned_m_s[0]) < 0.05


def test_auto_disarm_after_landing() -> None:
    sim = Simulation(params={"COM_DISARM_LAND": 1.0})
    sim.arm()
    sim.takeoff(1.0)
    sim.run_for(5.0)
    sim.land()
    sim.run_until(lambda s: s.landed, timeout_s=10.0)
    assert sim.state.armed
    sim.run_for(1.2)
    assert not sim.state.armed
    # Land refuses arming, so the disarmed vehicle is back in Hold and flies again at once
    assert sim.state.mode == "Hold"
    sim.arm()
    sim.takeoff(1.0)
    sim.run_for(3.0)
    assert not sim.state.landed


@pytest.mark.parametrize("configuration", ["air", "ground"])
def test_position_mode_sticks_move_the_vehicle_and_their_loss_is_a_failsafe(configuration) -> None:
    sim = Simulation(configuration=configuration)
    sim.arm()
    if configuration == "air":
        sim.takeoff(2.0)
        sim.run_until(lambda s: s.mode == "Hold", timeout_s=10.0)
    sim.command(SetMode(ModeId.POSITION))
    for _ in range(40):  # half stick forward, streamed at 20 Hz for 2 s
        sim.command(ManualControl(x=0.5, y=0.0, z=0.5, r=0.0))
        sim.run_for(0.05)
    speed_limit = sim.params["MPC_XY_VEL_MAX" if configuration == "air" else "HGAR_GND_VMAX"]
    assert sim.state.vel_ned_m_s[0] == pytest.approx(0.5 * speed_limit, rel=0.15)
    assert sim.state.mode == "Position"
    sim.run_for(1.0)  # sticks silent for > COM_RC_LOSS_T: NAV_RCL_ACT (2, return) takes over
    assert sim.state.mode == "Return"
    texts = [e.text for e in sim.events() if isinstance(e, StatusEvent)]
    assert any("Failsafe: manual control lost" in t for t in texts)
