"""Benchmarks of the in-flight payload estimator (docs/payload_estimation.md 7).

Figures: ``payload_estimator_step_us`` (median cost of one ``PayloadEstimator.step`` on a hover
frame: the per-tick integration plus, every 50th tick, the closing of a window and the three RLS
updates), ``payload_estimator_tick_us`` (the whole per-tick share of the firmware,
``FirmwareCore.update_payload_estimate``: gating, step, the blend check),
``firmware_update_pld_off_us`` and ``firmware_update_pld_on_us`` (one whole 500 Hz firmware
update in hover with PLD_EST_MODE 0 and 2, same frame) and their difference
``payload_estimator_added_us``.
"""

from __future__ import annotations

from hgar_fc import Simulation
from tools.benchmarks.firmware import update_us
from tools.benchmarks.timing import median_us_per_call

_UPDATES = 2000


def _hovering(mode: int) -> Simulation:
    sim = Simulation(payload_kg=0.2, believed_payload_kg=0.0, params={"PLD_EST_MODE": mode})
    sim.start_hover(10.0)
    sim.run_for(3.0)  # estimate converged and applied
    return sim


def bench_payload_estimator_step() -> dict[str, float]:
    """``PayloadEstimator.step`` alone, time advancing 2 ms per call."""
    sim = _hovering(2)
    pe = sim.firmware._core.payload_estimator  # the part measured, on its live state
    vehicle = sim.vehicle
    frame = vehicle.sensors.sample(vehicle.state, sim.firmware.t_us)
    est = sim.firmware.status.estimate
    assert est is not None
    omegas, quat, vel_d, rates = frame.rotor_omega_rad_s, est.quat_wxyz, 0.0, est.omega_frd_rad_s
    clock = [sim.t_s]

    def batch(n: int) -> None:
        t = clock[0]
        step = pe.step
        for _ in range(n):
            t += 0.002
            step(t, omegas, quat, vel_d, rates)
        clock[0] = t

    median, _ = median_us_per_call(batch, _UPDATES)
    core = sim.firmware._core

    def ticks(n: int) -> None:
        t = clock[0]
        tick = core.update_payload_estimate
        for _ in range(n):
            t += 0.002
            tick(t, 0.002, frame)
        clock[0] = t

    tick_median, _ = median_us_per_call(ticks, _UPDATES)
    return {"payload_estimator_step_us": median, "payload_estimator_tick_us": tick_median}


def _update_us(mode: int) -> float:
    median, _ = update_us(_hovering(mode))
    return median


def bench_firmware_update_pld() -> dict[str, float]:
    """A whole firmware update with the estimator off and on (estimate and use)."""
    off, on = _update_us(0), _update_us(2)
    return {
        "firmware_update_pld_off_us": off,
        "firmware_update_pld_on_us": on,
        "payload_estimator_added_us": on - off,
    }


BENCHMARKS = {
    "payload_estimator_step": bench_payload_estimator_step,
    "firmware_update_pld": bench_firmware_update_pld,
}
