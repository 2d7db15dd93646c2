"""Hold (PX4 AUTO.LOITER): hover at a point in the air; stop and hold heading on the ground.

A Reposition / DriveTo / ChangeAltitude command sets ``ctx.reposition`` and enters this mode, so the
vehicle goes to the new point (quintic in the air, waypoint loop on the ground) and holds it. An
AttitudeTarget (research, reference mode b) sets ``ctx.attitude_target`` instead: Hold then flies
that attitude profile until a new position target arrives.
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import Mode, ModeContext, Target, hold_setpoint
from hgar_fc.firmware.setpoints import AttitudeTo, Setpoint
from hgar_fc.firmware.types import ModeId


class HoldMode(Mode):
    mode_id = ModeId.HOLD
    name = "Hold"

    def __init__(self) -> None:
        self.target: Target | None = None
        self.attitude: AttitudeTo | None = None

    def enter(self, ctx: ModeContext) -> None:
        self.target = ctx.reposition or ctx.here()
        self.attitude = None
        ctx.reposition = None
        self.retarget(ctx)

    def retarget(self, ctx: ModeContext) -> None:
        """A new reposition (or attitude target) arrived while already holding."""
        if ctx.reposition is not None:
            self.target = ctx.reposition
            self.attitude = None
            ctx.reposition = None
        if ctx.attitude_target is not None:
            self.attitude = ctx.attitude_target
            ctx.attitude_target = None

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        self.retarget(ctx)
        if self.attitude is not None and ctx.flying:
            return self.attitude
        if self.target is None:
            self.target = ctx.here()
        return hold_setpoint(ctx, self.target)
