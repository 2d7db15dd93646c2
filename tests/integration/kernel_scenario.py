"""The 60 s closed-loop scenario of the kernel equivalence test, one fresh interpreter per path.

``python -m tests.integration.kernel_scenario`` prints one JSON object: the kernel path that ran,
where the plant module was loaded from, and the full state every 0.25 s of vehicle time -- every
float of the true ``PlantState`` and of the firmware's telemetry snapshot (its estimate), plus the
discrete facts (landed, configuration, mode), and whether the plant and the sensors ran their
typed kernels (for the flight controller: how many updates its kernel computed and how many it
handed back to the Python spec). The run uses everything the kernel compiles: noisy
sensors and the estimator (EKF_EN = 1), wind with turbulence and drag, the ground model, the
arms unfolding under rotor thrust, lift-off, flight and a touchdown.
"""

from __future__ import annotations

import dataclasses
import json
import sys

SCENARIO_S = 60.0
SAMPLE_EVERY_S = 0.25
PARAMS = {"SIM_WIND_SPD": 2.0, "SIM_WIND_DIR": 30.0, "SIM_WIND_TURB": 0.5}


def _floats(value: object) -> list[float]:
    if isinstance(value, bool | int) or value is None:
        return []
    if isinstance(value, float):
        return [value]
    if isinstance(value, tuple | list):
        return [f for v in value for f in _floats(v)]
    return []


def run() -> dict[str, object]:
    from hgar_fc import CommandRefusedError, Simulation, kernel
    from hgar_fc.sim import plant

    sim = Simulation(configuration="ground", sensors="noisy", seed=7, params=PARAMS)
    # the test reaches past the facade on purpose: it asks which code flew the vehicle
    flight = sim.firmware._core.flight
    samples: list[dict[str, object]] = []
    next_sample = [0.0]

    def sample() -> None:
        while sim.t_s + 1e-9 >= next_sample[0]:
            truth = sim.vehicle.state
            snap = sim.firmware.snapshot()
            floats = [
                f
                for field in dataclasses.fields(truth)
                for f in _floats(getattr(truth, field.name))
            ]
            floats += [f for value in snap for f in _floats(value)]
            st = sim.state
            samples.append(
                {
                    "t_s": sim.t_s,
                    "floats": floats,
                    "facts": [st.landed, st.configuration, st.mode, st.armed, st.hard_landing],
                }
            )
            next_sample[0] += SAMPLE_EVERY_S

    def run_until(predicate, timeout_s: float) -> None:
        end = sim.t_s + timeout_s
        while not predicate(sim.state) and sim.t_s < end:
            sim.run_for(0.05)
            sample()

    def when_accepted(command) -> None:
        """Send ``command`` until accepted: the vehicle refuses while a state must end first
        (the estimator converging, the wheels still driven)."""
        for _ in range(300):
            try:
                command()
                return
            except CommandRefusedError:
                sim.run_for(0.1)
                sample()
        raise RuntimeError("the scenario's command was never accepted")

    sample()
    when_accepted(sim.arm)
    when_accepted(lambda: sim.transform("air"))
    run_until(lambda s: s.configuration == "air", 10.0)
    sim.takeoff(3.0)
    run_until(lambda s: s.mode == "Hold" and not s.landed, 15.0)
    sim.goto(8.0, 3.0, 3.0)
    run_until(lambda s: abs(s.pos_ned_m[0] - 8.0) < 0.2, 12.0)
    sim.land()
    run_until(lambda s: False, SCENARIO_S - sim.t_s)
    return {
        "kernel": kernel.active(),
        "plant_module": plant.__file__,
        "plant_typed": sim.vehicle.plant.typed,
        "sensors_typed": sim.vehicle.sensors.typed,
        "flight_typed": flight.typed,
        "flight_typed_updates": flight._typed.updates if flight.typed else 0,
        "flight_handed_back": flight._typed.handed_back if flight.typed else 0,
        "flew": any(not s["facts"][0] for s in samples),
        "touched_down": samples[-1]["facts"][0],
        "samples": samples,
    }


if __name__ == "__main__":
    json.dump(run(), sys.stdout)
