"""Types of the firmware facade: commands in, results, telemetry snapshot and events out.

Role: the contract between the firmware (``hgar_fc.firmware.Firmware``) and whoever drives it:
the MAVLink endpoint, the in-process ``Simulation`` and tests. Nothing here knows MAVLink: units are
SI, frames NED/FRD, angles radians. Enum values are chosen to equal their MAVLink counterparts
where one exists (MAV_RESULT, MAV_LANDED_STATE, HGAR_CONFIGURATION) so that the wire layer maps
them without tables of its own, but the wire layer still owns every conversion.

Commands are small frozen dataclasses, one per intent; ``Firmware.handle_command`` dispatches on
the type through the table of ``hgar_fc.firmware.commands``. Outcomes (``Result``, ``Refusal``,
``CommandResult``) are defined in ``hgar_fc.firmware.results`` and re-exported here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum, IntEnum
from types import MappingProxyType
from typing import NamedTuple

from hgar_fc.firmware.estimator.status import EstimatorStatus
from hgar_fc.firmware.results import ACCEPTED as ACCEPTED
from hgar_fc.firmware.results import RESULT_OF as RESULT_OF
from hgar_fc.firmware.results import CommandResult as CommandResult
from hgar_fc.firmware.results import Refusal as Refusal
from hgar_fc.firmware.results import RefusalCode as RefusalCode
from hgar_fc.firmware.results import Result as Result
from hgar_fc.firmware.setpoints import PositionTarget
from hgar_fc.interfaces import IdealState, Quad, QuadBool, Vec3

# --------------------------------------------------------------------------- enums


class Configuration(IntEnum):
    """Ground/air configuration of the robot; values equal HGAR_CONFIGURATION."""

    GROUND = 1
    AIR = 2
    TO_GROUND = 3
    TO_AIR = 4


CONFIGURATION_NAMES: dict[Configuration, str] = {
    Configuration.GROUND: "ground",
    Configuration.AIR: "air",
    Configuration.TO_GROUND: "to_ground",
    Configuration.TO_AIR: "to_air",
}


class LandedState(IntEnum):
    """Values equal MAV_LANDED_STATE."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class ModeId(IntEnum):
    """Flight/drive modes (docs/mavlink.md 4). The PX4 custom_mode mapping lives in
    mavlink/convert."""

    POSITION = 1
    ALTITUDE = 2
    HOLD = 3
    TAKEOFF = 4
    LAND = 5
    RETURN = 6
    MISSION = 7
    OFFBOARD = 8


class PayloadSource(IntEnum):
    """Where the believed payload comes from; values equal HGAR_PAYLOAD_SOURCE."""

    COMMANDED = 0
    GRIPPER = 1
    ESTIMATED = 2


class Severity(IntEnum):
    """Values equal MAV_SEVERITY."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class MissionType(IntEnum):
    """Values equal MAV_MISSION_TYPE."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


# --------------------------------------------------------------------------- commands

TAKEOFF_ALTITUDE_RANGE_M = (0.5, 100.0)
"""Takeoff targets the firmware accepts, metres above home; the MAVLink edge checks plan items
against the same range (docs/mavlink.md 3.4)."""
CHANGE_ALTITUDE_MAX_M = 100.0
"""Highest change-altitude (and reposition) target above home [m]."""


@dataclass(frozen=True)
class Arm:
    force: bool = False


@dataclass(frozen=True)
class Disarm:
    force: bool = False


@dataclass(frozen=True)
class Takeoff:
    """Climb to ``altitude_m`` above home (None: the MIS_TAKEOFF_ALT parameter)."""

    altitude_m: float | None = None


@dataclass(frozen=True)
class Land:
    pass


@dataclass(frozen=True)
class ReturnToLaunch:
    pass


@dataclass(frozen=True)
class SetMode:
    mode: ModeId


@dataclass(frozen=True)
class Reposition:
    """Go to a point and hold there. None fields keep the current target component.

    ``altitude_m`` is height above home (h = -z); ``speed_m_s`` None keeps the current limit.
    """

    north_m: float | None = None
    east_m: float | None = None
    altitude_m: float | None = None
    yaw_rad: float | None = None
    speed_m_s: float | None = None
    duration_s: float | None = None
    """Research use: stretch the quintic to at least this duration (docs/model.md 8 manoeuvres)."""


@dataclass(frozen=True)
class AttitudeTarget:
    """Reference mode (b) of docs/model.md 5.1: quintics for altitude, roll, pitch and yaw directly.

    Research use (the paper's Fig. 6 and 10-12): the position loop is off, so a held tilt
    accelerates the vehicle horizontally. ``duration_s`` None lets the limits set the durations.
    """

    altitude_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    duration_s: float | None = None


@dataclass(frozen=True)
class ChangeAltitude:
    altitude_m: float


@dataclass(frozen=True)
class ChangeSpeed:
    speed_m_s: float


@dataclass(frozen=True)
class Transform:
    """Fold for driving (GROUND) or unfold for flight (AIR)."""

    target: Configuration


@dataclass(frozen=True)
class CancelTransform:
    pass


@dataclass(frozen=True)
class SetPayload:
    payload_kg: float


@dataclass(frozen=True)
class Gripper:
    """grab=True closes the gripper and takes the payload from its force sensor; False releases."""

    grab: bool


@dataclass(frozen=True)
class DriveTo:
    """Ground mode: drive to a point (NED, m) and stop there."""

    north_m: float
    east_m: float


@dataclass(frozen=True)
class OffboardSetpoint:
    """A streamed setpoint for Offboard mode; any field may be None (not controlled).

    In AIR configuration position/velocity are NED; in GROUND configuration only the forward speed
    (``vel_ned_m_s`` magnitude along the heading, or ``forward_speed_m_s``) and yaw rate are used.
    """

    pos_ned_m: Vec3 | None = None
    vel_ned_m_s: Vec3 | None = None
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None
    forward_speed_m_s: float | None = None


@dataclass(frozen=True)
class ManualControl:
    """Normalised sticks: x forward, y right, z throttle 0..1 (0.5 centre), r yaw right, -1..1."""

    x: float
    y: float
    z: float
    r: float


@dataclass(frozen=True)
class GcsHeartbeat:
    """A ground station's heartbeat arrived (for link-loss failsafe)."""


@dataclass(frozen=True)
class UploadPlan:
    """Replace the stored plan of one mission type atomically."""

    mission_type: MissionType
    items: tuple[MissionItem, ...]


@dataclass(frozen=True)
class SetMissionCurrent:
    seq: int


@dataclass(frozen=True)
class StartMission:
    first_seq: int = 0


Command = (
    Arm
    | Disarm
    | Takeoff
    | Land
    | ReturnToLaunch
    | SetMode
    | Reposition
    | ChangeAltitude
    | ChangeSpeed
    | AttitudeTarget
    | Transform
    | CancelTransform
    | SetPayload
    | Gripper
    | DriveTo
    | OffboardSetpoint
    | ManualControl
    | GcsHeartbeat
    | UploadPlan
    | SetMissionCurrent
    | StartMission
)


# --------------------------------------------------------------------------- missions


class MissionItemKind(IntEnum):
    """What a plan item does. Numbering is internal; mavlink/convert maps MAV_CMD ids to these."""

    WAYPOINT = 1
    TAKEOFF = 2
    LAND = 3
    RETURN_TO_LAUNCH = 4
    LOITER_TIME = 5
    DELAY = 6
    CHANGE_SPEED = 7
    TRANSFORM = 8
    SET_PAYLOAD = 9
    GRIPPER = 10
    FENCE_POLYGON_INCLUSION = 20
    FENCE_POLYGON_EXCLUSION = 21
    FENCE_CIRCLE_INCLUSION = 22
    FENCE_CIRCLE_EXCLUSION = 23
    RALLY_POINT = 30


@dataclass(frozen=True)
class MissionItem:
    """One plan item, free of MAVLink types. Positions are NED from the origin, metres.

    ``pos_ned_m`` None means "where the vehicle is" (e.g. LAND at the current position);
    ``value`` is the item's scalar (seconds, m/s, kg, configuration, 1 grab / 0 release, radius).
    ``vertex_count`` is the polygon size of fence vertices.
    """

    seq: int
    kind: MissionItemKind
    pos_ned_m: Vec3 | None = None
    value: float = 0.0
    yaw_rad: float | None = None
    vertex_count: int = 0
    autocontinue: bool = True


# --------------------------------------------------------------------------- telemetry


@dataclass(frozen=True)
class GeoOrigin:
    """Flat-earth origin of the NED frame (docs/model.md 1.4)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


@dataclass(frozen=True)
class Health:
    """Health flags: False == healthy (docs/architecture.md 3)."""

    gps_unhealthy: bool = False
    baro_unhealthy: bool = False
    imu_unhealthy: bool = False
    battery_low: bool = False
    battery_critical: bool = False
    gcs_link_lost: bool = False
    manual_control_lost: bool = False
    transform_fault: bool = False
    arms_unlocked: bool = False
    position_lost: bool = False
    """The estimator has no valid horizontal position (EKF_EN = 1 only; docs/estimator.md 6)."""
    estimator_unhealthy: bool = False
    """The estimator is flying but not ready (aligning, or a measurement failing its gate)."""


_NO_PLANS: Mapping[MissionType, tuple[MissionItem, ...]] = MappingProxyType({})
"""A snapshot's plans when none are given (read-only: a tuple's default is shared)."""


class TelemetrySnapshot(NamedTuple):
    """All the telemetry streams read: one consistent view of the vehicle at ``t_us``.

    A named tuple, not a frozen dataclass: the streams ask for one in most ticks, and a frozen
    dataclass of 65 fields costs about 25 us to build (one ``object.__setattr__`` per field),
    a tuple about 2 (docs/performance.md 6). Change a copy with ``_replace``."""

    t_us: int
    armed: bool
    mode: ModeId
    configuration: Configuration
    landed_state: LandedState
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    euler_rad: Vec3
    quat_wxyz: tuple[float, float, float, float]
    omega_frd_rad_s: Vec3
    origin: GeoOrigin
    home_ned_m: Vec3
    home_yaw_rad: float
    gps_lat_deg: float
    gps_lon_deg: float
    gps_alt_amsl_m: float
    gps_vel_ned_m_s: Vec3
    gps_fix_type: int
    gps_satellites: int
    gps_eph_m: float
    gps_epv_m: float
    baro_pressure_pa: float
    baro_temperature_c: float
    battery_voltage_v: float
    battery_current_a: float
    battery_consumed_ah: float
    battery_remaining_frac: float
    rotor_omega_rad_s: Quad
    rotor_omega_cmd_rad_s: Quad
    throttle_frac: float
    arm_angle_rad: Quad
    arm_rate_rad_s: Quad
    arm_locked: QuadBool
    transform_phase: int
    transform_phase_name: str
    transform_progress: int
    payload_kg: float
    payload_source: PayloadSource
    cg_frd_m: Vec3
    gripper_closed: bool
    gripper_force_n: float
    health: Health
    prearm_ok: bool
    prearm_reason: str | None
    mission_current_seq: int
    mission_count: int
    mission_active: bool
    mission_finished: bool
    """Every item of the plan has been executed (cleared by a restart, a new current item or a
    new plan): MISSION_CURRENT mission_state COMPLETE."""
    target_pos_ned_m: Vec3 | None
    failsafe_active: str | None
    plans: Mapping[MissionType, tuple[MissionItem, ...]] = _NO_PLANS
    truth: IdealState | None = None
    """The simulator's ground truth (SIM_STATE), None when SIM_IDEAL_EN = 0."""
    estimator: EstimatorStatus | None = None
    """The estimator's status (ESTIMATOR_STATUS); None when flying on the truth (EKF_EN = 0)."""
    position_target: PositionTarget | None = None
    """The setpoint of the tick (POSITION_TARGET_LOCAL_NED / _GLOBAL_INT); None when idle."""
    payload_estimate_kg: float | None = None
    """In-flight payload estimate (NAMED_VALUE_FLOAT PLD_EST); None while PLD_EST_MODE = 0."""
    payload_estimate_sigma_kg: float | None = None
    """Its 1-sigma (PLD_SIG; inf before the first window)."""


# --------------------------------------------------------------------------- events


@dataclass(frozen=True)
class StatusEvent:
    """A human-readable status message (STATUSTEXT on the wire)."""

    severity: Severity
    text: str


class LongCommand(Enum):
    """Commands that answer IN_PROGRESS and finish later with a ``LongCommandFinished``."""

    TRANSFORM = "transform"


@dataclass(frozen=True)
class LongCommandFinished:
    """A command answered IN_PROGRESS has ended (the final COMMAND_ACK on the wire).

    It is emitted in the firmware tick whose ``VehicleStatus`` already shows what the command
    promised (docs/architecture.md "The status contract")."""

    command: LongCommand
    result: Result
    reason: str | None = None


@dataclass(frozen=True)
class MissionItemReached:
    seq: int


@dataclass(frozen=True)
class MissionCurrentChanged:
    seq: int


Event = StatusEvent | LongCommandFinished | MissionItemReached | MissionCurrentChanged
