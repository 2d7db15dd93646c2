"""Land (PX4 AUTO.LAND): descend where it is, touch down, then idle until auto-disarm.

Descent at MPC_Z_VEL_MAX_DN down to 2 m, then MPC_LAND_SPEED; on the ground in GROUND configuration
Land means stop. Auto-disarm after COM_DISARM_LAND is the supervisor's (it applies to every
landing).
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import Mode, ModeActions, ModeInputs
from hgar_fc.firmware.setpoints import IDLE, Drive, FlyVelocity, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId

SLOW_BELOW_M = 2.0


def descend_setpoint(inp: ModeInputs) -> Setpoint:
    """Descend vertically at the landing speed schedule; idle once on the ground."""
    if not inp.flying:
        return IDLE
    p = inp.params
    height = inp.est.altitude_m - (-inp.home_ned_m[2])
    speed = p["MPC_Z_VEL_MAX_DN"] if height > SLOW_BELOW_M else p["MPC_LAND_SPEED"]
    return FlyVelocity((0.0, 0.0, speed), 0.0)


class LandMode(Mode):
    mode_id = ModeId.LAND
    name = "Land"
    arming_allowed = False

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        if inp.configuration is Configuration.GROUND:
            return Drive(0.0, 0.0) if abs(inp.est.ground_speed_m_s) > 0.01 else IDLE
        return descend_setpoint(inp)

    def landing(self) -> bool:
        return True
