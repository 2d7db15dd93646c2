"""Takeoff (PX4 AUTO.TAKEOFF): climb straight up to the takeoff altitude, then Hold. Air only.

The altitude is the one of the Takeoff command, else MIS_TAKEOFF_ALT, above home. Refused while
folded (GROUND configuration) or transforming, and unless every arm is locked at 0 (MODEL.md 6.4).
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import AIR_ONLY, Mode, ModeContext, Target
from hgar_fc.firmware.setpoints import HoverAt, Setpoint
from hgar_fc.firmware.types import ModeId

ARRIVAL_TOLERANCE_M = 0.1


class TakeoffMode(Mode):
    mode_id = ModeId.TAKEOFF
    name = "Takeoff"
    configurations = AIR_ONLY

    def __init__(self) -> None:
        self.target: Target | None = None

    def extra_refusal(self, ctx: ModeContext) -> str | None:
        if not ctx.armed:
            return "takeoff needs the vehicle armed"
        return None

    def enter(self, ctx: ModeContext) -> None:
        altitude = ctx.takeoff_altitude_m
        if altitude is None:
            altitude = ctx.params["MIS_TAKEOFF_ALT"]
        ctx.takeoff_altitude_m = None
        n, e, _ = ctx.estimate.pos_ned_m
        self.target = Target((n, e, ctx.home_ned_m[2] - altitude), ctx.estimate.yaw_rad)

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        assert self.target is not None
        z_target = self.target.pos_ned_m[2]
        if ctx.flight_reference_done and abs(ctx.estimate.pos_ned_m[2] - z_target) < (
            ARRIVAL_TOLERANCE_M
        ):
            ctx.reposition = self.target
            ctx.request_mode(ModeId.HOLD, "Takeoff complete")
        return HoverAt(self.target.pos_ned_m, self.target.yaw_rad, ctx.horizontal_speed_limit())
