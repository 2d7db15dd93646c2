"""Return (PX4 AUTO.RTL): air: climb to RTL_RETURN_ALT, fly home, land; ground: drive home.

The phases are a small table of (name, setpoint function, done predicate), advanced in order.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.modes.base import Mode, ModeContext, Target, hold_setpoint
from hgar_fc.firmware.modes.land import descend_setpoint
from hgar_fc.firmware.setpoints import IDLE, HoverAt, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId, Severity

ARRIVAL_M = 0.3


class ReturnMode(Mode):
    mode_id = ModeId.RETURN
    name = "Return"
    arming_allowed = False

    def __init__(self) -> None:
        self.phase = "climb"
        self.climb_target: Target | None = None

    def enter(self, ctx: ModeContext) -> None:
        est = ctx.estimate
        n, e, z = est.pos_ned_m
        z_return = min(z, ctx.home_ned_m[2] - ctx.params["RTL_RETURN_ALT"])
        self.climb_target = Target((n, e, z_return), est.yaw_rad)
        self.phase = "climb"

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        est = ctx.estimate
        home_n, home_e, _ = ctx.home_ned_m
        if ctx.configuration is Configuration.GROUND:
            return hold_setpoint(ctx, Target((home_n, home_e, 0.0), est.yaw_rad))
        if not ctx.flying and self.phase != "land":
            return IDLE
        assert self.climb_target is not None
        z_return = self.climb_target.pos_ned_m[2]
        home_at_alt = Target((home_n, home_e, z_return), est.yaw_rad)
        if self.phase == "climb":
            if ctx.flight_reference_done and abs(est.pos_ned_m[2] - z_return) < ARRIVAL_M:
                self.phase = "home"
                ctx.emit(Severity.INFO, "Return: flying home")
            return HoverAt(self.climb_target.pos_ned_m, est.yaw_rad, ctx.horizontal_speed_limit())
        if self.phase == "home":
            n, e, _ = est.pos_ned_m
            if ctx.flight_reference_done and math.hypot(n - home_n, e - home_e) < ARRIVAL_M:
                self.phase = "land"
                ctx.emit(Severity.INFO, "Return: landing")
            return HoverAt(home_at_alt.pos_ned_m, est.yaw_rad, ctx.horizontal_speed_limit())
        return descend_setpoint(ctx)
