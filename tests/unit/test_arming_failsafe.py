"""Arming checks and failsafe precedence, table-driven (pure functions, no plant)."""

from __future__ import annotations

import dataclasses

import pytest

from hgar_fc.firmware.arming import ARMING_CHECKS, ArmingContext, arming_denial, disarm_denial
from hgar_fc.firmware.failsafe import (
    FailsafeAction,
    FailsafeConfig,
    FailsafeInput,
    decide,
)
from hgar_fc.firmware.types import Configuration, Health, Refusal, RefusalCode, Result

READY = ArmingContext(
    configuration=Configuration.AIR,
    arms_locked_full=True,
    transform_active=False,
    transform_fault=None,
    battery_critical=False,
    mode_name="Hold",
    mode_allows_arming=True,
    estimate_valid=True,
    gps_ok=True,
    flying=False,
)

C = RefusalCode
# (change to the ready context, expected code and reason, still refused when forced)
DENIALS = [
    ({"transform_active": True}, C.ARMS_MOVING, "transformation in progress", True),
    (
        {"transform_fault": "stage A timeout"},
        C.TRANSFORM_FAULT,
        "transformation fault (stage A timeout)",
        False,
    ),
    (
        {"arms_locked_full": False},
        C.ARMS_NOT_LOCKED,
        "arms not locked in a full configuration",
        False,
    ),
    ({"battery_critical": True}, C.BATTERY_CRITICAL, "battery critical", False),
    (
        {"mode_allows_arming": False, "mode_name": "Land"},
        C.MODE_FORBIDS_ARMING,
        "arming not allowed in Land mode",
        False,
    ),
    ({"estimate_valid": False}, C.NO_ESTIMATE, "no attitude/position estimate", False),
    ({"gps_ok": False}, C.NO_GPS, "no GPS 3D fix", False),
]


def test_ready_vehicle_arms() -> None:
    assert arming_denial(READY) is None


@pytest.mark.parametrize(
    ("change", "code", "reason", "forced_too"), DENIALS, ids=[d[2] for d in DENIALS]
)
def test_every_arming_check_denies_with_its_code_and_reason(change, code, reason, forced_too):
    ctx = dataclasses.replace(READY, **change)
    assert arming_denial(ctx) == Refusal(code, f"Arming denied: {reason}")
    assert arming_denial(ctx).result is Result.DENIED
    forced = arming_denial(ctx, force=True)
    assert (forced is not None) is forced_too


def test_every_check_row_is_covered_by_the_table() -> None:
    assert len(DENIALS) == len(ARMING_CHECKS)


def test_gps_is_not_needed_for_driving() -> None:
    ctx = dataclasses.replace(READY, configuration=Configuration.GROUND, gps_ok=False)
    assert arming_denial(ctx) is None


def test_first_failing_check_wins() -> None:
    ctx = dataclasses.replace(READY, arms_locked_full=False, battery_critical=True)
    assert arming_denial(ctx).code is RefusalCode.ARMS_NOT_LOCKED


def test_disarm_refused_in_flight_unless_forced() -> None:
    flying = dataclasses.replace(READY, flying=True)
    assert disarm_denial(flying) == Refusal(RefusalCode.FLYING, "Disarm denied: vehicle is flying")
    assert disarm_denial(flying, force=True) is None
    assert disarm_denial(READY) is None
    moving = dataclasses.replace(READY, transform_active=True)
    assert disarm_denial(moving).code is RefusalCode.ARMS_MOVING
    assert disarm_denial(moving).result is Result.DENIED  # as the arming check: a safety rule


CFG = FailsafeConfig(link_loss_action=2, manual_loss_action=3, low_battery_action=3)


def _inp(
    config: Configuration = Configuration.AIR,
    on_ground: bool = False,
    manual: bool = False,
    **health: bool,
) -> FailsafeInput:
    return FailsafeInput(Health(**health), config, on_ground, manual)


FAILSAFE_TABLE = [
    # (input, expected action, expected reason)
    (_inp(), FailsafeAction.NONE, None),
    (_inp(gcs_link_lost=True), FailsafeAction.RETURN, "GCS link lost"),
    (_inp(battery_low=True), FailsafeAction.RETURN, "battery low"),
    (_inp(battery_critical=True, battery_low=True), FailsafeAction.LAND, "battery critical"),
    (_inp(gcs_link_lost=True, battery_critical=True), FailsafeAction.LAND, "battery critical"),
    (_inp(manual_control_lost=True), FailsafeAction.NONE, None),  # sticks not in use
    (_inp(manual=True, manual_control_lost=True), FailsafeAction.LAND, "manual control lost"),
    # on the ground: stop and hold instead of landing; landed in flight config: no return flight
    (
        _inp(Configuration.GROUND, True, battery_critical=True),
        FailsafeAction.HOLD,
        "battery critical",
    ),
    (
        _inp(Configuration.GROUND, True, battery_critical=True, battery_low=True),
        FailsafeAction.HOLD,
        "battery critical",
    ),
    (_inp(Configuration.GROUND, True, gcs_link_lost=True), FailsafeAction.RETURN, "GCS link lost"),
    (_inp(Configuration.AIR, True, gcs_link_lost=True), FailsafeAction.HOLD, "GCS link lost"),
    (_inp(Configuration.AIR, True, battery_critical=True), FailsafeAction.HOLD, "battery critical"),
]


@pytest.mark.parametrize(("inp", "action", "reason"), FAILSAFE_TABLE)
def test_failsafe_precedence_and_ground_behaviour(inp, action, reason) -> None:
    decision = decide(inp, CFG)
    assert decision.action is action
    assert decision.reason == reason


def test_disabled_actions_only_warn() -> None:
    cfg = FailsafeConfig(link_loss_action=0, manual_loss_action=0, low_battery_action=0)
    decision = decide(_inp(gcs_link_lost=True, battery_critical=True), cfg)
    assert decision.action is FailsafeAction.WARN


def test_actions_are_ordered_by_severity() -> None:
    assert FailsafeAction.NONE < FailsafeAction.WARN < FailsafeAction.HOLD
    assert FailsafeAction.HOLD < FailsafeAction.RETURN < FailsafeAction.LAND
