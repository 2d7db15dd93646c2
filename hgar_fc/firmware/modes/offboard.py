"""Offboard (PX4 OFFBOARD): follow streamed setpoints; fall back to Hold when they stop.

Air: a position setpoint becomes a new quintic whenever it changes (docs/mavlink.md 4), a velocity
setpoint is tracked directly. Ground: the forward speed (or the velocity projected on the heading)
and the yaw rate drive the wheels. Entering needs a fresh setpoint (PX4 requires the stream to run
before the switch); if none arrives within COM_OF_LOSS_T the mode hands over to Hold.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.modes.base import Mode, ModeActions, ModeInputs, hold_setpoint
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.setpoints import Drive, FlyVelocity, HoverAt, Setpoint
from hgar_fc.firmware.types import Configuration, ModeId, OffboardSetpoint


class OffboardMode(Mode):
    mode_id = ModeId.OFFBOARD
    name = "Offboard"

    def extra_refusal(self, inp: ModeInputs) -> Refusal | None:
        if inp.offboard() is None:
            return Refusal(RefusalCode.NO_OFFBOARD_SETPOINTS, "no offboard setpoints received")
        return None

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        sp = inp.offboard()
        if sp is None:
            act.switch(ModeId.HOLD, "Offboard setpoints lost, holding")
            return hold_setpoint(inp, inp.here())
        if inp.configuration is Configuration.GROUND:
            return _ground(inp, sp)
        est = inp.est
        yaw = sp.yaw_rad if sp.yaw_rad is not None else est.yaw_rad
        if sp.pos_ned_m is not None:
            return HoverAt(sp.pos_ned_m, yaw, inp.horizontal_speed_limit())
        if sp.vel_ned_m_s is not None:
            return FlyVelocity(sp.vel_ned_m_s, sp.yaw_rate_rad_s or 0.0)
        return hold_setpoint(inp, inp.here())


def _ground(inp: ModeInputs, sp: OffboardSetpoint) -> Setpoint:
    yaw = inp.est.yaw_rad
    if sp.forward_speed_m_s is not None:
        speed = sp.forward_speed_m_s
    elif sp.vel_ned_m_s is not None:
        vn, ve, _ = sp.vel_ned_m_s
        speed = vn * math.cos(yaw) + ve * math.sin(yaw)
    else:
        speed = 0.0
    p = inp.params
    v_max, r_max = p["HGAR_GND_VMAX"], p["HGAR_GND_RMAX"]
    return Drive(max(-v_max, min(v_max, speed)), max(-r_max, min(r_max, sp.yaw_rate_rad_s or 0.0)))
