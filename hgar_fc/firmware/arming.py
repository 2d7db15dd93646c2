"""Arming and disarming checks as a pure function over a table (docs/mavlink.md 7,
docs/model.md 6.4).

Role: decide whether ARM or DISARM may happen and say why not. Each check is one row of
``ARMING_CHECKS``: a name, the ``RefusalCode`` it gives, and functions of the frozen
``ArmingContext`` that tell whether it fails and in which words. The first failing row wins,
so the order is the order of importance. Forcing (MAV_CMD_COMPONENT_ARM_DISARM param2 = 21196)
skips every row except those marked ``always``: nothing may arm a vehicle whose arms are moving.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hgar_fc.firmware.results import Refusal, RefusalCode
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
    """One row: the refusal code and text when ``fails(ctx)``."""

    name: str
    code: RefusalCode
    fails: Callable[[ArmingContext], bool]
    text: Callable[[ArmingContext], str]
    always: bool = False
    """Checked even when forced."""


ARMING_CHECKS: tuple[Check, ...] = (
    Check(
        "transform_running",
        RefusalCode.ARMS_MOVING,
        lambda c: c.transform_active,
        lambda c: "transformation in progress",
        always=True,
    ),
    Check(
        "transform_fault",
        RefusalCode.TRANSFORM_FAULT,
        lambda c: c.transform_fault is not None,
        lambda c: f"transformation fault ({c.transform_fault})",
    ),
    Check(
        "arms_locked",
        RefusalCode.ARMS_NOT_LOCKED,
        lambda c: not c.arms_locked_full,
        lambda c: "arms not locked in a full configuration",
    ),
    Check(
        "battery",
        RefusalCode.BATTERY_CRITICAL,
        lambda c: c.battery_critical,
        lambda c: "battery critical",
    ),
    Check(
        "mode",
        RefusalCode.MODE_FORBIDS_ARMING,
        lambda c: not c.mode_allows_arming,
        lambda c: f"arming not allowed in {c.mode_name} mode",
    ),
    Check(
        "estimator",
        RefusalCode.ESTIMATOR_NOT_READY,
        lambda c: not c.estimator_ready,
        lambda c: "estimator not ready",
    ),
    Check(
        "estimate",
        RefusalCode.NO_ESTIMATE,
        lambda c: not c.estimate_valid,
        lambda c: "no attitude/position estimate",
    ),
    Check(
        "gps",
        RefusalCode.NO_GPS,
        lambda c: not c.gps_ok and c.configuration is Configuration.AIR,
        lambda c: "no GPS 3D fix",
    ),
)


def arming_denial(ctx: ArmingContext, force: bool = False) -> Refusal | None:
    """Why arming is refused ("Arming denied: ..."), or None when it may arm."""
    for check in ARMING_CHECKS:
        if force and not check.always:
            continue
        if check.fails(ctx):
            return Refusal(check.code, f"Arming denied: {check.text(ctx)}")
    return None


def disarm_denial(ctx: ArmingContext, force: bool = False) -> Refusal | None:
    """Why disarming is refused, or None. Forcing disarms anywhere (it is the kill switch)."""
    if force:
        return None
    if ctx.flying:
        return Refusal(RefusalCode.FLYING, "Disarm denied: vehicle is flying")
    if ctx.transform_active:
        return Refusal(RefusalCode.ARMS_MOVING, "Disarm denied: transformation in progress")
    return None
