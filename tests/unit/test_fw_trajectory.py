"""Quintic segments, durations and the reference generators of firmware/trajectory.py
(docs/model.md 5.1,
3.5): endpoint conditions, the closed-form peaks, limit compliance, straight paths, continuity
when a target changes mid-flight, braking without reversal, velocity ramps, yaw wrap."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.firmware import trajectory as tr

SQRT3_6 = math.sqrt(3.0) / 6.0


def _grid(seg, n: int = 4001) -> np.ndarray:
    ts = np.linspace(seg.t0_s, seg.t0_s + seg.duration_s, n)
    return np.array([seg.sample(float(t)) for t in ts])


def test_quintic_endpoints_and_holds() -> None:
    q = tr.Quintic(1.0, 3.0, 10.0, 4.0)
    assert q.sample(9.0) == (1.0, 0.0, 0.0)
    assert q.sample(10.0) == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
    assert q.sample(14.0) == (3.0, 0.0, 0.0)
    assert q.sample(100.0) == (3.0, 0.0, 0.0)
    assert q.end_s == 14.0
    assert q.sample(12.0)[0] == pytest.approx(2.0)  # s(0.5) = 0.5


@settings(max_examples=40)
@given(st.floats(-10, 10).filter(lambda d: abs(d) > 1e-3), st.floats(0.1, 20.0))
def test_quintic_peaks_are_the_closed_forms(delta: float, duration: float) -> None:
    q = tr.Quintic(0.0, delta, 0.0, duration)
    _, v_mid, a_mid = q.sample(0.5 * duration)
    assert v_mid == pytest.approx(1.875 * delta / duration)
    assert a_mid == pytest.approx(0.0, abs=1e-9 * abs(delta) / duration**2)
    _, _, a_peak = q.sample((0.5 - SQRT3_6) * duration)
    assert a_peak == pytest.approx(10.0 / math.sqrt(3.0) * delta / duration**2)
    assert abs(a_peak) == pytest.approx(5.774 * abs(delta) / duration**2, rel=1e-4)
    grid = _grid(q)
    assert np.max(np.abs(grid[:, 1])) <= abs(v_mid) * (1 + 1e-12)
    assert np.max(np.abs(grid[:, 2])) <= abs(a_peak) * (1 + 1e-12)


def test_quintic_derivatives_are_consistent() -> None:
    q = tr.Quintic(-1.0, 2.0, 0.5, 3.0, v0=0.7, a0=-0.4)
    grid = _grid(q, 30001)
    dt = 3.0 / 30000
    assert np.allclose(np.gradient(grid[:, 0], dt)[5:-5], grid[5:-5, 1], atol=1e-6)
    assert np.allclose(np.gradient(grid[:, 1], dt)[5:-5], grid[5:-5, 2], atol=1e-5)


@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3), st.floats(-3, 3), st.floats(0.2, 10))
def test_general_quintic_meets_its_boundary_conditions(q0, q1, v0, a0, duration) -> None:
    q = tr.Quintic(q0, q1, 2.0, duration, v0, a0)
    assert q.sample(2.0) == pytest.approx((q0, v0, a0), abs=1e-12)
    end = q.sample(2.0 + duration * (1 - 1e-12))
    assert end == pytest.approx((q1, 0.0, 0.0), abs=1e-8 * (1 + abs(v0) + abs(a0) + abs(q1 - q0)))


@settings(max_examples=40)
@given(st.floats(0.01, 50.0), st.floats(0.05, 5.0), st.floats(0.05, 5.0))
def test_quintic_duration_respects_both_limits_and_is_tight(delta, v_max, a_max) -> None:
    t = tr.quintic_duration(delta, v_max, a_max)
    grid = _grid(tr.Quintic(0.0, delta, 0.0, t))
    peak_v, peak_a = np.max(np.abs(grid[:, 1])), np.max(np.abs(grid[:, 2]))
    assert peak_v <= v_max * (1 + 1e-9)
    assert peak_a <= a_max * (1 + 1e-9)
    assert max(peak_v / v_max, peak_a / a_max) > 0.999


def test_quintic_duration_minimum_and_bad_limits() -> None:
    assert tr.quintic_duration(0.1, 10.0, 10.0, min_s=3.0) == 3.0
    assert tr.quintic_duration(0.0, 1.0, 1.0) == 0.0
    assert tr.quintic_duration(2.0, 0.0, -1.0) == 0.0  # no valid limit: no constraint
    assert tr.quintic_duration(math.nan, 1.0, 1.0, min_s=1.0) == 1.0
    assert tr.quintic_duration(-2.0, 1.0, math.inf) == pytest.approx(3.75)


def test_yaw_duration_is_19_s_for_90_deg() -> None:
    t = tr.yaw_duration(math.radians(90.0), 0.025)
    assert t == pytest.approx(math.sqrt(5.774 * math.pi / 2 / 0.025), rel=1e-4)
    assert round(t) == 19
    assert tr.yaw_duration(-math.radians(90.0), 0.025) == t


@settings(max_examples=30)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.1, 5))
def test_velocity_ramp_reaches_the_rate_and_integrates(v0, v1, duration) -> None:
    ramp = tr.VelocityRamp(1.0, v0, v1, 0.0, duration)
    grid = _grid(ramp, 4001)
    assert grid[0, 1] == pytest.approx(v0)
    assert ramp.sample(duration)[1] == v1
    peak = np.max(np.abs(grid[:, 2]))
    assert peak <= 1.875 * abs(v1 - v0) / duration * (1 + 1e-9)
    dt = duration / 4000
    integral = 1.0 + np.concatenate(([0.0], np.cumsum(0.5 * (grid[1:, 1] + grid[:-1, 1]) * dt)))
    assert np.allclose(grid[:, 0], integral, atol=1e-5)
    later = ramp.sample(duration + 2.0)
    assert later[1] == v1
    assert later[0] == pytest.approx(ramp.sample(duration)[0] + 2.0 * v1)


LIMITS = tr.ReferenceLimits(
    speed_max_m_s=2.0,
    accel_max_m_s2=1.0,
    climb_speed_max_m_s=1.0,
    descent_speed_max_m_s=0.5,
    vert_accel_max_m_s2=0.8,
    yaw_accel_max_rad_s2=0.025,
)


def _samples(ref, t0: float, t1: float, n: int = 2001):
    return [ref.sample(float(t)) for t in np.linspace(t0, t1, n)]


def test_position_reference_moves_on_a_straight_line_within_limits() -> None:
    ref = tr.PositionReference(LIMITS, 1.0, -1.0, 0.5, 0.0)
    end = ref.start(0.0, 7.0, 3.0, 2.5, math.radians(20.0))
    path = _samples(ref, 0.0, end)
    direction = np.array([6.0, 4.0, 2.0]) / np.linalg.norm([6.0, 4.0, 2.0])
    for r in path:
        offset = np.array([r.n - 1.0, r.e + 1.0, r.h - 0.5])
        assert np.linalg.norm(np.cross(offset, direction)) < 1e-12
        assert math.hypot(r.n_d, r.e_d) <= LIMITS.speed_max_m_s * (1 + 1e-9)
        assert math.hypot(r.n_dd, r.e_dd) <= LIMITS.accel_max_m_s2 * (1 + 1e-9)
        assert abs(r.h_d) <= LIMITS.climb_speed_max_m_s * (1 + 1e-9)
        assert abs(r.yaw_dd) <= LIMITS.yaw_accel_max_rad_s2 * (1 + 1e-9)
    translation_end = ref._n.end_s
    assert ref._e.end_s == ref._h.end_s == translation_end
    assert ref._yaw.end_s == pytest.approx(tr.yaw_duration(math.radians(20.0), 0.025))
    assert not ref.done(end - 1e-3)
    assert ref.done(end)
    last = ref.sample(end)
    assert (last.n, last.e, last.h, last.yaw) == pytest.approx((7.0, 3.0, 2.5, math.radians(20.0)))
    assert (last.n_d, last.e_d, last.h_d, last.yaw_d) == (0.0, 0.0, 0.0, 0.0)


def test_descent_uses_the_descent_limit() -> None:
    ref = tr.PositionReference(LIMITS, altitude_m=5.0)
    ref.start(0.0, altitude_m=1.0)
    peak = max(abs(r.h_d) for r in _samples(ref, 0.0, ref.end_s))
    assert peak == pytest.approx(LIMITS.descent_speed_max_m_s, rel=1e-3)


def test_speed_override_lowers_the_horizontal_limit() -> None:
    ref = tr.PositionReference(LIMITS)
    ref.start(0.0, 100.0, 0.0, speed_max_m_s=0.5)
    peak = max(abs(r.n_d) for r in _samples(ref, 0.0, ref.end_s))
    assert peak == pytest.approx(0.5, rel=1e-3)


def test_new_target_mid_flight_keeps_the_reference_smooth() -> None:
    ref = tr.PositionReference(LIMITS)
    ref.start(0.0, 10.0, 0.0, 3.0, 0.5)
    t_switch = 2.7
    before = ref.sample(t_switch)
    assert before.n_d > 0.5  # really moving
    end = ref.start(t_switch, -4.0, 6.0, 1.0, -0.5)
    after = ref.sample(t_switch)
    for name in ("n", "n_d", "n_dd", "e", "e_d", "e_dd", "h", "h_d", "h_dd", "yaw", "yaw_d"):
        assert getattr(after, name) == pytest.approx(getattr(before, name), abs=1e-12), name
    final = ref.sample(end)
    assert (final.n, final.e, final.h, final.yaw) == pytest.approx((-4.0, 6.0, 1.0, -0.5))
    # The shared duration still honours the limits, except for what the initial motion forces.
    accels = [math.hypot(r.n_dd, r.e_dd) for r in _samples(ref, t_switch, end)]
    assert max(accels) <= LIMITS.accel_max_m_s2 * 1.02


@pytest.mark.parametrize("t_hold", [3.0, 4.0, 6.0])
def test_hold_brakes_without_reversing(t_hold: float) -> None:
    ref = tr.PositionReference(LIMITS)
    end = ref.start(0.0, 20.0, 10.0, 5.0, 1.0)
    assert t_hold < ref._n.end_s <= end
    moving = ref.sample(t_hold)
    stop_t = ref.hold(t_hold)
    path = _samples(ref, t_hold, stop_t)
    assert max(math.hypot(r.n_dd, r.e_dd) for r in path) <= LIMITS.accel_max_m_s2 * 1.02
    dir0 = np.array([moving.n_d, moving.e_d])
    for r in path:
        assert np.dot([r.n_d, r.e_d], dir0) >= -1e-12  # never turns back
    rest = ref.sample(stop_t)
    assert (rest.n_d, rest.e_d, rest.h_d, rest.yaw_d) == (0.0, 0.0, 0.0, 0.0)
    assert ref.done(stop_t)


def test_hold_at_cruise_slows_monotonically() -> None:
    """Held when the reference is not accelerating, the speed only falls."""
    ref = tr.PositionReference(LIMITS)
    ref.start(0.0, 20.0, 0.0)
    t_mid = 0.5 * ref._n.end_s
    assert ref.sample(t_mid).n_dd == pytest.approx(0.0, abs=1e-12)
    stop_t = ref.hold(t_mid)
    speeds = [r.n_d for r in _samples(ref, t_mid, stop_t)]
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))
    assert stop_t - t_mid == pytest.approx(1.5 * speeds[0] / LIMITS.accel_max_m_s2)


def test_hold_at_rest_stays_put() -> None:
    ref = tr.PositionReference(LIMITS, 1.0, 2.0, 3.0, 0.1)
    assert ref.hold(5.0) == 5.0
    r = ref.sample(6.0)
    assert (r.n, r.e, r.h, r.yaw) == (1.0, 2.0, 3.0, 0.1)


def test_start_velocity_ramps_to_the_clamped_rates() -> None:
    ref = tr.PositionReference(LIMITS)
    ref.start_velocity(0.0, 3.0, 4.0, 2.0, 0.05)  # 5 m/s asked, 2 m/s allowed; climb 1 m/s
    r = ref.sample(50.0)
    assert (r.n_d, r.e_d) == pytest.approx((1.2, 1.6))
    assert r.h_d == pytest.approx(1.0)
    assert r.yaw_d == pytest.approx(0.05)
    assert not ref.done(50.0)
    peak = max(math.hypot(s.n_dd, s.e_dd) for s in _samples(ref, 0.0, 5.0))
    assert peak == pytest.approx(LIMITS.accel_max_m_s2, rel=1e-3)


def test_yaw_takes_the_short_way_and_stays_wrapped() -> None:
    ref = tr.PositionReference(LIMITS, yaw_rad=math.radians(170.0))
    end = ref.start(0.0, yaw_rad=math.radians(-170.0))
    assert end == pytest.approx(tr.yaw_duration(math.radians(20.0), 0.025))
    yaws = [r.yaw for r in _samples(ref, 0.0, end)]
    assert all(-math.pi < y <= math.pi for y in yaws)
    assert all(r.yaw_d >= -1e-15 for r in _samples(ref, 0.0, end))  # through 180, not 0
    assert ref.sample(end).yaw == pytest.approx(math.radians(-170.0))


def test_none_and_non_finite_targets_keep_the_current_target() -> None:
    ref = tr.PositionReference(LIMITS, 1.0, 2.0, 3.0, 0.0)
    ref.start(0.0, 5.0, None, math.nan, None)
    assert (ref.target_north_m, ref.target_east_m, ref.target_altitude_m) == (5.0, 2.0, 3.0)
    ref.start(1.0, None, math.inf, 4.0)
    assert (ref.target_north_m, ref.target_east_m, ref.target_altitude_m) == (5.0, 2.0, 4.0)


def test_reset_with_velocity_continues_the_motion() -> None:
    ref = tr.PositionReference(LIMITS)
    ref.reset(1.0, 0.0, 0.0, 2.0, 0.0, vel_ned_m_s=(1.0, 0.0, -0.5))
    r = ref.sample(3.0)
    assert (r.n, r.h, r.n_d, r.h_d) == pytest.approx((2.0, 3.0, 1.0, 0.5))


ATT_LIMITS = tr.AttitudeLimits(
    climb_speed_max_m_s=1.0,
    descent_speed_max_m_s=0.5,
    vert_accel_max_m_s2=1.0,
    tilt_max_rad=math.radians(30.0),
    tilt_rate_max_rad_s=1.0,
    tilt_accel_max_rad_s2=2.0,
    yaw_accel_max_rad_s2=0.025,
)


def test_attitude_reference_with_a_given_duration_ends_together() -> None:
    ref = tr.AttitudeReference(ATT_LIMITS, altitude_m=1.0)
    end = ref.start(0.0, 2.0, math.radians(10.0), math.radians(-5.0), 0.2, duration_s=5.0)
    assert end == 5.0
    mid = ref.sample(2.5)
    assert mid.h == pytest.approx(1.5)
    assert mid.eta == pytest.approx((math.radians(5.0), math.radians(-2.5), 0.1))
    assert mid.eta_d[0] == pytest.approx(1.875 * math.radians(10.0) / 5.0)
    final = ref.sample(5.0)
    assert final.eta == pytest.approx((math.radians(10.0), math.radians(-5.0), 0.2))
    assert ref.done(5.0)


def test_attitude_reference_clamps_tilt_and_uses_limits() -> None:
    ref = tr.AttitudeReference(ATT_LIMITS)
    end = ref.start(0.0, roll_rad=math.radians(80.0))
    assert ref.sample(end).eta[0] == pytest.approx(math.radians(30.0))
    rates = [abs(ref.sample(float(t)).eta_dd[0]) for t in np.linspace(0, end, 1001)]
    assert max(rates) <= ATT_LIMITS.tilt_accel_max_rad_s2 * (1 + 1e-9)


def test_attitude_set_rates_ramps_climb_and_yaw() -> None:
    ref = tr.AttitudeReference(ATT_LIMITS, altitude_m=2.0)
    ref.set_rates(0.0, -3.0, 0.01)
    r = ref.sample(20.0)
    assert r.h_d == pytest.approx(-0.5)
    assert r.eta_d[2] == pytest.approx(0.01)
