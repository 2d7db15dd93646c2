"""Wire units and wire enumerations: the only place where SI/NED values become MAVLink fields.

Role: plain functions (numbers in, numbers out; no pymavlink message objects in any signature) used
by the endpoint and the ground station alike. Inside the project everything is SI, NED earth frame,
FRD body frame, radians (docs/model.md 1); here it becomes degE7, mm, cm/s, cdeg, mV, cA, %, PX4
custom_mode words and MISSION_ITEM_INT fields, and back.

Equations (docs/model.md 1.4, flat earth about the GeoOrigin (lat0, lon0, h0_AMSL), R_E = 6 378 137
m):
    lat = lat0 + deg(x / R_E),  lon = lon0 + deg(y / (R_E cos lat0))   [degE7 on the wire]
    alt = (h0 - z) * 1000 [mm AMSL],  relative_alt = -z * 1000 [mm],  vx, vy, vz in cm/s
    hdg = round(100 deg(psi mod 2 pi)) mod 36000 [cdeg],  ATTITUDE yaw = wrap_pi(psi) in (-pi, pi]
"Relative" altitudes are relative to the NED origin, which is home (docs/model.md 1.1: origin at the
take-off point). Rotor speeds are the model's rad/s (docs/model.md 3.4): ``rotor_rad_s_to_rpm`` is
the
plain unit change of that number, not a physical propeller rpm.

Encoders saturate to the field's integer range and map NaN to the field's "unknown" value, so bad
telemetry never raises while packing. Decoders of client input return a ``Refusal`` or
``MissionRefusal`` carrying a human-readable reason instead of raising.

PX4 personality (docs/mavlink.md 4): custom_mode = main_mode << 16 | sub_mode << 24, values from PX4
``src/modules/commander/px4_custom_mode.h``; base_mode flags as PX4's
``get_mavlink_navigation_mode`` sets them; MAV_STANDARD_MODE as PX4's ``standard_modes.hpp`` maps
its multicopter modes (Hold and Offboard have no standard mode).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

from hgar_fc.firmware.types import (
    Configuration,
    GeoOrigin,
    MissionItem,
    MissionItemKind,
    MissionType,
    ModeId,
)
from hgar_fc.frames import wrap_2pi
from hgar_fc.interfaces import QuadBool, Vec3
from hgar_fc.mavlink.dialect import hgar as mav

EARTH_RADIUS_M = 6_378_137.0
"""Flat-earth radius of docs/model.md 1.4 (WGS-84 equatorial radius)."""

INT16_MIN, INT16_MAX = -(2**15), 2**15 - 1
UINT16_MAX = 2**16 - 1
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT32_MASK = 2**32 - 1
INT8_UNKNOWN = -1

_TAU = 2.0 * math.pi
_DEG_PER_RAD = 180.0 / math.pi
_RAD_PER_DEG = math.pi / 180.0
_E7 = 1e7
_LOCAL_XY_SCALE = 1e4
"""MISSION_ITEM_INT / COMMAND_INT local frames carry x, y in metres * 1e4."""
_RPM_PER_RAD_S = 60.0 / _TAU


@dataclass(frozen=True)
class Refusal:
    """A client value that cannot be converted; ``reason`` is meant for a STATUSTEXT."""

    reason: str


# Integer helpers.


def _sat(value: float, lo: int, hi: int, unknown: int) -> int:
    """round(value) saturated to [lo, hi]; NaN -> ``unknown``."""
    if value != value:
        return unknown
    if value >= hi:
        return hi
    if value <= lo:
        return lo
    return round(value)


# Angles.


def rad_to_deg(angle_rad: float) -> float:
    return angle_rad * _DEG_PER_RAD


def deg_to_rad(angle_deg: float) -> float:
    return angle_deg * _RAD_PER_DEG


def rad_to_cdeg(angle_rad: float) -> int:
    """Signed centidegrees, int32 (NaN -> INT32_MAX)."""
    return _sat(angle_rad * _DEG_PER_RAD * 100.0, INT32_MIN, INT32_MAX, INT32_MAX)


def cdeg_to_rad(angle_cdeg: float) -> float:
    return angle_cdeg * 0.01 * _RAD_PER_DEG


def heading_cdeg(psi_rad: float) -> int:
    """GLOBAL_POSITION_INT/VFR-style heading: round(100 deg(psi mod 2 pi)) mod 36000, uint16.

    NaN or infinite -> UINT16_MAX ("unknown" in MAVLink).
    """
    if not math.isfinite(psi_rad):
        return UINT16_MAX
    return round(100.0 * _DEG_PER_RAD * wrap_2pi(psi_rad)) % 36000


def heading_deg(psi_rad: float) -> int:
    """VFR_HUD heading: integer degrees 0..359 (NaN -> 0)."""
    if not math.isfinite(psi_rad):
        return 0
    return round(_DEG_PER_RAD * wrap_2pi(psi_rad)) % 360


# Position.


def deg_to_e7(angle_deg: float) -> int:
    """Degrees to int32 degE7 (NaN -> INT32_MAX, the MAVLink "unknown")."""
    return _sat(angle_deg * _E7, INT32_MIN, INT32_MAX, INT32_MAX)


def e7_to_deg(angle_e7: float) -> float:
    return angle_e7 / _E7


def ned_to_lat_lon_deg(north_m: float, east_m: float, origin: GeoOrigin) -> tuple[float, float]:
    """Flat-earth latitude and longitude in degrees of a NED point (docs/model.md 1.4)."""
    lat0 = origin.lat_deg
    lat = lat0 + _DEG_PER_RAD * (north_m / EARTH_RADIUS_M)
    lon = origin.lon_deg + _DEG_PER_RAD * (
        east_m / (EARTH_RADIUS_M * math.cos(lat0 * _RAD_PER_DEG))
    )
    return lat, lon


def ned_to_lat_lon_e7(north_m: float, east_m: float, origin: GeoOrigin) -> tuple[int, int]:
    """Flat-earth latitude and longitude in int degE7 of a NED point (docs/model.md 1.4)."""
    lat, lon = ned_to_lat_lon_deg(north_m, east_m, origin)
    return deg_to_e7(lat), deg_to_e7(lon)


def lat_lon_deg_to_ned(lat_deg: float, lon_deg: float, origin: GeoOrigin) -> tuple[float, float]:
    """Inverse of ``ned_to_lat_lon_deg``: (north_m, east_m) of a latitude/longitude."""
    lat0 = origin.lat_deg
    north = (lat_deg - lat0) * _RAD_PER_DEG * EARTH_RADIUS_M
    east = (
        (lon_deg - origin.lon_deg) * _RAD_PER_DEG * EARTH_RADIUS_M * math.cos(lat0 * _RAD_PER_DEG)
    )
    return north, east


def lat_lon_e7_to_ned(lat_e7: int, lon_e7: int, origin: GeoOrigin) -> tuple[float, float]:
    """Inverse of ``ned_to_lat_lon_e7``: (north_m, east_m) of a degE7 latitude/longitude."""
    return lat_lon_deg_to_ned(lat_e7 / _E7, lon_e7 / _E7, origin)


def alt_amsl_m(down_m: float, origin: GeoOrigin) -> float:
    """Altitude above mean sea level, m: h0 - z."""
    return origin.alt_amsl_m - down_m


def alt_amsl_mm(down_m: float, origin: GeoOrigin) -> int:
    """GLOBAL_POSITION_INT.alt / GPS_RAW_INT.alt: (h0 - z) * 1000, int32 mm."""
    return _sat((origin.alt_amsl_m - down_m) * 1000.0, INT32_MIN, INT32_MAX, INT32_MAX)


def relative_alt_mm(down_m: float) -> int:
    """GLOBAL_POSITION_INT.relative_alt: -z * 1000, int32 mm above home (the NED origin)."""
    return _sat(-down_m * 1000.0, INT32_MIN, INT32_MAX, INT32_MAX)


def amsl_m_to_down_m(alt_amsl_m_: float, origin: GeoOrigin) -> float:
    """NED z of an altitude above mean sea level (inverse of ``alt_amsl_m``)."""
    return origin.alt_amsl_m - alt_amsl_m_


def relative_alt_m_to_down_m(alt_m: float) -> float:
    """NED z of an altitude above home (the NED origin)."""
    return -alt_m


def m_to_mm(length_m: float) -> int:
    """Metres to int32 millimetres (NaN -> INT32_MAX)."""
    return _sat(length_m * 1000.0, INT32_MIN, INT32_MAX, INT32_MAX)


def m_to_cm_u16(length_m: float) -> int:
    """Non-negative metres to uint16 cm, e.g. GPS_RAW_INT eph/epv (NaN -> UINT16_MAX unknown)."""
    return _sat(length_m * 100.0, 0, UINT16_MAX, UINT16_MAX)


# Velocity.


def m_s_to_cm_s(speed_m_s: float) -> int:
    """GLOBAL_POSITION_INT vx/vy/vz: int16 cm/s, saturated (NaN -> 0)."""
    return _sat(speed_m_s * 100.0, INT16_MIN, INT16_MAX, 0)


def m_s_to_cm_s_u16(speed_m_s: float) -> int:
    """GPS_RAW_INT vel: uint16 cm/s ground speed (NaN -> UINT16_MAX unknown)."""
    return _sat(speed_m_s * 100.0, 0, UINT16_MAX, UINT16_MAX)


def cm_s_to_m_s(speed_cm_s: float) -> float:
    return speed_cm_s * 0.01


# Rotors, battery.


def rotor_rad_s_to_rpm(omega_rad_s: float) -> int:
    """ESC_STATUS.rpm, int32: the model's rad/s (docs/model.md 3.4) as rev/min, not a physical
    rpm."""
    return _sat(omega_rad_s * _RPM_PER_RAD_S, INT32_MIN, INT32_MAX, 0)


def volts_to_mv(voltage_v: float) -> int:
    """SYS_STATUS / BATTERY_STATUS voltage: uint16 mV (NaN -> UINT16_MAX "not provided")."""
    return _sat(voltage_v * 1000.0, 0, UINT16_MAX - 1, UINT16_MAX)


def amps_to_ca(current_a: float) -> int:
    """SYS_STATUS / BATTERY_STATUS current: int16 cA (NaN -> -1 "not measured")."""
    return _sat(current_a * 100.0, INT16_MIN, INT16_MAX, INT8_UNKNOWN)


def ah_to_mah(charge_ah: float) -> int:
    """BATTERY_STATUS.current_consumed: int32 mAh (NaN -> -1 "not provided")."""
    return _sat(charge_ah * 1000.0, INT32_MIN, INT32_MAX, INT8_UNKNOWN)


def remaining_percent(remaining_frac: float) -> int:
    """SYS_STATUS / BATTERY_STATUS battery_remaining: int8 0..100 % (NaN -> -1 unknown)."""
    return _sat(remaining_frac * 100.0, 0, 100, INT8_UNKNOWN)


def percent(fraction: float) -> int:
    """A 0..1 fraction as a whole percent 0..100 (VFR_HUD throttle); NaN -> 0."""
    return _sat(fraction * 100.0, 0, 100, 0)


def manual_axis_to_unit(value: int, invalid: float) -> float:
    """MANUAL_CONTROL axis (-1000..1000, INT16_MAX = invalid) -> -1..1; invalid -> ``invalid``."""
    if value == INT16_MAX:
        return invalid
    return min(max(value / 1000.0, -1.0), 1.0)


def celsius_to_cdegc(temperature_c: float) -> int:
    """SCALED_PRESSURE / BATTERY_STATUS temperature: int16 cdegC (NaN -> INT16_MAX unknown)."""
    return _sat(temperature_c * 100.0, INT16_MIN, INT16_MAX - 1, INT16_MAX)


def pa_to_hpa(pressure_pa: float) -> float:
    """SCALED_PRESSURE.press_abs: hPa."""
    return pressure_pa * 0.01


# HGAR_STATUS fields.


def arm_lock_bits(arm_locked: QuadBool) -> int:
    """HGAR_STATUS.arm_lock (HGAR_ARM_LOCK): bit i set when arm i+1 is locked."""
    bits = 0
    for i, locked in enumerate(arm_locked):
        if locked:
            bits |= 1 << i
    return bits


def arm_locked_from_bits(bits: int) -> QuadBool:
    """Inverse of ``arm_lock_bits``."""
    return (bool(bits & 1), bool(bits & 2), bool(bits & 4), bool(bits & 8))


# Time.


def time_boot_ms(t_us: int) -> int:
    """uint32 ``time_boot_ms`` of a simulation time in microseconds (wraps like the field)."""
    return (t_us // 1000) & UINT32_MASK


def us_to_ns(t_us: int) -> int:
    """TIMESYNC works in nanoseconds."""
    return t_us * 1000


def ns_to_us(t_ns: int) -> int:
    return t_ns // 1000


# Modes.


class Px4MainMode(IntEnum):
    """PX4 ``PX4_CUSTOM_MAIN_MODE`` (px4_custom_mode.h)."""

    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7


class Px4AutoSubMode(IntEnum):
    """PX4 ``PX4_CUSTOM_SUB_MODE_AUTO`` (px4_custom_mode.h)."""

    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


_FLAG_CUSTOM = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
_FLAG_ARMED = mav.MAV_MODE_FLAG_SAFETY_ARMED
_MANUAL_FLAGS = mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
_AUTO_FLAGS = (
    mav.MAV_MODE_FLAG_AUTO_ENABLED
    | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
    | mav.MAV_MODE_FLAG_GUIDED_ENABLED
)


def px4_custom_mode(main_mode: int, sub_mode: int = 0) -> int:
    """HEARTBEAT.custom_mode word: main_mode in bits 16..23, sub_mode in bits 24..31."""
    return ((main_mode & 0xFF) << 16) | ((sub_mode & 0xFF) << 24)


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    """(main_mode, sub_mode) of a custom_mode word."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


@dataclass(frozen=True)
class ModeWire:
    """How one mode looks on the wire."""

    mode: ModeId
    name: str
    """Name for AVAILABLE_MODES.mode_name (PX4's user-facing names)."""
    main_mode: int
    sub_mode: int
    standard_mode: int
    """MAV_STANDARD_MODE (NON_STANDARD where PX4 has none for a multicopter)."""
    base_flags: int
    """HEARTBEAT.base_mode flags of the mode, without MAV_MODE_FLAG_SAFETY_ARMED."""

    @property
    def custom_mode(self) -> int:
        return px4_custom_mode(self.main_mode, self.sub_mode)


def _mode(mode: ModeId, name: str, main: int, sub: int, standard: int, flags: int) -> ModeWire:
    return ModeWire(mode, name, main, sub, standard, _FLAG_CUSTOM | flags)


_M, _S = Px4MainMode, Px4AutoSubMode
MODE_TABLE: tuple[ModeWire, ...] = (
    _mode(ModeId.POSITION, "Position", _M.POSCTL, 0, mav.MAV_STANDARD_MODE_POSITION_HOLD,
          _MANUAL_FLAGS | mav.MAV_MODE_FLAG_GUIDED_ENABLED),
    _mode(ModeId.ALTITUDE, "Altitude", _M.ALTCTL, 0, mav.MAV_STANDARD_MODE_ALTITUDE_HOLD,
          _MANUAL_FLAGS),
    _mode(ModeId.HOLD, "Hold", _M.AUTO, _S.LOITER, mav.MAV_STANDARD_MODE_NON_STANDARD, _AUTO_FLAGS),
    _mode(ModeId.TAKEOFF, "Takeoff", _M.AUTO, _S.TAKEOFF, mav.MAV_STANDARD_MODE_TAKEOFF,
          _AUTO_FLAGS),
    _mode(ModeId.LAND, "Land", _M.AUTO, _S.LAND, mav.MAV_STANDARD_MODE_LAND, _AUTO_FLAGS),
    _mode(ModeId.RETURN, "Return", _M.AUTO, _S.RTL, mav.MAV_STANDARD_MODE_SAFE_RECOVERY,
          _AUTO_FLAGS),
    _mode(ModeId.MISSION, "Mission", _M.AUTO, _S.MISSION, mav.MAV_STANDARD_MODE_MISSION,
          _AUTO_FLAGS),
    _mode(ModeId.OFFBOARD, "Offboard", _M.OFFBOARD, 0, mav.MAV_STANDARD_MODE_NON_STANDARD,
          _AUTO_FLAGS),
)  # fmt: skip
"""Every mode, in ModeId order; AVAILABLE_MODES.mode_index is the 1-based position here."""

_BY_MODE: dict[ModeId, ModeWire] = {w.mode: w for w in MODE_TABLE}
_BY_MAIN_SUB: dict[tuple[int, int], ModeId] = {
    (w.main_mode, w.sub_mode): w.mode for w in MODE_TABLE
}
_BY_STANDARD: dict[int, ModeId] = {
    w.standard_mode: w.mode
    for w in MODE_TABLE
    if w.standard_mode != mav.MAV_STANDARD_MODE_NON_STANDARD
}


def custom_mode_of(mode: ModeId) -> int:
    """HEARTBEAT / CURRENT_MODE custom_mode of a mode."""
    return _BY_MODE[mode].custom_mode


def standard_mode_of(mode: ModeId) -> int:
    """CURRENT_MODE / AVAILABLE_MODES standard_mode of a mode."""
    return _BY_MODE[mode].standard_mode


def mode_name(mode: ModeId) -> str:
    return _BY_MODE[mode].name


def base_mode(mode: ModeId, armed: bool) -> int:
    """HEARTBEAT.base_mode as PX4 sets it: CUSTOM_MODE_ENABLED, the mode's flags, SAFETY_ARMED."""
    flags = _BY_MODE[mode].base_flags
    return flags | _FLAG_ARMED if armed else flags


def mav_state(armed: bool, failsafe_active: bool) -> int:
    """HEARTBEAT.system_status: STANDBY disarmed, ACTIVE armed, CRITICAL armed in a failsafe."""
    if not armed:
        return mav.MAV_STATE_STANDBY
    return mav.MAV_STATE_CRITICAL if failsafe_active else mav.MAV_STATE_ACTIVE


def _as_u8(value: float, what: str) -> int | Refusal:
    if not math.isfinite(value) or value != int(value) or not 0 <= value <= 0xFF:
        return Refusal(f"{what} {value!r} is not an integer 0..255")
    return int(value)


def mode_from_px4(main_mode: float, sub_mode: float) -> ModeId | Refusal:
    """ModeId of a PX4 (main_mode, sub_mode) pair, e.g. MAV_CMD_DO_SET_MODE param2/param3.

    The sub mode matters only for AUTO; for other main modes it is ignored, as PX4 does.
    """
    main = _as_u8(main_mode, "PX4 main mode")
    if isinstance(main, Refusal):
        return main
    sub = 0
    if main == Px4MainMode.AUTO:
        checked = _as_u8(sub_mode, "PX4 AUTO sub mode")
        if isinstance(checked, Refusal):
            return checked
        sub = checked
    mode = _BY_MAIN_SUB.get((main, sub))
    if mode is None:
        return Refusal(f"PX4 mode {_px4_mode_label(main, sub)} is not supported by HGAR")
    return mode


def _px4_mode_label(main: int, sub: int) -> str:
    try:
        label = Px4MainMode(main).name
    except ValueError:
        label = f"main {main}"
    if main == Px4MainMode.AUTO:
        try:
            label += "/" + Px4AutoSubMode(sub).name
        except ValueError:
            label += f"/sub {sub}"
    return label


def mode_from_custom_mode(custom_mode: int) -> ModeId | Refusal:
    """ModeId of a HEARTBEAT-style custom_mode word."""
    main, sub = px4_main_sub(custom_mode)
    return mode_from_px4(main, sub)


def mode_from_set_mode(base_mode_: float, custom_mode: float) -> ModeId | Refusal:
    """ModeId requested by SET_MODE (base_mode, custom_mode) or MAV_CMD_DO_SET_MODE param1..3.

    Only custom modes are understood: base_mode must carry MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.
    """
    base = _as_u8(base_mode_, "base mode")
    if isinstance(base, Refusal):
        return base
    if not base & _FLAG_CUSTOM:
        return Refusal("Mode change needs a PX4 custom mode (base flag 1)")
    if not math.isfinite(custom_mode) or not 0 <= custom_mode <= UINT32_MASK:
        return Refusal(f"custom mode {custom_mode!r} is not a uint32")
    return mode_from_custom_mode(int(custom_mode))


def mode_from_do_set_mode(param1: float, param2: float, param3: float) -> ModeId | Refusal:
    """ModeId requested by MAV_CMD_DO_SET_MODE: param1 base mode, param2 main, param3 sub mode."""
    base = _as_u8(param1, "base mode")
    if isinstance(base, Refusal):
        return base
    if not base & _FLAG_CUSTOM:
        return Refusal("DO_SET_MODE: param1 flag 1, PX4 modes in param2/3")
    return mode_from_px4(param2, 0.0 if param3 != param3 else param3)


def mode_from_standard_mode(standard_mode: float) -> ModeId | Refusal:
    """ModeId of a MAV_STANDARD_MODE (MAV_CMD_DO_SET_STANDARD_MODE param1)."""
    std = _as_u8(standard_mode, "standard mode")
    if isinstance(std, Refusal):
        return std
    mode = _BY_STANDARD.get(std)
    if mode is None:
        return Refusal(f"standard mode {std} is not supported by HGAR")
    return mode


# Mission items.


class MissionResult(IntEnum):
    """Values equal MAV_MISSION_RESULT (for MISSION_ACK)."""

    ACCEPTED = mav.MAV_MISSION_ACCEPTED
    ERROR = mav.MAV_MISSION_ERROR
    UNSUPPORTED_FRAME = mav.MAV_MISSION_UNSUPPORTED_FRAME
    UNSUPPORTED = mav.MAV_MISSION_UNSUPPORTED
    INVALID = mav.MAV_MISSION_INVALID
    INVALID_PARAM1 = mav.MAV_MISSION_INVALID_PARAM1
    INVALID_PARAM2 = mav.MAV_MISSION_INVALID_PARAM2
    INVALID_PARAM3 = mav.MAV_MISSION_INVALID_PARAM3
    INVALID_PARAM4 = mav.MAV_MISSION_INVALID_PARAM4
    INVALID_PARAM5_X = mav.MAV_MISSION_INVALID_PARAM5_X
    INVALID_PARAM6_Y = mav.MAV_MISSION_INVALID_PARAM6_Y
    INVALID_PARAM7 = mav.MAV_MISSION_INVALID_PARAM7


@dataclass(frozen=True)
class MissionRefusal:
    """Why a MISSION_ITEM_INT cannot become a MissionItem; ``result`` goes in the MISSION_ACK."""

    result: MissionResult
    reason: str


@dataclass(frozen=True)
class MissionItemWire:
    """The fields of one MISSION_ITEM_INT (x, y in degE7 for global frames)."""

    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    autocontinue: int
    mission_type: int


GLOBAL_FRAMES = frozenset(
    {
        mav.MAV_FRAME_GLOBAL,
        mav.MAV_FRAME_GLOBAL_INT,
        mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    }
)
_AMSL_FRAMES = frozenset({mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_INT})
SUPPORTED_FRAMES = GLOBAL_FRAMES | {mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_MISSION}
POSITION_FRAME_OUT = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
"""Frame of downloaded items with a position (the frame MAVSDK's mission plugin expects)."""


def _frame_name(frame: int) -> str:
    entry = mav.enums["MAV_FRAME"].get(frame)
    return entry.name if entry is not None else f"frame {frame}"


def _command_name(command: int) -> str:
    entry = mav.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"command {command}"


def _xy_unset(frame: int, x: int, y: int) -> bool:
    if x == INT32_MAX or y == INT32_MAX:
        return True
    return frame in GLOBAL_FRAMES and x == 0 and y == 0


def position_from_wire(
    frame: int, x: int, y: int, z: float, origin: GeoOrigin
) -> Vec3 | MissionRefusal:
    """NED position of MISSION_ITEM_INT / COMMAND_INT x, y, z in a global or LOCAL_NED frame.

    Global frames: x, y degE7; z AMSL (GLOBAL, GLOBAL_INT) or above home (*_RELATIVE_ALT*), m.
    LOCAL_NED: x, y in m * 1e4, z down in m.
    """
    if not math.isfinite(z):
        return MissionRefusal(MissionResult.INVALID_PARAM7, f"altitude {z!r} is not finite")
    if frame == mav.MAV_FRAME_LOCAL_NED:
        return (x / _LOCAL_XY_SCALE, y / _LOCAL_XY_SCALE, float(z))
    if frame not in GLOBAL_FRAMES:
        return MissionRefusal(
            MissionResult.UNSUPPORTED_FRAME, f"{_frame_name(frame)} is not supported for positions"
        )
    if not -90 * _E7 <= x <= 90 * _E7:
        return MissionRefusal(MissionResult.INVALID_PARAM5_X, f"latitude {x / _E7} is not valid")
    if not -180 * _E7 <= y <= 180 * _E7:
        return MissionRefusal(MissionResult.INVALID_PARAM6_Y, f"longitude {y / _E7} is not valid")
    north, east = lat_lon_e7_to_ned(x, y, origin)
    return (north, east, _down_of(frame, z, origin))


class _Pos(IntEnum):
    """How a command uses x, y, z."""

    NONE = 0
    REQUIRED = 1
    OPTIONAL = 2
    """x, y unset (0, 0 or INT32_MAX) means "where the vehicle is"."""
    HORIZONTAL = 3
    """Fence items: x, y only; z is ignored and stored as 0."""


Params = tuple[float, float, float, float]
Decoded = tuple[float, float | None, int]
"""(value, yaw_rad, vertex_count) of a MissionItem."""


@dataclass(frozen=True)
class _CommandSpec:
    command: int
    kind: MissionItemKind
    mission_type: MissionType
    position: _Pos
    decode: Callable[[Params], Decoded | MissionRefusal]
    encode: Callable[[MissionItem], Params]


_NAN = math.nan


def _yaw_in(param_deg: float) -> float | None:
    return None if not math.isfinite(param_deg) else deg_to_rad(param_deg)


def _yaw_out(yaw_rad: float | None) -> float:
    return _NAN if yaw_rad is None else rad_to_deg(yaw_rad)


def _nonneg(value: float, result: MissionResult, what: str) -> float | MissionRefusal:
    if not math.isfinite(value) or value < 0.0:
        return MissionRefusal(result, f"{what} {value!r} must be a finite number >= 0")
    return value


def _dec_waypoint(p: Params) -> Decoded | MissionRefusal:
    hold = 0.0 if p[0] != p[0] else _nonneg(p[0], MissionResult.INVALID_PARAM1, "hold time (s)")
    if isinstance(hold, MissionRefusal):
        return hold
    return hold, _yaw_in(p[3]), 0


def _dec_yaw_only(p: Params) -> Decoded | MissionRefusal:
    return 0.0, _yaw_in(p[3]), 0


def _dec_nothing(p: Params) -> Decoded | MissionRefusal:
    return 0.0, None, 0


def _dec_loiter_time(p: Params) -> Decoded | MissionRefusal:
    seconds = _nonneg(p[0], MissionResult.INVALID_PARAM1, "loiter time (s)")
    if isinstance(seconds, MissionRefusal):
        return seconds
    return seconds, None, 0


def _dec_delay(p: Params) -> Decoded | MissionRefusal:
    seconds = _nonneg(p[0], MissionResult.INVALID_PARAM1, "delay (s)")
    if isinstance(seconds, MissionRefusal):
        return MissionRefusal(seconds.result, seconds.reason + "; time-of-day delays unsupported")
    return seconds, None, 0


def _dec_change_speed(p: Params) -> Decoded | MissionRefusal:
    if p[0] not in (mav.SPEED_TYPE_AIRSPEED, mav.SPEED_TYPE_GROUNDSPEED):
        return MissionRefusal(
            MissionResult.INVALID_PARAM1,
            f"speed type {p[0]!r} unsupported (0 or 1)",
        )
    if not math.isfinite(p[1]) or p[1] <= 0.0:
        return MissionRefusal(
            MissionResult.INVALID_PARAM2,
            f"speed {p[1]!r} m/s must be > 0",
        )
    return p[1], None, 0


def _dec_gripper(p: Params) -> Decoded | MissionRefusal:
    if p[1] == mav.GRIPPER_ACTION_GRAB:
        return 1.0, None, 0
    if p[1] == mav.GRIPPER_ACTION_RELEASE:
        return 0.0, None, 0
    return MissionRefusal(
        MissionResult.INVALID_PARAM2, f"gripper action {p[1]!r} unsupported (0 release, 1 grab)"
    )


_TRANSFORM_TARGETS = {
    float(mav.HGAR_CONFIGURATION_GROUND): Configuration.GROUND,
    float(mav.HGAR_CONFIGURATION_AIR): Configuration.AIR,
}


def transform_target(param1: float) -> Configuration | Refusal:
    """Target configuration of MAV_CMD_HGAR_TRANSFORM param1 (1 GROUND or 2 AIR)."""
    target = _TRANSFORM_TARGETS.get(param1)
    if target is None:
        return Refusal(
            f"transform target {param1!r} invalid: {mav.HGAR_CONFIGURATION_GROUND} ground "
            f"or {mav.HGAR_CONFIGURATION_AIR} air"
        )
    return target


def _dec_transform(p: Params) -> Decoded | MissionRefusal:
    target = transform_target(p[0])
    if isinstance(target, Refusal):
        return MissionRefusal(MissionResult.INVALID_PARAM1, target.reason)
    return float(target), None, 0


def _dec_payload(p: Params) -> Decoded | MissionRefusal:
    # The range check (airframe PAYLOAD_MIN_KG..PAYLOAD_MAX_KG) belongs to the firmware, which
    # refuses out-of-range values when the item runs; only non-numbers are rejected here.
    if not math.isfinite(p[0]):
        return MissionRefusal(MissionResult.INVALID_PARAM1, f"payload {p[0]!r} kg is not finite")
    return p[0], None, 0


def _dec_vertices(p: Params) -> Decoded | MissionRefusal:
    if not math.isfinite(p[0]) or p[0] != int(p[0]) or p[0] < 3:
        return MissionRefusal(
            MissionResult.INVALID_PARAM1, f"polygon vertex count {p[0]!r} must be an integer >= 3"
        )
    return 0.0, None, int(p[0])


def _dec_radius(p: Params) -> Decoded | MissionRefusal:
    if not math.isfinite(p[0]) or p[0] <= 0.0:
        return MissionRefusal(MissionResult.INVALID_PARAM1, f"radius {p[0]!r} m must be > 0")
    return p[0], None, 0


def _enc_waypoint(i: MissionItem) -> Params:
    return (i.value, 0.0, 0.0, _yaw_out(i.yaw_rad))


def _enc_yaw_only(i: MissionItem) -> Params:
    return (0.0, 0.0, 0.0, _yaw_out(i.yaw_rad))


def _enc_nothing(i: MissionItem) -> Params:
    return (0.0, 0.0, 0.0, 0.0)


def _enc_value(i: MissionItem) -> Params:
    return (i.value, 0.0, 0.0, 0.0)


def _enc_delay(i: MissionItem) -> Params:
    # param2..4 (hour, minute, second of day) -1: not used.
    return (i.value, -1.0, -1.0, -1.0)


def _enc_change_speed(i: MissionItem) -> Params:
    # param3 -1: throttle unchanged.
    return (float(mav.SPEED_TYPE_GROUNDSPEED), i.value, -1.0, 0.0)


def _enc_gripper(i: MissionItem) -> Params:
    action = mav.GRIPPER_ACTION_GRAB if i.value >= 0.5 else mav.GRIPPER_ACTION_RELEASE
    return (1.0, float(action), 0.0, 0.0)


def _enc_vertices(i: MissionItem) -> Params:
    return (float(i.vertex_count), 0.0, 0.0, 0.0)


_K, _T, _P = MissionItemKind, MissionType, _Pos
_SPECS: tuple[_CommandSpec, ...] = (
    _CommandSpec(
        mav.MAV_CMD_NAV_WAYPOINT, _K.WAYPOINT, _T.MISSION, _P.REQUIRED, _dec_waypoint, _enc_waypoint
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_TAKEOFF, _K.TAKEOFF, _T.MISSION, _P.OPTIONAL, _dec_yaw_only, _enc_yaw_only
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_LAND, _K.LAND, _T.MISSION, _P.OPTIONAL, _dec_yaw_only, _enc_yaw_only
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_RETURN_TO_LAUNCH,
        _K.RETURN_TO_LAUNCH,
        _T.MISSION,
        _P.NONE,
        _dec_nothing,
        _enc_nothing,
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_LOITER_TIME,
        _K.LOITER_TIME,
        _T.MISSION,
        _P.OPTIONAL,
        _dec_loiter_time,
        _enc_value,
    ),
    _CommandSpec(mav.MAV_CMD_NAV_DELAY, _K.DELAY, _T.MISSION, _P.NONE, _dec_delay, _enc_delay),
    _CommandSpec(
        mav.MAV_CMD_DO_CHANGE_SPEED,
        _K.CHANGE_SPEED,
        _T.MISSION,
        _P.NONE,
        _dec_change_speed,
        _enc_change_speed,
    ),
    _CommandSpec(
        mav.MAV_CMD_DO_GRIPPER, _K.GRIPPER, _T.MISSION, _P.NONE, _dec_gripper, _enc_gripper
    ),
    _CommandSpec(
        mav.MAV_CMD_HGAR_TRANSFORM, _K.TRANSFORM, _T.MISSION, _P.NONE, _dec_transform, _enc_value
    ),
    _CommandSpec(
        mav.MAV_CMD_HGAR_SET_PAYLOAD, _K.SET_PAYLOAD, _T.MISSION, _P.NONE, _dec_payload, _enc_value
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        _K.FENCE_POLYGON_INCLUSION,
        _T.FENCE,
        _P.HORIZONTAL,
        _dec_vertices,
        _enc_vertices,
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        _K.FENCE_POLYGON_EXCLUSION,
        _T.FENCE,
        _P.HORIZONTAL,
        _dec_vertices,
        _enc_vertices,
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
        _K.FENCE_CIRCLE_INCLUSION,
        _T.FENCE,
        _P.HORIZONTAL,
        _dec_radius,
        _enc_value,
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
        _K.FENCE_CIRCLE_EXCLUSION,
        _T.FENCE,
        _P.HORIZONTAL,
        _dec_radius,
        _enc_value,
    ),
    _CommandSpec(
        mav.MAV_CMD_NAV_RALLY_POINT,
        _K.RALLY_POINT,
        _T.RALLY,
        _P.REQUIRED,
        _dec_nothing,
        _enc_nothing,
    ),
)
_BY_COMMAND: dict[int, _CommandSpec] = {s.command: s for s in _SPECS}
_BY_KIND: dict[MissionItemKind, _CommandSpec] = {s.kind: s for s in _SPECS}

MISSION_COMMANDS: dict[MissionItemKind, int] = {s.kind: s.command for s in _SPECS}
"""MAV_CMD id of each MissionItemKind."""


def _item_position(
    spec: _CommandSpec, frame: int, x: int, y: int, z: float, origin: GeoOrigin
) -> Vec3 | MissionRefusal | None:
    """The item's pos_ned_m (None: where the vehicle is), or why x, y, z are unusable."""
    if spec.position is _Pos.NONE:
        return None
    name = _command_name(spec.command)
    if frame == mav.MAV_FRAME_MISSION:
        return MissionRefusal(
            MissionResult.UNSUPPORTED_FRAME, f"{name} needs a global or local frame, not MISSION"
        )
    if _xy_unset(frame, x, y):
        if spec.position is _Pos.OPTIONAL:
            if spec.kind is MissionItemKind.TAKEOFF:
                # The firmware takes only the altitude from a takeoff item and climbs where the
                # vehicle is; without a position, north/east are those of home.
                if math.isinf(z):
                    return MissionRefusal(MissionResult.INVALID_PARAM7, f"altitude {z!r} invalid")
                return (0.0, 0.0, _down_of(frame, z, origin))
            return None
        return MissionRefusal(MissionResult.INVALID_PARAM5_X, f"{name} needs a position")
    if spec.position is _Pos.HORIZONTAL or (spec.kind is MissionItemKind.LAND and z != z):
        z = 0.0 if frame not in _AMSL_FRAMES else origin.alt_amsl_m
    return position_from_wire(frame, x, y, z, origin)


def _down_of(frame: int, z: float, origin: GeoOrigin) -> float:
    """NED z of a MISSION_ITEM_INT z in a supported position frame."""
    if frame == mav.MAV_FRAME_LOCAL_NED:
        return float(z)
    return amsl_m_to_down_m(z, origin) if frame in _AMSL_FRAMES else relative_alt_m_to_down_m(z)


def mission_item_from_wire(
    seq: int,
    frame: int,
    command: int,
    param1: float,
    param2: float,
    param3: float,
    param4: float,
    x: int,
    y: int,
    z: float,
    origin: GeoOrigin,
    *,
    autocontinue: int = 1,
    mission_type: int = MissionType.MISSION,
) -> MissionItem | MissionRefusal:
    """A firmware MissionItem from MISSION_ITEM_INT fields, or why it is refused.

    Supported frames: GLOBAL, GLOBAL_RELATIVE_ALT and their _INT variants (x, y degE7), LOCAL_NED
    (x, y in m * 1e4) and MISSION (items without a position). Conventions of the result:
    WAYPOINT value = hold s; TAKEOFF pos z = target z (north/east of home when no position given;
    pos None when z is NaN, meaning MIS_TAKEOFF_ALT); LAND/LOITER_TIME pos None = where the vehicle
    is; LOITER_TIME/DELAY value = s; CHANGE_SPEED value = m/s; GRIPPER value 1 grab / 0 release;
    TRANSFORM value = HGAR_CONFIGURATION; SET_PAYLOAD value = kg; fence circle value = radius m;
    fence vertices carry vertex_count and z = 0.
    """
    spec = _BY_COMMAND.get(command)
    if spec is None:
        return MissionRefusal(
            MissionResult.UNSUPPORTED, f"{_command_name(command)} is not supported in plans"
        )
    if mission_type != spec.mission_type:
        plan = _mission_type_name(mission_type)
        return MissionRefusal(
            MissionResult.UNSUPPORTED,
            f"{_command_name(command)} is not valid in a {plan} plan",
        )
    if frame not in SUPPORTED_FRAMES:
        return MissionRefusal(
            MissionResult.UNSUPPORTED_FRAME, f"{_frame_name(frame)} is not supported in plans"
        )
    decoded = spec.decode((param1, param2, param3, param4))
    if isinstance(decoded, MissionRefusal):
        return decoded
    if spec.kind is MissionItemKind.TAKEOFF and z != z:
        pos: Vec3 | MissionRefusal | None = None  # NaN altitude: MIS_TAKEOFF_ALT
    else:
        pos = _item_position(spec, frame, x, y, z, origin)
    if isinstance(pos, MissionRefusal):
        return pos
    value, yaw_rad, vertex_count = decoded
    return MissionItem(
        seq=seq,
        kind=spec.kind,
        pos_ned_m=pos,
        value=float(value),
        yaw_rad=yaw_rad,
        vertex_count=vertex_count,
        autocontinue=bool(autocontinue),
    )


def _mission_type_name(mission_type: int) -> str:
    try:
        return MissionType(mission_type).name.lower()
    except ValueError:
        return f"type-{mission_type}"


def mission_item_to_wire(item: MissionItem, origin: GeoOrigin) -> MissionItemWire:
    """MISSION_ITEM_INT fields of a stored MissionItem (for mission download).

    Items with a position use GLOBAL_RELATIVE_ALT_INT (x, y degE7, z m above home); an item whose
    position is "where the vehicle is" sends x = y = 0; items without a position use MISSION.
    """
    spec = _BY_KIND[item.kind]
    p1, p2, p3, p4 = spec.encode(item)
    if spec.position is _Pos.NONE:
        frame, x, y, z = mav.MAV_FRAME_MISSION, 0, 0, 0.0
    elif item.pos_ned_m is None:
        frame, x, y = POSITION_FRAME_OUT, 0, 0
        z = _NAN if item.kind is MissionItemKind.TAKEOFF else 0.0
    else:
        north, east, down = item.pos_ned_m
        x, y = ned_to_lat_lon_e7(north, east, origin)
        frame, z = POSITION_FRAME_OUT, -down
    return MissionItemWire(
        seq=item.seq,
        frame=frame,
        command=spec.command,
        param1=p1,
        param2=p2,
        param3=p3,
        param4=p4,
        x=x,
        y=y,
        z=z,
        autocontinue=int(item.autocontinue),
        mission_type=int(spec.mission_type),
    )


# --------------------------------------------------------------------------- float mission items


def wire_xy_from_float(frame: int, x: float, y: float) -> tuple[int, int] | MissionRefusal:
    """MISSION_ITEM_INT x, y of a (deprecated, float) MISSION_ITEM's x, y.

    Global frames: degrees -> degE7; LOCAL_NED: metres -> m * 1e4; other frames carry params 5
    and 6, rounded to integers as MISSION_ITEM_INT holds them. Non-finite values are refused with
    the MAV_MISSION_INVALID_PARAM5_X / _PARAM6_Y result.
    """
    if not math.isfinite(x):
        return MissionRefusal(MissionResult.INVALID_PARAM5_X, f"x {x!r} is not finite")
    if not math.isfinite(y):
        return MissionRefusal(MissionResult.INVALID_PARAM6_Y, f"y {y!r} is not finite")
    scale = _xy_scale(frame)
    xi, yi = round(x * scale), round(y * scale)
    if not (INT32_MIN <= xi <= INT32_MAX and INT32_MIN <= yi <= INT32_MAX):
        return MissionRefusal(MissionResult.INVALID_PARAM5_X, f"x, y ({x:g}, {y:g}) out of range")
    return xi, yi


def float_xy_of_wire(frame: int, x: int, y: int) -> tuple[float, float]:
    """MISSION_ITEM x, y (degrees, metres or params 5 and 6) of MISSION_ITEM_INT x, y."""
    scale = _xy_scale(frame)
    return x / scale, y / scale


def _xy_scale(frame: int) -> float:
    if frame in GLOBAL_FRAMES:
        return _E7
    return _LOCAL_XY_SCALE if frame == mav.MAV_FRAME_LOCAL_NED else 1.0
