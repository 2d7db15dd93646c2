"""Land (PX4 AUTO.LAND): land at the point where the mode was engaged, then idle until
auto-disarm.

Entered in flight with a usable position estimate, Land first holds the point (north, east,
altitude) where it was engaged: a vehicle that was moving brakes and comes back to it, as PX4's
Land "lands at the location at which the mode was engaged" (docs/mavlink.md 4.1). Once the
reference has reached that point, it descends at MPC_Z_VEL_MAX_DN down to 2 m, then
MPC_LAND_SPEED, holding the point (the velocity reference starts where the position reference
ended). Without a usable position (GPS lost: the failsafe's Land) it descends where it is. On
the ground in GROUND configuration Land means stop. Auto-disarm after COM_DISARM_LAND is the
supervisor's (it applies to every landing).
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import (
    HoverMemo,
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    Target,
    hold_setpoint,
)
from hgar_fc.firmware.setpoints import IDLE, Drive, FlyVelocity, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId
from hgar_fc.interfaces import Vec3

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

    def __init__(self) -> None:
        self.point: Target | None = None
        """Where Land was engaged, while the vehicle goes back there; None once it descends."""
        self._held = False
        """The point was asked for in an earlier tick, so ``flight_reference_done`` is about it."""
        self._hover = HoverMemo()

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        air = inp.configuration is Configuration.AIR
        self.point = inp.here() if air and inp.flying and inp.position_valid else None
        self._held = False

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        if inp.configuration is Configuration.GROUND:
            return Drive(0.0, 0.0) if abs(inp.est.ground_speed_m_s) > 0.01 else IDLE
        point = self.point
        if point is not None:
            if not inp.position_valid or (self._held and inp.flight_reference_done):
                self.point = None  # there (or lost): descend from here
            else:
                self._held = True
                return hold_setpoint(inp, point, self._hover)
        return descend_setpoint(inp)

    def landing(self) -> bool:
        return True

    def position_target(self) -> Vec3 | None:
        return None if self.point is None else self.point.pos_ned_m
