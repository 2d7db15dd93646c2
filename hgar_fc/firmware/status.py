"""``VehicleStatus``: the one view of the vehicle that commands, telemetry and tools read.

Role: the firmware publishes a new status at the end of every tick -- after the sequencer stepped,
the configuration was classified from the arms, the modes and the controllers ran and the
supervisor (health, failsafe, auto-disarm) judged the result -- and again after every command that
changed something. Everything outside the tick reads only the latest status: command handlers
judge on it, ``Firmware.snapshot()`` builds the telemetry from it, ``Simulation.state`` reports
it. Hence the contract (docs/architecture.md "The status contract"): when a long command's final
ACK is sent, every state it promised is already what the next command and the next telemetry see.

A NamedTuple (immutable, ~1 us to build at 500 Hz, where a frozen dataclass costs ~3 us). Units SI,
NED, radians; ``t_us`` is the vehicle time of the tick.
"""

from __future__ import annotations

from typing import NamedTuple

from hgar_fc.firmware.arming import ArmingContext
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.estimator.status import EstimatorStatus
from hgar_fc.firmware.payload import PayloadState
from hgar_fc.firmware.setpoints import IDLE, Setpoint
from hgar_fc.firmware.transform import TransformStatus
from hgar_fc.firmware.types import Configuration, Health, LandedState, ModeId
from hgar_fc.interfaces import ActuatorCommand, SensorFrame, Vec3


class VehicleStatus(NamedTuple):
    """The state of the vehicle at the end of the last tick (plus the commands since)."""

    t_us: int
    armed: bool
    mode: ModeId
    mode_name: str
    mode_allows_arming: bool
    configuration: Configuration
    """After the sequencer stepped: TO_* while it runs, else classified from the arms."""
    arms_locked_full: bool
    """All four arms locked in one full configuration (all at 0, or all at beta_lock)."""
    landed_state: LandedState
    flying: bool
    estimate: Estimate | None
    """None before the first sensor frame."""
    sensors: SensorFrame | None
    actuators: ActuatorCommand
    """The command of the tick (rotor speeds, locks, wheel torques, gripper)."""
    home_ned_m: Vec3
    home_yaw_rad: float
    transform: TransformStatus
    payload: PayloadState
    """The believed payload, its source and mass properties."""
    gripper_closed: bool
    gripper_busy: bool
    """A grab is weighing the payload."""
    health: Health
    failsafe: str | None
    """The reason of the active failsafe, None when none is active."""
    mission_active: bool
    mission_finished: bool
    mission_current_seq: int
    position_target_ned_m: Vec3 | None
    """The point the current mode holds (Hold), else None."""
    flight_reference_done: bool
    drive_reached_target: tuple[float, float] | None
    setpoint_idle: bool
    """The mode asked for nothing (Idle) in the tick."""
    wheels_driven: bool
    """The ground driver commanded wheel torque in the tick."""
    estimator: EstimatorStatus | None = None
    """The estimator's status; None when flying on the truth (EKF_EN = 0)."""
    estimator_ready: bool = True
    """The arming condition of the estimator (docs/estimator.md 6); True on the truth."""
    setpoint: Setpoint = IDLE
    """What the current mode asked of the controllers in the tick (its position target is the
    telemetry's POSITION_TARGET_*)."""
    rest_ground_speed_m_s: float = 0.0
    """The odometry speed low-passed for the at-rest test (``rest.RestFilter``) [m/s]."""
    rest_yaw_rate_rad_s: float = 0.0
    """The odometry yaw rate low-passed for the at-rest test, > 0 turns right [rad/s]."""


_TAKEOFF_MODE = ModeId.TAKEOFF
_LANDING, _TAKEOFF, _IN_AIR, _ON_GROUND = (
    LandedState.LANDING,
    LandedState.TAKEOFF,
    LandedState.IN_AIR,
    LandedState.ON_GROUND,
)
"""Enum members bound once: ``landed_state`` runs every tick (docs/performance.md 6)."""


def landed_state(flying: bool, armed: bool, mode: ModeId, landing: bool) -> LandedState:
    """MAV_LANDED_STATE: TAKEOFF while the Takeoff mode runs armed, LANDING while the mode brings
    the vehicle down (``Mode.landing``), else IN_AIR or ON_GROUND."""
    if flying:
        if landing:
            return _LANDING
        if mode is _TAKEOFF_MODE:
            return _TAKEOFF
        return _IN_AIR
    if armed and mode is _TAKEOFF_MODE:
        return _TAKEOFF
    return _ON_GROUND


def arming_context(s: VehicleStatus) -> ArmingContext:
    """What the arming and disarming checks of ``hgar_fc.firmware.arming`` judge, from a status.

    Needs a status with sensor data (``s.sensors`` and ``s.estimate`` not None)."""
    assert s.sensors is not None and s.estimate is not None
    return ArmingContext(
        configuration=s.configuration,
        arms_locked_full=s.arms_locked_full,
        transform_active=s.transform.active,
        transform_fault=s.transform.fault,
        battery_critical=s.health.battery_critical,
        mode_name=s.mode_name,
        mode_allows_arming=s.mode_allows_arming,
        estimate_valid=s.estimate.valid,
        gps_ok=s.sensors.gps.fix_type >= 3,
        flying=s.flying,
        estimator_ready=s.estimator_ready,
    )
