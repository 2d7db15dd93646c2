"""The stored plans (mission, fence, rally), free of MAVLink types (docs/mavlink.md 3, 5).

Role: keep the three plans, each replaced atomically and only when valid: items numbered 0..n-1,
of a kind that belongs to the plan type, with finite values. The mission executor
(``hgar_fc.firmware.modes.mission``) flies the mission plan; fence and rally plans are stored and
served (the fence is not enforced in flight).
"""

from __future__ import annotations

import math

from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.types import MissionItem, MissionItemKind, MissionType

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


class MissionStore:
    """The stored plans, replaced atomically and only when valid."""

    def __init__(self) -> None:
        self._plans: dict[MissionType, tuple[MissionItem, ...]] = {t: () for t in MissionType}

    def get(self, mission_type: MissionType) -> tuple[MissionItem, ...]:
        return self._plans[mission_type]

    def plans(self) -> dict[MissionType, tuple[MissionItem, ...]]:
        return dict(self._plans)

    def replace(self, mission_type: MissionType, items: tuple[MissionItem, ...]) -> Refusal | None:
        """Install ``items`` as the plan of ``mission_type``; why not when invalid."""
        reason = _invalid(mission_type, items)
        if reason is not None:
            return Refusal(RefusalCode.INVALID_PLAN, reason)
        self._plans[mission_type] = items
        return None


def _invalid(mission_type: MissionType, items: tuple[MissionItem, ...]) -> str | None:
    allowed = ALLOWED_KINDS[mission_type]
    for i, item in enumerate(items):
        if item.seq != i:
            return f"item {i} has sequence number {item.seq}"
        if item.kind not in allowed:
            return f"item {i}: {item.kind.name} is not valid in a {mission_type.name} plan"
        if not all(math.isfinite(v) for v in (item.pos_ned_m or ()) + (item.value,)):
            return f"item {i}: non-finite value"
    return None
