"""Hold (PX4 AUTO.LOITER): hover at a point in the air; stop and hold heading on the ground.

A Reposition / DriveTo / ChangeAltitude command sets ``ctx.reposition`` and enters this mode, so the
vehicle goes to the new point (quintic in the air, waypoint loop on the ground) and holds it.
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import Mode, ModeContext, Target, hold_setpoint
from hgar_fc.firmware.setpoints import Setpoint
from hgar_fc.firmware.types import ModeId


class HoldMode(Mode):
    mode_id = ModeId.HOLD
    name = "Hold"

    def __init__(self) -> None:
        self.target: Target | None = None

    def enter(self, ctx: ModeContext) -> None:
        self.target = ctx.reposition or ctx.here()
        ctx.reposition = None

    def retarget(self, ctx: ModeContext) -> None:
        """A new reposition arrived while already holding."""
        if ctx.reposition is not None:
            self.target = ctx.reposition
            ctx.reposition = None

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        self.retarget(ctx)
        if self.target is None:
            self.target = ctx.here()
        return hold_setpoint(ctx, self.target)
