"""Reference mode (b) of docs/model.md 5.1: quintics for altitude, roll, pitch and yaw directly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hgar_fc import CommandRefusedError, Simulation

pytestmark = pytest.mark.slow


def test_attitude_quintics_are_tracked_exactly_and_tilt_moves_the_vehicle() -> None:
    sim = Simulation(gains="paper", log_rate_hz=500)
    sim.start_hover(10.0)
    sim.run_for(0.5)
    t0 = sim.t_s
    roll = math.radians(5.0)
    sim.fly_attitude(11.0, roll, 0.0, 0.0, duration_s=4.0)
    sim.run_for(4.5)
    log = sim.log
    win = log.t_s >= t0
    err = np.abs(log.ref_euler_rad[win] - log.euler_rad[win])
    assert err.max() < 1e-4  # feedback linearisation: eta'' = U exactly, up to the control hold
    assert np.abs(log.ref_pos_ned_m[win, 2] - log.pos_ned_m[win, 2]).max() < 1e-4
    assert sim.state.euler_rad[0] == pytest.approx(roll, abs=1e-5)
    assert sim.state.pos_ned_m[2] == pytest.approx(-11.0, abs=1e-4)
    # roll right with the position loop off: the vehicle accelerates east
    assert sim.state.vel_ned_m_s[1] > 0.5
    # back to position control: it holds where it is sent
    sim.goto(0.0, 0.0, 10.0)
    sim.run_for(20.0)
    assert sim.state.pos_ned_m == pytest.approx((0.0, 0.0, -10.0), abs=0.02)
    assert abs(sim.state.euler_rad[0]) < 1e-3


def test_attitude_target_refused_on_the_ground_and_above_the_tilt_limit() -> None:
    sim = Simulation()
    sim.arm()
    with pytest.raises(CommandRefusedError, match="not flying"):
        sim.fly_attitude(1.0, 0.0, 0.0, 0.0)
    sim.start_hover(5.0)
    with pytest.raises(CommandRefusedError, match="HGAR_TILT_MAX"):
        sim.fly_attitude(5.0, math.radians(40.0), 0.0, 0.0)
