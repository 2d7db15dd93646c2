"""Mission (PX4 AUTO.MISSION): run the stored plan; flown in AIR, driven in GROUND configuration.

The executor (hgar_fc.firmware.mission) does the work; this mode only hands it the context and
returns its setpoint, and goes to Hold when the plan ends or fails.
"""

from __future__ import annotations

from hgar_fc.firmware.mission import MissionExecutor
from hgar_fc.firmware.modes.base import Mode, ModeContext
from hgar_fc.firmware.setpoints import Setpoint
from hgar_fc.firmware.types import ModeId


class MissionMode(Mode):
    mode_id = ModeId.MISSION
    name = "Mission"

    def __init__(self, executor: MissionExecutor) -> None:
        self.executor = executor

    def can_enter(self, ctx: ModeContext) -> str | None:
        # A mission may start in either configuration and transforms itself; only a running
        # transformation blocks entry (generic check), and an empty plan.
        reason = super().can_enter(ctx)
        if reason is not None:
            return reason
        if not self.executor.has_plan():
            return "no mission uploaded"
        return None

    def enter(self, ctx: ModeContext) -> None:
        self.executor.begin(ctx)

    def exit(self, ctx: ModeContext) -> None:
        self.executor.pause()

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        return self.executor.run(ctx, dt_s)
