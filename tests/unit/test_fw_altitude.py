"""Altitude law of firmware/control/altitude.py (docs/model.md 5.2) against the plant's vertical
equation m h'' = T cos(phi) cos(theta) - m g - K_fz h' (docs/model.md 4.1)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc.airframe import DRAG, GRAVITY_M_S2, mass_properties
from hgar_fc.firmware.control.altitude import altitude_thrust

MASS = mass_properties(0.0).mass_kg
K_FZ = DRAG.k_f_n_s_m[2]
G = GRAVITY_M_S2


def test_hover_at_the_reference_needs_m_g() -> None:
    thrust, u_h = altitude_thrust(2.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, MASS, 10.0, 5.0, K_FZ, G)
    assert u_h == 0.0
    assert thrust == pytest.approx(MASS * G)
    assert thrust == pytest.approx(3.653 * 9.8)


@pytest.mark.parametrize(("roll_deg", "pitch_deg"), [(20.0, 0.0), (0.0, -25.0), (15.0, 20.0)])
def test_tilt_divides_by_cos_phi_cos_theta(roll_deg: float, pitch_deg: float) -> None:
    roll, pitch = math.radians(roll_deg), math.radians(pitch_deg)
    thrust, _ = altitude_thrust(1.0, 0.0, 0.0, 1.0, 0.0, roll, pitch, MASS, 10.0, 5.0, K_FZ, G)
    assert thrust == pytest.approx(MASS * G / (math.cos(roll) * math.cos(pitch)))


def test_cosine_is_clamped_at_one_half() -> None:
    thrust, _ = altitude_thrust(
        1.0, 0.0, 0.0, 1.0, 0.0, math.radians(70.0), 0.0, MASS, 10.0, 5.0, K_FZ, G
    )
    assert thrust == pytest.approx(2.0 * MASS * G)


@given(
    st.floats(-5, 5),
    st.floats(-2, 2),
    st.floats(-3, 3),
    st.floats(-5, 5),
    st.floats(-2, 2),
    st.floats(-0.7, 0.7),  # cos(0.7)^2 = 0.585: inside the 0.5 clamp
    st.floats(-0.7, 0.7),
)
def test_plugged_into_the_plant_gives_h_ddot_equal_u_h(
    h_d, h_d_dot, h_d_ddot, h, h_dot, roll, pitch
):
    kp, kd = 10.0, 5.0
    thrust, u_h = altitude_thrust(
        h_d, h_d_dot, h_d_ddot, h, h_dot, roll, pitch, MASS, kp, kd, K_FZ, G
    )
    assert u_h == pytest.approx(h_d_ddot + kp * (h_d - h) + kd * (h_d_dot - h_dot))
    h_ddot = (thrust * math.cos(roll) * math.cos(pitch) - MASS * G - K_FZ * h_dot) / MASS
    assert h_ddot == pytest.approx(u_h, abs=1e-9)


def test_climb_demand_raises_thrust_and_drag_is_cancelled() -> None:
    still, _ = altitude_thrust(2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, MASS, 10.0, 5.0, K_FZ, G)
    assert still == pytest.approx(MASS * (G + 10.0))
    rising, _ = altitude_thrust(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, MASS, 10.0, 5.0, K_FZ, G)
    assert rising == pytest.approx(MASS * G + K_FZ * 1.0)
