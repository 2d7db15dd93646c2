"""Angle conventions of hgar_fc/frames.py (docs/model.md 1.2): wraps, Euler angles and quaternions.

References are built independently with numpy: R from elementary rotations, the rotation of a
quaternion from its textbook matrix.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc import frames
from hgar_fc.frames import euler_to_quat, quat_to_euler

angle = st.floats(-math.pi, math.pi)
tilt = st.floats(-1.3, 1.3)
eta_st = st.tuples(tilt, tilt, angle)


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
    assert frames.wrap_pi(value) == pytest.approx(expected, abs=1e-15)


@given(st.floats(-1e4, 1e4))
def test_wrap_pi_is_in_range_and_a_multiple_of_two_pi_away(value: float) -> None:
    w = frames.wrap_pi(value)
    assert -math.pi < w <= math.pi
    turns = (value - w) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_wrap_pi_of_non_finite_is_nan_not_an_exception(bad: float) -> None:
    assert math.isnan(frames.wrap_pi(bad))


@given(eta_st)
def test_quaternion_round_trip_and_rotation(eta) -> None:
    q = frames.euler_to_quat(eta)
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
    back = frames.quat_to_euler(q)
    assert np.allclose(back[:2], eta[:2], atol=1e-12)
    assert abs(frames.wrap_pi(back[2] - eta[2])) < 1e-12
    assert -math.pi < back[2] <= math.pi


@given(eta_st, st.floats(0.5, 2.0))
def test_quat_to_euler_ignores_the_norm(eta, scale: float) -> None:
    q = frames.euler_to_quat(eta)
    scaled = tuple(scale * c for c in q)
    a, b = frames.quat_to_euler(scaled), frames.quat_to_euler(q)
    assert np.allclose(a[:2], b[:2], atol=1e-12)
    assert abs(frames.wrap_pi(a[2] - b[2])) < 1e-12  # yaw +-pi are the same heading


def test_quat_to_euler_of_a_zero_quaternion_is_nan() -> None:
    assert all(math.isnan(a) for a in frames.quat_to_euler((0.0, 0.0, 0.0, 0.0)))


def test_euler_angles_round_trip_and_yaw_range() -> None:
    for angles in [(0.1, -0.2, 3.0), (-1.0, 0.5, -2.5), (0.0, 0.0, math.pi)]:
        assert quat_to_euler(euler_to_quat(angles)) == pytest.approx(angles, abs=1e-12)
    assert quat_to_euler((0.0, 0.0, 0.0, 1.0))[2] == math.pi
    assert quat_to_euler((0.0, 0.0, 0.0, -1.0))[2] == math.pi
    for yaw in np.linspace(-4 * math.pi, 4 * math.pi, 101):
        psi = quat_to_euler(euler_to_quat((0.0, 0.0, float(yaw))))[2]
        assert -math.pi < psi <= math.pi
        assert math.cos(psi) == pytest.approx(math.cos(yaw)) and math.sin(psi) == pytest.approx(
            math.sin(yaw), abs=1e-12
        )


@given(st.floats(-1e4, 1e4))
def test_wrap_2pi_is_in_range_and_keeps_the_direction(angle: float) -> None:
    w = frames.wrap_2pi(angle)
    assert 0.0 <= w < 2 * math.pi
    assert math.cos(w) == pytest.approx(math.cos(angle), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(angle), abs=1e-9)


def test_wrap_2pi_edges() -> None:
    assert frames.wrap_2pi(-1e-300) == 0.0, "rounds to 2 pi, reported as 0"
    assert frames.wrap_2pi(-math.pi / 2) == pytest.approx(3 * math.pi / 2)
    assert math.isnan(frames.wrap_2pi(math.inf)) and math.isnan(frames.wrap_2pi(math.nan))


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5, math.pi, -math.pi, 3.5, -7.0])
def test_level_quaternion_round_trip(yaw: float) -> None:
    q = frames.level_quat(yaw)
    assert np.allclose(_r((0.0, 0.0, yaw)), _r(quat_to_euler(q)), atol=1e-14)
    for same in (q, tuple(-c for c in q)):  # q and -q are the same attitude
        psi = frames.yaw_of_level_quat(same)
        assert -math.pi < psi <= math.pi
        assert abs(frames.wrap_pi(psi - yaw)) < 1e-12
