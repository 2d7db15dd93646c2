"""The closed-loop checks of docs/model.md section 8, through the in-process Simulation.

Each test reproduces one row of the table with the firmware's own controllers flying the plant,
and asserts the tabulated figure within a stated tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.types import LongCommandFinished, Reposition, Result

pytestmark = pytest.mark.slow

START_ALT_M = 10.0  # free air: the checks are of flight, not of ground contact


def _hover_then(sim: Simulation, hover_s: float) -> None:
    sim.start_hover(START_ALT_M)
    sim.run_for(hover_s)


@pytest.mark.parametrize(
    ("payload_kg", "omega2_range", "omega4_range"),
    [(0.0, (95.98, 100.81), (82.28, 86.43)), (0.25, None, None)],
)
def test_quintic_altitude_0_to_2_m_in_5_s_tracks_within_1e_4(
    payload_kg, omega2_range, omega4_range
) -> None:
    sim = Simulation(payload_kg=payload_kg, gains="paper", log_rate_hz=500)
    _hover_then(sim, 2.0)
    t0 = sim.t_s
    sim.goto(0.0, 0.0, START_ALT_M + 2.0, duration_s=5.0)
    sim.run_for(6.0)
    log = sim.log
    window = log.t_s >= t0
    err_h = np.abs(log.ref_pos_ned_m[window, 2] - log.pos_ned_m[window, 2])
    assert err_h.max() <= 1e-4
    assert sim.state.pos_ned_m[2] == pytest.approx(-(START_ALT_M + 2.0), abs=1e-4)
    # the eccentric CG is balanced exactly: no horizontal motion, no tilt
    assert np.abs(log.pos_ned_m[:, :2]).max() < 1e-9
    assert np.abs(log.euler_rad[:, :2]).max() < 1e-9
    w = log.rotor_omega_rad_s[window]
    if omega2_range:
        assert w[:, 1].min() == pytest.approx(omega2_range[0], abs=0.05)
        assert w[:, 1].max() == pytest.approx(omega2_range[1], abs=0.05)
        assert w[:, 3].min() == pytest.approx(omega4_range[0], abs=0.05)
        assert w[:, 3].max() == pytest.approx(omega4_range[1], abs=0.05)
    else:  # docs/model.md 8: peak omega_2 = 105.8 rad/s at 250 g
        assert w[:, 1].max() == pytest.approx(105.8, abs=0.1)


@pytest.mark.parametrize("payload_kg", [0.0, 0.25])
def test_combined_manoeuvre_within_twice_the_tabulated_errors(payload_kg) -> None:
    sim = Simulation(payload_kg=payload_kg, gains="paper", log_rate_hz=500)
    dyaw = math.radians(20.0)
    # yaw quintic of 10 s: HGAR_YAW_ACC_MAX = 5.774 dpsi / T^2 makes the limit-based duration 10 s
    sim.set_param("HGAR_YAW_ACC_MAX", 5.774 * dyaw / 10.0**2 * 1.0001)
    _hover_then(sim, 1.0)
    t0 = sim.t_s
    sim.command(Reposition(2.0, 1.0, START_ALT_M + 2.0, yaw_rad=dyaw, duration_s=8.0))
    sim.run_for(14.0)
    log = sim.log
    win = log.t_s >= t0
    err = np.abs(log.ref_pos_ned_m[win] - log.pos_ned_m[win])
    assert err[:, 0].max() <= 2 * 0.014
    assert err[:, 1].max() <= 2 * 0.007
    assert err[:, 2].max() <= 2 * 2e-5
    yaw_err = np.abs(log.ref_euler_rad[win, 2] - log.euler_rad[win, 2])
    assert math.degrees(yaw_err.max()) <= 2 * 0.005
    roll, pitch = log.euler_rad[win, 0], log.euler_rad[win, 1]
    tilt = np.degrees(np.arccos(np.cos(roll) * np.cos(pitch)))
    assert tilt.max() <= 2 * 1.3
    assert sim.state.pos_ned_m == pytest.approx((2.0, 1.0, -(START_ALT_M + 2.0)), abs=2e-3)
    assert sim.state.euler_rad[2] == pytest.approx(dyaw, abs=1e-4)


def test_unsensed_250_g_payload_settles_at_the_tabulated_offsets() -> None:
    sim = Simulation(payload_kg=0.25, believed_payload_kg=0.0, gains="paper", log_rate_hz=50)
    _hover_then(sim, 45.0)
    north, east, down = sim.state.pos_ned_m
    assert north == pytest.approx(1.63, rel=0.10)
    assert east == pytest.approx(0.61, rel=0.10)
    assert -down - START_ALT_M == pytest.approx(-0.067, rel=0.10)
    # and the maxima of the transient (docs/model.md 8: 1.81 m north, 0.070 m low)
    assert sim.log.pos_ned_m[:, 0].max() == pytest.approx(1.81, rel=0.10)


def test_yaw_with_paper_gains_still_rings_after_30_s() -> None:
    sim = Simulation(gains="paper", log_rate_hz=50)
    sim.start_hover(START_ALT_M, euler_rad=(0.0, 0.0, math.radians(3.0)), hold_yaw_rad=0.0)
    sim.run_for(30.0)
    log = sim.log
    late = (log.t_s >= 20.0) & (log.t_s <= 30.0)
    amplitude = np.degrees(np.abs(log.euler_rad[late, 2]).max())
    assert amplitude == pytest.approx(2.92, abs=0.15)  # zeta = 0.002: barely decays
    # period of 8.9 s from the zero crossings
    after = log.t_s > 0.1  # the first sample is from before start_hover
    t, yaw = log.t_s[after], log.euler_rad[after, 2]
    crossings = t[1:][np.sign(yaw[1:]) != np.sign(yaw[:-1])]
    assert np.diff(crossings).mean() * 2 == pytest.approx(8.9, rel=0.05)


def test_yaw_with_default_gains_settles_within_12_s() -> None:
    sim = Simulation(gains="default", log_rate_hz=50)
    sim.start_hover(START_ALT_M, euler_rad=(0.0, 0.0, math.radians(3.0)), hold_yaw_rad=0.0)
    sim.run_for(20.0)
    log = sim.log
    settled = log.t_s >= 12.0
    assert np.degrees(np.abs(log.euler_rad[settled, 2]).max()) <= 0.2
    assert np.degrees(log.euler_rad[:, 2].min()) == pytest.approx(-0.13, abs=0.05)


def _fold(sim: Simulation, timeout_s: float = 14.0) -> LongCommandFinished:
    sim.arm()
    sim.transform("ground")
    end = sim.t_s + timeout_s
    while sim.t_s < end:
        sim.run_for(0.1)
        for event in sim.events():
            if isinstance(event, LongCommandFinished):
                return event
    raise AssertionError("fold did not finish")


@pytest.mark.parametrize("gains", ["paper", "default"])
def test_arm_fold_0_to_85_deg_tracks_within_0_1_deg(gains) -> None:
    sim = Simulation(gains=gains, log_rate_hz=500)
    finished = _fold(sim)
    assert finished.result is Result.ACCEPTED
    log = sim.log
    err = np.abs(log.arm_ref_rad - log.arm_angle_rad)[log.arm_moving > 0]
    assert np.degrees(err.max()) <= 0.1
    assert sim.state.configuration == "ground"
    assert np.degrees(log.arm_angle_rad[-1]) == pytest.approx([85.0] * 4, abs=0.5)
    # thrust never saturates or clamps: the peak is about 2.11 N (omega 44 rad/s)
    assert log.rotor_omega_rad_s.max() == pytest.approx(44.2, abs=0.5)


def test_arm_model_error_plus_20_percent_paper_gains_stick_near_70_deg() -> None:
    sim = Simulation(
        gains="paper", params={"SIM_ARM_J_SCL": 1.2, "SIM_ARM_MG_SCL": 1.2}, log_rate_hz=100
    )
    finished = _fold(sim)
    assert finished.result is Result.FAILED
    peak = np.degrees(sim.log.arm_angle_rad[:, 0].max())
    assert peak == pytest.approx(70.0, abs=2.0)


def test_arm_model_error_plus_20_percent_default_gains_reach_84_deg() -> None:
    sim = Simulation(
        gains="default", params={"SIM_ARM_J_SCL": 1.2, "SIM_ARM_MG_SCL": 1.2}, log_rate_hz=100
    )
    finished = _fold(sim)
    assert np.degrees(sim.log.arm_angle_rad[:, 0].max()) >= 84.0
    assert finished.result is Result.ACCEPTED


def test_ground_waypoints_reached_at_the_tabulated_times() -> None:
    sim = Simulation(configuration="ground", log_rate_hz=50)
    sim.arm()
    reached = []
    for north, east in ((2.0, 0.0), (2.0, 2.0), (0.0, 2.0)):
        sim.drive_to(north, east)
        sim.run_for(0.01)
        sim.run_until(
            lambda s: sim.firmware.status.drive_reached_target is not None,
            timeout_s=10.0,
            check_every_s=0.01,
        )
        reached.append(sim.t_s)
    assert reached == pytest.approx([4.5, 9.5, 14.4], rel=0.10)
    speed = np.hypot(sim.log.vel_ned_m_s[:, 0], sim.log.vel_ned_m_s[:, 1])
    assert speed.max() <= 0.80 + 0.01
