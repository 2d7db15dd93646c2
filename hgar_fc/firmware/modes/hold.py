"""Hold (PX4 AUTO.LOITER): hover at a point in the air; stop and hold heading on the ground.

A Reposition / DriveTo / ChangeAltitude command enters this mode with a ``HoldRequest`` carrying
the new point, so the vehicle goes there (quintic in the air, waypoint loop on the ground) and
holds it. An AttitudeTarget (research, reference mode b) requests an attitude profile instead:
Hold then flies it until a new position target arrives. Entered with no request, Hold captures
the point where the vehicle is.
"""

from __future__ import annotations

from hgar_fc.firmware.modes.base import (
    HoldRequest,
    HoverMemo,
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    Target,
    hold_setpoint,
)
from hgar_fc.firmware.setpoints import AttitudeTo, Setpoint
from hgar_fc.firmware.types import ModeId
from hgar_fc.interfaces import Vec3


class HoldMode(Mode):
    mode_id = ModeId.HOLD
    name = "Hold"
    reselect_restarts = True

    def __init__(self) -> None:
        self.target: Target | None = None
        self.attitude: AttitudeTo | None = None
        self._hover = HoverMemo()

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        req = request if isinstance(request, HoldRequest) else HoldRequest()
        self.target = req.target or inp.here()
        self.attitude = req.attitude

    def request(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        """A new point replaces an attitude profile; a new attitude profile keeps the point."""
        if not isinstance(request, HoldRequest):
            self.enter(inp, request)
            return
        if request.target is not None:
            self.target = request.target
            self.attitude = None
        if request.attitude is not None:
            self.attitude = request.attitude

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        if self.attitude is not None and inp.flying:
            return self.attitude
        if self.target is None:
            self.target = inp.here()
        return hold_setpoint(inp, self.target, self._hover)

    def position_target(self) -> Vec3 | None:
        return None if self.target is None else self.target.pos_ned_m
