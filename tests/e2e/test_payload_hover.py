"""Payload end to end: with the true payload (SIM_PAYLOAD_KG over PARAM_SET) and the believed one
(MAV_CMD_HGAR_SET_PAYLOAD) both set, ESC_STATUS at hover shows that payload's hover speeds
(docs/model.md 2.2/3.5, ``hover_rotor_speeds``; ESC rpm = model rad/s x 60 / 2 pi,
docs/model.md 3.4)."""

from __future__ import annotations

import math

import pytest

from hgar_fc.airframe import hover_rotor_speeds

pytestmark = pytest.mark.e2e

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
RPM_TOL = 1.5
"""ESC_STATUS rounds to whole rpm; the rest is the hover controller's residual."""


def _hover_rpm(payload_kg: float) -> tuple[float, ...]:
    return tuple(w * RPM_PER_RAD_S for w in hover_rotor_speeds(payload_kg))


def test_esc_status_at_hover_shows_the_payload_hover_speeds(gcs) -> None:
    payload_kg = 0.2
    assert gcs.set_param("SIM_PAYLOAD_KG", payload_kg) == pytest.approx(payload_kg)
    gcs.set_payload(payload_kg)
    gcs.wait_for(
        lambda c: c.named_values.get("PAYLOAD", -1.0) == pytest.approx(payload_kg), 3.0, "payload"
    )
    status = gcs.wait_message("HGAR_STATUS")
    assert status.payload == pytest.approx(payload_kg)
    gcs.arm()
    gcs.takeoff(3.0)
    gcs.wait_altitude(3.0, 0.05, timeout_s=20.0)
    gcs.wait_mode("Hold")
    gcs.sleep(3.0)
    expected = _hover_rpm(payload_kg)
    empty = _hover_rpm(0.0)
    # ESC_STATUS carries whole rpm; the empty vehicle's speeds are several margins away.
    assert min(abs(p - e) for p, e in zip(expected, empty, strict=True)) > 4 * RPM_TOL
    for _ in range(5):
        rpm = gcs.wait_message("ESC_STATUS").rpm
        assert rpm == pytest.approx(expected, abs=RPM_TOL)
    assert gcs.altitude_m == pytest.approx(3.0, abs=0.05)
