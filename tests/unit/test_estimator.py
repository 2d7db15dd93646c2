"""The firmware estimator (docs/estimator.md 4): its Kalman algebra against the matrix forms, and
the filter on a recorded run of noisy sensors against the plant's truth."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.estimator import Estimator, EstimatorConfig, EstimatorFlag, kalman
from hgar_fc.vehicle import DEFAULT_ORIGIN


def _matrix(cov: kalman.Cov) -> np.ndarray:
    a, b, c, d, e, f = cov
    return np.array([[a, b, c], [b, d, e], [c, e, f]])


COV = (0.7, 0.1, -0.05, 0.4, 0.02, 0.09)


def test_propagation_is_f_p_ft_plus_q() -> None:
    t, qa, qb = 0.02, 0.3, 0.01
    f = np.array([[1, t, -t * t / 2], [0, 1, -t], [0, 0, 1]])
    q = np.array([[qa * t**3 / 3, qa * t * t / 2, 0], [qa * t * t / 2, qa * t, 0], [0, 0, qb * t]])
    expected = f @ _matrix(COV) @ f.T + q
    assert _matrix(kalman.propagate(COV, t, qa, qb)) == pytest.approx(expected, abs=1e-15)


def test_one_long_propagation_equals_many_short_ones_without_noise() -> None:
    many = COV
    for _ in range(10):
        many = kalman.propagate(many, 0.002, 0.0, 0.0)
    assert kalman.propagate(COV, 0.02, 0.0, 0.0) == pytest.approx(many, abs=1e-15)


@pytest.mark.parametrize("index", [0, 1])
def test_scalar_update_is_the_kalman_update(index: int) -> None:
    p = _matrix(COV)
    h = np.zeros((1, 3))
    h[0, index] = 1.0
    r, y = 0.09, 0.3
    s = float((h @ p @ h.T)[0, 0]) + r
    k = (p @ h.T / s).ravel()
    res = kalman.fuse(COV, index, y, r, gate_sigma=5.0)
    assert (res.dp, res.dv, res.db) == pytest.approx(tuple(k * y), abs=1e-15)
    assert _matrix(res.cov) == pytest.approx(p - np.outer(k, h @ p), abs=1e-15)
    assert res.test_ratio == pytest.approx(y * y / (25.0 * s))


def test_a_measurement_outside_its_gate_is_reported_not_fused() -> None:
    res = kalman.fuse(COV, 0, 10.0, 0.09, gate_sigma=5.0)
    assert res.test_ratio > 1.0
    assert (res.dp, res.dv, res.db, res.cov) == (0.0, 0.0, 0.0, COV)


@pytest.fixture(scope="module")
def recorded():
    """Noisy sensors, 16 s: 3 s at rest, take-off to 2 m, a 3 m reposition. The firmware flies on
    the truth (EKF_EN = 0), so the filter under test only listens."""
    sim = Simulation(sensors="noisy", params={"EKF_EN": 0}, seed=7)
    frames, truth = [], []
    vehicle = sim.vehicle
    tick = vehicle.firmware_tick

    def record(t_us: int) -> None:
        tick(t_us)
        frames.append(vehicle.frame)
        truth.append(vehicle.state)

    vehicle.firmware_tick = record  # type: ignore[method-assign]
    sim.run_for(3.0)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(5.0)
    sim.goto(3.0, -2.0, 3.0)
    sim.run_for(8.0)
    return frames, truth, vehicle.sensors


def _run(frames, **config):
    est = Estimator(EstimatorConfig(**config), DEFAULT_ORIGIN.lat_deg, DEFAULT_ORIGIN.lon_deg)
    out = [est.update(f) for f in frames]
    return est, out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def test_estimate_tracks_the_truth_of_a_recorded_flight(recorded) -> None:
    frames, truth, _ = recorded
    est, out = _run(frames)
    assert est.status.ready
    after = slice(1500, None)  # from 3 s on
    pos = np.array([e.pos_ned_m for e in out])[after] - [s.pos_ned_m for s in truth][1500:]
    vel = np.array([e.vel_ned_m_s for e in out])[after] - [s.vel_ned_m_s for s in truth][1500:]
    eul = np.array([e.euler_rad for e in out])[after] - [s.euler_rad for s in truth][1500:]
    eul = (eul + np.pi) % (2 * np.pi) - np.pi
    assert _rms(np.hypot(pos[:, 0], pos[:, 1])) < 0.3
    assert _rms(pos[:, 2]) < 0.15
    assert _rms(np.linalg.norm(vel, axis=1)) < 0.1
    assert math.degrees(_rms(np.hypot(eul[:, 0], eul[:, 1]))) < 0.5
    assert math.degrees(_rms(eul[:, 2])) < 1.5


def test_gyro_bias_is_estimated(recorded) -> None:
    frames, truth, _ = recorded
    est, _ = _run(frames)
    # the true bias: the mean gyro reading minus the true rate over the first second at rest
    measured = np.array([f.imu.gyro_frd_rad_s for f in frames[:500]])
    rates = np.array([s.omega_frd_rad_s for s in truth[:500]])
    true_bias = (measured - rates).mean(axis=0)
    assert np.abs(true_bias).max() > 5e-4  # there is a bias to find
    assert est.status.gyro_bias_frd_rad_s == pytest.approx(true_bias, abs=3e-4)


def test_estimator_reads_no_ground_truth(recorded) -> None:
    frames, _, _ = recorded
    blind = [dataclasses.replace(f, ideal=None) for f in frames[:3000]]
    _, with_truth = _run(frames[:3000])
    _, without = _run(blind)
    assert with_truth == without


def test_not_valid_while_aligning_and_ready_within_5_s(recorded) -> None:
    frames, _, _ = recorded
    est = Estimator(EstimatorConfig(), DEFAULT_ORIGIN.lat_deg, DEFAULT_ORIGIN.lon_deg)
    ready_at = None
    for f in frames[:2500]:
        e = est.update(f)
        if f.t_us < 900_000:
            assert not e.valid and not est.status.ready
        if ready_at is None and est.status.ready:
            ready_at = f.t_us
    assert ready_at is not None and ready_at <= 5_000_000
    assert est.status.flags & EstimatorFlag.POS_HORIZ_ABS
    assert est.status.pos_horiz_accuracy_m < 1.0


def test_gps_latency_compensation_matters_while_moving(recorded) -> None:
    """Fusing the 110 ms old fix as if it were current biases the estimate along the motion."""
    frames, truth, _ = recorded
    moving = slice(4000, 8000)  # the reposition leg
    errors = []
    for delay_us in (110_000, 0):
        _, out = _run(frames, gps_delay_us=delay_us)
        pos = np.array([e.pos_ned_m for e in out])[moving]
        errors.append(_rms(pos - [s.pos_ned_m for s in truth][moving]))
    assert errors[0] < 0.8 * errors[1]
