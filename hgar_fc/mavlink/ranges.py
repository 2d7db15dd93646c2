"""Range rules of positions a client sends, shared by mission items and the commands they mirror.

Role: docs/mavlink.md 3.4 (range rules) and 3.2 (DO_REPOSITION). A plan item is checked at upload
against the rule of the command it corresponds to (a NAV_TAKEOFF item as MAV_CMD_NAV_TAKEOFF, a
waypoint as DO_REPOSITION), so a plan the vehicle would refuse to fly is refused with a
MISSION_ACK INVALID_PARAMn and a reason instead of leaving the vehicle armed on the ground in
Mission. Heights are metres above home (up positive), from NED ``pos_ned_m``:
``h = home_d - d`` (docs/model.md 1.4: NED, d down).

The altitude limits are the firmware's own (``hgar_fc.firmware.types``: takeoff 0.5..100 m, change
altitude up to 100 m): the MAVLink edge refuses a plan item by the same numbers before the
firmware ever sees it.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.types import (
    CHANGE_ALTITUDE_MAX_M,
    TAKEOFF_ALTITUDE_RANGE_M,
    MissionItem,
    MissionItemKind,
)
from hgar_fc.interfaces import Vec3

ALTITUDE_MAX_M = min(CHANGE_ALTITUDE_MAX_M, TAKEOFF_ALTITUDE_RANGE_M[1])
"""Highest target above home the firmware flies to (takeoff, change altitude) [m]."""
TAKEOFF_ALTITUDE_MIN_M = TAKEOFF_ALTITUDE_RANGE_M[0]
"""Lowest takeoff altitude above home [m]."""
BELOW_HOME_TOLERANCE_M = 0.5
"""A ground target may lie this far below home (uneven ground, AMSL rounding) [m]."""
DISTANCE_MAX_M = 10_000.0
"""Farthest horizontal target from home [m]: beyond the 3.65 kg vehicle's battery range."""

_AIR_TARGETS = frozenset(
    (
        MissionItemKind.WAYPOINT,
        MissionItemKind.LOITER_TIME,
        MissionItemKind.LAND,
        MissionItemKind.RALLY_POINT,
    )
)
"""Items flown to as a reposition: height 0..ALTITUDE_MAX_M above home."""


def height_refusal(height_m: float, minimum_m: float, what: str) -> str | None:
    """Why ``height_m`` above home is not a target in ``minimum_m``..ALTITUDE_MAX_M, or None."""
    if not math.isfinite(height_m):
        return f"{what} altitude {height_m!r} m is not a number"
    if height_m < minimum_m:
        below = f"{-height_m:g} m below home" if height_m < 0 else f"{height_m:g} m above home"
        return f"{what} altitude {below}: minimum {minimum_m:g} m above home"
    if height_m > ALTITUDE_MAX_M:
        return f"{what} altitude {height_m:g} m above home: maximum {ALTITUDE_MAX_M:g} m"
    return None


def distance_refusal(north_m: float, east_m: float, home_ned_m: Vec3, what: str) -> str | None:
    """Why a horizontal target is not within DISTANCE_MAX_M of home, or None."""
    if not (math.isfinite(north_m) and math.isfinite(east_m)):
        return f"{what} position is not a number"
    d = math.hypot(north_m - home_ned_m[0], east_m - home_ned_m[1])
    if d > DISTANCE_MAX_M:
        return f"{what} {d / 1000.0:.4g} km from home: maximum {DISTANCE_MAX_M / 1000.0:g} km"
    return None


def mission_item_refusal(item: MissionItem, home_ned_m: Vec3) -> tuple[str, str] | None:
    """(which field, why) a converted plan item is out of range, or None.

    The field is "xy" (horizontal position: INVALID_PARAM5_X) or "z" (altitude: INVALID_PARAM7).
    """
    pos = item.pos_ned_m
    if pos is None:
        return None
    what = f"{item.kind.name.lower()} item {item.seq}"
    far = distance_refusal(pos[0], pos[1], home_ned_m, what)
    if far is not None:
        return "xy", far
    height = home_ned_m[2] - pos[2]
    if item.kind is MissionItemKind.TAKEOFF:
        why = height_refusal(height, TAKEOFF_ALTITUDE_MIN_M, what)
    elif item.kind in _AIR_TARGETS:
        why = height_refusal(height, -BELOW_HOME_TOLERANCE_M, what)
    else:
        why = None
    return None if why is None else ("z", why)
