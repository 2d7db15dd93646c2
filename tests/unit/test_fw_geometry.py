"""Euler kinematics, rotations and quaternions of firmware/geometry.py against MODEL.md 1.2-1.3.

The references are built independently with numpy: R from elementary rotations, the Euler-rate
map from differentiating the angles of a rotating body, E_dot from finite differences of E.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc.firmware import geometry as geo

angle = st.floats(-math.pi, math.pi)
tilt = st.floats(-1.3, 1.3)  # |pitch| < 75 deg keeps W well conditioned
rate = st.floats(-3.0, 3.0)
eta_st = st.tuples(tilt, tilt, angle)
vec_st = st.tuples(rate, rate, rate)


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _r(eta) -> np.ndarray:
    return _rz(eta[2]) @ _ry(eta[1]) @ _rx(eta[0])


def _euler_of(r: np.ndarray) -> np.ndarray:
    return np.array(
        [math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0]), math.atan2(r[1, 0], r[0, 0])]
    )


def _skew(w) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _expm_so3(w, h: float) -> np.ndarray:
    """Rodrigues: exp(h [w]x)."""
    theta = float(np.linalg.norm(w)) * h
    if theta == 0.0:
        return np.eye(3)
    k = _skew(np.asarray(w) / np.linalg.norm(w))
    return np.eye(3) + math.sin(theta) * k + (1 - math.cos(theta)) * k @ k


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi, math.pi),
        (-3 * math.pi, math.pi),
        (2 * math.pi, 0.0),
        (0.5, 0.5),
        (-0.5, -0.5),
        (7.0, 7.0 - 2 * math.pi),
    ],
)
def test_wrap_pi_edges(value: float, expected: float) -> None:
    assert geo.wrap_pi(value) == pytest.approx(expected, abs=1e-15)


@given(st.floats(-1e4, 1e4))
def test_wrap_pi_is_in_range_and_a_multiple_of_two_pi_away(value: float) -> None:
    w = geo.wrap_pi(value)
    assert -math.pi < w <= math.pi
    turns = (value - w) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_wrap_pi_of_non_finite_is_nan_not_an_exception(bad: float) -> None:
    assert math.isnan(geo.wrap_pi(bad))


@given(eta_st)
def test_rotation_matches_rz_ry_rx_and_is_orthonormal(eta) -> None:
    r = np.array(geo.rotation_body_to_ned(eta))
    assert np.allclose(r, _r(eta), atol=1e-15)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0)


@given(eta_st)
def test_w_times_e_is_identity(eta) -> None:
    w = np.array(geo.w_matrix(eta))
    e = np.array(geo.e_matrix(eta))
    assert np.allclose(w @ e, np.eye(3), atol=1e-12)


@given(eta_st, vec_st)
def test_euler_rates_are_the_derivative_of_the_angles_of_a_rotating_body(eta, omega) -> None:
    """R' = R [omega]x with body rates: differentiate the ZYX angles numerically."""
    h = 1e-6
    r0 = _r(eta)
    plus = _euler_of(r0 @ _expm_so3(omega, h))
    minus = _euler_of(r0 @ _expm_so3(omega, -h))
    diff = plus - minus
    diff[2] = math.remainder(diff[2], 2 * math.pi)
    numeric = diff / (2 * h)
    assert np.allclose(geo.euler_rates(eta, omega), numeric, atol=2e-6)
    assert np.allclose(geo.euler_rates(eta, omega), np.array(geo.w_matrix(eta)) @ omega)


@given(eta_st, vec_st)
def test_body_rates_invert_euler_rates(eta, omega) -> None:
    back = geo.body_rates(eta, geo.euler_rates(eta, omega))
    assert np.allclose(back, omega, atol=1e-10)


@given(eta_st, vec_st)
def test_e_dot_matches_a_finite_difference_of_e(eta, eta_dot) -> None:
    """E_dot eta_dot = d/dt E(eta + eta_dot t) at t = 0, five-point stencil (error ~ h^4)."""
    h = 1e-3
    eta_v, rate_v = np.array(eta), np.array(eta_dot)

    def e_at(t: float) -> np.ndarray:
        return np.array(geo.e_matrix(tuple(eta_v + rate_v * t)))

    e_dot = (-e_at(2 * h) + 8 * e_at(h) - 8 * e_at(-h) + e_at(-2 * h)) / (12 * h)
    assert np.allclose(geo.e_dot_eta_dot(eta, eta_dot), e_dot @ rate_v, atol=1e-9)


@given(eta_st)
def test_quaternion_round_trip_and_rotation(eta) -> None:
    q = geo.euler_to_quat(eta)
    assert math.fsum(c * c for c in q) == pytest.approx(1.0)
    w, x, y, z = q
    r_q = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(r_q, _r(eta), atol=1e-14)
    back = geo.quat_to_euler(q)
    assert np.allclose(back[:2], eta[:2], atol=1e-12)
    assert abs(geo.wrap_pi(back[2] - eta[2])) < 1e-12
    assert -math.pi < back[2] <= math.pi


@given(eta_st, st.floats(0.5, 2.0))
def test_quat_to_euler_ignores_the_norm(eta, scale: float) -> None:
    q = geo.euler_to_quat(eta)
    scaled = tuple(scale * c for c in q)
    a, b = geo.quat_to_euler(scaled), geo.quat_to_euler(q)
    assert np.allclose(a[:2], b[:2], atol=1e-12)
    assert abs(geo.wrap_pi(a[2] - b[2])) < 1e-12  # yaw +-pi are the same heading


def test_quat_to_euler_of_a_zero_quaternion_is_nan() -> None:
    assert all(math.isnan(a) for a in geo.quat_to_euler((0.0, 0.0, 0.0, 0.0)))


def test_w_stays_finite_at_the_pitch_singularity() -> None:
    rates = geo.euler_rates((0.1, math.pi / 2, 0.0), (0.1, 0.2, 0.3))
    assert all(math.isfinite(v) for v in rates)
