"""The Mode contract: what a mode reads, what it may be asked, and what it may ask for.

Role: a mode turns the situation into a ``Setpoint``; it never touches the mixer, the sequencer or
MAVLink (docs/architecture.md "Adding a mode"). Its class attributes say where it may be entered
(configurations), whether the vehicle may arm in it, and its name; ``can_enter`` adds
situation-dependent refusals (typed ``Refusal``s).

What flows in and out, explicitly:

* ``ModeInputs`` -- an immutable view of the vehicle built once per firmware tick (after the
  sequencer ran and the configuration was classified), or from the published ``VehicleStatus``
  when a command enters a mode. Modes read it; nobody writes it.
* a ``ModeRequest`` -- what a command asks of the mode it enters (``HoldRequest``: go to a
  point or fly an attitude profile; ``TakeoffRequest``: the altitude), handed to ``enter`` or,
  while the mode already runs, to ``request``.
* ``ModeActions`` -- the only requests a running mode may make of the firmware: switch to another
  mode (applied after ``run`` returns), say something, post a mission event, and issue a firmware
  command (executed after the tick's status is published, so it is judged like any ground
  station's command; its result comes back through ``on_command_result``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple, Protocol

from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.pilot import PilotInputs
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.setpoints import IDLE, AttitudeTo, DriveTo, HoverAt, Setpoint
from hgar_fc.firmware.types import (
    Command,
    CommandResult,
    Configuration,
    Event,
    ManualControl,
    ModeId,
    OffboardSetpoint,
    Severity,
)
from hgar_fc.interfaces import Vec3
from hgar_fc.params import ParamRegistry

AIR_ONLY = frozenset({Configuration.AIR})
BOTH = frozenset({Configuration.AIR, Configuration.GROUND})
_TRANSFORMING = frozenset({Configuration.TO_AIR, Configuration.TO_GROUND})
_AIR = Configuration.AIR
"""Bound once for ``hold_setpoint``, which runs every tick (docs/performance.md 6)."""


@dataclass(frozen=True, slots=True)
class Target:
    """A position (NED) and heading to hold or reach; ``min_duration_s`` stretches the quintic.

    ``drive`` False marks "where the vehicle already is": on the ground that means brake and stay,
    never creep towards the CG position with the axle point.
    """

    pos_ned_m: Vec3
    yaw_rad: float
    min_duration_s: float = 0.0
    drive: bool = True


class ModeInputs(NamedTuple):
    """What every mode may read, for one tick (or one command). Units SI, NED, radians."""

    t_s: float
    est: Estimate
    configuration: Configuration
    armed: bool
    flying: bool
    home_ned_m: Vec3
    flight_reference_done: bool
    """The flight references reached their target and rest."""
    drive_reached_target: tuple[float, float] | None
    """The ground waypoint (north, east) the driver has reached, latched until a new one."""
    transform_active: bool
    gripper_busy: bool
    params: ParamRegistry
    pilot: PilotInputs
    position_valid: bool
    """The horizontal position estimate can be flown on (always on the ground truth, EKF_EN 0);
    False after GPS loss, when a mode must not steer to a point."""

    def here(self) -> Target:
        est = self.est
        return Target(est.pos_ned_m, est.yaw_rad, drive=False)

    def sticks(self) -> ManualControl | None:
        """Fresh MANUAL_CONTROL sticks (within COM_RC_LOSS_T), else None."""
        return self.pilot.fresh_manual(self.t_s, self.params["COM_RC_LOSS_T"])

    def offboard(self) -> OffboardSetpoint | None:
        """A fresh Offboard setpoint (within COM_OF_LOSS_T), else None."""
        return self.pilot.fresh_offboard(self.t_s, self.params["COM_OF_LOSS_T"])

    @property
    def speed_override_m_s(self) -> float | None:
        return self.pilot.speed_override_m_s

    def horizontal_speed_limit(self) -> float:
        limit = self.params["MPC_XY_VEL_MAX"]
        override = self.pilot.speed_override_m_s
        if override is not None:
            limit = min(limit, override)
        return limit


@dataclass(frozen=True, slots=True)
class HoldRequest:
    """Hold a new point (``target``) or fly an attitude profile (``attitude``, reference mode b).

    Entering Hold with neither captures the point where the vehicle is."""

    target: Target | None = None
    attitude: AttitudeTo | None = None


@dataclass(frozen=True, slots=True)
class TakeoffRequest:
    """Climb to ``altitude_m`` above home (None: MIS_TAKEOFF_ALT)."""

    altitude_m: float | None = None


ModeRequest = HoldRequest | TakeoffRequest


class ModeActions(Protocol):
    """What a running mode may ask of the firmware (see the module docstring)."""

    def switch(self, mode: ModeId, reason: str, request: ModeRequest | None = None) -> None: ...

    def notify(self, severity: Severity, text: str) -> None: ...

    def post(self, event: Event) -> None: ...

    def command(self, cmd: Command) -> None: ...


class Mode:
    """Base class: subclasses set the class attributes and override what they need."""

    mode_id: ClassVar[ModeId]
    name: ClassVar[str]
    configurations: ClassVar[frozenset[Configuration]] = BOTH
    arming_allowed: ClassVar[bool] = True
    reselect_restarts: ClassVar[bool] = False
    """Selecting the mode while it runs starts it over (Hold: capture the point where it is)."""

    def can_enter(self, inp: ModeInputs) -> Refusal | None:
        """Why the mode cannot be entered now, or None. The configuration check is generic."""
        configuration = inp.configuration
        if configuration in _TRANSFORMING:
            return Refusal(RefusalCode.TRANSFORM_RUNNING, "transformation in progress")
        if configuration not in self.configurations:
            where = (
                "ground configuration"
                if configuration is Configuration.GROUND
                else "flight configuration"
            )
            return Refusal(
                RefusalCode.MODE_NOT_AVAILABLE, f"{self.name} mode is not available in {where}"
            )
        return self.extra_refusal(inp)

    def extra_refusal(self, inp: ModeInputs) -> Refusal | None:
        return None

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        return None

    def request(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        """A command's request while this mode already runs; by default the mode starts over."""
        self.enter(inp, request)

    def exit(self, inp: ModeInputs) -> None:
        return None

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        raise NotImplementedError

    def on_command_result(self, cmd: Command, result: CommandResult) -> None:
        """The answer to a command this mode issued through ``ModeActions.command``."""
        return None

    def landing(self) -> bool:
        """True while the mode is bringing the vehicle down (MAV_LANDED_STATE_LANDING)."""
        return False

    def position_target(self) -> Vec3 | None:
        """The point the mode holds, reported as the position target; None for none."""
        return None


class HoverMemo:
    """The ``HoverAt`` of the point a mode holds, built again only when the target or the speed
    limit is another object.

    A mode holding a point asks for an equal setpoint 500 times a second, and a frozen dataclass
    costs ~2 us to build (docs/performance.md 6). Identity, not equality, decides: the setpoint
    given back is then exactly the one a fresh build would give (no -0.0 for 0.0, no NaN trouble).
    """

    __slots__ = ("_setpoint", "_speed_m_s", "_target")

    def __init__(self) -> None:
        self._target: Target | None = None
        self._speed_m_s: float | None = None
        self._setpoint: HoverAt | None = None

    def hover_at(self, target: Target, speed_m_s: float) -> HoverAt:
        setpoint = self._setpoint
        if setpoint is None or target is not self._target or speed_m_s is not self._speed_m_s:
            self._target, self._speed_m_s = target, speed_m_s
            setpoint = self._setpoint = HoverAt(
                target.pos_ned_m, target.yaw_rad, speed_m_s, target.min_duration_s
            )
        return setpoint


def hold_setpoint(inp: ModeInputs, target: Target, memo: HoverMemo | None = None) -> Setpoint:
    """Hold ``target``: hover there in AIR configuration, stay (or drive there) on the ground.

    A mode that holds the same ``Target`` object tick after tick passes its ``memo``."""
    if inp.configuration is _AIR:
        if not inp.flying and target.pos_ned_m[2] > -0.05:
            return IDLE
        if memo is not None:
            return memo.hover_at(target, inp.horizontal_speed_limit())
        return HoverAt(
            target.pos_ned_m, target.yaw_rad, inp.horizontal_speed_limit(), target.min_duration_s
        )
    n, e, _ = target.pos_ned_m
    if not target.drive or inp.drive_reached_target == (n, e):
        return IDLE
    return DriveTo(n, e, inp.pilot.speed_override_m_s)
