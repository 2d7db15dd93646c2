"""Command outcomes: ``Result``, typed ``Refusal``s and the ``CommandResult`` the facade returns.

Role: every "no" of the firmware is a ``Refusal``: a ``RefusalCode`` (what kind of no) and a human
text that names the state that really holds ("Takeoff refused: transformation in progress"). The
MAVLink result of a refusal is chosen from its code by one table, ``RESULT_OF``, never from its
text: TEMPORARILY_REJECTED for a state that ends by itself (a transformation, a vehicle still
rolling, a grab, no sensor data yet), DENIED for everything a client must change first
(docs/architecture.md "Refusals"). Values of ``Result`` equal MAV_RESULT.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum


class Result(IntEnum):
    """Outcome of a command; values equal MAV_RESULT."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6


class RefusalCode(Enum):
    """Why a command (or a mode entry, an arming, a plan) is refused."""

    # Temporary: the state ends by itself, the same command may succeed later.
    NO_SENSOR_DATA = "no_sensor_data"
    TRANSFORM_RUNNING = "transform_running"
    VEHICLE_MOVING = "vehicle_moving"
    GRAB_IN_PROGRESS = "grab_in_progress"
    MISSION_RUNNING = "mission_running"
    # Denied: something must change first.
    NOT_ARMED = "not_armed"
    FLYING = "flying"
    NOT_FLYING = "not_flying"
    GROUND_CONFIGURATION = "ground_configuration"
    ARMS_BETWEEN_CONFIGURATIONS = "arms_between_configurations"
    ARMS_NOT_LOCKED = "arms_not_locked"
    ARMS_MOVING = "arms_moving"
    TRANSFORM_FAULT = "transform_fault"
    NOT_TRANSFORMING = "not_transforming"
    ALREADY_CANCELLING = "already_cancelling"
    ARM_NOT_ON_A_STOP = "arm_not_on_a_stop"
    ARM_PAIR_SPLIT = "arm_pair_split"
    ENCODER_INVALID = "encoder_invalid"
    INVALID_TARGET = "invalid_target"
    TILT_TOO_LARGE = "tilt_too_large"
    MANIPULATOR_OUT = "manipulator_out"
    BATTERY_LOW = "battery_low"
    BATTERY_CRITICAL = "battery_critical"
    MODE_NOT_AVAILABLE = "mode_not_available"
    MODE_FORBIDS_ARMING = "mode_forbids_arming"
    NO_ESTIMATE = "no_estimate"
    NO_GPS = "no_gps"
    OUT_OF_RANGE = "out_of_range"
    NOT_FINITE = "not_finite"
    NO_MISSION = "no_mission"
    NO_SUCH_ITEM = "no_such_item"
    INVALID_PLAN = "invalid_plan"
    NO_OFFBOARD_SETPOINTS = "no_offboard_setpoints"
    # Not a command this firmware knows.
    UNSUPPORTED_COMMAND = "unsupported_command"


_TEMPORARY = frozenset(
    {
        RefusalCode.NO_SENSOR_DATA,
        RefusalCode.TRANSFORM_RUNNING,
        RefusalCode.VEHICLE_MOVING,
        RefusalCode.GRAB_IN_PROGRESS,
        RefusalCode.MISSION_RUNNING,
    }
)

RESULT_OF: dict[RefusalCode, Result] = {
    code: (
        Result.TEMPORARILY_REJECTED
        if code in _TEMPORARY
        else Result.UNSUPPORTED
        if code is RefusalCode.UNSUPPORTED_COMMAND
        else Result.DENIED
    )
    for code in RefusalCode
}
"""The MAVLink result of each refusal code: the one place that decides."""


@dataclass(frozen=True, slots=True)
class Refusal:
    """A "no" with its kind and the words a ground station shows (STATUSTEXT)."""

    code: RefusalCode
    text: str

    @property
    def result(self) -> Result:
        return RESULT_OF[self.code]

    def prefixed(self, what: str) -> Refusal:
        """The same refusal said by a command: ``"<what>: <text>"``."""
        return Refusal(self.code, f"{what}: {self.text}")


@dataclass(frozen=True, slots=True)
class CommandResult:
    """The answer to one command. ``reason`` is the text of a refusal (or of a failure)."""

    result: Result
    reason: str | None = None
    progress: int | None = None
    """0..100 for IN_PROGRESS."""
    refusal: Refusal | None = None
    """The typed refusal behind a DENIED / TEMPORARILY_REJECTED / UNSUPPORTED answer."""

    @property
    def ok(self) -> bool:
        return self.result in (Result.ACCEPTED, Result.IN_PROGRESS)

    @property
    def code(self) -> RefusalCode | None:
        return None if self.refusal is None else self.refusal.code

    @staticmethod
    def refused(refusal: Refusal) -> CommandResult:
        """The answer to a refused command: result from the code, reason from the text."""
        return CommandResult(refusal.result, refusal.text, None, refusal)


ACCEPTED = CommandResult(Result.ACCEPTED)
