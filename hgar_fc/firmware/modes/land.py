"""Land (PX4 AUTO.LAND): descend where it is, touch down, then idle until auto-disarm.

Descent at MPC_Z_VEL_MAX_DN down to 2 m, then MPC_LAND_SPEED; on the ground in GROUND configuration
Land means stop. Auto-disarm after COM_DISARM_LAND is the firmware's (it applies to every landing).
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import Mode, ModeContext
from hgar_fc.firmware.setpoints import IDLE, Drive, FlyVelocity, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId

SLOW_BELOW_M = 2.0


def descend_setpoint(ctx: ModeContext) -> Setpoint:
    """Descend vertically at the landing speed schedule; idle once on the ground."""
    if not ctx.flying:
        return IDLE
    p = ctx.params
    height = ctx.estimate.altitude_m - (-ctx.home_ned_m[2])
    speed = p["MPC_Z_VEL_MAX_DN"] if height > SLOW_BELOW_M else p["MPC_LAND_SPEED"]
    return FlyVelocity((0.0, 0.0, speed), 0.0)


class LandMode(Mode):
    mode_id = ModeId.LAND
    name = "Land"
    arming_allowed = False

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        if ctx.configuration is Configuration.GROUND:
            return Drive(0.0, 0.0) if abs(ctx.estimate.ground_speed_m_s) > 0.01 else IDLE
        return descend_setpoint(ctx)
