"""The typed sensor kernel against its specification, ``Sensors.sample`` (docs/performance.md 4).

Two ``Sensors`` with the same seed (so the same turn-on biases and the same noise stream) sample
the same sequence of plant states, one with ``Sensors.sample`` (the spec), one with
``sensors_typed.SensorKernel``; every float of every frame must have the same bits
(``float.hex``), every other field the same value. The states come from random draws
(hypothesis) and from a flight of the plant; the configurations cover noise on and off, the GPS
rate and latency, the GPS failure, the ideal state off, the battery faults, the manipulator
fault, a reconfiguration between samples and an altitude above the ISA troposphere.

Loaded from the kernel cache whatever path this process runs; skips without a built cache, and
fails instead under ``HGAR_FC_KERNEL=compiled``.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hgar_fc import kernel
from hgar_fc.airframe import hover_rotor_speeds
from hgar_fc.interfaces import ActuatorCommand, SensorFrame
from hgar_fc.sim import Plant, PlantConfig, PlantState, Sensors
from tests.unit.typed_kernel_helpers import bits, load_or_skip

MODULE = "hgar_fc.sim.sensors_typed"
ORIGIN = (47.397742, 8.545594, 488.0)


@pytest.fixture(scope="module")
def typed():
    return load_or_skip(MODULE, "sensor")


class Pair:
    """The spec and the typed kernel, each on its own ``Sensors`` with the same seed."""

    def __init__(self, typed, config: PlantConfig, seed: int = 3) -> None:
        self.spec = Sensors(config, *ORIGIN, np.random.default_rng(seed))
        self.fast = Sensors(config, *ORIGIN, np.random.default_rng(seed))
        self.kernel = typed.SensorKernel(self.fast)

    def reconfigure(self, config: PlantConfig) -> None:
        self.spec.reconfigure(config)
        self.fast.reconfigure(config)

    def sample(self, state: PlantState, t_us: int) -> SensorFrame:
        # each side its own copy: PlantState caches its Euler angles at the first read, and the
        # kernel computes them itself (in C) only when the cache is empty
        own = dataclasses.replace(state)
        a = Sensors.sample(self.spec, state, t_us)
        b = self.kernel.sample(own, t_us)
        assert type(b) is SensorFrame
        assert bits(a) == bits(b), f"t_us = {t_us}:\n{a}\n{b}"
        if b.ideal is not None:
            assert own._euler_rad is b.ideal.euler_rad  # computed once, kept in the state
        return a


def _flight(n: int) -> list[PlantState]:
    """Plant states of a climb with the arms unfolding and wheels turning."""
    plant = Plant(PlantConfig.default())
    state = dataclasses.replace(
        plant.initial_state("air"), landed=False, pos_ned_m=(1.0, -2.0, -3.0)
    )
    cmd = ActuatorCommand(
        rotor_omega_rad_s=tuple(1.03 * w for w in hover_rotor_speeds(0.0)),
        arm_lock_engaged=(True,) * 4,
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )
    states = []
    for _ in range(n):
        state = plant.step(state, cmd)
        states.append(state)
    return states


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"SIM_NOISE_EN": 1},
        {"SIM_NOISE_EN": 1, "SIM_GPS_HZ": 10, "SIM_GPS_DELAY_MS": 120, "SIM_IDEAL_EN": 0},
        {"SIM_NOISE_EN": 1, "SIM_GPS_FAIL": 1, "SIM_MANIP_FAULT": 1},
        {"SIM_BAT_FAIL": 1},
        {"SIM_BAT_FAIL": 2, "SIM_NOISE_EN": 1},
        {"SIM_BAT_FAIL": 3, "SIM_PAYLOAD_KG": 0.2},
    ],
    ids=["default", "noise", "slow-gps", "gps-fail", "bat-off", "bat-stuck", "bat-cut"],
)
def test_a_flight_samples_the_same(typed, params) -> None:
    pair = Pair(typed, PlantConfig.from_params(params))
    frames = [pair.sample(s, 1000 * (i + 1)) for i, s in enumerate(_flight(600))]
    assert frames[-1].baro.alt_amsl_m != frames[0].baro.alt_amsl_m  # the vehicle climbed


def test_reconfigure_between_samples(typed) -> None:
    pair = Pair(typed, PlantConfig.default())
    states = _flight(300)
    for i, state in enumerate(states):
        if i == 100:
            pair.reconfigure(PlantConfig.from_params({"SIM_NOISE_EN": 1, "SIM_BAT_FAIL": 2}))
        if i == 200:
            pair.reconfigure(PlantConfig.from_params({"SIM_NOISE_EN": 1, "SIM_GPS_FAIL": 1}))
        pair.sample(state, 2000 * i)


def test_above_the_troposphere(typed) -> None:
    """Where the ISA base goes negative the typed kernel hands the pressure to the spec."""
    pair = Pair(typed, PlantConfig.default())
    high = dataclasses.replace(_flight(1)[0], pos_ned_m=(0.0, 0.0, -60_000.0))
    frame = pair.sample(high, 1000)
    assert frame.baro.alt_amsl_m > 44_330.0  # 1 - L h / T0 < 0


def test_a_compiled_path_sensors_sample_with_the_typed_kernel() -> None:
    sensors = Sensors(PlantConfig.default(), *ORIGIN, np.random.default_rng(0))
    assert sensors.typed == (kernel.active() == "compiled")


def test_a_copy_samples_from_its_own_generator_and_receiver() -> None:
    config = PlantConfig.from_params({"SIM_NOISE_EN": 1, "SIM_GPS_HZ": 50})
    sensors = Sensors(config, *ORIGIN, np.random.default_rng(5))
    copied = copy.deepcopy(sensors)
    assert copied.typed == sensors.typed
    states = _flight(40)
    # interleaved: a copy bound to the original would advance the original's noise stream
    for i, state in enumerate(states):
        a = sensors.sample(state, 1000 * i)
        b = copied.sample(state, 1000 * i)
        assert bits(a) == bits(b)


finite = st.floats(-50.0, 50.0, allow_nan=False)


@st.composite
def sequences(draw):
    params = {
        "SIM_NOISE_EN": draw(st.sampled_from([0, 1])),
        "SIM_IDEAL_EN": draw(st.sampled_from([0, 1])),
        "SIM_GPS_FAIL": draw(st.sampled_from([0, 1])),
        "SIM_BAT_FAIL": draw(st.integers(0, 3)),
        "SIM_ENC_BIAS": draw(st.sampled_from([0.0, 0.01])),
    }
    base = Plant(PlantConfig.default()).initial_state("air")
    states = []
    for _ in range(draw(st.integers(1, 6))):
        raw = [draw(st.floats(-1.0, 1.0)) for _ in range(4)]
        norm = math.sqrt(sum(q * q for q in raw))
        quat = tuple(q / norm for q in raw) if norm > 0.1 else (1.0, 0.0, 0.0, 0.0)
        states.append(
            dataclasses.replace(
                base,
                pos_ned_m=(draw(finite), draw(finite), draw(st.floats(-3000.0, 0.0))),
                vel_ned_m_s=(draw(finite), draw(finite), draw(finite)),
                quat_wxyz=quat,
                omega_frd_rad_s=(draw(finite), draw(finite), draw(finite)),
                arm_angle_rad=tuple(draw(st.floats(0.0, 1.5)) for _ in range(4)),
                wheel_omega_rad_s=(draw(finite), draw(finite)),
                specific_force_frd_m_s2=(draw(finite), draw(finite), draw(finite)),
                landed=draw(st.booleans()),
                gripper_closed=draw(st.booleans()),
                payload_kg=draw(st.sampled_from([0.0, 0.1])),
                voltage_v=draw(st.floats(0.0, 26.0)),
            )
        )
    return params, states, draw(st.integers(0, 2**31))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sequences())
def test_random_states_sample_the_same(typed, sequence) -> None:
    params, states, seed = sequence
    pair = Pair(typed, PlantConfig.from_params(params), seed)
    for i, state in enumerate(states):
        pair.sample(state, 1000 * i + 7)
