"""Benchmarks of the firmware's estimator (docs/estimator.md 4.5).

Figures: ``estimator_update_us`` (median cost of one ``Estimator.update`` over a recorded noisy
hover, its 50 Hz fusion epochs and 10 Hz GPS fixes included: what one 500 Hz firmware update pays
on average), ``truth_estimate_us`` (the same for the ground-truth source, ``estimate_from``),
``estimator_added_us`` (their difference; target <= 15 us), and ``closed_loop_rtf_ekf0`` /
``closed_loop_rtf_ekf1`` with their ratio ``closed_loop_rtf_ekf_ratio`` (target >= 0.7): the
in-process closed loop with noisy sensors flying on the truth and on the estimator, runs
interleaved so that both see the same machine load.
"""

from __future__ import annotations

import statistics
import time

from hgar_fc import Simulation
from hgar_fc.firmware.estimate import estimate_from
from hgar_fc.firmware.estimator import Estimator, EstimatorConfig
from hgar_fc.interfaces import SensorFrame
from hgar_fc.vehicle import DEFAULT_ORIGIN

_RECORD_S = 14.0
_WARM_FRAMES = 1000
_BATCH = 500
_RTF_SIM_S = 6.0


def _recorded_frames() -> list[SensorFrame]:
    sim = Simulation(sensors="noisy", params={"EKF_EN": 0}, seed=1, log_rate_hz=1)
    frames: list[SensorFrame] = []
    vehicle = sim.vehicle
    tick = vehicle.firmware_tick

    def record(t_us: int) -> None:
        tick(t_us)
        assert vehicle.frame is not None
        frames.append(vehicle.frame)

    vehicle.firmware_tick = record  # type: ignore[method-assign]
    sim.run_for(2.0)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(_RECORD_S - 2.0)
    return frames


def bench_estimator_update() -> dict[str, float]:
    frames = _recorded_frames()
    est = Estimator(EstimatorConfig(), DEFAULT_ORIGIN.lat_deg, DEFAULT_ORIGIN.lon_deg)
    for f in frames[:_WARM_FRAMES]:
        est.update(f)
    update = est.update
    ekf, truth = [], []
    for start in range(_WARM_FRAMES, len(frames) - _BATCH + 1, _BATCH):
        chunk = frames[start : start + _BATCH]
        t0 = time.perf_counter_ns()
        for f in chunk:
            update(f)
        t1 = time.perf_counter_ns()
        for f in chunk:
            estimate_from(f, 0.05, 0.30)
        t2 = time.perf_counter_ns()
        ekf.append((t1 - t0) / _BATCH / 1e3)
        truth.append((t2 - t1) / _BATCH / 1e3)
    e, t = statistics.median(ekf), statistics.median(truth)
    return {"estimator_update_us": e, "truth_estimate_us": t, "estimator_added_us": e - t}


def _rtf(ekf: int) -> float:
    sim = Simulation(sensors="noisy", params={"EKF_EN": ekf}, seed=2, log_rate_hz=10)
    sim.run_for(3.0)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(1.0)
    t0 = time.perf_counter()
    sim.run_for(_RTF_SIM_S)
    return _RTF_SIM_S / (time.perf_counter() - t0)


def bench_closed_loop_ekf() -> dict[str, float]:
    """Best of three interleaved runs of each."""
    off, on = 0.0, 0.0
    for _ in range(3):
        off = max(off, _rtf(0))
        on = max(on, _rtf(1))
    return {
        "closed_loop_rtf_ekf0": off,
        "closed_loop_rtf_ekf1": on,
        "closed_loop_rtf_ekf_ratio": on / off,
    }


BENCHMARKS = {
    "estimator_update": bench_estimator_update,
    "closed_loop_ekf": bench_closed_loop_ekf,
}
