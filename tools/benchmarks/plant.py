"""Benchmarks of the simulated plant: one RK4 step in hover, with lag, driving; sensor sampling.

Figures (microseconds per call, median of batches): ``plant_step_us`` (hover flight, algebraic
rotors, arms locked: the closed-loop case), ``plant_step_lag_us`` (SIM_MOTOR_TAU_S > 0, wrench at
three RK4 nodes), ``plant_ground_step_us`` (driving on the wheels), ``sensors_sample_us``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hgar_fc.airframe import hover_rotor_speeds
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState, Sensors
from tools.benchmarks.timing import median_us_per_call

_STEPS = 5000


def _hover_command() -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=hover_rotor_speeds(0.0),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )


def _hovering(plant: Plant) -> PlantState:
    return dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -10.0))


def _time_steps(plant: Plant, state: PlantState, cmd: ActuatorCommand) -> tuple[float, float]:
    holder = [state]
    step = plant.step

    def batch(n: int) -> None:
        s = holder[0]
        for _ in range(n):
            s = step(s, cmd)
        holder[0] = s

    return median_us_per_call(batch, _STEPS)


def bench_plant_step() -> dict[str, float]:
    """RK4 step cost in hover, with rotor lag, and while driving."""
    plant = Plant(PlantConfig.default())
    hover_us, hover_min_us = _time_steps(plant, _hovering(plant), _hover_command())
    lagged = Plant(PlantConfig.from_params({"SIM_MOTOR_TAU_S": 0.03}))
    lag_us, _ = _time_steps(lagged, _hovering(lagged), _hover_command())
    drive = dataclasses.replace(
        _hover_command(),
        rotor_omega_rad_s=(0.0,) * 4,
        wheel_torque_n_m=(0.02, 0.01),
        wheel_brake=False,
    )
    ground_us, _ = _time_steps(plant, plant.initial_state("ground"), drive)
    return {
        "plant_step_us": hover_us,
        "plant_step_min_us": hover_min_us,
        "plant_step_lag_us": lag_us,
        "plant_ground_step_us": ground_us,
    }


def bench_sensors_sample() -> dict[str, float]:
    """Cost of one SensorFrame, noise off and on."""
    cfg = PlantConfig.default()
    plant = Plant(cfg)
    state = plant.step(_hovering(plant), _hover_command())
    out = {}
    for key, config in (
        ("sensors_sample_us", cfg),
        ("sensors_sample_noise_us", PlantConfig.from_params({"SIM_NOISE_EN": 1})),
    ):
        sensors = Sensors(config, 47.0, 8.0, 400.0, np.random.default_rng(0))
        sample = sensors.sample

        def batch(n: int, sample=sample) -> None:
            for i in range(n):
                sample(state, i)

        out[key], _ = median_us_per_call(batch, _STEPS)
    return out


BENCHMARKS = {
    "plant_step": bench_plant_step,
    "sensors_sample": bench_sensors_sample,
}
