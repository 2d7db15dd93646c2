"""The two data structures that cross between the simulated plant and the firmware.

Role: the only vocabulary shared by ``hgar_fc.sim`` (which produces ``SensorFrame`` and consumes
``ActuatorCommand``) and ``hgar_fc.firmware`` (the reverse). Imports nothing internal.

Conventions (docs/model.md 1): SI units, NED earth frame, FRD body frame at the CG, quaternions
w-x-y-z, radians; the unit and frame are part of every field name. Rotor tuples are indexed
rotor 1..4 = left, front, right, rear; arm tuples likewise (arm i carries rotor i).
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Quad = tuple[float, float, float, float]
QuadBool = tuple[bool, bool, bool, bool]


@dataclass(frozen=True, slots=True)
class ActuatorCommand:
    """Physical commands from the firmware to the actuators, held until the next update."""

    rotor_omega_rad_s: Quad
    """Commanded rotor speeds, rotors 1..4 [rad/s]; the plant clamps to [0, omega_max]."""
    arm_lock_engaged: QuadBool
    """True = solenoid lock pin engaged (holds the arm at a stop it is seated on)."""
    wheel_torque_n_m: tuple[float, float]
    """Driven-wheel torques (left, right) [N*m], positive drives forward."""
    wheel_brake: bool
    """True = wheels braked (holds the platform while transforming or disarmed)."""
    gripper_closed: bool
    """True = gripper closed on its object (the object then adds to the carried payload)."""


ACTUATORS_SAFE = ActuatorCommand(
    rotor_omega_rad_s=(0.0, 0.0, 0.0, 0.0),
    arm_lock_engaged=(True, True, True, True),
    wheel_torque_n_m=(0.0, 0.0),
    wheel_brake=True,
    gripper_closed=True,
)
"""Rotors stopped, arms locked, wheels braked, gripper holding: the disarmed vehicle."""


@dataclass(frozen=True, slots=True)
class ImuSample:
    """Body-frame inertial sample at the CG."""

    specific_force_frd_m_s2: Vec3
    """Accelerometer: a - g in FRD [m/s^2]; at rest level it reads (0, 0, -g)."""
    gyro_frd_rad_s: Vec3
    """Body rates (p, q, r) [rad/s]."""


@dataclass(frozen=True, slots=True)
class GpsSample:
    """GNSS fix, from a flat-earth map about the home location (docs/model.md 1.4)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    vel_ned_m_s: Vec3
    fix_type: int
    """0 none, 3 = 3D fix (GPS_FIX_TYPE)."""
    satellites: int
    eph_m: float
    epv_m: float
    t_fix_us: int = 0
    """Time the receiver delivered this fix [us]: a new value means a new fix (10 Hz); the fix
    describes the vehicle ``SIM_GPS_DELAY_MS`` before that (the receiver's latency)."""


@dataclass(frozen=True, slots=True)
class MagSample:
    """Three-axis magnetometer (compass) in FRD."""

    field_frd_gauss: Vec3
    """Earth's field in body axes plus the sensor's bias and noise [gauss]."""


@dataclass(frozen=True, slots=True)
class BaroSample:
    """Static pressure and the altitude it implies (ISA)."""

    pressure_pa: float
    temperature_c: float
    alt_amsl_m: float


@dataclass(frozen=True, slots=True)
class ArmSample:
    """Fold-mechanism encoders and lock switches, arms 1..4."""

    angle_rad: Quad
    """beta: 0 = horizontal (flight), beta_lock = folded upright."""
    rate_rad_s: Quad
    locked: QuadBool
    """Lock pin switch: True when the pin is engaged and the arm is seated at a stop."""


@dataclass(frozen=True, slots=True)
class WheelSample:
    """Driven-wheel odometry (left, right)."""

    omega_rad_s: tuple[float, float]
    angle_rad: tuple[float, float]


@dataclass(frozen=True, slots=True)
class BatterySample:
    """Flight pack monitor."""

    voltage_v: float
    current_a: float
    consumed_ah: float
    remaining_frac: float
    """State of charge as the fuel gauge estimates it, 0..1."""


@dataclass(frozen=True, slots=True)
class IdealState:
    """Ground truth, the "external AHRS" source that reproduces the paper's full-state feedback.

    Position is of the CG in NED from the take-off point; the attitude maps FRD to NED.
    """

    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    quat_wxyz: Quat
    euler_rad: Vec3
    """(roll, pitch, yaw), ZYX order, yaw in (-pi, pi]."""
    omega_frd_rad_s: Vec3


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """Everything the firmware can know at one instant."""

    t_us: int
    imu: ImuSample
    mag: MagSample
    gps: GpsSample
    baro: BaroSample
    arms: ArmSample
    wheels: WheelSample
    rotor_omega_rad_s: Quad
    """ESC telemetry: measured rotor speeds [rad/s]."""
    battery: BatterySample
    gripper_closed: bool
    gripper_force_n: float
    """Load-cell force of the object held by the gripper [N] (0 when open)."""
    manipulator_home: bool
    """True when the 3-DOF manipulator is in its stowed home pose."""
    ground_contact: bool
    """Weight-on-wheels switch: True while the wheels carry the vehicle."""
    ideal: IdealState | None
    """Ground truth (None when the ideal source is switched off)."""
