"""Failsafe decision as a pure function over health flags (docs/mavlink.md 7; PX4 failsafe
framework).

Role: map the health flags (False == healthy) and the configured actions to one ordered action.
Every triggered row proposes an action; the most severe wins (``FailsafeAction`` is ordered).
On the ground -- GROUND configuration or landed -- landing makes no sense: LAND becomes HOLD
(stop and hold), and RETURN means "drive home" only in GROUND configuration. In flight without a
position estimate (EKF_EN = 1, GPS lost) COM_POSCTL_NAVL chooses altitude hold or land, and a
HOLD or RETURN of another rule becomes that action too (docs/estimator.md 6).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

from hgar_fc.firmware.types import Configuration, Health


class FailsafeAction(IntEnum):
    """Ordered by severity: a larger value overrides a smaller one."""

    NONE = 0
    WARN = 1
    HOLD = 2
    ALTITUDE = 3
    """Hold altitude without a position (the position estimate is lost)."""
    RETURN = 4
    LAND = 5


# NAV_DLL_ACT / NAV_RCL_ACT parameter values (PX4 numbering for 0..3).
PARAM_ACTION = {
    0: FailsafeAction.WARN,
    1: FailsafeAction.HOLD,
    2: FailsafeAction.RETURN,
    3: FailsafeAction.LAND,
}
# COM_LOW_BAT_ACT: (action at low, action at critical)
LOW_BATTERY_ACTION = {
    0: (FailsafeAction.WARN, FailsafeAction.WARN),
    2: (FailsafeAction.WARN, FailsafeAction.LAND),
    3: (FailsafeAction.RETURN, FailsafeAction.LAND),
}


# COM_POSCTL_NAVL: action when the position estimate is lost in flight
POSITION_LOSS_ACTION = {0: FailsafeAction.ALTITUDE, 1: FailsafeAction.LAND}


@dataclass(frozen=True, slots=True)
class FailsafeConfig:
    link_loss_action: int
    manual_loss_action: int
    low_battery_action: int
    position_loss_action: int = 1


@dataclass(frozen=True, slots=True)
class FailsafeInput:
    health: Health
    configuration: Configuration
    on_ground: bool
    manual_control_in_use: bool


@dataclass(frozen=True, slots=True)
class FailsafeDecision:
    action: FailsafeAction
    reason: str | None


Rule = Callable[[FailsafeInput, FailsafeConfig], FailsafeAction | None]

FAILSAFE_RULES: tuple[tuple[str, Rule], ...] = (
    (
        "battery critical",
        lambda i, c: (
            LOW_BATTERY_ACTION[c.low_battery_action][1] if i.health.battery_critical else None
        ),
    ),
    (
        "battery low",
        lambda i, c: LOW_BATTERY_ACTION[c.low_battery_action][0] if i.health.battery_low else None,
    ),
    (
        "position estimate lost",
        lambda i, c: (
            POSITION_LOSS_ACTION[c.position_loss_action]
            if i.health.position_lost and not i.on_ground
            else None
        ),
    ),
    (
        "GCS link lost",
        lambda i, c: PARAM_ACTION[c.link_loss_action] if i.health.gcs_link_lost else None,
    ),
    (
        "manual control lost",
        lambda i, c: (
            PARAM_ACTION[c.manual_loss_action]
            if i.health.manual_control_lost and i.manual_control_in_use
            else None
        ),
    ),
)


def _on_ground_action(action: FailsafeAction, inp: FailsafeInput) -> FailsafeAction:
    if action is FailsafeAction.LAND and (
        inp.on_ground or inp.configuration is not Configuration.AIR
    ):
        return FailsafeAction.HOLD
    if action is FailsafeAction.RETURN and inp.on_ground and inp.configuration is Configuration.AIR:
        return FailsafeAction.HOLD  # landed in flight configuration: do not take off to return
    return action


def decide(inp: FailsafeInput, config: FailsafeConfig) -> FailsafeDecision:
    """The most severe action of every triggered rule, then adapted for a vehicle on the ground.

    Severity is judged before the ground adaptation, so a critical battery (LAND, on the ground
    HOLD) still overrides a low one (RETURN, on the ground "drive home").
    """
    best = FailsafeDecision(FailsafeAction.NONE, None)
    for name, rule in FAILSAFE_RULES:
        action = rule(inp, config)
        if action is not None and action > best.action:
            best = FailsafeDecision(action, name)
    action = best.action
    if (
        inp.health.position_lost
        and not inp.on_ground
        and action in (FailsafeAction.HOLD, FailsafeAction.RETURN)
    ):
        # holding or returning needs a position: do what position loss does instead
        action = POSITION_LOSS_ACTION[config.position_loss_action]
    return FailsafeDecision(_on_ground_action(action, inp), best.reason)
