"""Mission (PX4 AUTO.MISSION): the executor that runs the stored plan, and the mode around it.

Role: ``MissionExecutor`` walks the mission plan of the ``MissionStore`` item by item, each item
kind through its handler in ``mission_items.ITEM_HANDLERS``; it reports MISSION_ITEM_REACHED and
MISSION_CURRENT as events and hands over to Hold when the plan ends or an item fails. The plan is
flown in AIR and driven in GROUND configuration. ``MissionMode`` is the mode contract around it:
entering starts (or resumes at the current item), leaving pauses.
"""

from __future__ import annotations

from collections.abc import Callable

from hgar_fc.firmware.modes.base import (
    Mode,
    ModeActions,
    ModeInputs,
    ModeRequest,
    hold_setpoint,
)
from hgar_fc.firmware.modes.mission_items import ITEM_HANDLERS, ItemRun, MissionItemError
from hgar_fc.firmware.plans import MissionStore
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.setpoints import Setpoint
from hgar_fc.firmware.types import (
    Command,
    CommandResult,
    Event,
    MissionCurrentChanged,
    MissionItem,
    MissionItemReached,
    MissionType,
    ModeId,
    Severity,
)


class MissionExecutor:
    """Runs the mission plan of a ``MissionStore``; posts item reached / current changed."""

    def __init__(self, store: MissionStore, post: Callable[[Event], None]) -> None:
        self.store = store
        self._post = post
        self.current_seq = 0
        self.active = False
        self._run: ItemRun | None = None
        self._last: Setpoint | None = None
        """The setpoint of the tick before, kept while an item waits for a command's answer."""

    def has_plan(self) -> bool:
        return bool(self.store.get(MissionType.MISSION))

    def set_current(self, seq: int) -> Refusal | None:
        count = len(self.store.get(MissionType.MISSION))
        if not 0 <= seq < max(count, 1):
            return Refusal(
                RefusalCode.NO_SUCH_ITEM,
                f"mission item {seq} does not exist (plan has {count} items)",
            )
        self.current_seq = seq
        self._run = None
        self._post(MissionCurrentChanged(seq))
        return None

    def plan_replaced(self) -> None:
        self.current_seq = 0
        self.pause()

    def begin(self) -> None:
        if self.current_seq >= len(self.store.get(MissionType.MISSION)):
            self.current_seq = 0
        self.active = True
        self._run = None
        self._last = None
        self._post(MissionCurrentChanged(self.current_seq))

    def pause(self) -> None:
        self.active = False
        self._run = None
        self._last = None

    def on_command_result(self, cmd: Command, result: CommandResult) -> None:
        run = self._run
        if run is not None and run.command is cmd:
            run.result = result

    def run(self, inp: ModeInputs, act: ModeActions) -> Setpoint:
        plan = self.store.get(MissionType.MISSION)
        for _ in range(len(plan)):
            if not self.active or self.current_seq >= len(plan):
                break
            run = self._run
            if run is None or run.item is not plan[self.current_seq]:
                run = self._run = ItemRun(plan[self.current_seq], inp.t_s)
            try:
                setpoint, done = ITEM_HANDLERS[run.item.kind](inp, act, run)
            except MissionItemError as exc:
                act.notify(Severity.ERROR, f"Mission item {self.current_seq} failed: {exc}")
                self.active = False
                act.switch(ModeId.HOLD, "Mission aborted")
                break
            if done:
                self._advance(act, plan)
            if setpoint is not None:
                self._last = setpoint
                return setpoint
            if not done:  # waiting for the answer to its command: keep doing what we did
                return self._last if self._last is not None else hold_setpoint(inp, inp.here())
        return hold_setpoint(inp, inp.here())

    def _advance(self, act: ModeActions, plan: tuple[MissionItem, ...]) -> None:
        self._post(MissionItemReached(self.current_seq))
        self._run = None
        if self.current_seq + 1 < len(plan):
            self.current_seq += 1
            self._post(MissionCurrentChanged(self.current_seq))
            return
        self.active = False
        act.notify(Severity.INFO, "Mission complete")
        act.switch(ModeId.HOLD, "Mission complete, holding")


class MissionMode(Mode):
    mode_id = ModeId.MISSION
    name = "Mission"

    def __init__(self, executor: MissionExecutor) -> None:
        self.executor = executor

    def can_enter(self, inp: ModeInputs) -> Refusal | None:
        # A mission may start in either configuration and transforms itself; only a running
        # transformation blocks entry (generic check), and an empty plan.
        refusal = super().can_enter(inp)
        if refusal is not None:
            return refusal
        if not self.executor.has_plan():
            return Refusal(RefusalCode.NO_MISSION, "no mission uploaded")
        return None

    def enter(self, inp: ModeInputs, request: ModeRequest | None) -> None:
        self.executor.begin()

    def exit(self, inp: ModeInputs) -> None:
        self.executor.pause()

    def run(self, inp: ModeInputs, act: ModeActions, dt_s: float) -> Setpoint:
        return self.executor.run(inp, act)

    def on_command_result(self, cmd: Command, result: CommandResult) -> None:
        self.executor.on_command_result(cmd, result)
