"""Return (PX4 AUTO.RTL): air: climb to RTL_RETURN_ALT, fly home, land; ground: drive home.

In the air the mode walks through its ``ReturnPhase``s in order: CLIMB to the return altitude
(never lower than where it is), HOME at that altitude, then LAND with Land's descent schedule.
"""

from __future__ import annotations

import math
from enum import Enum

from hgar_fc.firmware.modes.base import (
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    Target,
    hold_setpoint,
)
from hgar_fc.firmware.modes.land import descend_setpoint
from hgar_fc.firmware.setpoints import IDLE, HoverAt, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId, Severity

ARRIVAL_M = 0.3


class ReturnPhase(Enum):
    CLIMB = "climb"
    HOME = "home"
    LAND = "land"


class ReturnMode(Mode):
    mode_id = ModeId.RETURN
    name = "Return"
    arming_allowed = False

    def __init__(self) -> None:
        self.phase = ReturnPhase.CLIMB
        self.climb_target: Target | None = None

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        est = inp.est
        n, e, z = est.pos_ned_m
        z_return = min(z, inp.home_ned_m[2] - inp.params["RTL_RETURN_ALT"])
        self.climb_target = Target((n, e, z_return), est.yaw_rad)
        self.phase = ReturnPhase.CLIMB

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        est = inp.est
        home_n, home_e, _ = inp.home_ned_m
        if inp.configuration is Configuration.GROUND:
            return hold_setpoint(inp, Target((home_n, home_e, 0.0), est.yaw_rad))
        if not inp.flying and self.phase is not ReturnPhase.LAND:
            return IDLE
        assert self.climb_target is not None
        z_return = self.climb_target.pos_ned_m[2]
        if self.phase is ReturnPhase.CLIMB:
            if inp.flight_reference_done and abs(est.pos_ned_m[2] - z_return) < ARRIVAL_M:
                self.phase = ReturnPhase.HOME
                act.notify(Severity.INFO, "Return: flying home")
            return HoverAt(self.climb_target.pos_ned_m, est.yaw_rad, inp.horizontal_speed_limit())
        if self.phase is ReturnPhase.HOME:
            n, e, _ = est.pos_ned_m
            if inp.flight_reference_done and math.hypot(n - home_n, e - home_e) < ARRIVAL_M:
                self.phase = ReturnPhase.LAND
                act.notify(Severity.INFO, "Return: landing")
            return HoverAt((home_n, home_e, z_return), est.yaw_rad, inp.horizontal_speed_limit())
        return descend_setpoint(inp)

    def landing(self) -> bool:
        return self.phase is ReturnPhase.LAND
