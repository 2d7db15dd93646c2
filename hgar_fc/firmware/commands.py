"""The command table: one handler per command type, judged on the published ``VehicleStatus``.

Role: ``HANDLERS[type(cmd)](core, status, cmd) -> CommandResult``. A handler first decides --
only from ``status`` (the state at the end of the last tick, plus the commands since) and the
parameters -- and refuses with a typed ``Refusal`` whose text names the state that holds; only
then does it act on the parts (``FirmwareCore``). Nothing here runs in the fast loop; adding a
command is one dataclass in ``types.py``, one handler and one row here (docs/architecture.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from hgar_fc.firmware.arming import arming_denial, disarm_denial
from hgar_fc.firmware.core import FirmwareCore
from hgar_fc.firmware.modes.base import HoldRequest, ModeRequest, TakeoffRequest, Target
from hgar_fc.firmware.results import ACCEPTED, CommandResult, Refusal, RefusalCode, Result
from hgar_fc.firmware.setpoints import AttitudeTo
from hgar_fc.firmware.status import VehicleStatus, arming_context
from hgar_fc.firmware.types import (
    CHANGE_ALTITUDE_MAX_M,
    TAKEOFF_ALTITUDE_RANGE_M,
    Arm,
    AttitudeTarget,
    CancelTransform,
    ChangeAltitude,
    ChangeSpeed,
    Configuration,
    Disarm,
    DriveTo,
    GcsHeartbeat,
    Gripper,
    Land,
    ManualControl,
    MissionType,
    ModeId,
    OffboardSetpoint,
    PayloadSource,
    Reposition,
    ReturnToLaunch,
    SetMissionCurrent,
    SetMode,
    SetPayload,
    Severity,
    StartMission,
    Takeoff,
    Transform,
    UploadPlan,
)

C = RefusalCode


def _refuse(code: RefusalCode, text: str) -> CommandResult:
    return CommandResult.refused(Refusal(code, text))


def _no_data(what: str) -> CommandResult:
    return _refuse(C.NO_SENSOR_DATA, f"{what}: no sensor data yet")


# --------------------------------------------------------------------------- modes


def set_mode(
    core: FirmwareCore, s: VehicleStatus, mode: ModeId, request: ModeRequest | None = None
) -> CommandResult:
    """Enter ``mode`` if its checks allow (shared by SetMode, Land, Return, Takeoff, ...)."""
    name = core.modes[mode].name
    inp = core.mode_inputs()
    if inp is None:
        if mode is s.mode:
            return ACCEPTED
        return _no_data(f"{name} refused")
    refusal = core.modes.enter(mode, inp, request)
    if refusal is not None:
        return CommandResult.refused(refusal.prefixed(f"{name} refused"))
    return ACCEPTED


def _hold(core: FirmwareCore, s: VehicleStatus, request: HoldRequest) -> CommandResult:
    return set_mode(core, s, ModeId.HOLD, request)


def _set_mode(core: FirmwareCore, s: VehicleStatus, cmd: SetMode) -> CommandResult:
    return set_mode(core, s, cmd.mode)


def _land(core: FirmwareCore, s: VehicleStatus, cmd: Land) -> CommandResult:
    return set_mode(core, s, ModeId.LAND)


def _return(core: FirmwareCore, s: VehicleStatus, cmd: ReturnToLaunch) -> CommandResult:
    return set_mode(core, s, ModeId.RETURN)


# --------------------------------------------------------------------------- arming


def _arm(core: FirmwareCore, s: VehicleStatus, cmd: Arm) -> CommandResult:
    if s.armed:
        return ACCEPTED
    if s.sensors is None or s.estimate is None:
        return _no_data("Arming denied")
    refusal = arming_denial(arming_context(s), force=cmd.force)
    if refusal is not None:
        return CommandResult.refused(refusal)
    core.arm(cmd.force)
    return ACCEPTED


def _disarm(core: FirmwareCore, s: VehicleStatus, cmd: Disarm) -> CommandResult:
    if not s.armed:
        return ACCEPTED
    refusal = disarm_denial(arming_context(s), force=cmd.force)
    if refusal is not None:
        return CommandResult.refused(refusal)
    core.disarm("Disarmed (forced)" if cmd.force else "Disarmed")
    return ACCEPTED


# --------------------------------------------------------------------------- flight


def takeoff_refusal(s: VehicleStatus) -> Refusal | None:
    """Why a takeoff cannot start in ``s`` (docs/model.md 6.4: every arm locked at 0), or None."""
    what = "Takeoff refused"
    if s.sensors is None:  # before the first tick the configuration is not known yet
        return Refusal(C.NO_SENSOR_DATA, f"{what}: no sensor data yet")
    tf = s.transform
    if tf.active:
        return Refusal(C.TRANSFORM_RUNNING, f"{what}: transformation in progress")
    if tf.fault is not None:
        return Refusal(C.TRANSFORM_FAULT, f"{what}: transformation fault ({tf.fault})")
    if s.configuration is Configuration.GROUND:
        return Refusal(C.GROUND_CONFIGURATION, f"{what}: folded (ground configuration)")
    if s.configuration is not Configuration.AIR:
        return Refusal(
            C.ARMS_BETWEEN_CONFIGURATIONS,
            f"{what}: arms between the ground and flight configurations",
        )
    if not s.arms_locked_full:
        return Refusal(C.ARMS_NOT_LOCKED, f"{what}: arms not locked at 0 deg")
    if not s.armed:
        return Refusal(C.NOT_ARMED, f"{what}: not armed")
    return None


def _takeoff(core: FirmwareCore, s: VehicleStatus, cmd: Takeoff) -> CommandResult:
    refusal = takeoff_refusal(s)
    if refusal is not None:
        return CommandResult.refused(refusal)
    altitude = cmd.altitude_m
    low, high = TAKEOFF_ALTITUDE_RANGE_M
    if altitude is not None and not (low <= altitude <= high):
        return _refuse(
            C.OUT_OF_RANGE, f"Takeoff refused: altitude {altitude:g} m outside {low:g}..{high:g} m"
        )
    return set_mode(core, s, ModeId.TAKEOFF, TakeoffRequest(altitude))


def _reposition(core: FirmwareCore, s: VehicleStatus, cmd: Reposition) -> CommandResult:
    est = s.estimate
    if est is None:
        return _no_data("Reposition refused")
    if not s.armed:
        return _refuse(C.NOT_ARMED, "Reposition refused: not armed")
    if s.transform.active:
        return _refuse(C.TRANSFORM_RUNNING, "Reposition refused: transformation in progress")
    n, e, d = est.pos_ned_m
    yaw = est.yaw_rad if cmd.yaw_rad is None else cmd.yaw_rad
    # In AIR configuration the vehicle only flies: on the ground any target, even one at
    # ground level, would be accepted and then held idle (docs/mavlink.md 4.3).
    in_air = s.configuration is Configuration.AIR
    if in_air and not s.flying:
        return _refuse(C.NOT_FLYING, "Reposition refused: on the ground; take off first")
    if cmd.speed_m_s is not None and cmd.speed_m_s > 0:
        core.pilot.speed_override_m_s = cmd.speed_m_s
    n = n if cmd.north_m is None else cmd.north_m
    e = e if cmd.east_m is None else cmd.east_m
    if not in_air:  # a drive target
        return _hold(core, s, HoldRequest(target=Target((n, e, 0.0), yaw)))
    held = s.position_target_ned_m
    if held is not None:  # unset components keep the held point's
        n = held[0] if cmd.north_m is None else n
        e = held[1] if cmd.east_m is None else e
        d = held[2]
    d = d if cmd.altitude_m is None else s.home_ned_m[2] - cmd.altitude_m
    return _hold(core, s, HoldRequest(target=Target((n, e, d), yaw, cmd.duration_s or 0.0)))


def _change_altitude(core: FirmwareCore, s: VehicleStatus, cmd: ChangeAltitude) -> CommandResult:
    if not s.flying:
        return _refuse(C.NOT_FLYING, "Change altitude refused: not flying")
    if not (0.0 < cmd.altitude_m <= CHANGE_ALTITUDE_MAX_M):
        return _refuse(
            C.OUT_OF_RANGE,
            f"Change altitude refused: {cmd.altitude_m:g} m outside 0..{CHANGE_ALTITUDE_MAX_M:g} m",
        )
    return _reposition(core, s, Reposition(altitude_m=cmd.altitude_m))


def _attitude_target(core: FirmwareCore, s: VehicleStatus, cmd: AttitudeTarget) -> CommandResult:
    values = (cmd.altitude_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad)
    if not all(math.isfinite(v) for v in values):
        return _refuse(C.NOT_FINITE, "Attitude target refused: non-finite value")
    if not s.flying:
        return _refuse(C.NOT_FLYING, "Attitude target refused: not flying")
    tilt_deg = core.params["HGAR_TILT_MAX"]
    tilt = math.radians(tilt_deg)
    if abs(cmd.roll_rad) > tilt or abs(cmd.pitch_rad) > tilt:
        return _refuse(
            C.TILT_TOO_LARGE,
            f"Attitude refused: tilt > HGAR_TILT_MAX {tilt_deg:g}",
        )
    attitude = AttitudeTo(cmd.altitude_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad, cmd.duration_s)
    return _hold(core, s, HoldRequest(attitude=attitude))


def _change_speed(core: FirmwareCore, s: VehicleStatus, cmd: ChangeSpeed) -> CommandResult:
    speed = cmd.speed_m_s
    core.pilot.speed_override_m_s = speed if math.isfinite(speed) and speed > 0 else None
    return ACCEPTED


def _drive_to(core: FirmwareCore, s: VehicleStatus, cmd: DriveTo) -> CommandResult:
    if s.flying:
        return _refuse(C.FLYING, "Drive refused: vehicle is flying")
    return _reposition(core, s, Reposition(north_m=cmd.north_m, east_m=cmd.east_m))


# --------------------------------------------------------------------------- transformation


def _stationary_refusal(core: FirmwareCore, s: VehicleStatus) -> str | None:
    """Why the vehicle is not at rest (docs/model.md 6.4), or None. The odometry is the low-passed
    one (``rest.RestFilter``: one raw sample is encoder noise); "not below" rather than "above", so
    that a NaN is never at rest."""
    est = s.estimate
    assert est is not None
    p = core.params
    still_v = p["HGAR_STILL_V"]
    if not (abs(s.rest_ground_speed_m_s) < still_v and est.speed_m_s < still_v):
        return "vehicle is moving"
    if not abs(s.rest_yaw_rate_rad_s) < p["HGAR_STILL_R"]:
        return "vehicle is turning"
    if s.wheels_driven:
        return "wheels are driven"
    return None


def _transform(core: FirmwareCore, s: VehicleStatus, cmd: Transform) -> CommandResult:
    target = cmd.target
    what = "Transform refused"
    if target not in (Configuration.GROUND, Configuration.AIR):
        return _refuse(C.INVALID_TARGET, f"{what}: {target!r} is not a target configuration")
    tf = s.transform
    if tf.active:
        if tf.cancelling:  # the arms go back; neither target is "in progress" any more
            return _refuse(C.TRANSFORM_RUNNING, f"{what}: cancelling the running one")
        if tf.target is target:
            return CommandResult(Result.IN_PROGRESS, None, tf.progress)
        return _refuse(C.TRANSFORM_RUNNING, f"{what}: another one is running")
    est, sensors = s.estimate, s.sensors
    if est is None or sensors is None:
        return _no_data(what)
    if s.flying:
        return _refuse(C.FLYING, f"{what}: vehicle is flying; land first")
    if not s.armed:
        return _refuse(C.NOT_ARMED, f"{what}: vehicle is disarmed; arm first")
    if s.configuration is target and tf.fault is None:
        return ACCEPTED
    still = _stationary_refusal(core, s)
    if still is not None:
        return _refuse(C.VEHICLE_MOVING, f"{what}: {still}")
    if est.tilt_rad > math.radians(core.params["HGAR_TF_TILT_MAX"]):
        return _refuse(C.TILT_TOO_LARGE, f"{what}: tilt above the transform limit")
    if not sensors.manipulator_home:
        return _refuse(C.MANIPULATOR_OUT, f"{what}: manipulator not at home")
    if s.health.battery_low or s.health.battery_critical:
        return _refuse(C.BATTERY_LOW, f"{what}: battery low")
    refusal = core.sequencer.start(target, est.t_s, sensors.arms)
    if refusal is not None:
        return CommandResult.refused(refusal.prefixed(what))
    core.transform_commanded = True
    core.sequencer_changed()
    return CommandResult(Result.IN_PROGRESS, None, core.sequencer.progress)


def _cancel_transform(core: FirmwareCore, s: VehicleStatus, cmd: CancelTransform) -> CommandResult:
    if not s.transform.active:
        return _refuse(C.NOT_TRANSFORMING, "Cancel refused: no transformation running")
    refusal = core.sequencer.cancel(s.t_us * 1e-6)
    if refusal is not None:
        return CommandResult.refused(refusal.prefixed("Cancel refused"))
    core.sequencer_changed()
    return ACCEPTED


# --------------------------------------------------------------------------- payload


def _set_payload(core: FirmwareCore, s: VehicleStatus, cmd: SetPayload) -> CommandResult:
    reason = core.payload.set(cmd.payload_kg, PayloadSource.COMMANDED)
    if reason is not None:
        return _refuse(C.OUT_OF_RANGE, f"Set payload refused: {reason}")
    core.notify(Severity.INFO, f"Payload set to {core.payload.state.payload_kg:.3f} kg")
    return ACCEPTED


def _gripper(core: FirmwareCore, s: VehicleStatus, cmd: Gripper) -> CommandResult:
    if s.flying:
        return _refuse(C.FLYING, "Gripper refused: only on the ground")
    if s.gripper_busy:
        return _refuse(C.GRAB_IN_PROGRESS, "Gripper refused: grab in progress")
    core.gripper_closed = cmd.grab
    if cmd.grab:
        core.payload.start_grab(s.t_us * 1e-6)
    else:
        core.payload.set(0.0, PayloadSource.GRIPPER)
        core.notify(Severity.INFO, "Gripper released: payload 0 kg")
    return ACCEPTED


# --------------------------------------------------------------------------- streamed inputs


def _offboard(core: FirmwareCore, s: VehicleStatus, cmd: OffboardSetpoint) -> CommandResult:
    core.pilot.offboard = cmd
    core.pilot.offboard_t_s = s.t_us * 1e-6
    return ACCEPTED


def _manual(core: FirmwareCore, s: VehicleStatus, cmd: ManualControl) -> CommandResult:
    core.pilot.manual = cmd
    core.pilot.manual_t_s = s.t_us * 1e-6
    return ACCEPTED


def _gcs_heartbeat(core: FirmwareCore, s: VehicleStatus, cmd: GcsHeartbeat) -> CommandResult:
    core.supervisor.gcs_heartbeat(s.t_us * 1e-6)
    return ACCEPTED


# --------------------------------------------------------------------------- missions


def _upload(core: FirmwareCore, s: VehicleStatus, cmd: UploadPlan) -> CommandResult:
    mission = cmd.mission_type is MissionType.MISSION
    if mission and s.mode is ModeId.MISSION and s.mission_active:
        return _refuse(C.MISSION_RUNNING, "Upload refused: mission running; change mode")
    refusal = core.store.replace(cmd.mission_type, cmd.items)
    if refusal is not None:
        return CommandResult.refused(refusal.prefixed("Plan refused"))
    if mission:
        core.executor.plan_replaced()
    return ACCEPTED


def _set_current(core: FirmwareCore, s: VehicleStatus, cmd: SetMissionCurrent) -> CommandResult:
    refusal = core.executor.set_current(cmd.seq)
    return ACCEPTED if refusal is None else CommandResult.refused(refusal)


def _start_mission(core: FirmwareCore, s: VehicleStatus, cmd: StartMission) -> CommandResult:
    if not core.executor.has_plan():
        return _refuse(C.NO_MISSION, "Mission refused: no mission uploaded")
    inp = core.mode_inputs()
    if inp is None:
        return _no_data("Mission refused")
    if s.mode is not ModeId.MISSION:
        refusal = core.modes.refusal(ModeId.MISSION, inp)
        if refusal is not None:
            return CommandResult.refused(refusal.prefixed("Mission refused"))
    refusal = core.executor.set_current(cmd.first_seq)
    if refusal is not None:
        return CommandResult.refused(refusal)
    if s.mode is ModeId.MISSION:
        core.modes.current.request(inp, None)  # start over at the chosen item
        return ACCEPTED
    core.switch_mode(ModeId.MISSION)
    return ACCEPTED


Handler = Callable[[FirmwareCore, VehicleStatus, Any], CommandResult]

HANDLERS: dict[type, Handler] = {
    Arm: _arm,
    Disarm: _disarm,
    Takeoff: _takeoff,
    Land: _land,
    ReturnToLaunch: _return,
    SetMode: _set_mode,
    Reposition: _reposition,
    ChangeAltitude: _change_altitude,
    ChangeSpeed: _change_speed,
    AttitudeTarget: _attitude_target,
    Transform: _transform,
    CancelTransform: _cancel_transform,
    SetPayload: _set_payload,
    Gripper: _gripper,
    DriveTo: _drive_to,
    OffboardSetpoint: _offboard,
    ManualControl: _manual,
    GcsHeartbeat: _gcs_heartbeat,
    UploadPlan: _upload,
    SetMissionCurrent: _set_current,
    StartMission: _start_mission,
}
"""Every command the firmware executes, by its type."""

STREAMED: frozenset[type] = frozenset({OffboardSetpoint, ManualControl, GcsHeartbeat})
"""Commands that only record an input (at up to 50 Hz): nothing the status shows changes."""
