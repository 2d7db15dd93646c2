"""Telemetry messages built from the firmware snapshot, the one table of them, per-link timing.

Role: docs/mavlink.md 6 (default telemetry) and 3 (message intervals, REQUEST_MESSAGE). ``MESSAGES``
registers every message the vehicle can produce: its name, id, builder and, for the default
streams, the ``SR_*`` rate parameter of ``link_params``. A message without a rate parameter is
sent on request (MAV_CMD_REQUEST_MESSAGE) or when a client sets an interval for it.
``StreamSchedule`` keeps one link's intervals and due times; SET_MESSAGE_INTERVAL changes them per
link (-1 off, 0 back to the parameter's default).

Builders read only ``TelemetrySnapshot`` and the time passed in; every wire unit comes from
``hgar_fc.mavlink.convert`` (docs/model.md 1.4: LOCAL_POSITION_NED = (x, y, z, vx, vy, vz),
ATTITUDE =
(phi, theta, wrap_pi(psi), p, q, r), GLOBAL_POSITION_INT by the flat-earth map). Encoding is a hot
path (about a hundred messages a second per link): builders are plain functions over floats and
tuples, and the schedule answers "nothing due" with one integer comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hgar_fc.firmware.setpoints import PositionTarget
from hgar_fc.firmware.types import ModeId, Severity, TelemetrySnapshot
from hgar_fc.frames import wrap_pi
from hgar_fc.mavlink import convert, link_params
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.heartbeat import Identity, autopilot_version, heartbeat, protocol_version
from hgar_fc.params import ParamDef, ParamRegistry

NEVER_US = 2**62
"""Due time of a stream that is off."""

UINT16_MAX = convert.UINT16_MAX
STATUSTEXT_CHUNK_LEN = 50

_SENSORS = (
    hgar.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | hgar.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | hgar.MAV_SYS_STATUS_SENSOR_3D_MAG
    | hgar.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | hgar.MAV_SYS_STATUS_SENSOR_GPS
    | hgar.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | hgar.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | hgar.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | hgar.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | hgar.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | hgar.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | hgar.MAV_SYS_STATUS_AHRS
    | hgar.MAV_SYS_STATUS_SENSOR_BATTERY
    | hgar.MAV_SYS_STATUS_PREARM_CHECK
)
"""Present and enabled. 3D_MAG is the magnetometer the estimator takes its heading from
(docs/estimator.md 2.4); MAVSDK's health_all_ok needs it present and healthy."""

_IMU_BITS = hgar.MAV_SYS_STATUS_SENSOR_3D_GYRO | hgar.MAV_SYS_STATUS_SENSOR_3D_ACCEL

_HEALTHY_ABSENT = hgar.MAV_SYS_STATUS_GEOFENCE
"""Health bits set for functions that are not present: the fence is stored but not enforced
(so not present), and it is never breached. MAVProxy's fence module starts from "healthy" and
announces "fence breach" on the first SYS_STATUS whose GEOFENCE health bit is clear, whatever the
present and enabled bits say (ArduPilot, its home, always sets it when there is no breach)."""


Builder = Callable[[Identity, TelemetrySnapshot, int, int], tuple[Any, ...] | None]
"""(identity, snapshot, t_us, request index) -> messages, or None when the index is invalid."""


@dataclass(frozen=True)
class MessageDef:
    """One producible message: streamed at ``rate`` (None: on request only)."""

    name: str
    msg_id: int
    build: Builder
    rate: ParamDef | None = None


# --------------------------------------------------------------------------- builders


def _sensor_health(s: TelemetrySnapshot) -> int:
    h = s.health
    health = _SENSORS | _HEALTHY_ABSENT
    if h.imu_unhealthy:
        health &= ~_IMU_BITS
    if h.gps_unhealthy:
        health &= ~hgar.MAV_SYS_STATUS_SENSOR_GPS
    if h.baro_unhealthy:
        health &= ~hgar.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    if h.position_lost:  # MAVSDK: global/local position not OK (docs/estimator.md 6)
        health &= ~(hgar.MAV_SYS_STATUS_SENSOR_GPS | hgar.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL)
    if h.estimator_unhealthy:
        health &= ~hgar.MAV_SYS_STATUS_AHRS
    if h.battery_critical:
        health &= ~hgar.MAV_SYS_STATUS_SENSOR_BATTERY
    if h.transform_fault or h.arms_unlocked:
        health &= ~hgar.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    if not s.prearm_ok:
        health &= ~hgar.MAV_SYS_STATUS_PREARM_CHECK
    return health


def sys_status(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """SYS_STATUS: sensor present/enabled/health bits (MAVSDK's health flags) and the battery."""
    return (
        hgar.MAVLink_sys_status_message(
            _SENSORS,
            _SENSORS,
            _sensor_health(s),
            0,
            convert.volts_to_mv(s.battery_voltage_v),
            convert.amps_to_ca(s.battery_current_a),
            convert.remaining_percent(s.battery_remaining_frac),
            0,
            0,
            0,
            0,
            0,
            0,
        ),
    )


def extended_sys_state(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """EXTENDED_SYS_STATE: landed_state, QGC's only source for "flying"."""
    return (
        hgar.MAVLink_extended_sys_state_message(hgar.MAV_VTOL_STATE_UNDEFINED, int(s.landed_state)),
    )


def attitude(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    roll, pitch, yaw = s.euler_rad
    p, q, r = s.omega_frd_rad_s
    return (
        hgar.MAVLink_attitude_message(
            convert.time_boot_ms(t_us), roll, pitch, wrap_pi(yaw), p, q, r
        ),
    )


_NO_REPR_OFFSET = (0.0, 0.0, 0.0, 0.0)


def attitude_quaternion(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    w, x, y, z = s.quat_wxyz
    p, q, r = s.omega_frd_rad_s
    return (
        hgar.MAVLink_attitude_quaternion_message(
            convert.time_boot_ms(t_us), w, x, y, z, p, q, r, _NO_REPR_OFFSET
        ),
    )


def local_position_ned(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    x, y, z = s.pos_ned_m
    vx, vy, vz = s.vel_ned_m_s
    return (
        hgar.MAVLink_local_position_ned_message(convert.time_boot_ms(t_us), x, y, z, vx, vy, vz),
    )


def global_position_int(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    north, east, down = s.pos_ned_m
    vn, ve, vd = s.vel_ned_m_s
    origin = s.origin
    lat, lon = convert.ned_to_lat_lon_e7(north, east, origin)
    cm_s = convert.m_s_to_cm_s
    return (
        hgar.MAVLink_global_position_int_message(
            convert.time_boot_ms(t_us),
            lat,
            lon,
            convert.alt_amsl_mm(down, origin),
            convert.relative_alt_mm(down),
            cm_s(vn),
            cm_s(ve),
            cm_s(vd),
            convert.heading_cdeg(s.euler_rad[2]),
        ),
    )


def sim_state(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """SIM_STATE (108): the simulator's ground truth, for comparing the estimate with it. Not
    sent while SIM_IDEAL_EN = 0. The accelerations are not part of the truth channel (0)."""
    truth = s.truth
    if truth is None:
        return ()
    w, x, y, z = truth.quat_wxyz
    roll, pitch, yaw = truth.euler_rad
    p, q, r = truth.omega_frd_rad_s
    north, east, down = truth.pos_ned_m
    vn, ve, vd = truth.vel_ned_m_s
    origin = s.origin
    lat, lon = convert.ned_to_lat_lon_deg(north, east, origin)
    return (
        hgar.MAVLink_sim_state_message(
            w, x, y, z, roll, pitch, yaw, 0.0, 0.0, 0.0, p, q, r,
            lat, lon, origin.alt_amsl_m - down, 0.0, 0.0, vn, ve, vd,
            convert.deg_to_e7(lat), convert.deg_to_e7(lon),
        ),
    )  # fmt: skip


_TRUTH_FLAGS = (
    hgar.ESTIMATOR_ATTITUDE
    | hgar.ESTIMATOR_VELOCITY_HORIZ
    | hgar.ESTIMATOR_VELOCITY_VERT
    | hgar.ESTIMATOR_POS_HORIZ_REL
    | hgar.ESTIMATOR_POS_HORIZ_ABS
    | hgar.ESTIMATOR_POS_VERT_ABS
    | hgar.ESTIMATOR_PRED_POS_HORIZ_REL
    | hgar.ESTIMATOR_PRED_POS_HORIZ_ABS
)
"""Flying on the ground truth (EKF_EN = 0): everything is known exactly."""


def estimator_status(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """ESTIMATOR_STATUS (230): flags, innovation test ratios (> 1: rejected) and accuracies."""
    e = s.estimator
    if e is None:
        return (hgar.MAVLink_estimator_status_message(t_us, _TRUTH_FLAGS, *(0.0,) * 8),)
    return (
        hgar.MAVLink_estimator_status_message(
            t_us,
            e.flags,
            e.vel_ratio,
            e.pos_horiz_ratio,
            e.pos_vert_ratio,
            e.mag_ratio,
            0.0,
            0.0,
            e.pos_horiz_accuracy_m,
            e.pos_vert_accuracy_m,
        ),
    )


def gps_raw_int(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    vn, ve, _ = s.gps_vel_ned_m_s
    speed = math.hypot(vn, ve)
    cog = convert.heading_cdeg(math.atan2(ve, vn)) if speed > 0.0 else UINT16_MAX
    return (
        hgar.MAVLink_gps_raw_int_message(
            t_us,
            s.gps_fix_type,
            convert.deg_to_e7(s.gps_lat_deg),
            convert.deg_to_e7(s.gps_lon_deg),
            convert.m_to_mm(s.gps_alt_amsl_m),
            convert.m_to_cm_u16(s.gps_eph_m),
            convert.m_to_cm_u16(s.gps_epv_m),
            convert.m_s_to_cm_s_u16(speed),
            cog,
            s.gps_satellites,
            0,
            max(0, convert.m_to_mm(s.gps_eph_m)),
            max(0, convert.m_to_mm(s.gps_epv_m)),
            0,
            0,
            0,
        ),
    )


def vfr_hud(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    vn, ve, vd = s.vel_ned_m_s
    ground_speed = math.hypot(vn, ve)
    return (
        hgar.MAVLink_vfr_hud_message(
            ground_speed,
            ground_speed,
            convert.heading_deg(s.euler_rad[2]),
            convert.percent(s.throttle_frac),
            convert.alt_amsl_m(s.pos_ned_m[2], s.origin),
            -vd,
        ),
    )


_NO_CELLS = (UINT16_MAX,) * 9
_NO_EXT_CELLS = (0, 0, 0, 0)


def battery_status(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """BATTERY_STATUS: no per-cell voltages, so the pack voltage goes in cell 0 (as the spec says
    and MAVSDK sums); QGC reads the battery only from this message."""
    h = s.health
    if h.battery_critical:
        charge = hgar.MAV_BATTERY_CHARGE_STATE_CRITICAL
    elif h.battery_low:
        charge = hgar.MAV_BATTERY_CHARGE_STATE_LOW
    else:
        charge = hgar.MAV_BATTERY_CHARGE_STATE_OK
    return (
        hgar.MAVLink_battery_status_message(
            0,
            hgar.MAV_BATTERY_FUNCTION_ALL,
            hgar.MAV_BATTERY_TYPE_LIPO,
            convert.celsius_to_cdegc(math.nan),
            (convert.volts_to_mv(s.battery_voltage_v), *_NO_CELLS),
            convert.amps_to_ca(s.battery_current_a),
            convert.ah_to_mah(s.battery_consumed_ah),
            -1,
            convert.remaining_percent(s.battery_remaining_frac),
            0,
            charge,
            _NO_EXT_CELLS,
            0,
            0,
        ),
    )


def home_position(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    north, east, down = s.home_ned_m
    lat, lon = convert.ned_to_lat_lon_e7(north, east, s.origin)
    half = 0.5 * s.home_yaw_rad
    return (
        hgar.MAVLink_home_position_message(
            lat,
            lon,
            convert.alt_amsl_mm(down, s.origin),
            north,
            east,
            down,
            (math.cos(half), 0.0, 0.0, math.sin(half)),
            0.0,
            0.0,
            0.0,
            t_us,
        ),
    )


def esc_status(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """ESC_STATUS: rotor speeds as rpm of the model's rad/s (docs/model.md 3.4); the ESCs sit on the
    pack, so each reports its voltage; per-ESC current is not modelled (0)."""
    rpm = convert.rotor_rad_s_to_rpm
    o1, o2, o3, o4 = s.rotor_omega_rad_s
    v = s.battery_voltage_v
    return (
        hgar.MAVLink_esc_status_message(
            0, t_us, (rpm(o1), rpm(o2), rpm(o3), rpm(o4)), (v, v, v, v), (0.0, 0.0, 0.0, 0.0)
        ),
    )


def hgar_status(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """HGAR_STATUS (docs/mavlink.md 5): SI units, as the dialect declares them."""
    return (
        hgar.MAVLink_hgar_status_message(
            convert.time_boot_ms(t_us),
            int(s.configuration),
            s.transform_phase,
            s.transform_progress,
            s.arm_angle_rad,
            s.arm_rate_rad_s,
            convert.arm_lock_bits(s.arm_locked),
            s.rotor_omega_rad_s,
            s.payload_kg,
            int(s.payload_source),
            s.cg_frd_m,
            int(s.gripper_closed),
        ),
    )


def system_time(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    epoch = ident.epoch_unix_us
    unix_us = 0 if epoch is None else epoch + t_us
    return (hgar.MAVLink_system_time_message(unix_us, convert.time_boot_ms(t_us)),)


def current_mode(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """CURRENT_MODE; intended_custom_mode 0 = "not supplied" (the facade does not report it)."""
    return (
        hgar.MAVLink_current_mode_message(
            convert.standard_mode_of(s.mode), convert.custom_mode_of(s.mode), 0
        ),
    )


_ARM_NAMES = tuple(f"ARM{i}".encode() for i in range(1, 5))
_PAYLOAD_NAME = b"PAYLOAD"
_PLD_EST_NAME = b"PLD_EST"
_PLD_SIG_NAME = b"PLD_SIG"


def named_values(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """NAMED_VALUE_FLOAT mirrors for stock tools: ARM1..ARM4 in degrees, PAYLOAD in kg, and
    while the payload estimator runs PLD_EST and its 1-sigma PLD_SIG in kg
    (docs/payload_estimation.md 7; PLD_SIG is NaN before the first window)."""
    ms = convert.time_boot_ms(t_us)
    deg = convert.rad_to_deg
    nvf = hgar.MAVLink_named_value_float_message
    a1, a2, a3, a4 = s.arm_angle_rad
    n1, n2, n3, n4 = _ARM_NAMES
    mirrors = (
        nvf(ms, n1, deg(a1)),
        nvf(ms, n2, deg(a2)),
        nvf(ms, n3, deg(a3)),
        nvf(ms, n4, deg(a4)),
        nvf(ms, _PAYLOAD_NAME, s.payload_kg),
    )
    estimate = s.payload_estimate_kg
    if estimate is None:
        return mirrors
    sigma = s.payload_estimate_sigma_kg
    sigma = sigma if sigma is not None and math.isfinite(sigma) else math.nan
    return (*mirrors, nvf(ms, _PLD_EST_NAME, estimate), nvf(ms, _PLD_SIG_NAME, sigma))


def mission_current(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """MISSION_CURRENT: seq, total and mission_state (NO_MISSION, NOT_STARTED, ACTIVE, COMPLETE;
    MAVSDK's ``is_mission_finished`` is true only on COMPLETE); after the last item seq stays on
    it, as PX4 reports it."""
    count = s.mission_count
    if count == 0:
        state = hgar.MISSION_STATE_NO_MISSION
    elif s.mission_active:
        state = hgar.MISSION_STATE_ACTIVE
    elif s.mission_finished:
        state = hgar.MISSION_STATE_COMPLETE
    else:
        state = hgar.MISSION_STATE_NOT_STARTED
    return (
        hgar.MAVLink_mission_current_message(
            s.mission_current_seq,
            count if count > 0 else UINT16_MAX,
            state,
            1 if s.mode is ModeId.MISSION else 2,
        ),
    )


_IGNORE_BITS = (
    (hgar.POSITION_TARGET_TYPEMASK_X_IGNORE, hgar.POSITION_TARGET_TYPEMASK_Y_IGNORE,
     hgar.POSITION_TARGET_TYPEMASK_Z_IGNORE),
    (hgar.POSITION_TARGET_TYPEMASK_VX_IGNORE, hgar.POSITION_TARGET_TYPEMASK_VY_IGNORE,
     hgar.POSITION_TARGET_TYPEMASK_VZ_IGNORE),
)  # fmt: skip
_ACCEL_IGNORE = (
    hgar.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_AZ_IGNORE
)
_YAW_IGNORE = hgar.POSITION_TARGET_TYPEMASK_YAW_IGNORE
_YAW_RATE_IGNORE = hgar.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
NO_TARGET_MASK = (
    sum(sum(bits) for bits in _IGNORE_BITS) | _ACCEL_IGNORE | _YAW_IGNORE | _YAW_RATE_IGNORE
)
"""type_mask of a vehicle with no setpoint (idle): every field ignored."""
_NAN = math.nan
_NO_TARGET = PositionTarget((_NAN,) * 3, (_NAN,) * 3, _NAN, _NAN)


def position_target_mask(pt: PositionTarget) -> int:
    """POSITION_TARGET type_mask: an ignore bit for every part the target does not set (NaN);
    accelerations are never set (docs/mavlink.md 6.2)."""
    mask = _ACCEL_IGNORE
    for values, bits in zip((pt.pos_ned_m, pt.vel_ned_m_s), _IGNORE_BITS, strict=True):
        for v, bit in zip(values, bits, strict=True):
            if v != v:  # NaN
                mask |= bit
    if pt.yaw_rad != pt.yaw_rad:
        mask |= _YAW_IGNORE
    if pt.yaw_rate_rad_s != pt.yaw_rate_rad_s:
        mask |= _YAW_RATE_IGNORE
    return mask


def position_target_local_ned(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """POSITION_TARGET_LOCAL_NED: the setpoint of the tick (``Firmware.snapshot``) in
    MAV_FRAME_LOCAL_NED about the origin; ignored parts are NaN with their type_mask bit set (as
    PX4 sends them), and a vehicle with no setpoint sends every bit set."""
    pt = s.position_target
    mask = NO_TARGET_MASK if pt is None else position_target_mask(pt)
    if pt is None:
        pt = _NO_TARGET
    x, y, z = pt.pos_ned_m
    vx, vy, vz = pt.vel_ned_m_s
    return (
        hgar.MAVLink_position_target_local_ned_message(
            convert.time_boot_ms(t_us), hgar.MAV_FRAME_LOCAL_NED, mask,
            x, y, z, vx, vy, vz, _NAN, _NAN, _NAN, pt.yaw_rad, pt.yaw_rate_rad_s,
        ),
    )  # fmt: skip


def position_target_global_int(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """POSITION_TARGET_GLOBAL_INT: the same target by the flat-earth map, MAV_FRAME_GLOBAL (alt
    AMSL [m]); sent, as PX4 sends it, only while the target sets a horizontal position."""
    pt = s.position_target
    if pt is None:
        return ()
    north, east, down = pt.pos_ned_m
    if north != north or east != east:
        return ()
    lat, lon = convert.ned_to_lat_lon_e7(north, east, s.origin)
    vx, vy, vz = pt.vel_ned_m_s
    return (
        hgar.MAVLink_position_target_global_int_message(
            convert.time_boot_ms(t_us), hgar.MAV_FRAME_GLOBAL, position_target_mask(pt),
            lat, lon, convert.alt_amsl_m(down, s.origin), vx, vy, vz, _NAN, _NAN, _NAN,
            pt.yaw_rad, pt.yaw_rate_rad_s,
        ),
    )  # fmt: skip


def available_modes(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...] | None:
    """AVAILABLE_MODES: ``index`` 1..N for one mode, 0 for all (REQUEST_MESSAGE param2)."""
    table = convert.MODE_TABLE
    n = len(table)
    if index == 0:
        chosen = range(n)
    elif 1 <= index <= n:
        chosen = range(index - 1, index)
    else:
        return None
    return tuple(
        hgar.MAVLink_available_modes_message(
            n,
            i + 1,
            table[i].standard_mode,
            table[i].custom_mode,
            0,
            table[i].name.encode("ascii"),
        )
        for i in chosen
    )


MESSAGES: tuple[MessageDef, ...] = (
    MessageDef("HEARTBEAT", hgar.MAVLINK_MSG_ID_HEARTBEAT, heartbeat, link_params.SR_HEARTBEAT),
    MessageDef("SYS_STATUS", hgar.MAVLINK_MSG_ID_SYS_STATUS, sys_status, link_params.SR_SYS_STATUS),
    MessageDef(
        "EXTENDED_SYS_STATE",
        hgar.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
        extended_sys_state,
        link_params.SR_EXT_SYS_STATE,
    ),
    MessageDef("ATTITUDE", hgar.MAVLINK_MSG_ID_ATTITUDE, attitude, link_params.SR_ATTITUDE),
    MessageDef(
        "ATTITUDE_QUATERNION",
        hgar.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
        attitude_quaternion,
        link_params.SR_ATT_QUAT,
    ),
    MessageDef(
        "LOCAL_POSITION_NED",
        hgar.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
        local_position_ned,
        link_params.SR_LOCAL_POS,
    ),
    MessageDef(
        "GLOBAL_POSITION_INT",
        hgar.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        global_position_int,
        link_params.SR_GLOBAL_POS,
    ),
    MessageDef("GPS_RAW_INT", hgar.MAVLINK_MSG_ID_GPS_RAW_INT, gps_raw_int, link_params.SR_GPS_RAW),
    MessageDef("VFR_HUD", hgar.MAVLINK_MSG_ID_VFR_HUD, vfr_hud, link_params.SR_VFR_HUD),
    MessageDef(
        "BATTERY_STATUS", hgar.MAVLINK_MSG_ID_BATTERY_STATUS, battery_status, link_params.SR_BATTERY
    ),
    MessageDef(
        "HOME_POSITION", hgar.MAVLINK_MSG_ID_HOME_POSITION, home_position, link_params.SR_HOME_POS
    ),
    MessageDef("ESC_STATUS", hgar.MAVLINK_MSG_ID_ESC_STATUS, esc_status, link_params.SR_ESC_STATUS),
    MessageDef(
        "HGAR_STATUS", hgar.MAVLINK_MSG_ID_HGAR_STATUS, hgar_status, link_params.SR_HGAR_STATUS
    ),
    MessageDef(
        "SYSTEM_TIME", hgar.MAVLINK_MSG_ID_SYSTEM_TIME, system_time, link_params.SR_SYSTEM_TIME
    ),
    MessageDef(
        "CURRENT_MODE", hgar.MAVLINK_MSG_ID_CURRENT_MODE, current_mode, link_params.SR_CURRENT_MODE
    ),
    MessageDef(
        "NAMED_VALUE_FLOAT",
        hgar.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
        named_values,
        link_params.SR_NAMED_VALUE,
    ),
    MessageDef(
        "MISSION_CURRENT",
        hgar.MAVLINK_MSG_ID_MISSION_CURRENT,
        mission_current,
        link_params.SR_MISSION_CUR,
    ),
    MessageDef("SIM_STATE", hgar.MAVLINK_MSG_ID_SIM_STATE, sim_state, link_params.SR_SIM_STATE),
    MessageDef(
        "ESTIMATOR_STATUS",
        hgar.MAVLINK_MSG_ID_ESTIMATOR_STATUS,
        estimator_status,
        link_params.SR_EST_STATUS,
    ),
    MessageDef(
        "POSITION_TARGET_LOCAL_NED",
        hgar.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
        position_target_local_ned,
        link_params.SR_POS_TGT_LOCAL,
    ),
    MessageDef(
        "POSITION_TARGET_GLOBAL_INT",
        hgar.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT,
        position_target_global_int,
        link_params.SR_POS_TGT_GLOB,
    ),
    MessageDef("AUTOPILOT_VERSION", hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION, autopilot_version),
    MessageDef("PROTOCOL_VERSION", hgar.MAVLINK_MSG_ID_PROTOCOL_VERSION, protocol_version),
    MessageDef("AVAILABLE_MODES", hgar.MAVLINK_MSG_ID_AVAILABLE_MODES, available_modes),
)
"""Every message the vehicle produces; the ones with a rate are the default streams."""

MESSAGES_BY_ID: dict[int, MessageDef] = {m.msg_id: m for m in MESSAGES}
STREAMED_IDS: frozenset[int] = frozenset(m.msg_id for m in MESSAGES if m.rate is not None)
"""Ids of the default streams (each has an ``SR_*`` rate)."""
_INDEX_BY_ID: dict[int, int] = {m.msg_id: i for i, m in enumerate(MESSAGES)}


# --------------------------------------------------------------------------- STATUSTEXT


def statustext_messages(severity: Severity, text: str, chunk_id: int) -> list[Any]:
    """STATUSTEXT frames of ``text``: one with id 0 if it fits in 50 characters, else chunks
    sharing ``chunk_id`` (non-zero), the last one NUL-terminated (MAVLink 2 extension fields)."""
    raw = text.encode("ascii", errors="replace")
    n = STATUSTEXT_CHUNK_LEN
    if len(raw) <= n:
        return [hgar.MAVLink_statustext_message(int(severity), raw, 0, 0)]
    chunks = [raw[i : i + n] for i in range(0, len(raw), n)]
    if len(chunks[-1]) == n:
        chunks.append(b"")
    cid = chunk_id & 0xFFFF or 1
    return [hgar.MAVLink_statustext_message(int(severity), c, cid, k) for k, c in enumerate(chunks)]


# --------------------------------------------------------------------------- per-link timing


def default_interval_us(registry: ParamRegistry, rate: ParamDef | None) -> int:
    """Interval [us] of a stream at its ``SR_*`` parameter's value; -1 when off or on request."""
    if rate is None:
        return -1
    hz = registry.get(rate.name) if rate.name in registry else rate.default
    if not hz > 0.0:
        return -1
    return max(1, round(1e6 / hz))


class StreamSchedule:
    """Intervals and due times of every producible message on one link (mutable).

    Every stream of a link lies on the link's grid: a stream of interval ``T`` is due at
    ``anchor + k * T`` (vehicle time), ``anchor`` being the link's creation. A stream switched on
    or changed later (SET_MESSAGE_INTERVAL, a new ``SR_*`` rate) sends its first message at once
    and joins the grid at the next point, less than ``T`` later. So the streams of one rate leave
    together on a link, whatever tick each was asked for in: the endpoint takes a telemetry
    snapshot and sends the link a datagram once per rate point, not once per request's phase
    (docs/mavlink.md 3.5). A stream pumped late skips the points it missed instead of bursting.
    """

    __slots__ = ("_anchor_us", "_defaults", "_interval", "_next", "_override", "earliest_us")

    def __init__(self, registry: ParamRegistry, t_us: int = 0) -> None:
        self._anchor_us = t_us
        self._defaults = [default_interval_us(registry, m.rate) for m in MESSAGES]
        self._override: list[int | None] = [None] * len(MESSAGES)
        self._interval = list(self._defaults)
        self._next = [t_us if i > 0 else NEVER_US for i in self._interval]
        self.earliest_us = min(self._next)

    def due(self, t_us: int) -> list[int]:
        """Indices into ``MESSAGES`` due at ``t_us``, each next time advanced to the link's grid
        point after ``t_us`` (class docstring)."""
        if t_us < self.earliest_us:
            return []
        nxt = self._next
        interval = self._interval
        since = t_us - self._anchor_us
        out = []
        for i, when in enumerate(nxt):
            if when <= t_us:
                out.append(i)
                step = interval[i]
                nxt[i] = t_us - since % step + step
        self.earliest_us = min(nxt)
        return out

    def refresh_defaults(self, registry: ParamRegistry, t_us: int) -> None:
        """Re-read the ``SR_*`` parameters; streams without a per-link override follow them."""
        self._defaults = [default_interval_us(registry, m.rate) for m in MESSAGES]
        for i, d in enumerate(self._defaults):
            if self._override[i] is None and d != self._interval[i]:
                self._apply(i, d, t_us)

    def set_interval(self, msg_id: int, interval_us: int, t_us: int) -> bool:
        """SET_MESSAGE_INTERVAL: -1 off, 0 the default, > 0 that interval. False: not ours."""
        i = _INDEX_BY_ID.get(msg_id)
        if i is None:
            return False
        if interval_us == 0:
            self._override[i] = None
            self._apply(i, self._defaults[i], t_us)
        else:
            value = -1 if interval_us < 0 else interval_us
            self._override[i] = value
            self._apply(i, value, t_us)
        return True

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL.interval_us: -1 off, 0 not available, > 0 the interval."""
        i = _INDEX_BY_ID.get(msg_id)
        return 0 if i is None else self._interval[i]

    def _apply(self, i: int, interval: int, t_us: int) -> None:
        self._interval[i] = interval
        self._next[i] = t_us if interval > 0 else NEVER_US
        self.earliest_us = min(self._next)
