"""Flying on the estimator (docs/estimator.md 5-6): the firmware closed around noisy sensors
through its own estimator, against the plant's truth. Runs are shorter than the 60 s of the
targets (tools/estimator_report.py measures those); the bounds are the targets'."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.types import Reposition
from hgar_fc.simulation import CommandRefusedError, SimLog

pytestmark = pytest.mark.slow

HOVER_BOUNDS = {"tilt_deg": 0.5, "yaw_deg": 1.5, "horiz_m": 0.3, "alt_m": 0.15, "vel_m_s": 0.1}


def _ready(sim: Simulation) -> None:
    sim.run_until(lambda s: sim.firmware.status.estimator.ready, timeout_s=5.0)


def _errors(sim: Simulation, t0: float, t1: float = math.inf) -> dict[str, float]:
    log = sim.log
    w = (log.t_s >= t0) & (log.t_s <= t1)
    dp = log.est_pos_ned_m[w] - log.pos_ned_m[w]
    dv = log.est_vel_ned_m_s[w] - log.vel_ned_m_s[w]
    de = (log.est_euler_rad[w] - log.euler_rad[w] + np.pi) % (2 * np.pi) - np.pi

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.square(x))))

    return {
        "tilt_deg": math.degrees(rms(np.hypot(de[:, 0], de[:, 1]))),
        "yaw_deg": math.degrees(rms(de[:, 2])),
        "horiz_m": rms(np.hypot(dp[:, 0], dp[:, 1])),
        "alt_m": rms(dp[:, 2]),
        "vel_m_s": rms(np.linalg.norm(dv, axis=1)),
    }


def _within(errors: dict[str, float], scale: float) -> None:
    for name, bound in HOVER_BOUNDS.items():
        assert errors[name] <= scale * bound, (name, errors[name], scale * bound)


def test_arming_is_refused_until_the_estimator_is_ready_within_5_s() -> None:
    sim = Simulation(sensors="noisy", seed=3)
    sim.run_for(0.5)
    with pytest.raises(CommandRefusedError, match="estimator not ready"):
        sim.arm()
    _ready(sim)
    assert sim.t_s <= 5.0
    sim.arm()
    assert sim.state.armed


def test_hover_and_combined_manoeuvre_on_the_estimator_within_the_target_bounds() -> None:
    sim = Simulation(sensors="noisy", seed=1)
    _ready(sim)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(6.0)
    t0 = sim.t_s
    sim.run_for(10.0)
    _within(_errors(sim, t0), 1.0)
    t1 = sim.t_s
    sim.command(Reposition(2.0, 1.0, 4.0, yaw_rad=math.radians(20.0), duration_s=8.0))
    sim.run_for(10.0)
    _within(_errors(sim, t1), 1.0)
    assert sim.state.pos_ned_m == pytest.approx((2.0, 1.0, -4.0), abs=0.3)


def test_wind_and_turbulence_stay_within_twice_the_bounds_and_hold_station() -> None:
    sim = Simulation(sensors="noisy", seed=2, params={"SIM_WIND_SPD": 5.0, "SIM_WIND_TURB": 1.0})
    _ready(sim)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(8.0)
    t0 = sim.t_s
    sim.run_for(10.0)
    _within(_errors(sim, t0), 2.0)
    log = sim.log
    w = log.t_s >= t0
    station = np.hypot(log.pos_ned_m[w, 0], log.pos_ned_m[w, 1])
    assert float(np.sqrt(np.mean(station**2))) <= 0.5


def test_gps_loss_in_flight_lands_within_1_s_and_position_recovers() -> None:
    sim = Simulation(sensors="noisy", seed=4)
    _ready(sim)
    sim.arm()
    sim.takeoff(4.0)
    sim.run_for(8.0)
    assert sim.firmware.status.estimator.position_valid
    sim.events()
    sim.set_param("SIM_GPS_FAIL", 1)
    t_fail = sim.t_s
    sim.run_until(lambda s: s.mode == "Land", timeout_s=1.0, check_every_s=0.01)
    assert sim.t_s - t_fail <= 1.0
    texts = [getattr(e, "text", "") for e in sim.events()]
    assert "Failsafe: position estimate lost, land" in texts
    assert not sim.firmware.status.estimator.position_valid
    sim.run_for(1.5)
    sim.set_param("SIM_GPS_FAIL", 0)
    sim.run_for(1.5)
    status = sim.firmware.status.estimator
    assert status.position_valid
    est, truth = sim.firmware.status.estimate.pos_ned_m, sim.state.pos_ned_m
    assert math.hypot(est[0] - truth[0], est[1] - truth[1]) < 0.5
    assert any("Failsafe cleared" in getattr(e, "text", "") for e in sim.events())


def test_ground_square_with_noise_reaches_every_waypoint_within_0_3_m() -> None:
    sim = Simulation(configuration="ground", sensors="noisy", seed=5, log_rate_hz=20)
    _ready(sim)
    sim.arm()
    for north, east in ((2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0)):
        sim.drive_to(north, east)
        sim.run_for(0.02)
        reached = lambda s: sim.firmware.status.drive_reached_target is not None  # noqa: E731
        sim.run_until(reached, timeout_s=15.0)
        n, e, _ = sim.state.pos_ned_m
        assert math.hypot(n - north, e - east) <= 0.3


def _flight(seed: int, sensors: str, **params: float) -> SimLog:
    sim = Simulation(sensors=sensors, seed=seed, params=params or None)
    sim.run_for(3.0)
    sim.arm(force=True)
    sim.takeoff(1.5)
    sim.run_for(3.0)
    return sim.log


def test_a_fixed_seed_reproduces_a_noisy_windy_run_bit_for_bit() -> None:
    a = _flight(9, "noisy", SIM_WIND_SPD=3.0, SIM_WIND_TURB=1.0)
    b = _flight(9, "noisy", SIM_WIND_SPD=3.0, SIM_WIND_TURB=1.0)
    c = _flight(10, "noisy", SIM_WIND_SPD=3.0, SIM_WIND_TURB=1.0)
    assert np.array_equal(a.rotor_omega_rad_s, b.rotor_omega_rad_s)
    assert np.array_equal(a.est_pos_ned_m, b.est_pos_ned_m)
    assert not np.array_equal(a.rotor_omega_rad_s, c.rotor_omega_rad_s)


def test_ideal_sensors_ignore_the_noise_settings_and_the_seed() -> None:
    """With the "ideal" profile the noise parameters, the seed and the estimator's tuning cannot
    reach the flight: the paper's full-state feedback is exact."""
    base = _flight(0, "ideal")
    other = _flight(
        7, "ideal", SIM_ACC_NOISE=1.0, SIM_GYR_BIAS=0.1, SIM_MAG_BIAS=0.3, EKF_GPS_P_NOISE=3.0
    )
    assert np.array_equal(base.rotor_omega_rad_s, other.rotor_omega_rad_s)
    assert np.array_equal(base.pos_ned_m, other.pos_ned_m)
    assert np.array_equal(base.est_pos_ned_m, base.pos_ned_m)  # flying on the truth
