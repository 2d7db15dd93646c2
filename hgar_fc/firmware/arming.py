"""Arming and disarming checks as a pure function over a table (MAVLINK.md 7, MODEL.md 6.4).

Role: decide whether ARM or DISARM may happen and say why not. Each check is one row of
``ARMING_CHECKS``: a name and a function of the frozen ``ArmingContext`` that returns the reason
it fails, or None. The first failing row wins, so the order is the order of importance. Forcing
(MAV_CMD_COMPONENT_ARM_DISARM param2 = 21196) skips every row except those marked ``always``:
nothing may arm a vehicle whose arms are moving.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hgar_fc.firmware.types import Configuration


@dataclass(frozen=True, slots=True)
class ArmingContext:
    """What the arming decision depends on."""

    configuration: Configuration
    arms_locked_full: bool
    """All four arms locked in one full configuration (all at 0, or all at beta_lock)."""
    transform_active: bool
    transform_fault: str | None
    battery_critical: bool
    mode_name: str
    mode_allows_arming: bool
    estimate_valid: bool
    gps_ok: bool
    flying: bool
    estimator_ready: bool = True
    """EKF_EN = 1: aligned, settled and (in AIR configuration) with a valid position."""


@dataclass(frozen=True, slots=True)
class Check:
    name: str
    reason: Callable[[ArmingContext], str | None]
    always: bool = False
    """Checked even when forced."""


ARMING_CHECKS: tuple[Check, ...] = (
    Check(
        "transform_running",
        lambda c: "transformation in progress" if c.transform_active else None,
        always=True,
    ),
    Check(
        "transform_fault",
        lambda c: f"transformation fault ({c.transform_fault})" if c.transform_fault else None,
    ),
    Check(
        "arms_locked",
        lambda c: None if c.arms_locked_full else "arms not locked in a full configuration",
    ),
    Check("battery", lambda c: "battery critical" if c.battery_critical else None),
    Check(
        "mode",
        lambda c: None if c.mode_allows_arming else f"arming not allowed in {c.mode_name} mode",
    ),
    Check("estimator", lambda c: None if c.estimator_ready else "estimator not ready"),
    Check("estimate", lambda c: None if c.estimate_valid else "no attitude/position estimate"),
    Check(
        "gps",
        lambda c: None if c.gps_ok or c.configuration is not Configuration.AIR else "no GPS 3D fix",
    ),
)


def arming_denial(ctx: ArmingContext, force: bool = False) -> str | None:
    """Why arming is refused ("Arming denied: ..."), or None when it may arm."""
    for check in ARMING_CHECKS:
        if force and not check.always:
            continue
        reason = check.reason(ctx)
        if reason is not None:
            return f"Arming denied: {reason}"
    return None


def disarm_denial(ctx: ArmingContext, force: bool = False) -> str | None:
    """Why disarming is refused, or None. Forcing disarms anywhere (it is the kill switch)."""
    if force:
        return None
    if ctx.flying:
        return "Disarm denied: vehicle is flying"
    if ctx.transform_active:
        return "Disarm denied: transformation in progress"
    return None
