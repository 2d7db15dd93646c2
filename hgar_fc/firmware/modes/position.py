"""Position (PX4 POSCTL): hold position; MANUAL_CONTROL sticks move it (air) or drive it (ground).

Air: sticks command a velocity (x forward/north along the heading, y right, throttle z around 0.5
climbs or descends, r turns) scaled by MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_*; centred sticks hold the
point where they were released. Ground: x sets the forward speed (HGAR_GND_VMAX) and r the yaw rate
(HGAR_GND_RMAX); no sticks means stop.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.modes.base import Mode, ModeContext, Target, hold_setpoint
from hgar_fc.firmware.setpoints import Drive, FlyVelocity, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId

STICK_DEADBAND = 0.05


def _dead(value: float) -> float:
    return 0.0 if abs(value) < STICK_DEADBAND else value


class PositionMode(Mode):
    mode_id = ModeId.POSITION
    name = "Position"

    def __init__(self) -> None:
        self.hold: Target | None = None

    def enter(self, ctx: ModeContext) -> None:
        self.hold = ctx.here()

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        sticks = ctx.manual if ctx.manual_fresh() else None
        p = ctx.params
        if ctx.configuration is Configuration.GROUND:
            if sticks is None:
                return Drive(0.0, 0.0)
            return Drive(_dead(sticks.x) * p["HGAR_GND_VMAX"], _dead(sticks.r) * p["HGAR_GND_RMAX"])
        x, y, r = (
            (0.0, 0.0, 0.0)
            if sticks is None
            else (_dead(sticks.x), _dead(sticks.y), _dead(sticks.r))
        )
        z = 0.0 if sticks is None else _dead(2.0 * (sticks.z - 0.5))
        if not ctx.flying and z <= 0.0:
            self.hold = ctx.here()
            return hold_setpoint(ctx, self.hold)
        if x == 0.0 and y == 0.0 and z == 0.0 and r == 0.0:
            if self.hold is None:
                self.hold = ctx.here()
            return hold_setpoint(ctx, self.hold)
        self.hold = None
        yaw = ctx.estimate.yaw_rad
        v_max = ctx.horizontal_speed_limit()
        vn = v_max * (x * math.cos(yaw) - y * math.sin(yaw))
        ve = v_max * (x * math.sin(yaw) + y * math.cos(yaw))
        vd = -z * (p["MPC_Z_VEL_MAX_UP"] if z > 0 else p["MPC_Z_VEL_MAX_DN"])
        yaw_rate = r * math.sqrt(p["HGAR_YAW_ACC_MAX"])  # about 0.16 rad/s at full stick
        return FlyVelocity((vn, ve, vd), yaw_rate)
