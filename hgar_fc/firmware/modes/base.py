"""The Mode contract and the context a mode may read (ARCHITECTURE.md "Mode").

Role: a mode turns the situation into a ``Setpoint``; it never touches the mixer, the sequencer or
MAVLink. Its class attributes say where it may be entered (configurations), whether the vehicle may
arm in it, and its name; ``can_enter`` adds situation-dependent refusals with a reason. The
``ModeContext`` is the whole of what a mode sees: explicit fields, refreshed by the firmware before
every ``run``, plus three requests: change mode, say something, and issue a firmware command
(the mission uses it for its transform, payload and gripper items, so they obey the same checks).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.setpoints import IDLE, AttitudeTo, DriveTo, HoverAt, Setpoint
from hgar_fc.firmware.types import (
    Command,
    CommandResult,
    Configuration,
    ManualControl,
    ModeId,
    OffboardSetpoint,
    Severity,
)
from hgar_fc.interfaces import Vec3
from hgar_fc.params import ParamRegistry

AIR_ONLY = frozenset({Configuration.AIR})
BOTH = frozenset({Configuration.AIR, Configuration.GROUND})


@dataclass(slots=True)
class Target:
    """A position (NED) and heading to hold or reach; ``min_duration_s`` stretches the quintic.

    ``drive`` False marks "where the vehicle already is": on the ground that means brake and stay,
    never creep towards the CG position with the axle point.
    """

    pos_ned_m: Vec3
    yaw_rad: float
    min_duration_s: float = 0.0
    drive: bool = True


class ModeContext:
    """What modes read, refreshed by the firmware each update, and what they may request."""

    def __init__(
        self,
        params: ParamRegistry,
        request_mode: Callable[[ModeId, str], None],
        emit: Callable[[Severity, str], None],
        command: Callable[[Command], CommandResult],
    ) -> None:
        self.params = params
        self.request_mode = request_mode
        self.emit = emit
        self.command = command
        self.t_s = 0.0
        self.est: Estimate | None = None
        self.configuration = Configuration.GROUND
        self.armed = False
        self.flying = False
        self.home_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self.home_yaw_rad = 0.0
        self.manual: ManualControl | None = None
        self.manual_t_s = -math.inf
        self.offboard: OffboardSetpoint | None = None
        self.offboard_t_s = -math.inf
        self.speed_override_m_s: float | None = None
        self.takeoff_altitude_m: float | None = None
        self.flight_reference_done = True
        self.drive_reached_target: tuple[float, float] | None = None
        """The ground waypoint (north, east) the driver has reached, latched until a new one."""
        self.transform_active = False
        self.gripper_busy = False
        self.reposition: Target | None = None
        self.attitude_target: AttitudeTo | None = None

    # -- helpers shared by several modes
    @property
    def estimate(self) -> Estimate:
        assert self.est is not None, "modes run only after the first sensor frame"
        return self.est

    def here(self) -> Target:
        est = self.estimate
        return Target(est.pos_ned_m, est.yaw_rad, drive=False)

    def manual_fresh(self) -> bool:
        return (
            self.manual is not None and self.t_s - self.manual_t_s <= self.params["COM_RC_LOSS_T"]
        )

    def offboard_fresh(self) -> bool:
        return (
            self.offboard is not None
            and self.t_s - self.offboard_t_s <= self.params["COM_OF_LOSS_T"]
        )

    def horizontal_speed_limit(self) -> float:
        limit = self.params["MPC_XY_VEL_MAX"]
        if self.speed_override_m_s is not None:
            limit = min(limit, self.speed_override_m_s)
        return limit


class Mode:
    """Base class: subclasses set the class attributes and override what they need."""

    mode_id: ClassVar[ModeId]
    name: ClassVar[str]
    configurations: ClassVar[frozenset[Configuration]] = BOTH
    arming_allowed: ClassVar[bool] = True

    def can_enter(self, ctx: ModeContext) -> str | None:
        """Why the mode cannot be entered now, or None. The configuration check is generic."""
        if ctx.configuration in (Configuration.TO_AIR, Configuration.TO_GROUND):
            return "transformation in progress"
        if ctx.configuration not in self.configurations:
            where = (
                "ground configuration"
                if ctx.configuration is Configuration.GROUND
                else ("flight configuration")
            )
            return f"{self.name} mode is not available in {where}"
        return self.extra_refusal(ctx)

    def extra_refusal(self, ctx: ModeContext) -> str | None:
        return None

    def enter(self, ctx: ModeContext) -> None:
        return None

    def exit(self, ctx: ModeContext) -> None:
        return None

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        raise NotImplementedError


def hold_setpoint(ctx: ModeContext, target: Target) -> Setpoint:
    """Hold ``target``: hover there in AIR configuration, stay (or drive there) on the ground."""
    if ctx.configuration is Configuration.AIR:
        if not ctx.flying and target.pos_ned_m[2] > -0.05:
            return IDLE
        return HoverAt(
            target.pos_ned_m, target.yaw_rad, ctx.horizontal_speed_limit(), target.min_duration_s
        )
    n, e, _ = target.pos_ned_m
    if not target.drive or ctx.drive_reached_target == (n, e):
        return IDLE
    return DriveTo(n, e, ctx.speed_override_m_s)
