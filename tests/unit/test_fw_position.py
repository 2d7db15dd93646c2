"""Horizontal loop of firmware/control/position.py (docs/model.md 5.3): the PD outer loop, the exact
round trip of the nonholonomic mapping (G = T R e_z built with numpy), its signs and clamps, and
the tilt filter against the closed-form critically damped step response."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc.airframe import DRAG, GRAVITY_M_S2, TILT_LIMIT_RAD, mass_properties
from hgar_fc.firmware.control.position import TiltFilter, horizontal_accel, tilt_from_accel

MASS = mass_properties(0.0).mass_kg
K_FX, K_FY, K_FZ = DRAG.k_f_n_s_m
G = GRAVITY_M_S2
LIMIT = math.radians(30.0)


def _r(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_horizontal_accel_is_feedforward_plus_pd() -> None:
    a_n, a_e = horizontal_accel((2.0, 0.5, 0.1), (-1.0, 0.0, -0.2), 1.5, -0.5, 0.3, 0.1, 1.0, 1.6)
    assert a_n == pytest.approx(0.1 + 1.0 * 0.5 + 1.6 * 0.2)
    assert a_e == pytest.approx(-0.2 + 1.0 * -0.5 + 1.6 * -0.1)
    assert horizontal_accel((1.0, 0.2, 0.3), (2.0, 0.0, 0.0), 1.0, 2.0, 0.2, 0.0, 1.0, 1.6) == (
        0.3,
        0.0,
    )


angle = st.floats(-math.radians(29.0), math.radians(29.0))


@given(
    angle,
    angle,
    st.floats(-math.pi, math.pi),
    st.floats(5.0, 80.0),
    st.floats(-3, 3),
    st.floats(-3, 3),
    st.floats(-2, 2),
)
def test_mapping_recovers_the_attitude_that_built_g(roll, pitch, yaw, thrust, vn, ve, h_dot):
    """G = T R e_z from known angles; invert the G definition for (a_n, a_e, U_h); recover."""
    gx, gy, gz = thrust * _r(roll, pitch, yaw)[:, 2]
    a_n = (-gx - K_FX * vn) / MASS
    a_e = (-gy - K_FY * ve) / MASS
    u_h = (gz - K_FZ * h_dot) / MASS - G
    got = tilt_from_accel(a_n, a_e, u_h, vn, ve, h_dot, yaw, MASS, K_FX, K_FY, K_FZ, G, LIMIT)
    assert got == pytest.approx((roll, pitch), abs=1e-12)


def test_north_pitches_nose_down_and_east_rolls_right() -> None:
    roll, pitch = tilt_from_accel(1.0, 0.0, 0.0, 0, 0, 0, 0.0, MASS, K_FX, K_FY, K_FZ, G, LIMIT)
    assert pitch < 0.0 and roll == pytest.approx(0.0, abs=1e-15)
    assert pitch == pytest.approx(-math.atan(1.0 / G))
    roll, pitch = tilt_from_accel(0.0, 1.0, 0.0, 0, 0, 0, 0.0, MASS, K_FX, K_FY, K_FZ, G, LIMIT)
    assert roll > 0.0 and pitch == pytest.approx(0.0, abs=1e-15)
    # Heading east, north is to the left: roll left.
    roll, pitch = tilt_from_accel(
        1.0, 0.0, 0.0, 0, 0, 0, math.pi / 2, MASS, K_FX, K_FY, K_FZ, G, LIMIT
    )
    assert roll < 0.0 and pitch == pytest.approx(0.0, abs=1e-12)


def test_drag_is_compensated_by_tilting_into_the_wind() -> None:
    """Cruising north at 3 m/s needs 1.5 N of forward force: 2.4 deg of nose down."""
    _, pitch = tilt_from_accel(0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, MASS, K_FX, K_FY, K_FZ, G, LIMIT)
    assert pitch == pytest.approx(-math.atan(K_FX * 3.0 / (MASS * G)))


def test_angles_are_clamped_to_the_tilt_limit() -> None:
    roll, pitch = tilt_from_accel(
        50.0, -50.0, 0.0, 0, 0, 0, 0.0, MASS, K_FX, K_FY, K_FZ, G, TILT_LIMIT_RAD
    )
    assert pitch == -TILT_LIMIT_RAD
    assert roll == -TILT_LIMIT_RAD


def test_lift_floor_keeps_the_thrust_pointing_up() -> None:
    """A free-fall demand (U_h = -5 g) uses G_z = 0.1 m g instead of a downward thrust."""
    _, pitch = tilt_from_accel(0.05, 0.0, -5.0 * G, 0, 0, 0, 0.0, MASS, K_FX, K_FY, K_FZ, G, LIMIT)
    assert pitch == pytest.approx(math.atan2(-0.05 * MASS, 0.1 * MASS * G))


@pytest.mark.parametrize("dt_s", [0.002, 0.01])
def test_tilt_filter_step_is_the_critically_damped_closed_form(dt_s: float) -> None:
    w = 15.0
    f = TiltFilter(w)
    f.reset(0.0)
    for k in range(1, int(1.0 / dt_s) + 1):
        q, qd, qdd = f.update(1.0, dt_s)
        t = k * dt_s
        e = math.exp(-w * t)
        assert q == pytest.approx(1.0 - (1.0 + w * t) * e, abs=1e-12)
        assert qd == pytest.approx(w * w * t * e, abs=1e-10)
        assert qdd == pytest.approx(w * w * (1.0 - w * t) * e, abs=1e-9)
        assert q <= 1.0 and qd >= 0.0  # no overshoot


def test_tilt_filter_result_does_not_depend_on_the_step_size() -> None:
    a, b = TiltFilter(), TiltFilter()
    for _ in range(50):
        a.update(0.3, 0.002)
    for _ in range(10):
        b.update(0.3, 0.01)
    assert a.q == pytest.approx(b.q, abs=1e-14)
    assert a.q_dot == pytest.approx(b.q_dot, abs=1e-12)


def test_tilt_filter_moving_target_settles_and_nan_holds() -> None:
    f = TiltFilter()
    f.reset(0.2, 1.0)
    for _ in range(2000):
        f.update(-0.1, 0.002)
    assert f.q == pytest.approx(-0.1, abs=1e-12)
    q_before = f.q
    q, qd, _ = f.update(math.nan, 0.002)
    assert q == q_before and qd == pytest.approx(0.0, abs=1e-12)
    f.set_bandwidth(-3.0)  # refused: keeps 15 rad/s
    assert f.omega_f_rad_s == 15.0
