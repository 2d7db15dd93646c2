"""What each kind of mission item does, one handler per ``MissionItemKind`` (docs/mavlink.md 5).

Role: ``ITEM_HANDLERS[kind](inp, act, run)`` returns the setpoint for this tick and whether the
item is done (``Step``); an instantaneous item returns ``(None, True)`` and the executor moves on
at once. Waypoints are driven in GROUND configuration and flown in AIR configuration, so one plan
can drive, unfold, fly, land, fold and drive. Transform, payload, gripper and speed items issue
the firmware's own commands through ``ModeActions.command``, so they meet the same checks as a
ground station's; the answer arrives before the next tick (``ItemRun.result``). An item that cannot
be carried out raises ``MissionItemError`` and the mission stops with its reason. Units SI, NED.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from hgar_fc.firmware.modes.base import ModeActions, ModeInputs, Target, hold_setpoint
from hgar_fc.firmware.modes.land import descend_setpoint
from hgar_fc.firmware.setpoints import IDLE, DriveTo, HoverAt, Setpoint
from hgar_fc.firmware.types import (
    ChangeSpeed,
    Command,
    CommandResult,
    Configuration,
    Gripper,
    MissionItem,
    MissionItemKind,
    ModeId,
    Result,
    SetPayload,
    Transform,
)

K = MissionItemKind
TAKEOFF_TOLERANCE_M = 0.15
TRANSFORM_RETRY_S = 10.0
"""How long a transform item waits for the vehicle to come to rest before the mission fails."""


class ItemPhase(Enum):
    START = "start"
    """Nothing done yet (a command item issues its command here)."""
    AWAIT_ANSWER = "await_answer"
    """The item's command was issued; its answer arrives before the next tick."""
    RUNNING = "running"
    """The command was accepted and its effect is under way (a transformation, a grab)."""
    HOLDING = "holding"
    """A waypoint was reached; its hold time runs."""


class MissionItemError(Exception):
    """An item cannot be carried out; the mission stops with this reason."""


@dataclass(slots=True)
class ItemRun:
    """Progress of the item being executed (mutable, owned by the executor)."""

    item: MissionItem
    started_s: float
    phase: ItemPhase = ItemPhase.START
    target: Target | None = None
    retry_until_s: float = 0.0
    command: Command | None = None
    """The command this item issued and awaits the answer to."""
    result: CommandResult | None = None


Step = tuple[Setpoint | None, bool]
"""(setpoint, done). An instantaneous item returns (None, True) and the next item runs at once;
(None, False) -- waiting for a command's answer -- keeps the setpoint of the tick before."""


def _here_or(inp: ModeInputs, item: MissionItem) -> Target:
    if item.pos_ned_m is None:
        return inp.here()
    yaw = item.yaw_rad if item.yaw_rad is not None else inp.est.yaw_rad
    return Target(item.pos_ned_m, yaw)


def _issue(act: ModeActions, run: ItemRun, cmd: Command) -> None:
    run.command = cmd
    run.result = None
    run.phase = ItemPhase.AWAIT_ANSWER
    act.command(cmd)


def _answer(run: ItemRun) -> CommandResult:
    """The answer to the item's command (the firmware gives it before the next tick)."""
    result = run.result
    if result is None:
        raise MissionItemError(f"{type(run.command).__name__} was never answered")
    return result


def _waypoint(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    item = run.item
    if run.target is None:
        run.target = _here_or(inp, item)
    n, e, z = run.target.pos_ned_m
    here_n, here_e, here_z = inp.est.pos_ned_m
    if inp.configuration is Configuration.GROUND:
        reached = not run.target.drive or inp.drive_reached_target == (n, e)
        setpoint: Setpoint = IDLE if reached else DriveTo(n, e, inp.speed_override_m_s)
    else:
        dist = math.sqrt((n - here_n) ** 2 + (e - here_e) ** 2 + (z - here_z) ** 2)
        reached = inp.flight_reference_done and dist < inp.params["NAV_ACC_RAD"]
        setpoint = HoverAt(run.target.pos_ned_m, run.target.yaw_rad, inp.horizontal_speed_limit())
    if reached and run.phase is ItemPhase.START:
        run.phase = ItemPhase.HOLDING
        run.started_s = inp.t_s
    return setpoint, run.phase is ItemPhase.HOLDING and inp.t_s - run.started_s >= item.value


def _takeoff(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if inp.configuration is not Configuration.AIR:
        raise MissionItemError("takeoff item while not in flight configuration")
    if run.target is None:
        n, e, _ = inp.est.pos_ned_m
        if run.item.pos_ned_m is not None:
            z = run.item.pos_ned_m[2]  # NED z of the item, as convert.py maps its frame
        else:
            z = inp.home_ned_m[2] - inp.params["MIS_TAKEOFF_ALT"]
        run.target = Target((n, e, z), inp.est.yaw_rad)
    z = run.target.pos_ned_m[2]
    done = inp.flight_reference_done and abs(inp.est.pos_ned_m[2] - z) < TAKEOFF_TOLERANCE_M
    return HoverAt(run.target.pos_ned_m, run.target.yaw_rad, inp.horizontal_speed_limit()), done


def _land(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if inp.configuration is not Configuration.AIR:
        return IDLE, True
    return descend_setpoint(inp), not inp.flying


def _return(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    act.switch(ModeId.RETURN, "Mission: return to launch")
    return hold_setpoint(inp, inp.here()), True


def _wait(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if run.target is None:
        run.target = _here_or(inp, run.item) if run.item.kind is K.LOITER_TIME else inp.here()
    return hold_setpoint(inp, run.target), inp.t_s - run.started_s >= run.item.value


def _change_speed(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if run.phase is ItemPhase.START:
        _issue(act, run, ChangeSpeed(run.item.value))
        return None, False
    _answer(run)  # always accepted: a speed <= 0 restores the parameter's limit
    return None, True


def _transform(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    target = Configuration(int(run.item.value))
    if run.phase is ItemPhase.START:
        if inp.configuration is target:
            return None, True
        _issue(act, run, Transform(target))
        return hold_setpoint(inp, inp.here()), False
    if run.phase is ItemPhase.AWAIT_ANSWER:
        result = _answer(run)
        if result.result is Result.TEMPORARILY_REJECTED:
            if run.retry_until_s == 0.0:
                run.retry_until_s = inp.t_s + TRANSFORM_RETRY_S
            elif inp.t_s > run.retry_until_s:
                raise MissionItemError(f"transform not possible: {result.reason}")
            run.phase = ItemPhase.START  # ask again next tick
            return hold_setpoint(inp, inp.here()), False
        if not result.ok:
            raise MissionItemError(f"transform refused: {result.reason}")
        run.phase = ItemPhase.RUNNING
    if inp.transform_active:
        return IDLE, False
    if inp.configuration is not target:
        raise MissionItemError("transformation did not complete")
    return IDLE, True


def _set_payload(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if run.phase is ItemPhase.START:
        _issue(act, run, SetPayload(run.item.value))
        return None, False
    result = _answer(run)
    if not result.ok:
        raise MissionItemError(f"set payload refused: {result.reason}")
    return None, True


def _gripper(inp: ModeInputs, act: ModeActions, run: ItemRun) -> Step:
    if run.phase is ItemPhase.START:
        _issue(act, run, Gripper(grab=run.item.value >= 0.5))
    elif run.phase is ItemPhase.AWAIT_ANSWER:
        result = _answer(run)
        if not result.ok:
            raise MissionItemError(f"gripper refused: {result.reason}")
        run.phase = ItemPhase.RUNNING
    done = run.phase is ItemPhase.RUNNING and not inp.gripper_busy
    return hold_setpoint(inp, inp.here()), done


ITEM_HANDLERS: dict[MissionItemKind, Callable[[ModeInputs, ModeActions, ItemRun], Step]] = {
    K.WAYPOINT: _waypoint,
    K.TAKEOFF: _takeoff,
    K.LAND: _land,
    K.RETURN_TO_LAUNCH: _return,
    K.LOITER_TIME: _wait,
    K.DELAY: _wait,
    K.CHANGE_SPEED: _change_speed,
    K.TRANSFORM: _transform,
    K.SET_PAYLOAD: _set_payload,
    K.GRIPPER: _gripper,
}
