"""Attitude feedback linearisation of firmware/control/attitude.py (docs/model.md 5.4).

The check is the defining property: the torque, plugged into the plant's Euler equation
I w' = tau - w x I w - w x (h_r e_z) - K_fa w (docs/model.md 4.2, solved with numpy), gives
eta'' = U exactly at arbitrary attitudes and rates. eta'' is formed from w' as
W (w' - E_dot eta_dot), with W and E written out from docs/model.md 1.3 and E_dot by finite
differences, independent of the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.airframe import DRAG, mass_properties
from hgar_fc.firmware.control.attitude import attitude_torque
from hgar_fc.frames import wrap_pi

INERTIA = mass_properties(0.25).inertia_frd_kg_m2
K_FA = DRAG.k_fa_n_m_s_rad
KP = (11.0, 10.0, 0.5)
KD = (5.0, 7.0, 1.0)


def _w(eta) -> np.ndarray:
    r, p, _ = eta
    return np.array(
        [
            [1, math.sin(r) * math.tan(p), math.cos(r) * math.tan(p)],
            [0, math.cos(r), -math.sin(r)],
            [0, math.sin(r) / math.cos(p), math.cos(r) / math.cos(p)],
        ]
    )


def _e(eta) -> np.ndarray:
    return np.linalg.inv(_w(eta))


def _eta_ddot(eta, omega, tau, h_r) -> np.ndarray:
    i = np.array(INERTIA)
    w = np.array(omega)
    torque = np.array(tau) - np.cross(w, i @ w) - np.cross(w, [0.0, 0.0, h_r]) - np.array(K_FA) * w
    w_dot = np.linalg.solve(i, torque)
    eta_v = np.array(eta)
    eta_dot = _w(eta) @ w
    h = 1e-3
    e = [_e(tuple(eta_v + eta_dot * k * h)) for k in (-2, -1, 1, 2)]
    e_dot = (e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * h)
    return _w(eta) @ (w_dot - e_dot @ eta_dot)


tilt = st.floats(-1.0, 1.0)
ang = st.floats(-math.pi, math.pi)
rate = st.floats(-2.0, 2.0)
acc = st.floats(-5.0, 5.0)
triple = st.tuples


@settings(max_examples=60)
@given(
    triple(tilt, tilt, ang),
    triple(rate, rate, rate),
    triple(tilt, tilt, ang),
    triple(rate, rate, rate),
    triple(acc, acc, acc),
    st.floats(-1e-3, 1e-3),
)
def test_torque_in_the_true_euler_equation_gives_eta_ddot_equal_u(
    eta, omega, eta_d, eta_d_dot, eta_d_ddot, h_r
) -> None:
    tau = attitude_torque(eta_d, eta_d_dot, eta_d_ddot, eta, omega, INERTIA, h_r, K_FA, KP, KD)
    eta_dot = _w(eta) @ np.array(omega)
    err = np.array(eta_d) - np.array(eta)
    err[2] = wrap_pi(err[2])
    u = np.array(eta_d_ddot) + np.array(KP) * err + np.array(KD) * (np.array(eta_d_dot) - eta_dot)
    got = _eta_ddot(eta, omega, tau, h_r)
    assert np.allclose(got, u, rtol=0.0, atol=1e-9 * max(1.0, float(np.max(np.abs(u)))))


def test_small_angle_limit_is_the_papers_law() -> None:
    """At eta = 0, omega = 0 the law reduces to tau = I U (eq. 38-43 with E = identity)."""
    eta_d = (0.1, -0.05, 0.02)
    tau = attitude_torque(
        eta_d, (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), INERTIA, 0.0, K_FA, KP, KD
    )
    u = np.array(KP) * np.array(eta_d)
    assert np.allclose(tau, np.array(INERTIA) @ u, atol=1e-15)


def test_yaw_error_takes_the_short_way_round() -> None:
    eta = (0.0, 0.0, -math.pi + 0.1)
    wrapped = attitude_torque(
        (0, 0, math.pi - 0.1), (0, 0, 0), (0, 0, 0), eta, (0, 0, 0), INERTIA, 0.0, K_FA, KP, KD
    )
    unwrapped = attitude_torque(
        (0, 0, -math.pi - 0.1), (0, 0, 0), (0, 0, 0), eta, (0, 0, 0), INERTIA, 0.0, K_FA, KP, KD
    )
    assert wrapped == pytest.approx(unwrapped, abs=1e-15)
    assert wrapped[2] < 0.0  # -0.2 rad of error, not +6.08


def test_gyroscopic_and_drag_terms_are_cancelled_at_the_reference() -> None:
    """On the reference (U = 0) the law supplies exactly I E_dot eta_dot + w x Iw + w x h_r e_z
    + K_fa w, the terms the plant would otherwise turn into an angular acceleration."""
    omega = (0.3, -0.2, 0.1)
    eta = (0.1, 0.05, 0.0)
    eta_dot = _w(eta) @ np.array(omega)
    h_r = 2.4e-5
    tau = attitude_torque(eta, tuple(eta_dot), (0, 0, 0), eta, omega, INERTIA, h_r, K_FA, KP, KD)
    i, w = np.array(INERTIA), np.array(omega)
    h = 1e-4
    e_dot = (_e(tuple(np.array(eta) + eta_dot * h)) - _e(tuple(np.array(eta) - eta_dot * h))) / (
        2 * h
    )
    expected = i @ (e_dot @ eta_dot) + np.cross(w, i @ w) + np.cross(w, [0, 0, h_r])
    expected += np.array(K_FA) * w
    assert np.allclose(tau, expected, atol=1e-9)
