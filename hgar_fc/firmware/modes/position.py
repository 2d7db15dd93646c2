"""Position (PX4 POSCTL): hold position; MANUAL_CONTROL sticks move it (air) or drive it (ground).

Air: sticks command a velocity (x forward/north along the heading, y right, throttle z around 0.5
climbs or descends, r turns) scaled by MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_*; centred sticks hold the
point where they were released. Ground: x sets the forward speed (HGAR_GND_VMAX) and r the yaw rate
(HGAR_GND_RMAX); no sticks means stop.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.modes.base import (
    HoverMemo,
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    Target,
    hold_setpoint,
)
from hgar_fc.firmware.setpoints import Drive, FlyVelocity, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId

STICK_DEADBAND = 0.05


def _dead(value: float) -> float:
    return 0.0 if abs(value) < STICK_DEADBAND else value


def stick_axes(inp: ModeInputs) -> tuple[float, float, float, float]:
    """(x, y, z, r) of fresh MANUAL_CONTROL sticks with the deadband applied, z as -1..1 around
    the throttle centre; all zero when there are no sticks (or they went stale)."""
    sticks = inp.sticks()
    if sticks is None:
        return 0.0, 0.0, 0.0, 0.0
    return _dead(sticks.x), _dead(sticks.y), _dead(2.0 * (sticks.z - 0.5)), _dead(sticks.r)


class PositionMode(Mode):
    mode_id = ModeId.POSITION
    name = "Position"

    def __init__(self) -> None:
        self.hold: Target | None = None
        self._hover = HoverMemo()

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        self.hold = inp.here()

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        p = inp.params
        x, y, z, r = stick_axes(inp)
        if inp.configuration is Configuration.GROUND:
            return Drive(x * p["HGAR_GND_VMAX"], r * p["HGAR_GND_RMAX"])
        if not inp.flying and z <= 0.0:
            self.hold = inp.here()
            return hold_setpoint(inp, self.hold)
        if x == 0.0 and y == 0.0 and z == 0.0 and r == 0.0:
            if self.hold is None:
                self.hold = inp.here()
            return hold_setpoint(inp, self.hold, self._hover)
        self.hold = None
        yaw = inp.est.yaw_rad
        v_max = inp.horizontal_speed_limit()
        vn = v_max * (x * math.cos(yaw) - y * math.sin(yaw))
        ve = v_max * (x * math.sin(yaw) + y * math.cos(yaw))
        vd = -z * (p["MPC_Z_VEL_MAX_UP"] if z > 0 else p["MPC_Z_VEL_MAX_DN"])
        yaw_rate = r * math.sqrt(p["HGAR_YAW_ACC_MAX"])  # about 0.16 rad/s at full stick
        return FlyVelocity((vn, ve, vd), yaw_rate)
