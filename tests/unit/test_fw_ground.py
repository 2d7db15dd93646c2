"""Ground control of firmware/control/ground.py (docs/model.md 7.2-7.3): odometry against the wheel
map, the computed-torque loop against the unicycle dynamics, saturation, waypoint steering and a
closed-loop drive through the docs/model.md 8 waypoints with the 7.2 model written here."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc.airframe import GROUND, mass_properties
from hgar_fc.firmware.control.ground import (
    GroundController,
    odometry,
    waypoint_refs,
    wheel_speeds,
)

MP = mass_properties(0.0)
MASS, D, IZZ = MP.mass_kg, MP.cg_frd_m[0], MP.inertia_frd_kg_m2[2][2]
RW, B = GROUND.wheel_radius_m, GROUND.track_width_m


def _dynamics(v: float, r: float, tau_l: float, tau_r: float) -> tuple[float, float]:
    """(v', r') of docs/model.md 7.2."""
    force = (tau_r + tau_l) / RW
    moment = 0.5 * B * (tau_l - tau_r) / RW
    v_dot = D * r * r + (force - GROUND.damping_v_n_s_m * v) / MASS
    r_dot = (moment - GROUND.damping_r_n_m_s * r - MASS * D * v * r) / (IZZ + MASS * D * D)
    return v_dot, r_dot


@given(st.floats(-1, 1), st.floats(-2, 2))
def test_odometry_inverts_the_wheel_map(v: float, r: float) -> None:
    w_l, w_r = wheel_speeds(v, r, RW, B)
    assert w_r == pytest.approx((v - r * B / 2) / RW)
    assert odometry(w_l, w_r, RW, B) == pytest.approx((v, r), abs=1e-12)


def test_turning_right_spins_the_left_wheel_faster() -> None:
    w_l, w_r = wheel_speeds(0.0, 1.0, RW, B)
    assert w_l > 0 > w_r
    assert odometry(10.0, 8.0, RW, B)[1] > 0.0


@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_computed_torque_gives_the_commanded_accelerations(v_ref, r_ref, v, r) -> None:
    tau_l, tau_r = GroundController(GROUND).torques(v_ref, r_ref, v, r, MASS, D, IZZ)
    if max(abs(tau_l), abs(tau_r)) >= GROUND.wheel_torque_max_n_m:
        return  # saturated: covered below
    v_dot, r_dot = _dynamics(v, r, tau_l, tau_r)
    accel = max(-GROUND.accel_max_m_s2, min(GROUND.accel_max_m_s2, GROUND.k_v_1_s * (v_ref - v)))
    assert v_dot == pytest.approx(accel, abs=1e-12)
    assert r_dot == pytest.approx(GROUND.k_r_1_s * (r_ref - r), abs=1e-12)


def test_acceleration_command_is_limited() -> None:
    tau_l, tau_r = GroundController(GROUND).torques(0.8, 0.0, 0.0, 0.0, MASS, D, IZZ)
    v_dot, _ = _dynamics(0.0, 0.0, tau_l, tau_r)
    assert v_dot == pytest.approx(GROUND.accel_max_m_s2)


@pytest.mark.parametrize(
    ("v_ref", "r_ref", "v", "r"),
    [(0.0, 1.5, 0.0, -5.0), (0.8, -1.5, 0.0, 5.0), (0.8, 1.5, 0.0, -6.0)],
)
def test_torques_saturate_at_the_motor_limit(v_ref, r_ref, v, r) -> None:
    tau_l, tau_r = GroundController(GROUND).torques(v_ref, r_ref, v, r, MASS, D, IZZ)
    assert max(abs(tau_l), abs(tau_r)) == pytest.approx(GROUND.wheel_torque_max_n_m)
    assert abs(tau_l) <= 0.6 and abs(tau_r) <= 0.6


def test_references_beyond_the_command_limits_are_clipped() -> None:
    ctl = GroundController(GROUND)
    assert ctl.torques(5.0, 9.0, 0.8, 1.5, MASS, D, IZZ) == ctl.torques(
        0.8, 1.5, 0.8, 1.5, MASS, D, IZZ
    )
    assert ctl.torques(math.nan, 0.0, 0.0, 0.0, MASS, D, IZZ) == ctl.torques(
        0.0, 0.0, 0.0, 0.0, MASS, D, IZZ
    )


def test_waypoint_refs_turn_the_right_way() -> None:
    v, r, reached = waypoint_refs(0.0, 0.0, 0.0, 0.0, 2.0, GROUND)  # target due east
    assert r == GROUND.yaw_rate_max_rad_s and not reached  # 2.0 * 90 deg, clipped to 1.5
    assert v == pytest.approx(0.0, abs=1e-12)  # cos(90 deg): turn on the spot first
    _, r, _ = waypoint_refs(0.0, 0.0, 0.0, 0.0, -2.0, GROUND)  # due west: turn left
    assert r < 0.0
    v, r, _ = waypoint_refs(0.0, 0.0, math.pi / 2, 0.0, 0.5, GROUND)  # dead ahead, heading east
    assert v == pytest.approx(0.8 * 0.5) and r == pytest.approx(0.0, abs=1e-12)
    v, r, _ = waypoint_refs(0.0, 0.0, 0.0, 0.5, 0.1, GROUND)  # slightly right: proportional
    alpha = math.atan2(0.1, 0.5)
    assert r == pytest.approx(2.0 * alpha)
    assert v == pytest.approx(0.8 * math.hypot(0.5, 0.1) * math.cos(alpha))
    v, _, _ = waypoint_refs(0.0, 0.0, 0.0, 10.0, 0.0, GROUND)
    assert v == GROUND.speed_max_m_s
    v, r, _ = waypoint_refs(0.0, 0.0, 0.0, -1.0, 0.0, GROUND)  # behind: no forward speed
    assert v == 0.0 and abs(r) == GROUND.yaw_rate_max_rad_s


def test_waypoint_reached_inside_the_radius() -> None:
    assert waypoint_refs(1.0, 1.0, 0.3, 1.04, 1.02, GROUND) == (0.0, 0.0, True)
    assert waypoint_refs(1.0, 1.0, 0.3, 1.06, 1.0, GROUND)[2] is False
    assert waypoint_refs(math.nan, 0.0, 0.0, 1.0, 1.0, GROUND) == (0.0, 0.0, False)


def test_closed_loop_drive_through_the_model_waypoints() -> None:
    """docs/model.md 8: (2,0) -> (2,2) -> (0,2) reached at 4.5, 9.5 and 14.4 s, v <= 0.80 m/s."""
    ctl = GroundController(GROUND)
    x = y = psi = v = r = 0.0
    t, dt, sub = 0.0, 0.002, 4
    waypoints = [(2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]
    reached_at: list[float] = []
    peak_v = peak_tau = 0.0
    while waypoints and t < 30.0:
        v_meas, r_meas = odometry(*wheel_speeds(v, r, RW, B), RW, B)
        v_ref, r_ref, reached = waypoint_refs(x, y, psi, *waypoints[0], GROUND)
        if reached:
            reached_at.append(t)
            waypoints.pop(0)
            continue
        tau_l, tau_r = ctl.torques(v_ref, r_ref, v_meas, r_meas, MASS, D, IZZ)
        peak_tau = max(peak_tau, abs(tau_l), abs(tau_r))
        h = dt / sub
        for _ in range(sub):
            v_dot, r_dot = _dynamics(v, r, tau_l, tau_r)
            x += v * math.cos(psi) * h
            y += v * math.sin(psi) * h
            psi += r * h
            v += v_dot * h
            r += r_dot * h
        peak_v = max(peak_v, v)
        t += dt
    assert reached_at == pytest.approx([4.5, 9.5, 14.4], abs=0.1)
    assert peak_v <= GROUND.speed_max_m_s
    assert peak_tau < 0.25
