"""What the viewer knows of each vehicle: state rebuilt from decoded MAVLink messages.

Role: docs/viewer.md 3. ``Fleet.feed(msg, now_s)`` routes one decoded message to the
``VehicleTrack`` of its sysid; a table maps each message type to the handler that turns its wire
units into SI/NED fields (docs/mavlink.md 5.3, 6.1 and 6.2): LOCAL_POSITION_NED (m, m/s),
ATTITUDE_QUATERNION (body FRD -> NED; ATTITUDE's ZYX Euler angles when no quaternion comes),
HGAR_STATUS (rad, rad/s, kg, SI already), ESC_STATUS (rpm -> rad/s, for vehicles without
HGAR_STATUS), BATTERY_STATUS (mV, cA, %), EXTENDED_SYS_STATE, HEARTBEAT (armed bit, PX4 custom
mode), HOME_POSITION, MISSION_CURRENT, POSITION_TARGET_LOCAL_NED and
STATUSTEXT (chunks joined by id). Uplink frames that a telemetry log also holds (a ground station's
SET_POSITION_TARGET_LOCAL_NED, MISSION_COUNT and MISSION_ITEM_INT addressed to a vehicle) give its
setpoint and uploaded plan in a replay.

A track is created by a HEARTBEAT of a vehicle (not a GCS, not MAV_AUTOPILOT_INVALID) and fed
only by its own sysid. No sockets, no clock: ``now_s`` is passed in (wall time when live, log time
in a replay) and only serves liveness; plots use vehicle time (time_boot_ms). Tracks hold plain
floats and deques, so ``copy.deepcopy`` of a fleet is a replay keyframe.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hgar_view.dialect import enum_label, hgar

PLOT_POINTS = 400
"""Samples kept per plotted series (40 s of 10 Hz streams)."""
TRAIL_POINTS = 3000
TRAIL_STEP_M = 0.02
"""A trail point is added when the CG moved this far from the last one."""
TEXTS_KEPT = 6
LOST_AFTER_S = 3.0
"""No message for this long: the vehicle is shown as lost."""
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
EARTH_RADIUS_M = 6378137.0
"""The flat-earth map of docs/mavlink.md 4 (docs/model.md 1.4), used about the home position."""
UINT16_MAX = 65535
INT32_MAX = 2**31 - 1

_GCS_TYPE = hgar.MAV_TYPE_GCS
_NO_AUTOPILOT = hgar.MAV_AUTOPILOT_INVALID
_ARMED = hgar.MAV_MODE_FLAG_SAFETY_ARMED
_CUSTOM_MODE = hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED

PX4_MODES: dict[tuple[int, int], str] = {
    (1, 0): "Manual",
    (2, 0): "Altitude",
    (3, 0): "Position",
    (4, 1): "Ready",
    (4, 2): "Takeoff",
    (4, 3): "Hold",
    (4, 4): "Mission",
    (4, 5): "Return",
    (4, 6): "Land",
    (4, 8): "Follow me",
    (4, 9): "Precision land",
    (5, 0): "Acro",
    (6, 0): "Offboard",
    (7, 0): "Stabilized",
}
"""PX4 custom_mode = main << 16 | sub << 24 (px4_custom_mode.h), named as QGroundControl names
them; the names of docs/mavlink.md 4.1. Sub modes count only for AUTO (main 4)."""

_GLOBAL_FRAMES = frozenset(
    (
        hgar.MAV_FRAME_GLOBAL,
        hgar.MAV_FRAME_GLOBAL_INT,
        hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    )
)
_RELATIVE_FRAMES = frozenset(
    (hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT, hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
)
LOCAL_FRAME_SCALE = 1e4
"""MISSION_ITEM_INT in MAV_FRAME_LOCAL_NED carries x, y in metres x 1e4 (docs/mavlink.md 6.2)."""
_HORIZONTAL_MASK = hgar.POSITION_TARGET_TYPEMASK_X_IGNORE | hgar.POSITION_TARGET_TYPEMASK_Y_IGNORE
_Z_MASK = hgar.POSITION_TARGET_TYPEMASK_Z_IGNORE


def px4_mode_name(custom_mode: int) -> str:
    """Mode name of a PX4 custom_mode word, or ``custom main/sub`` when unknown."""
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF if main == 4 else 0
    return PX4_MODES.get((main, sub), f"custom {main}/{sub}")


def _finite(v: float) -> float:
    return v if math.isfinite(v) else math.nan


@dataclass
class Home:
    """HOME_POSITION: NED position [m] and the geodetic point it maps to (deg, m AMSL)."""

    ned_m: tuple[float, float, float]
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    def ned_of(self, frame: int, x: float, y: float, z: float) -> tuple[float, float, float] | None:
        """NED [m] of a mission position in a global frame (flat earth about home), or None."""
        lat = x * 1e-7
        lon = y * 1e-7
        north = self.ned_m[0] + math.radians(lat - self.lat_deg) * EARTH_RADIUS_M
        east = self.ned_m[1] + math.radians(lon - self.lon_deg) * EARTH_RADIUS_M * math.cos(
            math.radians(self.lat_deg)
        )
        if frame in _RELATIVE_FRAMES:
            down = self.ned_m[2] - z
        else:
            down = self.ned_m[2] - (z - self.alt_amsl_m)
        return (north, east, down)


@dataclass
class MissionPoint:
    """One stored mission item as sent (MISSION_ITEM_INT fields the view needs)."""

    seq: int
    command: int
    frame: int
    x: float
    y: float
    z: float

    def ned_m(self, home: Home | None) -> tuple[float, float, float] | None:
        """Where the item is, NED [m]; None without a position (or without home, if global)."""
        if self.frame == hgar.MAV_FRAME_LOCAL_NED:
            return (self.x / LOCAL_FRAME_SCALE, self.y / LOCAL_FRAME_SCALE, self.z)
        if self.frame not in _GLOBAL_FRAMES or home is None:
            return None
        if (self.x == 0 and self.y == 0) or INT32_MAX in (self.x, self.y):
            return None  # "lat/lon unset" (docs/mavlink.md 6.2): the item acts where it is
        return home.ned_of(self.frame, self.x, self.y, self.z)

    @classmethod
    def of(cls, msg: Any) -> MissionPoint:
        """The point of a MISSION_ITEM_INT."""
        return cls(msg.seq, msg.command, msg.frame, msg.x, msg.y, msg.z)

    @property
    def command_name(self) -> str:
        return enum_label("MAV_CMD", self.command)


@dataclass
class StatusText:
    t_s: float
    severity: int
    text: str

    @property
    def severity_name(self) -> str:
        return enum_label("MAV_SEVERITY", self.severity)


@dataclass
class Plots:
    """Plot series in vehicle time [s]: altitude and its setpoint [m], rotor speeds [rad/s],
    arm angles [rad]."""

    alt_t_s: deque[float] = field(default_factory=lambda: deque(maxlen=PLOT_POINTS))
    alt_m: deque[float] = field(default_factory=lambda: deque(maxlen=PLOT_POINTS))
    alt_setpoint_m: deque[float] = field(default_factory=lambda: deque(maxlen=PLOT_POINTS))
    hgar_t_s: deque[float] = field(default_factory=lambda: deque(maxlen=PLOT_POINTS))
    rotor_rad_s: tuple[deque[float], ...] = field(
        default_factory=lambda: tuple(deque(maxlen=PLOT_POINTS) for _ in range(4))
    )
    arm_rad: tuple[deque[float], ...] = field(
        default_factory=lambda: tuple(deque(maxlen=PLOT_POINTS) for _ in range(4))
    )


@dataclass
class VehicleTrack:
    """Everything known about one vehicle (sysid), SI units and NED; NaN = not received."""

    sysid: int
    seen_s: float = -math.inf
    """``now_s`` of the last message (liveness)."""
    t_boot_s: float = math.nan
    """Vehicle time of the last timed message [s]."""
    messages: int = 0
    # HEARTBEAT
    mav_type: int = 0
    autopilot: int = 0
    armed: bool = False
    mode: str = "?"
    system_status: int = 0
    # HGAR_STATUS
    hgar_seen: bool = False
    configuration: int = 0
    transform_phase: int = 0
    transform_progress_pct: int = 0
    arm_angle_rad: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    arm_lock_bits: int = 0
    rotor_rad_s: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    payload_kg: float = math.nan
    payload_source: int = -1
    payload_by_source_kg: dict[int, float] = field(default_factory=dict)
    """Last payload reported under each HGAR_PAYLOAD_SOURCE (commanded, gripper, estimated)."""
    gripper_closed: bool = False
    cg_offset_frd_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # pose
    pos_ned_m: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    vel_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q_body_ned: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    quaternion_seen: bool = False
    landed_state: int = 0
    # battery
    battery_v: float = math.nan
    battery_a: float = math.nan
    battery_pct: int = -1
    # where it goes
    home: Home | None = None
    setpoint_ned_m: tuple[float, float, float] | None = None
    """The position the vehicle reports as its setpoint (z NaN: a ground point); None: none."""
    setpoint_reported: bool = False
    """The vehicle sends POSITION_TARGET_LOCAL_NED (hgar-fc, PX4): its setpoint is the target."""
    mission: list[MissionPoint] = field(default_factory=list)
    mission_seq: int = -1
    mission_total: int = 0
    """MISSION_CURRENT.total (0: no mission); a download is due when it differs from ``mission``."""
    upload: list[MissionPoint | None] = field(default_factory=list)
    """A plan being uploaded by a ground station (seen in a telemetry log)."""
    texts: deque[StatusText] = field(default_factory=lambda: deque(maxlen=TEXTS_KEPT))
    _chunks: dict[int, list[str]] = field(default_factory=dict)
    trail_ned_m: deque[tuple[float, float, float]] = field(
        default_factory=lambda: deque(maxlen=TRAIL_POINTS)
    )
    plots: Plots = field(default_factory=Plots)

    # ---------------------------------------------------------------- derived

    @property
    def configuration_name(self) -> str:
        return enum_label("HGAR_CONFIGURATION", self.configuration) if self.hgar_seen else "?"

    @property
    def transform_phase_name(self) -> str:
        return enum_label("HGAR_TRANSFORM_PHASE", self.transform_phase) if self.hgar_seen else "?"

    @property
    def landed_state_name(self) -> str:
        return enum_label("MAV_LANDED_STATE", self.landed_state)

    @property
    def altitude_m(self) -> float:
        """Height above home [m] (h = -z, docs/model.md 1.1)."""
        return -self.pos_ned_m[2]

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vel_ned_m_s[0], self.vel_ned_m_s[1])

    @property
    def climb_m_s(self) -> float:
        return -self.vel_ned_m_s[2]

    @property
    def has_position(self) -> bool:
        return math.isfinite(self.pos_ned_m[0])

    def alive(self, now_s: float) -> bool:
        return now_s - self.seen_s <= LOST_AFTER_S

    def target_ned_m(self) -> tuple[float, float, float] | None:
        """What the vehicle is heading for: the setpoint it reports (None while it reports none);
        from a vehicle that does not report one, a streamed uplink setpoint or the current
        mission item."""
        if self.setpoint_reported or self.setpoint_ned_m is not None:
            return self.setpoint_ned_m
        for item in self.mission:
            if item.seq == self.mission_seq:
                return item.ned_m(self.home)
        return None

    def mission_ned_m(self) -> list[tuple[int, tuple[float, float, float]]]:
        """(seq, NED) of every mission item that has a position."""
        out = []
        for item in self.mission:
            p = item.ned_m(self.home)
            if p is not None:
                out.append((item.seq, p))
        return out

    def mission_wanted(self) -> bool:
        """True when MISSION_CURRENT names a plan other than the one held."""
        return self.mission_total != len(self.mission)


# --------------------------------------------------------------------------- handlers


def _time(track: VehicleTrack, msg: Any) -> None:
    track.t_boot_s = msg.time_boot_ms * 1e-3


def _heartbeat(track: VehicleTrack, msg: Any) -> None:
    track.mav_type = msg.type
    track.autopilot = msg.autopilot
    track.armed = bool(msg.base_mode & _ARMED)
    track.system_status = msg.system_status
    if msg.base_mode & _CUSTOM_MODE:
        track.mode = px4_mode_name(msg.custom_mode)


def _hgar_status(track: VehicleTrack, msg: Any) -> None:
    _time(track, msg)
    track.hgar_seen = True
    track.configuration = msg.configuration
    track.transform_phase = msg.transform_phase
    track.transform_progress_pct = msg.transform_progress
    angles = tuple(_finite(a) for a in msg.arm_angle)
    speeds = tuple(_finite(w) for w in msg.rotor_speed)
    track.arm_angle_rad = angles  # type: ignore[assignment]
    track.rotor_rad_s = speeds  # type: ignore[assignment]
    track.arm_lock_bits = msg.arm_lock
    track.payload_kg = _finite(msg.payload)
    track.payload_source = msg.payload_source
    track.payload_by_source_kg[msg.payload_source] = track.payload_kg
    track.gripper_closed = bool(msg.gripper_closed)
    track.cg_offset_frd_m = tuple(msg.cg_offset)  # type: ignore[assignment]
    p = track.plots
    p.hgar_t_s.append(track.t_boot_s)
    for i in range(4):
        p.rotor_rad_s[i].append(speeds[i])
        p.arm_rad[i].append(angles[i])


def _esc_status(track: VehicleTrack, msg: Any) -> None:
    if track.hgar_seen:
        return  # HGAR_STATUS carries the model rad/s directly (docs/mavlink.md 5.3)
    track.rotor_rad_s = tuple(float(r) * RPM_TO_RAD_S for r in msg.rpm[:4])  # type: ignore[assignment]


def _local_position(track: VehicleTrack, msg: Any) -> None:
    _time(track, msg)
    pos = (_finite(msg.x), _finite(msg.y), _finite(msg.z))
    track.pos_ned_m = pos
    track.vel_ned_m_s = (_finite(msg.vx), _finite(msg.vy), _finite(msg.vz))
    trail = track.trail_ned_m
    if math.isfinite(pos[0]) and math.isfinite(pos[1]) and math.isfinite(pos[2]):
        if not trail or math.dist(trail[-1], pos) >= TRAIL_STEP_M:
            trail.append(pos)
    p = track.plots
    p.alt_t_s.append(track.t_boot_s)
    p.alt_m.append(-pos[2])
    target = track.target_ned_m()
    p.alt_setpoint_m.append(-target[2] if target is not None else math.nan)


def _attitude_quaternion(track: VehicleTrack, msg: Any) -> None:
    _time(track, msg)
    track.q_body_ned = (msg.q1, msg.q2, msg.q3, msg.q4)
    track.quaternion_seen = True


def _attitude(track: VehicleTrack, msg: Any) -> None:
    """ZYX Euler angles (docs/model.md 1.2) -> quaternion, only while no quaternion arrives."""
    if track.quaternion_seen:
        return
    _time(track, msg)
    hr, hp, hy = 0.5 * msg.roll, 0.5 * msg.pitch, 0.5 * msg.yaw
    cr, sr = math.cos(hr), math.sin(hr)
    cp, sp = math.cos(hp), math.sin(hp)
    cy, sy = math.cos(hy), math.sin(hy)
    track.q_body_ned = (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def _extended_sys_state(track: VehicleTrack, msg: Any) -> None:
    track.landed_state = msg.landed_state


def _battery_status(track: VehicleTrack, msg: Any) -> None:
    mv = msg.voltages[0]
    track.battery_v = mv * 1e-3 if mv != UINT16_MAX else math.nan
    track.battery_a = msg.current_battery * 1e-2 if msg.current_battery >= 0 else math.nan
    track.battery_pct = msg.battery_remaining


def _home_position(track: VehicleTrack, msg: Any) -> None:
    track.home = Home(
        (msg.x, msg.y, msg.z), msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3
    )


def _mission_current(track: VehicleTrack, msg: Any) -> None:
    track.mission_seq = msg.seq
    total = getattr(msg, "total", UINT16_MAX)
    track.mission_total = 0 if total == UINT16_MAX else total


def _target_point(msg: Any) -> tuple[float, float, float] | None:
    """The position of a local NED target, z NaN when only x, y are set; None without x, y (a
    velocity target, or none: docs/mavlink.md 6.2)."""
    if msg.type_mask & _HORIZONTAL_MASK:
        return None
    z = math.nan if msg.type_mask & _Z_MASK else _finite(msg.z)
    return (_finite(msg.x), _finite(msg.y), z)


def _position_target(track: VehicleTrack, msg: Any) -> None:
    """POSITION_TARGET_LOCAL_NED from the vehicle: its live setpoint."""
    if msg.coordinate_frame != hgar.MAV_FRAME_LOCAL_NED:
        return
    track.setpoint_reported = True
    track.setpoint_ned_m = _target_point(msg)


def _statustext(track: VehicleTrack, msg: Any) -> None:
    raw = msg.text
    text = raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)
    text = text.split("\x00", 1)[0]
    chunk_id = getattr(msg, "id", 0)
    if chunk_id == 0:
        track.texts.append(StatusText(track.t_boot_s, msg.severity, text))
        return
    parts = track._chunks.setdefault(chunk_id, [])
    parts.append(text)
    if len(text) < 50:  # the last chunk is shorter (NUL-terminated), docs/mavlink.md 6.1
        track.texts.append(StatusText(track.t_boot_s, msg.severity, "".join(parts)))
        del track._chunks[chunk_id]


Handler = Callable[[VehicleTrack, Any], None]

HANDLERS: dict[str, Handler] = {
    "HEARTBEAT": _heartbeat,
    "HGAR_STATUS": _hgar_status,
    "ESC_STATUS": _esc_status,
    "LOCAL_POSITION_NED": _local_position,
    "ATTITUDE_QUATERNION": _attitude_quaternion,
    "ATTITUDE": _attitude,
    "EXTENDED_SYS_STATE": _extended_sys_state,
    "BATTERY_STATUS": _battery_status,
    "HOME_POSITION": _home_position,
    "MISSION_CURRENT": _mission_current,
    "POSITION_TARGET_LOCAL_NED": _position_target,
    "STATUSTEXT": _statustext,
}
"""Messages from a vehicle, by type: what each one changes in its track."""


# --------------------------------------------------------------------------- uplink (replay)


def _uplink_setpoint(track: VehicleTrack, msg: Any) -> None:
    """A ground station's streamed setpoint: the target of a vehicle that reports none itself."""
    if track.setpoint_reported or msg.coordinate_frame != hgar.MAV_FRAME_LOCAL_NED:
        return
    point = _target_point(msg)
    if point is not None:
        track.setpoint_ned_m = point


def _uplink_mission_count(track: VehicleTrack, msg: Any) -> None:
    if getattr(msg, "mission_type", 0) == hgar.MAV_MISSION_TYPE_MISSION:
        track.upload = [None] * msg.count


def _uplink_mission_item(track: VehicleTrack, msg: Any) -> None:
    if getattr(msg, "mission_type", 0) != hgar.MAV_MISSION_TYPE_MISSION:
        return
    if not 0 <= msg.seq < len(track.upload):
        return
    track.upload[msg.seq] = MissionPoint.of(msg)
    if all(m is not None for m in track.upload):
        track.mission = list(track.upload)  # type: ignore[arg-type]
        track.upload = []


UPLINK_HANDLERS: dict[str, Handler] = {
    "SET_POSITION_TARGET_LOCAL_NED": _uplink_setpoint,
    "MISSION_COUNT": _uplink_mission_count,
    "MISSION_ITEM_INT": _uplink_mission_item,
}
"""Messages a ground station sends to a vehicle (``target_system``), as a telemetry log holds
them: the setpoint it streams and the plan it uploads."""


# --------------------------------------------------------------------------- the fleet


class Fleet:
    """The tracks of every vehicle seen, by sysid (mutable; the caller serialises access)."""

    def __init__(self) -> None:
        self.tracks: dict[int, VehicleTrack] = {}
        self.messages = 0

    def feed(self, msg: Any, now_s: float) -> VehicleTrack | None:
        """Apply one decoded message; returns the track it changed, if any."""
        mtype = msg.get_type()
        src = msg.get_srcSystem()
        track = self.tracks.get(src)
        if track is None:
            if mtype == "HEARTBEAT" and msg.type != _GCS_TYPE and msg.autopilot != _NO_AUTOPILOT:
                track = self.tracks[src] = VehicleTrack(sysid=src)
            else:
                return self._uplink(msg, mtype)
        elif mtype == "HEARTBEAT" and (msg.type == _GCS_TYPE or msg.autopilot == _NO_AUTOPILOT):
            return None  # a GCS that shares the vehicle's sysid (MAVProxy does)
        self.messages += 1
        track.messages += 1
        track.seen_s = now_s
        handler = HANDLERS.get(mtype)
        if handler is not None:
            handler(track, msg)
        return track

    def _uplink(self, msg: Any, mtype: str) -> VehicleTrack | None:
        handler = UPLINK_HANDLERS.get(mtype)
        target = getattr(msg, "target_system", None)
        track = self.tracks.get(target) if handler is not None else None
        if track is None or msg.get_srcSystem() == track.sysid:
            return None
        handler(track, msg)  # type: ignore[misc]
        return track

    def sysids(self) -> list[int]:
        return sorted(self.tracks)
