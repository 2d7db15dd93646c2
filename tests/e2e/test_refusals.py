"""Commands in a wrong state are answered DENIED or TEMPORARILY_REJECTED with a STATUSTEXT that
says why (docs/mavlink.md 3 and 7); unknown commands are UNSUPPORTED. Vehicle in lockstep."""

from __future__ import annotations

import pytest

from ground_station.client import CommandError, mavlink

pytestmark = pytest.mark.e2e

DENIED = mavlink.MAV_RESULT_DENIED
TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED


def _refusal(call, *args) -> CommandError:
    with pytest.raises(CommandError) as info:
        call(*args)
    assert info.value.ack is not None
    return info.value


def test_refusals_on_the_ground_disarmed(gcs) -> None:
    e = _refusal(gcs.takeoff, 2.0)
    assert e.ack.result == DENIED and "not armed" in e.reason
    e = _refusal(gcs.transform, "ground")
    assert e.ack.result == DENIED and "disarmed" in e.reason
    e = _refusal(gcs.set_payload, 0.5)
    assert e.ack.result == DENIED and "0.25" in e.reason  # the model's fitted range
    e = _refusal(gcs.set_altitude, 5.0)
    assert e.ack.result == DENIED and "not flying" in e.reason
    unknown = gcs.command_long(31099)
    assert unknown.result == mavlink.MAV_RESULT_UNSUPPORTED
    assert not gcs.armed


def test_refusals_while_transforming_flying_and_folded(gcs) -> None:
    gcs.arm()
    started = gcs.command_long(mavlink.MAV_CMD_HGAR_TRANSFORM, mavlink.HGAR_CONFIGURATION_GROUND)
    assert started.result == mavlink.MAV_RESULT_IN_PROGRESS
    e = _refusal(gcs.takeoff, 2.0)
    assert e.ack.result == TEMPORARILY_REJECTED and "transformation" in e.reason
    other = gcs.command_long(mavlink.MAV_CMD_HGAR_TRANSFORM, mavlink.HGAR_CONFIGURATION_AIR)
    assert other.result == TEMPORARILY_REJECTED
    gcs.wait_configuration("ground", timeout_s=30.0)

    e = _refusal(gcs.takeoff, 2.0)
    assert e.ack.result == DENIED and "folded" in e.reason

    gcs.transform("air")
    gcs.takeoff(2.0)
    gcs.wait_altitude(2.0, 0.2, timeout_s=20.0)
    e = _refusal(gcs.transform, "ground")
    assert e.ack.result == DENIED and "land first" in e.reason
    assert gcs.configuration == "air"
    assert any("land first" in t for t in gcs.texts())
