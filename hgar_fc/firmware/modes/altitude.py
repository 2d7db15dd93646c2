"""Altitude (PX4 ALTCTL): hold altitude, sticks tilt the vehicle (reference mode b). Air only.

Sticks: x pitches forward (nose down), y rolls right, both up to HGAR_TILT_MAX; z around 0.5 sets
the climb rate; r the yaw rate. Without sticks the vehicle stays level at its altitude (and drifts
with the wind it does not see, as a real ALTCTL does).
"""

from __future__ import annotations

import math

from hgar_fc.firmware.modes.base import AIR_ONLY, Mode, ModeActions, ModeInputs, hold_setpoint
from hgar_fc.firmware.modes.position import stick_axes
from hgar_fc.firmware.setpoints import FlyAttitude, Setpoint
from hgar_fc.firmware.types import ModeId


class AltitudeMode(Mode):
    mode_id = ModeId.ALTITUDE
    name = "Altitude"
    configurations = AIR_ONLY

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        p = inp.params
        x, y, z, r = stick_axes(inp)
        if not inp.flying and z <= 0.0:
            return hold_setpoint(inp, inp.here())
        tilt = math.radians(p["HGAR_TILT_MAX"])
        climb = z * (p["MPC_Z_VEL_MAX_UP"] if z > 0 else p["MPC_Z_VEL_MAX_DN"])
        return FlyAttitude(y * tilt, -x * tilt, r * math.sqrt(p["HGAR_YAW_ACC_MAX"]), climb)
