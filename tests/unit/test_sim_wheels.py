"""Ground-mode dynamics of the plant against docs/model.md 7.2 closed forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState

GP = af.GROUND
MP = af.mass_properties(0.0)
M = MP.mass_kg
D = MP.cg_frd_m[0]
J_P = MP.inertia_frd_kg_m2[2][2] + M * D * D


def _drive(tau_left: float, tau_right: float, brake: bool = False, omega=(0.0,) * 4):
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(tau_left, tau_right),
        wheel_brake=brake,
        gripper_closed=True,
    )


def _run(plant: Plant, s: PlantState, cmd: ActuatorCommand, seconds: float) -> PlantState:
    for _ in range(round(seconds / 1e-3)):
        s = plant.step(s, cmd)
    return s


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, -2.0])
def test_straight_line_speed_and_distance_follow_the_first_order_closed_form(yaw: float) -> None:
    plant = Plant(PlantConfig.default())
    tau = 0.02
    force = 2.0 * tau / GP.wheel_radius_m
    v_term = force / GP.damping_v_n_s_m
    assert v_term / GP.wheel_radius_m < GP.wheel_speed_max_rad_s  # inside the wheel limit
    time_const = M / GP.damping_v_n_s_m
    t = 5.0
    s = _run(plant, plant.initial_state("ground", yaw), _drive(tau, tau), t)
    assert s.landed
    v = v_term * (1.0 - math.exp(-t / time_const))
    dist = v_term * (t - time_const * (1.0 - math.exp(-t / time_const)))
    assert s.ground_speed_m_s == pytest.approx(v, rel=1e-9)
    assert s.pos_ned_m[0] == pytest.approx(dist * math.cos(yaw), abs=1e-9)
    assert s.pos_ned_m[1] == pytest.approx(dist * math.sin(yaw), abs=1e-9)
    assert s.vel_ned_m_s[:2] == pytest.approx((v * math.cos(yaw), v * math.sin(yaw)), abs=1e-12)
    assert s.pos_ned_m[2] == 0.0 and s.euler_rad[2] == pytest.approx(yaw, abs=1e-12)
    assert s.wheel_omega_rad_s == pytest.approx((v / GP.wheel_radius_m,) * 2, rel=1e-12)
    assert s.wheel_angle_rad[0] == pytest.approx(dist / GP.wheel_radius_m, rel=1e-9)
    # at the terminal speed F / c_v the speed stays put
    s = dataclasses.replace(s, ground_speed_m_s=v_term)
    s = _run(plant, s, _drive(tau, tau), 1.0)
    assert s.ground_speed_m_s == pytest.approx(v_term, rel=1e-12)


def test_wheel_speed_limit_caps_the_ground_speed() -> None:
    plant = Plant(PlantConfig.default())
    s = _run(plant, plant.initial_state("ground"), _drive(0.3, 0.3), 8.0)
    v_max = GP.wheel_speed_max_rad_s * GP.wheel_radius_m
    assert s.ground_speed_m_s == pytest.approx(v_max, rel=1e-3)
    assert max(s.wheel_omega_rad_s) <= GP.wheel_speed_max_rad_s + 1e-9


def test_torque_limit_caps_the_initial_acceleration() -> None:
    plant = Plant(PlantConfig.default())
    dt = 1e-3
    s = plant.step(plant.initial_state("ground"), _drive(5.0, 5.0), dt)
    accel = 2.0 * GP.wheel_torque_max_n_m / GP.wheel_radius_m / M
    assert s.ground_speed_m_s / dt == pytest.approx(accel, rel=1e-3)
    assert s.specific_force_frd_m_s2[0] == pytest.approx(accel, rel=1e-2)
    assert s.specific_force_frd_m_s2[2] == -af.GRAVITY_M_S2


def test_turning_reaches_the_steady_state_of_model_7_2() -> None:
    plant = Plant(PlantConfig.default())
    tau = 0.05
    moment = 0.5 * GP.track_width_m * (2.0 * tau) / GP.wheel_radius_m
    dt = 1e-3
    s = plant.step(plant.initial_state("ground"), _drive(tau, -tau), dt)
    assert s.ground_yaw_rate_rad_s / dt == pytest.approx(moment / J_P, rel=1e-3)  # turns right
    c_v, c_r = GP.damping_v_n_s_m, GP.damping_r_n_m_s
    # steady: v = m d r^2 / c_v and c_r r + m d v r = M_z
    r_ss = brentq(lambda r: c_r * r + M * D * (M * D * r * r / c_v) * r - moment, 0.0, 10.0)
    v_ss = M * D * r_ss**2 / c_v
    s = _run(plant, s, _drive(tau, -tau), 15.0)  # converges from rest (slowest pole ~ m / c_v)
    assert s.ground_yaw_rate_rad_s == pytest.approx(r_ss, rel=1e-3)
    assert s.ground_speed_m_s == pytest.approx(v_ss, rel=1e-2)
    s = dataclasses.replace(s, ground_speed_m_s=v_ss, ground_yaw_rate_rad_s=r_ss)
    s = _run(plant, s, _drive(tau, -tau), 1.0)
    assert s.ground_yaw_rate_rad_s == pytest.approx(r_ss, rel=1e-10)
    assert s.ground_speed_m_s == pytest.approx(v_ss, rel=1e-10)
    wl, wr = s.wheel_omega_rad_s
    half = 0.5 * r_ss * GP.track_width_m
    assert (wl, wr) == pytest.approx(
        (
            (s.ground_speed_m_s + half) / GP.wheel_radius_m,
            (s.ground_speed_m_s - half) / GP.wheel_radius_m,
        )
    )


def test_cg_velocity_is_the_rate_of_the_cg_position_while_turning() -> None:
    plant = Plant(PlantConfig.default())
    s = _run(plant, plant.initial_state("ground", 0.4), _drive(0.08, -0.02), 2.0)
    dt = 1e-3
    s1 = plant.step(s, _drive(0.08, -0.02), dt)
    rate = (np.array(s1.pos_ned_m) - s.pos_ned_m) / dt
    mid_vel = 0.5 * (np.array(s1.vel_ned_m_s) + s.vel_ned_m_s)
    assert rate == pytest.approx(mid_vel, abs=1e-6)
    assert s.omega_frd_rad_s[2] == s.ground_yaw_rate_rad_s
    assert np.linalg.norm(mid_vel) > 0.05  # it was really moving


def test_cg_is_placed_at_rz_psi_r_cg_from_the_axle() -> None:
    """p = P + Rz(psi) [x_c, y_c] (docs/model.md 7.2), and the inverse, at any heading."""
    ground = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.25})).models(0.25).ground
    xc, yc, _ = af.mass_properties(0.25).cg_frd_m
    for psi in np.linspace(-3.0, 3.0, 7):
        rz = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        expect = np.array([1.0, -2.0]) + rz @ np.array([xc, yc])
        assert ground.cg_from_axle(1.0, -2.0, float(psi)) == pytest.approx(expect, abs=1e-15)
        assert ground.axle_from_cg(*expect, float(psi)) == pytest.approx((1.0, -2.0), abs=1e-15)


def test_brake_holds_against_wheel_torque_and_stops_a_moving_robot() -> None:
    plant = Plant(PlantConfig.default())
    s = _run(plant, plant.initial_state("ground"), _drive(0.6, 0.6, brake=True), 1.0)
    assert s.pos_ned_m == (0.0, 0.0, 0.0)
    assert s.ground_speed_m_s == 0.0 and s.ground_yaw_rate_rad_s == 0.0
    moving = dataclasses.replace(s, ground_speed_m_s=0.5, ground_yaw_rate_rad_s=0.3)
    s = plant.step(moving, _drive(0.6, 0.6, brake=True))
    assert (s.ground_speed_m_s, s.ground_yaw_rate_rad_s) == (0.0, 0.0)
    assert s.vel_ned_m_s == (0.0, 0.0, 0.0) and s.wheel_omega_rad_s == (0.0, 0.0)


def test_non_finite_wheel_torque_reads_zero() -> None:
    plant = Plant(PlantConfig.default())
    s = _run(plant, plant.initial_state("ground"), _drive(math.nan, math.inf), 0.1)
    assert s.ground_speed_m_s == 0.0 and s.pos_ned_m == (0.0, 0.0, 0.0)


def test_lift_off_while_driving_is_continuous() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_DRAG_EN": 0}))
    s = _run(plant, plant.initial_state("air", 1.0), _drive(0.02, 0.02), 3.0)
    assert s.landed
    up = tuple(w * math.sqrt(1.1) for w in af.hover_rotor_speeds(0.0))
    s1 = plant.step(s, _drive(0.0, 0.0, omega=up))
    assert not s1.landed
    dt = 1e-3
    assert np.array(s1.pos_ned_m[:2]) == pytest.approx(
        np.array(s.pos_ned_m[:2]) + dt * np.array(s.vel_ned_m_s[:2]), abs=1e-9
    )
    assert s1.vel_ned_m_s[:2] == pytest.approx(s.vel_ned_m_s[:2], abs=1e-9)
