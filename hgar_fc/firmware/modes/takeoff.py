"""Takeoff (PX4 AUTO.TAKEOFF): climb straight up to the takeoff altitude, then Hold. Air only.

The altitude is the ``TakeoffRequest``'s (the Takeoff command's), else MIS_TAKEOFF_ALT, above
home. Refused while folded (GROUND configuration) or transforming, and unless armed; the Takeoff
command adds the arm-lock checks of docs/model.md 6.4.
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import (
    AIR_ONLY,
    HoldRequest,
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    TakeoffRequest,
    Target,
)
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.setpoints import HoverAt, Setpoint
from hgar_fc.firmware.types import ModeId

ARRIVAL_TOLERANCE_M = 0.1


class TakeoffMode(Mode):
    mode_id = ModeId.TAKEOFF
    name = "Takeoff"
    configurations = AIR_ONLY

    def __init__(self) -> None:
        self.target: Target | None = None

    def extra_refusal(self, inp: ModeInputs) -> Refusal | None:
        if not inp.armed:
            return Refusal(RefusalCode.NOT_ARMED, "takeoff needs the vehicle armed")
        return None

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        altitude = request.altitude_m if isinstance(request, TakeoffRequest) else None
        if altitude is None:
            altitude = inp.params["MIS_TAKEOFF_ALT"]
        n, e, _ = inp.est.pos_ned_m
        self.target = Target((n, e, inp.home_ned_m[2] - altitude), inp.est.yaw_rad)

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        target = self.target
        assert target is not None
        z_target = target.pos_ned_m[2]
        if inp.flight_reference_done and abs(inp.est.pos_ned_m[2] - z_target) < (
            ARRIVAL_TOLERANCE_M
        ):
            act.switch(ModeId.HOLD, "Takeoff complete", HoldRequest(target=target))
        return HoverAt(target.pos_ned_m, target.yaw_rad, inp.horizontal_speed_limit())
