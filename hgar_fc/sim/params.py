"""Plant parameters (``SIM_*``) and the typed ``PlantConfig`` the simulator is built from.

Role: declares every tunable of the simulated world once, with units, range and a one-line
description, so that the composition root can put them in the MAVLink parameter table next to the
firmware's own. ``PlantConfig.from_params`` turns a registry (or a plain mapping, for tests) into
a frozen, typed configuration; the plant and the sensors read only that.

Defaults follow docs/model.md: payload 0 (3.2), algebraic rotors (4, tau_m = 0), linear drag on
(4.3),
the 6S 5 Ah pack of ``airframe.BATTERY``, no noise, still air, no model error, no fault. The
noise values are those of typical small-UAV parts (docs/estimator.md 2).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import IntEnum

from hgar_fc.airframe import BATTERY, NUM_ROTORS, PAYLOAD_MAX_KG, PAYLOAD_MIN_KG
from hgar_fc.params import ParamDef, ParamRegistry, ParamType

_OFF_ON = ((0, "off"), (1, "on"))
_R = ParamType.REAL32
_I = ParamType.INT32

SIM_PARAM_DEFS: tuple[ParamDef, ...] = (
    ParamDef(
        "SIM_PAYLOAD_KG", _R, 0.0, PAYLOAD_MIN_KG, PAYLOAD_MAX_KG, "kg",
        "True mass of the object in the gripper (carried while the gripper is closed)",
    ),
    ParamDef(
        "SIM_MOTOR_TAU_S", _R, 0.0, 0.0, 0.5, "s",
        "Rotor speed first-order lag time constant; 0 = algebraic, as in the paper",
    ),
    ParamDef(
        "SIM_DRAG_EN", _I, 1, 0, 1, "",
        "Linear translational and rotational drag of docs/model.md 4.3; 0 = paper-ideal",
        _OFF_ON,
    ),
    ParamDef(
        "SIM_NOISE_EN", _I, 0, 0, 1, "",
        "Sensor noise and turn-on biases (drawn from the seeded generator)",
        _OFF_ON,
    ),
    ParamDef(
        "SIM_ACC_NOISE", _R, 0.05, 0.0, 5.0, "m/s/s",
        "Accelerometer white noise, 1-sigma per sample and axis",
    ),
    ParamDef(
        "SIM_ACC_BIAS", _R, 0.05, 0.0, 2.0, "m/s/s",
        "Accelerometer turn-on bias, 1-sigma per axis",
    ),
    ParamDef(
        "SIM_GYR_NOISE", _R, 0.003, 0.0, 0.5, "rad/s",
        "Gyroscope white noise, 1-sigma per sample and axis",
    ),
    ParamDef(
        "SIM_GYR_BIAS", _R, 0.002, 0.0, 0.2, "rad/s",
        "Gyroscope turn-on bias, 1-sigma per axis",
    ),
    ParamDef(
        "SIM_GPS_NOISE_M", _R, 0.3, 0.0, 20.0, "m",
        "GPS position white noise, 1-sigma per NED axis",
    ),
    ParamDef(
        "SIM_GPS_VNOISE", _R, 0.05, 0.0, 5.0, "m/s",
        "GPS velocity white noise, 1-sigma per NED axis",
    ),
    ParamDef(
        "SIM_BARO_NOISE_M", _R, 0.1, 0.0, 10.0, "m",
        "Barometric altitude white noise, 1-sigma",
    ),
    ParamDef(
        "SIM_MAG_NOISE", _R, 0.003, 0.0, 0.5, "gauss",
        "Magnetometer white noise, 1-sigma per sample and axis",
    ),
    ParamDef(
        "SIM_MAG_BIAS", _R, 0.002, 0.0, 0.5, "gauss",
        "Magnetometer turn-on bias (residual hard iron after calibration), 1-sigma per axis",
    ),
    ParamDef(
        "SIM_ODO_NOISE", _R, 0.05, 0.0, 5.0, "rad/s",
        "Wheel odometry speed white noise, 1-sigma per sample and wheel",
    ),
    ParamDef(
        "SIM_ODO_SCALE", _R, 0.005, 0.0, 0.1, "",
        "Wheel odometry scale-factor error (tyre radius), 1-sigma per wheel",
    ),
    ParamDef(
        "SIM_ENC_BIAS", _R, 0.002, 0.0, 0.02, "rad",
        "Arm encoder mounting offset, 1-sigma per arm (readings quantised to 12 bit)",
    ),
    ParamDef(
        "SIM_GPS_HZ", _I, 10, 1, 50, "Hz",
        "GPS fix rate",
    ),
    ParamDef(
        "SIM_GPS_DELAY_MS", _I, 110, 0, 500, "ms",
        "GPS latency: a fix describes the vehicle this long before it is delivered",
    ),
    ParamDef(
        "SIM_GPS_SATS", _I, 12, 0, 40, "",
        "Number of satellites the GPS reports while it has a fix",
    ),
    ParamDef(
        "SIM_GPS_EPH_M", _R, 0.5, 0.0, 100.0, "m",
        "Horizontal accuracy (HDOP-style) the GPS reports while it has a fix",
    ),
    ParamDef(
        "SIM_GPS_EPV_M", _R, 0.8, 0.0, 100.0, "m",
        "Vertical accuracy (VDOP-style) the GPS reports while it has a fix",
    ),
    ParamDef(
        "SIM_IDEAL_EN", _I, 1, 0, 1, "",
        "Publish the ground-truth state (external AHRS) in every sensor frame",
        _OFF_ON,
    ),
    ParamDef(
        "SIM_WIND_SPD", _R, 0.0, 0.0, 40.0, "m/s",
        "Steady wind speed",
    ),
    ParamDef(
        "SIM_WIND_DIR", _R, 0.0, 0.0, 360.0, "deg",
        "Direction the steady wind blows from (0 = from north)",
    ),
    ParamDef(
        "SIM_WIND_TURB", _R, 0.0, 0.0, 10.0, "m/s",
        "Dryden turbulence, rms per axis",
    ),
    ParamDef(
        "SIM_ARM_J_SCL", _R, 1.0, 0.5, 2.0, "",
        "Scale of the true arm inertia J_arm against the airframe value (model error)",
    ),
    ParamDef(
        "SIM_ARM_MG_SCL", _R, 1.0, 0.5, 2.0, "",
        "Scale of the true arm gravity moment M_g against the airframe value (model error)",
    ),
    ParamDef(
        "SIM_BAT_CAP_AH", _R, BATTERY.capacity_ah, 0.1, 50.0, "Ah",
        "Flight pack capacity",
    ),
    ParamDef(
        "SIM_BAT_SOC0", _R, 1.0, 0.0, 1.0, "",
        "State of charge of the pack at the start of a run",
    ),
    ParamDef(
        "SIM_GPS_FAIL", _I, 0, 0, 1, "",
        "Fault injection: the GPS loses its fix",
        _OFF_ON,
    ),
    ParamDef(
        "SIM_MOT_FAIL", _I, 0, 0, NUM_ROTORS, "",
        "Fault injection: this rotor (1..4) stops and gives no thrust; 0 = none",
        ((0, "none"), (1, "rotor 1"), (2, "rotor 2"), (3, "rotor 3"), (4, "rotor 4")),
    ),
    ParamDef(
        "SIM_ARM_JAM", _I, 0, 0, NUM_ROTORS, "",
        "Fault injection: this arm (1..4) jams and stays where it is; 0 = none",
        ((0, "none"), (1, "arm 1"), (2, "arm 2"), (3, "arm 3"), (4, "arm 4")),
    ),
    ParamDef(
        "SIM_BAT_FAIL", _I, 0, 0, 3, "",
        "Fault injection: battery monitor reads 0 (off), freezes (stuck), or the pack is cut",
        ((0, "none"), (1, "off: reads 0 V, 0 %"), (2, "stuck: readings frozen"),
         (3, "cut: no power, reads 0")),
    ),
    ParamDef(
        "SIM_MANIP_FAULT", _I, 0, 0, 1, "",
        "Fault injection: the manipulator reports that it is not in its home pose",
        _OFF_ON,
    ),
)  # fmt: skip

_DEFS_BY_NAME: dict[str, ParamDef] = {d.name: d for d in SIM_PARAM_DEFS}


class BatteryFault(IntEnum):
    """SIM_BAT_FAIL: what is wrong with the flight pack (docs/parameters.md)."""

    NONE = 0
    OFF = 1
    """The monitor reads an empty pack (0 V, 0 %), as PX4 SITL's battery failure; power flows."""
    STUCK = 2
    """The monitor's readings freeze at their value when the fault began."""
    CUT = 3
    """The pack delivers no power: rotors and wheel drives stop; the monitor reads 0."""


@dataclass(frozen=True)
class PlantConfig:
    """Typed view of the ``SIM_*`` parameters; the only configuration the plant reads."""

    payload_kg: float
    """SIM_PAYLOAD_KG: mass of the object in the gripper [kg]."""
    motor_tau_s: float
    """SIM_MOTOR_TAU_S: rotor lag [s]; 0 = algebraic."""
    drag_enabled: bool
    """SIM_DRAG_EN: linear drag of docs/model.md 4.3 on."""
    noise_enabled: bool
    """SIM_NOISE_EN: sensor noise and biases on."""
    accel_noise_m_s2: float
    accel_bias_m_s2: float
    gyro_noise_rad_s: float
    gyro_bias_rad_s: float
    gps_noise_m: float
    gps_vel_noise_m_s: float
    baro_noise_m: float
    mag_noise_gauss: float
    mag_bias_gauss: float
    odometry_noise_rad_s: float
    odometry_scale_sigma: float
    encoder_bias_rad: float
    gps_rate_hz: int
    gps_delay_ms: int
    gps_satellites: int
    gps_eph_m: float
    gps_epv_m: float
    ideal_enabled: bool
    """SIM_IDEAL_EN: publish the ground truth in every sensor frame."""
    wind_speed_m_s: float
    wind_from_deg: float
    """SIM_WIND_DIR: the direction the wind blows from, clockwise from north."""
    wind_turbulence_m_s: float
    arm_inertia_scale: float
    """SIM_ARM_J_SCL: true J_arm / airframe J_arm."""
    arm_gravity_scale: float
    """SIM_ARM_MG_SCL: true M_g / airframe M_g."""
    battery_capacity_ah: float
    battery_soc0: float
    gps_fail: bool
    motor_fail: int
    """SIM_MOT_FAIL: failed rotor number 1..4, 0 = none."""
    manipulator_fault: bool
    arm_jam: int
    """SIM_ARM_JAM: jammed arm number 1..4, 0 = none."""
    battery_fault: BatteryFault
    """SIM_BAT_FAIL."""

    @classmethod
    def from_params(cls, params: ParamRegistry | Mapping[str, float]) -> PlantConfig:
        """Build from a registry or a mapping of ``SIM_*`` names; missing names take defaults.

        Names that do not start with ``SIM_`` are ignored (a registry also holds the firmware's).
        A mapping value that its ``ParamDef`` refuses raises ``ValueError`` with every reason.
        """
        values: dict[str, float] = {}
        problems: list[str] = []
        for d in SIM_PARAM_DEFS:
            value = params[d.name] if d.name in params else d.default
            reason = d.check(value)
            if reason is not None:
                problems.append(reason)
                continue
            values[d.name] = d.coerce(value)
        if isinstance(params, Mapping):
            problems.extend(
                f"unknown plant parameter {name!r}"
                for name in params
                if name.startswith("SIM_") and name not in _DEFS_BY_NAME
            )
        if problems:
            raise ValueError("; ".join(problems))
        return cls(**{field: conv(values[name]) for name, field, conv in _FIELD_MAP})

    @classmethod
    def default(cls) -> PlantConfig:
        """Every ``SIM_*`` parameter at its default."""
        return cls.from_params({})


_FIELD_MAP: tuple[tuple[str, str, Callable[[float], object]], ...] = (
    ("SIM_PAYLOAD_KG", "payload_kg", float),
    ("SIM_MOTOR_TAU_S", "motor_tau_s", float),
    ("SIM_DRAG_EN", "drag_enabled", bool),
    ("SIM_NOISE_EN", "noise_enabled", bool),
    ("SIM_ACC_NOISE", "accel_noise_m_s2", float),
    ("SIM_ACC_BIAS", "accel_bias_m_s2", float),
    ("SIM_GYR_NOISE", "gyro_noise_rad_s", float),
    ("SIM_GYR_BIAS", "gyro_bias_rad_s", float),
    ("SIM_GPS_NOISE_M", "gps_noise_m", float),
    ("SIM_GPS_VNOISE", "gps_vel_noise_m_s", float),
    ("SIM_BARO_NOISE_M", "baro_noise_m", float),
    ("SIM_MAG_NOISE", "mag_noise_gauss", float),
    ("SIM_MAG_BIAS", "mag_bias_gauss", float),
    ("SIM_ODO_NOISE", "odometry_noise_rad_s", float),
    ("SIM_ODO_SCALE", "odometry_scale_sigma", float),
    ("SIM_ENC_BIAS", "encoder_bias_rad", float),
    ("SIM_GPS_HZ", "gps_rate_hz", int),
    ("SIM_GPS_DELAY_MS", "gps_delay_ms", int),
    ("SIM_GPS_SATS", "gps_satellites", int),
    ("SIM_GPS_EPH_M", "gps_eph_m", float),
    ("SIM_GPS_EPV_M", "gps_epv_m", float),
    ("SIM_IDEAL_EN", "ideal_enabled", bool),
    ("SIM_WIND_SPD", "wind_speed_m_s", float),
    ("SIM_WIND_DIR", "wind_from_deg", float),
    ("SIM_WIND_TURB", "wind_turbulence_m_s", float),
    ("SIM_ARM_J_SCL", "arm_inertia_scale", float),
    ("SIM_ARM_MG_SCL", "arm_gravity_scale", float),
    ("SIM_BAT_CAP_AH", "battery_capacity_ah", float),
    ("SIM_BAT_SOC0", "battery_soc0", float),
    ("SIM_GPS_FAIL", "gps_fail", bool),
    ("SIM_MOT_FAIL", "motor_fail", int),
    ("SIM_MANIP_FAULT", "manipulator_fault", bool),
    ("SIM_ARM_JAM", "arm_jam", int),
    ("SIM_BAT_FAIL", "battery_fault", lambda v: BatteryFault(int(v))),
)
