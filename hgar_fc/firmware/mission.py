"""Mission store and executor, free of MAVLink types (MAVLINK.md 3, 5; issue "Missions").

Role: keep the three plans (mission, fence, rally) and run the mission plan item by item. Each item
kind has one handler in ``HANDLERS`` with ``start`` and ``step``; ``step`` returns the setpoint for
this update and whether the item is done. Waypoints are driven in GROUND configuration and flown in
AIR configuration, so one plan can drive, unfold, fly, land, fold and drive. Transform, payload and
gripper items go through the firmware's own command handler (``ctx.command``), so they meet the same
checks as a ground station's commands. Fence and rally plans are stored and served; the fence is not
enforced in flight.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from hgar_fc.firmware.modes.base import ModeContext, Target, hold_setpoint
from hgar_fc.firmware.modes.land import descend_setpoint
from hgar_fc.firmware.setpoints import IDLE, DriveTo, HoverAt, Setpoint
from hgar_fc.firmware.types import (
    ChangeSpeed,
    Configuration,
    Event,
    Gripper,
    MissionCurrentChanged,
    MissionItem,
    MissionItemKind,
    MissionItemReached,
    MissionType,
    ModeId,
    Result,
    SetPayload,
    Severity,
    Transform,
)

K = MissionItemKind
MISSION_KINDS = frozenset(
    {
        K.WAYPOINT,
        K.TAKEOFF,
        K.LAND,
        K.RETURN_TO_LAUNCH,
        K.LOITER_TIME,
        K.DELAY,
        K.CHANGE_SPEED,
        K.TRANSFORM,
        K.SET_PAYLOAD,
        K.GRIPPER,
    }
)
FENCE_KINDS = frozenset(
    {
        K.FENCE_POLYGON_INCLUSION,
        K.FENCE_POLYGON_EXCLUSION,
        K.FENCE_CIRCLE_INCLUSION,
        K.FENCE_CIRCLE_EXCLUSION,
    }
)
RALLY_KINDS = frozenset({K.RALLY_POINT})
ALLOWED_KINDS = {
    MissionType.MISSION: MISSION_KINDS,
    MissionType.FENCE: FENCE_KINDS,
    MissionType.RALLY: RALLY_KINDS,
}

TAKEOFF_TOLERANCE_M = 0.15
TRANSFORM_RETRY_S = 10.0
"""How long a transform item waits for the vehicle to come to rest before the mission fails."""


class MissionStore:
    """The stored plans, replaced atomically and only when valid."""

    def __init__(self) -> None:
        self._plans: dict[MissionType, tuple[MissionItem, ...]] = {t: () for t in MissionType}

    def get(self, mission_type: MissionType) -> tuple[MissionItem, ...]:
        return self._plans[mission_type]

    def plans(self) -> dict[MissionType, tuple[MissionItem, ...]]:
        return dict(self._plans)

    def replace(self, mission_type: MissionType, items: tuple[MissionItem, ...]) -> str | None:
        """Install ``items`` as the plan of ``mission_type``; the reason when invalid."""
        allowed = ALLOWED_KINDS[mission_type]
        for i, item in enumerate(items):
            if item.seq != i:
                return f"item {i} has sequence number {item.seq}"
            if item.kind not in allowed:
                return f"item {i}: {item.kind.name} is not valid in a {mission_type.name} plan"
            if not all(math.isfinite(v) for v in (item.pos_ned_m or ()) + (item.value,)):
                return f"item {i}: non-finite value"
        self._plans[mission_type] = items
        return None


@dataclass(slots=True)
class ItemRun:
    """Progress of the item being executed."""

    item: MissionItem
    started_s: float
    phase: str = "start"
    target: Target | None = None
    retry_until_s: float = 0.0


Step = tuple[Setpoint | None, bool]
"""(setpoint, done); an instantaneous item returns (None, True) and the next item runs at once."""


def _here_or(ctx: ModeContext, item: MissionItem) -> Target:
    if item.pos_ned_m is None:
        return ctx.here()
    yaw = item.yaw_rad if item.yaw_rad is not None else ctx.estimate.yaw_rad
    return Target(item.pos_ned_m, yaw)


def _waypoint(ctx: ModeContext, run: ItemRun) -> Step:
    item = run.item
    if run.target is None:
        run.target = _here_or(ctx, item)
    n, e, z = run.target.pos_ned_m
    here_n, here_e, here_z = ctx.estimate.pos_ned_m
    if ctx.configuration is Configuration.GROUND:
        reached = not run.target.drive or ctx.drive_reached_target == (n, e)
        setpoint: Setpoint = IDLE if reached else DriveTo(n, e, ctx.speed_override_m_s)
    else:
        dist = math.sqrt((n - here_n) ** 2 + (e - here_e) ** 2 + (z - here_z) ** 2)
        reached = ctx.flight_reference_done and dist < ctx.params["NAV_ACC_RAD"]
        setpoint = HoverAt(run.target.pos_ned_m, run.target.yaw_rad, ctx.horizontal_speed_limit())
    if reached and run.phase == "start":
        run.phase = "hold"
        run.started_s = ctx.t_s
    return setpoint, run.phase == "hold" and ctx.t_s - run.started_s >= item.value


def _takeoff(ctx: ModeContext, run: ItemRun) -> Step:
    if ctx.configuration is not Configuration.AIR:
        raise MissionItemError("takeoff item while not in flight configuration")
    if run.target is None:
        n, e, _ = ctx.estimate.pos_ned_m
        if run.item.pos_ned_m is not None:
            z = run.item.pos_ned_m[2]  # NED z of the item, as convert.py maps its frame
        else:
            z = ctx.home_ned_m[2] - ctx.params["MIS_TAKEOFF_ALT"]
        run.target = Target((n, e, z), ctx.estimate.yaw_rad)
    z = run.target.pos_ned_m[2]
    done = ctx.flight_reference_done and abs(ctx.estimate.pos_ned_m[2] - z) < TAKEOFF_TOLERANCE_M
    return HoverAt(run.target.pos_ned_m, run.target.yaw_rad, ctx.horizontal_speed_limit()), done


def _land(ctx: ModeContext, run: ItemRun) -> Step:
    if ctx.configuration is not Configuration.AIR:
        return IDLE, True
    setpoint = descend_setpoint(ctx)
    return setpoint, not ctx.flying


def _return(ctx: ModeContext, run: ItemRun) -> Step:
    ctx.request_mode(ModeId.RETURN, "Mission: return to launch")
    return hold_setpoint(ctx, ctx.here()), True


def _wait(ctx: ModeContext, run: ItemRun) -> Step:
    if run.target is None:
        run.target = _here_or(ctx, run.item) if run.item.kind is K.LOITER_TIME else ctx.here()
    return hold_setpoint(ctx, run.target), ctx.t_s - run.started_s >= run.item.value


def _change_speed(ctx: ModeContext, run: ItemRun) -> Step:
    ctx.command(ChangeSpeed(run.item.value))
    return None, True


def _transform(ctx: ModeContext, run: ItemRun) -> Step:
    target = Configuration(int(run.item.value))
    here = ctx.here()
    if run.phase == "start":
        if ctx.configuration is target:
            return None, True
        result = ctx.command(Transform(target))
        if result.result is Result.TEMPORARILY_REJECTED:
            if run.retry_until_s == 0.0:
                run.retry_until_s = ctx.t_s + TRANSFORM_RETRY_S
            elif ctx.t_s > run.retry_until_s:
                raise MissionItemError(f"transform not possible: {result.reason}")
            return hold_setpoint(ctx, here), False
        if not result.ok:
            raise MissionItemError(f"transform refused: {result.reason}")
        run.phase = "running"
        return IDLE, False
    if ctx.transform_active:
        return IDLE, False
    if ctx.configuration is not target:
        raise MissionItemError("transformation did not complete")
    return IDLE, True


def _set_payload(ctx: ModeContext, run: ItemRun) -> Step:
    result = ctx.command(SetPayload(run.item.value))
    if not result.ok:
        raise MissionItemError(f"set payload refused: {result.reason}")
    return None, True


def _gripper(ctx: ModeContext, run: ItemRun) -> Step:
    if run.phase == "start":
        result = ctx.command(Gripper(grab=run.item.value >= 0.5))
        if not result.ok:
            raise MissionItemError(f"gripper refused: {result.reason}")
        run.phase = "wait"
    return hold_setpoint(ctx, ctx.here()), not ctx.gripper_busy


HANDLERS: dict[MissionItemKind, Callable[[ModeContext, ItemRun], Step]] = {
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


class MissionItemError(Exception):
    """An item cannot be carried out; the mission stops with this reason."""


class MissionExecutor:
    """Runs the mission plan of a ``MissionStore``; emits item reached / current changed."""

    def __init__(self, store: MissionStore, emit_event: Callable[[Event], None]) -> None:
        self.store = store
        self._emit = emit_event
        self.current_seq = 0
        self.active = False
        self.finished = False
        """The last item is done; ``current_seq`` stays on it (as PX4 reports it)."""
        self._run: ItemRun | None = None

    def has_plan(self) -> bool:
        return bool(self.store.get(MissionType.MISSION))

    @property
    def remaining(self) -> int:
        return max(0, len(self.store.get(MissionType.MISSION)) - self.current_seq)

    def set_current(self, seq: int) -> str | None:
        count = len(self.store.get(MissionType.MISSION))
        if not 0 <= seq < max(count, 1):
            return f"mission item {seq} does not exist (plan has {count} items)"
        self.current_seq = seq
        self.finished = False
        self._run = None
        self._emit(MissionCurrentChanged(seq))
        return None

    def plan_replaced(self) -> None:
        self.current_seq = 0
        self._run = None
        self.active = False
        self.finished = False

    def begin(self, ctx: ModeContext) -> None:
        if self.finished or self.current_seq >= len(self.store.get(MissionType.MISSION)):
            self.current_seq = 0
        self.finished = False
        self.active = True
        self._run = None
        self._emit(MissionCurrentChanged(self.current_seq))

    def pause(self) -> None:
        self.active = False
        self._run = None

    def run(self, ctx: ModeContext, dt_s: float) -> Setpoint:
        plan = self.store.get(MissionType.MISSION)
        for _ in range(len(plan)):
            if not self.active or self.current_seq >= len(plan):
                break
            if self._run is None or self._run.item is not plan[self.current_seq]:
                self._run = ItemRun(plan[self.current_seq], ctx.t_s)
            try:
                setpoint, done = HANDLERS[self._run.item.kind](ctx, self._run)
            except MissionItemError as exc:
                ctx.emit(Severity.ERROR, f"Mission item {self.current_seq} failed: {exc}")
                self.active = False
                ctx.request_mode(ModeId.HOLD, "Mission aborted")
                break
            if done:
                self._advance(ctx, plan)
            if setpoint is not None:
                return setpoint
        return hold_setpoint(ctx, ctx.here())

    def _advance(self, ctx: ModeContext, plan: tuple[MissionItem, ...]) -> None:
        self._emit(MissionItemReached(self.current_seq))
        self._run = None
        if self.current_seq + 1 < len(plan):
            self.current_seq += 1
            self._emit(MissionCurrentChanged(self.current_seq))
            return
        self.active = False
        self.finished = True
        self._emit(MissionCurrentChanged(self.current_seq))  # announces mission_state COMPLETE
        ctx.emit(Severity.INFO, "Mission complete")
        ctx.request_mode(ModeId.HOLD, "Mission complete, holding")
