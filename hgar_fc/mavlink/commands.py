"""Command protocol: COMMAND_LONG / COMMAND_INT -> facade commands, ACKs, resends, long commands.

Role: docs/mavlink.md 3 "Command protocol" and 4 (which MAV_CMD means what). One table,
``FACADE_COMMANDS``, maps each MAV_CMD id the firmware executes to a function that builds the
facade ``Command`` from the parameters (the commands the endpoint answers itself -- REQUEST_MESSAGE,
intervals, capabilities -- live in the endpoint's own table because they need its state). A
parameter that cannot be used raises ``CommandRefusedError`` and becomes DENIED with its reason.

Conventions taken from the clients (docs/mavlink.md 3): NaN in a parameter means "use the default"
(MAVSDK sends unset parameters as NaN); a resend of the same command with the same parameters
from the same sender within the dedupe window is answered again with the same result and executed
once, whatever its ``confirmation`` (MAVSDK increments it, QGC does not); COMMAND_INT carries
positions as degE7 integers in ``x``/``y`` with INT32_MAX meaning "not set".

Units: altitudes in metres above home (h = -z, home at the NED origin, docs/model.md 1.4), speeds
m/s,
yaw from degrees to radians and all lat/lon through ``hgar_fc.mavlink.convert``.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hgar_fc.firmware.types import (
    Arm,
    ChangeAltitude,
    ChangeSpeed,
    Command,
    CommandResult,
    Disarm,
    Gripper,
    Land,
    LongCommand,
    ManualControl,
    MissionItemKind,
    MissionType,
    OffboardSetpoint,
    Reposition,
    Result,
    ReturnToLaunch,
    SetMissionCurrent,
    SetMode,
    SetPayload,
    StartMission,
    Takeoff,
    TelemetrySnapshot,
    Transform,
)
from hgar_fc.mavlink import convert, ranges
from hgar_fc.mavlink.dialect import hgar

ARM_FORCE_MAGIC = 21196
"""MAV_CMD_COMPONENT_ARM_DISARM param2 that forces arming/disarming (PX4, ArduPilot)."""

INT32_UNSET = convert.INT32_MAX
"""COMMAND_INT x/y value meaning "not set"."""

PROGRESS_UNKNOWN = 255
"""COMMAND_ACK.progress when the progress of an IN_PROGRESS command is not known."""

RELATIVE_ALT_FRAMES = frozenset(
    {hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT, hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
)
AMSL_FRAMES = frozenset({hgar.MAV_FRAME_GLOBAL, hgar.MAV_FRAME_GLOBAL_INT})


class CommandRefusedError(Exception):
    """A command's parameters cannot be used; ``result`` and ``reason`` go into the answer."""

    def __init__(self, reason: str, result: Result = Result.DENIED) -> None:
        super().__init__(reason)
        self.reason = reason
        self.result = result


_KEY = struct.Struct("<HiB7fii")


@dataclass(frozen=True, slots=True)
class CommandArgs:
    """One received COMMAND_LONG or COMMAND_INT, independent of which it was."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    """param1..param7; for COMMAND_INT param5/param6 are ``x``/``y`` as floats."""
    frame: int
    """COMMAND_INT frame; for COMMAND_LONG the frame PX4 assumes (GLOBAL, AMSL)."""
    is_int: bool
    x: int
    """COMMAND_INT x (degE7 for global frames); unused for COMMAND_LONG."""
    y: int
    sender_system: int
    sender_component: int
    confirmation: int

    def dedupe_key(self) -> bytes:
        """Bytes that equal for a resend of the same command (NaN compares equal by its bits);
        the last two are the sender's system and component ids."""
        return _KEY.pack(
            self.command, self.frame, self.is_int, *self.params, self.x, self.y
        ) + bytes((self.sender_system & 0xFF, self.sender_component & 0xFF))

    @staticmethod
    def from_long(msg: Any) -> CommandArgs:
        return CommandArgs(
            command=msg.command,
            params=(
                msg.param1,
                msg.param2,
                msg.param3,
                msg.param4,
                msg.param5,
                msg.param6,
                msg.param7,
            ),
            frame=hgar.MAV_FRAME_GLOBAL,
            is_int=False,
            x=0,
            y=0,
            sender_system=msg.get_srcSystem(),
            sender_component=msg.get_srcComponent(),
            confirmation=msg.confirmation,
        )

    @staticmethod
    def from_int(msg: Any) -> CommandArgs:
        return CommandArgs(
            command=msg.command,
            params=(
                msg.param1,
                msg.param2,
                msg.param3,
                msg.param4,
                float(msg.x),
                float(msg.y),
                msg.z,
            ),
            frame=msg.frame,
            is_int=True,
            x=msg.x,
            y=msg.y,
            sender_system=msg.get_srcSystem(),
            sender_component=msg.get_srcComponent(),
            confirmation=0,
        )


# --------------------------------------------------------------------------- parameter access


def optional(value: float, what: str) -> float | None:
    """NaN -> None ("use the default"); +-inf is refused; finite values pass."""
    if value != value:
        return None
    if math.isinf(value):
        raise CommandRefusedError(f"{what} {value!r} is not finite")
    return value


def required(value: float, what: str) -> float:
    """A parameter that has no default: NaN or +-inf is refused."""
    if not math.isfinite(value):
        raise CommandRefusedError(f"{what} is required (got {value!r})")
    return value


NO_STATE = "vehicle state not available yet"


def state(snap: TelemetrySnapshot | None) -> TelemetrySnapshot:
    """The snapshot a command needs, or TEMPORARILY_REJECTED while the firmware has none."""
    if snap is None:
        raise CommandRefusedError(NO_STATE, Result.TEMPORARILY_REJECTED)
    return snap


def _unwrap(value: Any) -> Any:
    if isinstance(value, convert.Refusal):
        raise CommandRefusedError(value.reason)
    return value


def _height_above_home_m(alt_m: float, frame: int, snap: TelemetrySnapshot | None) -> float:
    """Height above home of an altitude given in a global frame (AMSL minus home's AMSL, or the
    relative altitude as it is)."""
    if frame in AMSL_FRAMES:
        s = state(snap)
        return s.home_ned_m[2] - convert.amsl_m_to_down_m(alt_m, s.origin)
    if frame in RELATIVE_ALT_FRAMES:
        return -convert.relative_alt_m_to_down_m(alt_m)
    raise CommandRefusedError(f"altitude frame {frame} unsupported (0, 3, 5, 6 only)")


def _horizontal_ned_m(
    args: CommandArgs, snap: TelemetrySnapshot | None
) -> tuple[float, float] | None:
    """(north_m, east_m) of the command's latitude/longitude, or None when they are not set."""
    if args.is_int:
        if args.x == INT32_UNSET or args.y == INT32_UNSET:
            return None
        return convert.lat_lon_e7_to_ned(args.x, args.y, state(snap).origin)
    lat = optional(args.params[4], "latitude")
    lon = optional(args.params[5], "longitude")
    if lat is None or lon is None:
        return None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise CommandRefusedError(f"latitude/longitude {lat!r}/{lon!r} out of range")
    return convert.lat_lon_deg_to_ned(lat, lon, state(snap).origin)


# --------------------------------------------------------------------------- the mapping table


def _arm_disarm(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    force = a.params[1] == ARM_FORCE_MAGIC
    if a.params[0] == 1.0:
        return Arm(force=force)
    if a.params[0] == 0.0:
        return Disarm(force=force)
    raise CommandRefusedError(f"param1 {a.params[0]!r} must be 1 (arm) or 0 (disarm)")


def _takeoff(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    alt = optional(a.params[6], "takeoff altitude")
    if alt is None:
        return Takeoff(None)
    return Takeoff(_height_above_home_m(alt, a.frame, s))


def _land(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return Land()


def _return_to_launch(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return ReturnToLaunch()


def _set_mode(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    p = a.params
    return SetMode(_unwrap(convert.mode_from_do_set_mode(p[0], p[1], p[2])))


def _set_standard_mode(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return SetMode(_unwrap(convert.mode_from_standard_mode(a.params[0])))


def _reposition(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    p = a.params
    speed = optional(p[0], "ground speed")
    if speed is not None and speed < 0.0:
        speed = None  # -1: the default speed
    yaw_deg = optional(p[3], "yaw")
    ne = _horizontal_ned_m(a, s)
    alt = optional(p[6], "altitude")
    height = None if alt is None else _height_above_home_m(alt, a.frame, s)
    # The range rules of waypoints (docs/mavlink.md 3.4).
    if ne is not None:
        _refuse(ranges.distance_refusal(ne[0], ne[1], state(s).home_ned_m, "Reposition target"))
    if height is not None:
        _refuse(ranges.height_refusal(height, -ranges.BELOW_HOME_TOLERANCE_M, "Reposition"))
    return Reposition(
        north_m=None if ne is None else ne[0],
        east_m=None if ne is None else ne[1],
        altitude_m=height,
        yaw_rad=None if yaw_deg is None else convert.deg_to_rad(yaw_deg),
        speed_m_s=speed,
    )


def _refuse(reason: str | None) -> None:
    if reason is not None:
        raise CommandRefusedError(reason)


def _change_altitude(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    alt = required(a.params[0], "altitude (param1)")
    frame = optional(a.params[1], "frame (param2)")
    return ChangeAltitude(
        _height_above_home_m(alt, hgar.MAV_FRAME_GLOBAL if frame is None else int(frame), s)
    )


def _change_speed(a: CommandArgs, s: TelemetrySnapshot | None) -> Command | None:
    speed = optional(a.params[1], "speed (param2)")
    if speed is None or speed == -1.0:
        return None  # "no change"
    if speed < 0.0:
        raise CommandRefusedError(f"speed {speed!r} m/s must be >= 0 (or -1: no change)")
    return ChangeSpeed(speed)


def _gripper(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    action = a.params[1]
    if action == hgar.GRIPPER_ACTION_GRAB:
        return Gripper(grab=True)
    if action == hgar.GRIPPER_ACTION_RELEASE:
        return Gripper(grab=False)
    raise CommandRefusedError(f"gripper action {action!r} must be 0 (release) or 1 (grab)")


def _seq(value: float | None, what: str) -> int:
    if value is None:
        return 0
    if value != int(value) or value < 0:
        raise CommandRefusedError(f"{what} {value!r} must be an integer >= 0")
    return int(value)


def _mission_start(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return StartMission(_seq(optional(a.params[0], "first item"), "first item"))


def _land_start(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    """MAV_CMD_DO_LAND_START (MAVProxy's ``land``): continue the mission from its landing, as PX4
    does; the landing is the first LAND (or RETURN_TO_LAUNCH) item, since plans here have no
    DO_LAND_START marker. Without one the command is refused (Land mode lands where it is)."""
    plan = state(s).plans.get(MissionType.MISSION, ())
    for item in plan:
        if item.kind in _LANDING_KINDS:
            return StartMission(item.seq)
    raise CommandRefusedError("No landing in the mission; use Land mode")


_LANDING_KINDS = frozenset({MissionItemKind.LAND, MissionItemKind.RETURN_TO_LAUNCH})


def _set_mission_current(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    seq = required(a.params[0], "mission sequence number (param1)")
    return SetMissionCurrent(_seq(seq, "mission sequence number"))


def _transform(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return Transform(_unwrap(convert.transform_target(a.params[0])))


def _set_payload(a: CommandArgs, s: TelemetrySnapshot | None) -> Command:
    return SetPayload(required(a.params[0], "payload mass (param1, kg)"))


Mapper = Callable[[CommandArgs, TelemetrySnapshot | None], Command | None]
"""Builds the facade command (None: nothing to do, ACCEPTED) or raises CommandRefusedError."""

FACADE_COMMANDS: dict[int, Mapper] = {
    hgar.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
    hgar.MAV_CMD_NAV_TAKEOFF: _takeoff,
    hgar.MAV_CMD_NAV_LAND: _land,
    hgar.MAV_CMD_NAV_RETURN_TO_LAUNCH: _return_to_launch,
    hgar.MAV_CMD_DO_SET_MODE: _set_mode,
    hgar.MAV_CMD_DO_SET_STANDARD_MODE: _set_standard_mode,
    hgar.MAV_CMD_DO_REPOSITION: _reposition,
    hgar.MAV_CMD_DO_CHANGE_ALTITUDE: _change_altitude,
    hgar.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    hgar.MAV_CMD_DO_GRIPPER: _gripper,
    hgar.MAV_CMD_MISSION_START: _mission_start,
    hgar.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
    hgar.MAV_CMD_DO_LAND_START: _land_start,
    hgar.MAV_CMD_HGAR_TRANSFORM: _transform,
    hgar.MAV_CMD_HGAR_SET_PAYLOAD: _set_payload,
}
"""Every MAV_CMD the firmware executes, and how its parameters become a facade Command."""

LONG_COMMANDS: dict[int, LongCommand] = {hgar.MAV_CMD_HGAR_TRANSFORM: LongCommand.TRANSFORM}
"""Commands that may answer IN_PROGRESS, by the ``LongCommandFinished.command`` that ends them."""


def ack_message(
    command: int, result: CommandResult, target_system: int, target_component: int
) -> Any:
    """COMMAND_ACK for ``result`` (progress only for IN_PROGRESS)."""
    progress = 0
    if result.result is Result.IN_PROGRESS:
        p = result.progress
        progress = PROGRESS_UNKNOWN if p is None else max(0, min(100, int(p)))
    return hgar.MAVLink_command_ack_message(
        command, int(result.result), progress, 0, target_system, target_component
    )


# --------------------------------------------------------------------------- resends


@dataclass
class _Remembered:
    key: bytes
    result: CommandResult
    last_seen_us: int
    pinned: bool
    """True while a long command runs: its entry must outlive the window."""
    confirmation: int = 0
    """The highest ``confirmation`` seen of this command's copies."""


class CommandDeduper:
    """Remembers each sender's last command so that its resends are answered, not re-executed.

    Only the *last* command of a sender (per link) counts: a client resends a command only while
    it waits for that command's ACK, so a different command in between means the earlier one is
    done -- ARM, DISARM, ARM within the window therefore arms again. A resend arriving within
    ``window_us`` of the previous copy refreshes the entry, so a whole resend train (MAVSDK: every
    0.5 s) maps onto one execution; a running long command's entry does not expire. A client that
    numbers its resends (``confirmation`` 1, 2, ...: MAVSDK and ``ground_station.client``) says how
    many copies it sent since the last one seen: a copy whose ``confirmation`` is k above it may
    come k windows after it (copies lost on the way, or a client that stalled between them), and
    is still that train, never a new command (docs/mavlink.md 3.2).
    """

    def __init__(self, window_us: int) -> None:
        self._window_us = window_us
        self._last: dict[tuple[object, bytes], _Remembered] = {}

    @staticmethod
    def _sender(key: bytes) -> bytes:
        return key[-2:]

    def lookup(
        self, link: object, key: bytes, t_us: int, confirmation: int = 0
    ) -> CommandResult | None:
        """The remembered result if ``key`` resends the sender's last command, else None."""
        slot = (link, self._sender(key))
        entry = self._last.get(slot)
        if entry is None or entry.key != key:
            return None
        windows = max(1, confirmation - entry.confirmation)
        if not entry.pinned and t_us - entry.last_seen_us > windows * self._window_us:
            del self._last[slot]
            return None
        entry.last_seen_us = t_us
        entry.confirmation = max(entry.confirmation, confirmation)
        return entry.result

    def remember(
        self, link: object, key: bytes, t_us: int, result: CommandResult, confirmation: int = 0
    ) -> None:
        pinned = result.result is Result.IN_PROGRESS
        self._last[(link, self._sender(key))] = _Remembered(key, result, t_us, pinned, confirmation)

    def finish(self, link: object, key: bytes, t_us: int, result: CommandResult) -> None:
        """The final result of a long command: its resends get it, within the window."""
        slot = (link, self._sender(key))
        entry = self._last.get(slot)
        if entry is not None and entry.key == key:
            self._last[slot] = _Remembered(key, result, t_us, False, entry.confirmation)

    def forget_link(self, link: object) -> None:
        for slot in [s for s in self._last if s[0] == link]:
            del self._last[slot]


@dataclass
class PendingLongCommand:
    """A command answered IN_PROGRESS whose final ACK is still owed (mutable)."""

    link: object
    command: int
    name: LongCommand
    sender_system: int
    sender_component: int
    key: bytes
    last_progress_us: int


# --------------------------------------------------------------------------- streamed control


_MASK_POS = (
    hgar.POSITION_TARGET_TYPEMASK_X_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_Z_IGNORE
)
_MASK_VEL = (
    hgar.POSITION_TARGET_TYPEMASK_VX_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_VY_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_VZ_IGNORE
)
_MASK_YAW = hgar.POSITION_TARGET_TYPEMASK_YAW_IGNORE
_MASK_YAW_RATE = hgar.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE

_LOCAL_FRAMES = frozenset({hgar.MAV_FRAME_LOCAL_NED, hgar.MAV_FRAME_LOCAL_OFFSET_NED})
_BODY_FRAMES = frozenset(
    {hgar.MAV_FRAME_BODY_NED, hgar.MAV_FRAME_BODY_OFFSET_NED, hgar.MAV_FRAME_BODY_FRD}
)
_GLOBAL_TARGET_FRAMES = frozenset(
    {
        hgar.MAV_FRAME_GLOBAL,
        hgar.MAV_FRAME_GLOBAL_INT,
        hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    }
)


def _vec(a: float, b: float, c: float) -> tuple[float, float, float] | None:
    """A used vector; None if any component is not finite (treated like an ignored group)."""
    if math.isfinite(a) and math.isfinite(b) and math.isfinite(c):
        return (a, b, c)
    return None


def _yaw_parts(msg: Any) -> tuple[float | None, float | None]:
    mask = msg.type_mask
    yaw = None if mask & _MASK_YAW or not math.isfinite(msg.yaw) else msg.yaw
    rate = None if mask & _MASK_YAW_RATE or not math.isfinite(msg.yaw_rate) else msg.yaw_rate
    return yaw, rate


def offboard_from_local(msg: Any, snap: TelemetrySnapshot) -> OffboardSetpoint | str:
    """SET_POSITION_TARGET_LOCAL_NED -> OffboardSetpoint, honouring type_mask (a position or
    velocity group is used only when none of its three components is ignored).

    Frames: LOCAL_NED (absolute), LOCAL_OFFSET_NED (position relative to the vehicle), BODY_NED /
    BODY_OFFSET_NED / BODY_FRD (relative to the vehicle and rotated by its yaw, as PX4 does).
    In body frames ``vx`` is also the forward speed used in GROUND configuration.
    """
    frame, mask = msg.coordinate_frame, msg.type_mask
    if frame not in _LOCAL_FRAMES and frame not in _BODY_FRAMES:
        return f"SET_POSITION_TARGET_LOCAL_NED frame {frame} unsupported"
    pos = None if mask & _MASK_POS else _vec(msg.x, msg.y, msg.z)
    vel = None if mask & _MASK_VEL else _vec(msg.vx, msg.vy, msg.vz)
    forward = None
    if frame in _BODY_FRAMES:
        psi = snap.euler_rad[2]
        c, s = math.cos(psi), math.sin(psi)
        if vel is not None:
            forward = vel[0]
            vel = (c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2])
        if pos is not None:
            pos = (c * pos[0] - s * pos[1], s * pos[0] + c * pos[1], pos[2])
    if pos is not None and frame != hgar.MAV_FRAME_LOCAL_NED:
        n, e, d = snap.pos_ned_m
        pos = (n + pos[0], e + pos[1], d + pos[2])
    yaw, rate = _yaw_parts(msg)
    return OffboardSetpoint(
        pos_ned_m=pos,
        vel_ned_m_s=vel,
        yaw_rad=yaw,
        yaw_rate_rad_s=rate,
        forward_speed_m_s=forward,
    )


def offboard_from_global(msg: Any, snap: TelemetrySnapshot) -> OffboardSetpoint | str:
    """SET_POSITION_TARGET_GLOBAL_INT -> OffboardSetpoint (lat/lon degE7, altitude AMSL for
    GLOBAL[_INT], above home for GLOBAL_RELATIVE_ALT[_INT]); velocities are NED."""
    frame, mask = msg.coordinate_frame, msg.type_mask
    if frame not in _GLOBAL_TARGET_FRAMES:
        return f"SET_POSITION_TARGET_GLOBAL_INT frame {frame} unsupported"
    pos = None
    if not mask & _MASK_POS and math.isfinite(msg.alt):
        north, east = convert.lat_lon_e7_to_ned(msg.lat_int, msg.lon_int, snap.origin)
        if frame in AMSL_FRAMES:
            down = convert.amsl_m_to_down_m(msg.alt, snap.origin)
        else:
            down = convert.relative_alt_m_to_down_m(msg.alt)
        pos = (north, east, down)
    vel = None if mask & _MASK_VEL else _vec(msg.vx, msg.vy, msg.vz)
    yaw, rate = _yaw_parts(msg)
    return OffboardSetpoint(pos_ned_m=pos, vel_ned_m_s=vel, yaw_rad=yaw, yaw_rate_rad_s=rate)


def set_mode_command(msg: Any) -> SetMode | str:
    """SET_MODE (QGC-PX4's mode switch, no ACK) -> SetMode, or why not."""
    mode = convert.mode_from_set_mode(msg.base_mode, msg.custom_mode)
    if isinstance(mode, convert.Refusal):
        return mode.reason
    return SetMode(mode)


def manual_control(msg: Any) -> ManualControl:
    """MANUAL_CONTROL -> ManualControl: x, y, r in -1..1, z (throttle) in 0..1; an axis marked
    invalid (INT16_MAX) reads as centred."""
    axis = convert.manual_axis_to_unit
    z = min(max(axis(msg.z, 0.5), 0.0), 1.0)
    return ManualControl(x=axis(msg.x, 0.0), y=axis(msg.y, 0.0), z=z, r=axis(msg.r, 0.0))
