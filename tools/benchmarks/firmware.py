"""Benchmarks of the firmware and of the in-process closed loop.

Figures: ``firmware_update_us`` (median cost of one 500 Hz fast-loop update in hover flight: mode,
references, altitude/position/attitude laws and mixer, health bookkeeping) and ``closed_loop_rtf``
(simulated seconds per wall second of ``Simulation``: 1 kHz RK4 physics, sensor sampling and the
500 Hz firmware, flying a goto, as fast as possible).
"""

from __future__ import annotations

import time

from hgar_fc import Simulation
from tools.benchmarks.timing import median_us_per_call

_UPDATES = 2000
_RTF_SIM_S = 10.0


def _flying() -> Simulation:
    sim = Simulation(log_rate_hz=10)
    sim.start_hover(10.0)
    sim.goto(5.0, 2.0, 12.0)
    sim.run_for(1.0)
    return sim


def update_us(sim: Simulation) -> tuple[float, float]:
    """(median, minimum) microseconds of one ``firmware.update`` of ``sim`` on its live sensor
    frame, time advancing 2 ms per call."""
    fw = sim.firmware
    vehicle = sim.vehicle
    frame = vehicle.sensors.sample(vehicle.state, fw.t_us)
    clock = [fw.t_us]

    def batch(n: int) -> None:
        t = clock[0]
        update = fw.update
        for _ in range(n):
            t += 2000
            update(frame, t)
        clock[0] = t

    return median_us_per_call(batch, _UPDATES)


def bench_firmware_update() -> dict[str, float]:
    """One firmware.update on a live hover sensor frame, time advancing 2 ms per call."""
    median, minimum = update_us(_flying())
    return {"firmware_update_us": median, "firmware_update_min_us": minimum}


def bench_closed_loop() -> dict[str, float]:
    """Real-time factor of the in-process closed loop (best of three runs)."""
    best = 0.0
    for _ in range(3):
        sim = _flying()
        t0 = time.perf_counter()
        sim.run_for(_RTF_SIM_S)
        best = max(best, _RTF_SIM_S / (time.perf_counter() - t0))
    return {"closed_loop_rtf": best}


BENCHMARKS = {
    "firmware_update": bench_firmware_update,
    "closed_loop": bench_closed_loop,
}
