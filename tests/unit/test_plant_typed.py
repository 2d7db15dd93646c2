"""The typed plant kernel against its specification, ``Plant.step`` (docs/performance.md 4).

``hgar_fc.sim.plant_typed`` performs the Python step's floating-point operations in the same
order on C doubles, so the two must agree bit for bit: every float of the resulting
``PlantState`` is compared by its bits (``float.hex``, so -0.0 differs from 0.0), every flag by
value, over random states, commands, winds and ``SIM_*`` configurations (hypothesis), and over
named cases that each check they exercise what they are named after (touchdown, lift-off,
driving, arms moving, a jammed arm, rotor saturation and NaN commands, rotor lag, battery sag,
the battery cut, a payload change).

The typed module is loaded from the kernel cache whatever path this process runs (on the
pure-Python path ``Plant.step`` is then the pure-Python source itself); without a built cache
the tests skip, and fail instead when ``HGAR_FC_KERNEL=compiled`` asked for the compiled path.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hgar_fc import airframe as af
from hgar_fc import kernel
from hgar_fc.airframe import hover_rotor_speeds
from hgar_fc.frames import level_quat
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState
from tests.unit.typed_kernel_helpers import bits, load_or_skip

MODULE = "hgar_fc.sim.plant_typed"
OMEGA_MAX = af.HGAR.rotor.omega_max_rad_s
BETA_LOCK = af.ARM.beta_lock_rad
HOVER = hover_rotor_speeds(0.0)


@pytest.fixture(scope="module")
def typed():
    return load_or_skip(MODULE, "plant")


def assert_same_state(spec: PlantState, typed_state: PlantState) -> None:
    assert type(typed_state) is PlantState
    for field in dataclasses.fields(PlantState):
        a, b = getattr(spec, field.name), getattr(typed_state, field.name)
        assert bits(a) == bits(b), f"{field.name}: {a!r} (spec) vs {b!r} (typed)"


def _both(typed, plant: Plant, state: PlantState, cmd, dt_s=1e-3, wind=(0.0, 0.0, 0.0), n=1):
    """Advance ``n`` steps on each path from ``state``, comparing after every step; returns the
    states of the spec."""
    stepper = typed.PlantKernel(plant, Plant.step)
    spec, fast = state, state
    history = [state]
    for _ in range(n):
        spec = Plant.step(plant, spec, cmd, dt_s, wind)
        fast = stepper.step(fast, cmd, dt_s, wind)
        assert_same_state(spec, fast)
        history.append(spec)
    return history


def _cmd(
    rotors=HOVER, pins=(True,) * 4, torque=(0.0, 0.0), brake=True, gripper=True
) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(rotors),
        arm_lock_engaged=tuple(pins),
        wheel_torque_n_m=tuple(torque),
        wheel_brake=brake,
        gripper_closed=gripper,
    )


def _flying(plant: Plant, **changes) -> PlantState:
    base = dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0.0, 0.0, -5.0))
    return dataclasses.replace(base, **changes)


# ---------------------------------------------------------------------- named cases


def test_hover_with_drag_and_wind(typed) -> None:
    plant = Plant(PlantConfig.default())
    history = _both(typed, plant, _flying(plant), _cmd(), wind=(2.0, -1.0, 0.3), n=200)
    assert history[-1].pos_ned_m != history[0].pos_ned_m


def test_touchdown_latches_a_hard_landing(typed) -> None:
    plant = Plant(PlantConfig.default())
    state = _flying(plant, pos_ned_m=(1.0, 2.0, -0.01), vel_ned_m_s=(0.3, 0.1, 2.0))
    history = _both(typed, plant, state, _cmd(rotors=(0.0,) * 4), n=20)
    assert history[-1].landed and history[-1].hard_landing


def test_lift_off_from_the_wheels(typed) -> None:
    plant = Plant(PlantConfig.default())
    state = dataclasses.replace(
        plant.initial_state("air", yaw_rad=0.7), ground_speed_m_s=0.2, ground_yaw_rate_rad_s=0.1
    )
    history = _both(typed, plant, state, _cmd(rotors=(0.9 * OMEGA_MAX,) * 4), n=50)
    assert state.landed and not history[-1].landed


def test_driving_with_torque_limits_and_wind(typed) -> None:
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.2}))
    state = plant.initial_state("ground", yaw_rad=3.1)
    cmd = _cmd(rotors=(30.0,) * 4, torque=(2.0, -0.3), brake=False)
    history = _both(typed, plant, state, cmd, wind=(3.0, 1.0, 0.0), n=3000)
    assert history[-1].landed and history[-1].ground_speed_m_s != 0.0
    # the yaw wrapped through +-pi while turning
    yaws = [s.euler_rad[2] for s in history]
    assert max(yaws) > 3.0 and min(yaws) < -3.0


def test_wheel_speed_limit_and_nan_torque(typed) -> None:
    plant = Plant(PlantConfig.default())
    state = dataclasses.replace(plant.initial_state("ground"), ground_speed_m_s=2.0)
    cmd = _cmd(rotors=(0.0,) * 4, torque=(0.6, math.nan), brake=False)
    history = _both(typed, plant, state, cmd, n=50)
    w_max = af.HGAR.ground.wheel_speed_max_rad_s
    assert max(abs(w) for s in history[1:] for w in s.wheel_omega_rad_s) == pytest.approx(w_max)


def test_arms_fall_open_and_fold_under_thrust_and_lock(typed) -> None:
    plant = Plant(PlantConfig.default())
    state = plant.initial_state("ground")
    released = _cmd(rotors=(0.0,) * 4, pins=(False,) * 4)
    history = _both(typed, plant, state, released, n=600)
    angles = {b for s in history for b in s.arm_angle_rad}
    assert len(angles) > 100  # the arms moved, not only sat on a stop
    near_flat = dataclasses.replace(
        history[-1], arm_angle_rad=(0.01,) * 4, arm_rate_rad_s=(-2.0, -1.0, -0.5, -3.0)
    )
    history = _both(typed, plant, near_flat, released, n=20)
    assert history[-1].arm_angle_rad == (0.0,) * 4  # on the inelastic stop
    fold = _cmd(rotors=(0.6 * OMEGA_MAX,) * 4, pins=(True, False, True, False))
    history = _both(typed, plant, history[-1], fold, n=600)
    assert history[-1].arm_angle_rad[1] > 0.0


def test_jammed_arm_and_failed_rotor_with_lag(typed) -> None:
    plant = Plant(
        PlantConfig.from_params({"SIM_ARM_JAM": 2, "SIM_MOT_FAIL": 3, "SIM_MOTOR_TAU_S": 0.03})
    )
    state = dataclasses.replace(
        plant.initial_state("ground"), arm_angle_rad=(1.0, 0.8, 0.5, 0.2), arm_locked=(False,) * 4
    )
    cmd = _cmd(rotors=(0.5 * OMEGA_MAX,) * 4, pins=(False, True, False, True))
    history = _both(typed, plant, state, cmd, n=300)
    assert all(s.arm_angle_rad[1] == 0.8 for s in history)
    assert history[-1].rotor_omega_rad_s[2] < history[0].rotor_omega_rad_s[2] + 1.0


def test_rotor_saturation_and_bad_commands(typed) -> None:
    plant = Plant(PlantConfig.default())
    cmd = _cmd(rotors=(2.0 * OMEGA_MAX, math.nan, -5.0, math.inf))
    history = _both(typed, plant, _flying(plant), cmd, n=30)
    assert history[-1].rotor_omega_rad_s == (OMEGA_MAX, 0.0, 0.0, OMEGA_MAX)


def test_battery_sag_near_empty_and_the_cut(typed) -> None:
    plant = Plant(PlantConfig.from_params({"SIM_BAT_SOC0": 0.02, "SIM_BAT_CAP_AH": 0.1}))
    cmd = _cmd(rotors=(OMEGA_MAX,) * 4)
    history = _both(typed, plant, _flying(plant, battery_soc=0.0001), cmd, n=200)
    assert history[-1].battery_soc == 0.0
    assert history[-1].voltage_v < plant.battery_model.open_circuit_voltage_v(0.0) - 1.0
    cut = Plant(PlantConfig.from_params({"SIM_BAT_FAIL": 3, "SIM_MOTOR_TAU_S": 0.05}))
    history = _both(typed, cut, _flying(cut, rotor_omega_rad_s=HOVER), cmd, n=50)
    assert history[-1].voltage_v == 0.0 and history[-1].rotor_omega_rad_s[0] < HOVER[0]


def test_payload_pick_up_and_release_shift_the_cg(typed) -> None:
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.2}))
    tilted = (0.96, 0.2, -0.15, 0.1)
    norm = math.sqrt(sum(q * q for q in tilted))
    state = _flying(plant, quat_wxyz=tuple(q / norm for q in tilted), payload_kg=0.0)
    history = _both(typed, plant, state, _cmd(), n=5)
    assert history[1].payload_kg == plant.config.payload_kg > 0.0
    _both(typed, plant, history[-1], _cmd(gripper=False), n=5)
    landed = plant.initial_state("ground")
    _both(typed, plant, dataclasses.replace(landed, payload_kg=0.0), _cmd(), n=3)


def test_reconfigure_reaches_the_typed_step(typed) -> None:
    plant = Plant(PlantConfig.default())
    stepper = typed.PlantKernel(plant, Plant.step)
    plant.reconfigure(PlantConfig.from_params({"SIM_DRAG_EN": 0, "SIM_MOTOR_TAU_S": 0.02}))
    stepper.sync()
    state = _flying(plant, vel_ned_m_s=(3.0, 0.0, 0.0))
    assert_same_state(Plant.step(plant, state, _cmd()), stepper.step(state, _cmd()))


def test_an_index_outside_the_table_runs_the_spec(typed) -> None:
    plant = Plant(dataclasses.replace(PlantConfig.default(), motor_fail=-1))
    _both(typed, plant, _flying(plant), _cmd(), n=3)


def test_bad_step_is_refused_the_same_way(typed) -> None:
    plant = Plant(PlantConfig.default())
    stepper = typed.PlantKernel(plant, Plant.step)
    state = _flying(plant)
    for dt in (0.0, -1e-3, math.nan, math.inf):
        with pytest.raises(ValueError) as spec_error:
            Plant.step(plant, state, _cmd(), dt)
        with pytest.raises(ValueError) as typed_error:
            stepper.step(state, _cmd(), dt)
        assert str(spec_error.value) == str(typed_error.value)


def test_a_compiled_path_plant_steps_with_the_typed_kernel() -> None:
    plant = Plant(PlantConfig.default())
    assert plant.typed == (kernel.active() == "compiled")
    if plant.typed:
        state = _flying(plant)
        assert_same_state(Plant.step(plant, state, _cmd()), plant.step(state, _cmd()))


def test_a_copied_plant_steps_with_its_own_configuration() -> None:
    plant = Plant(PlantConfig.default())
    copied = copy.deepcopy(plant)
    copied.reconfigure(PlantConfig.from_params({"SIM_MOTOR_TAU_S": 0.05, "SIM_DRAG_EN": 0}))
    state = _flying(plant, vel_ned_m_s=(2.0, 0.0, 0.0), rotor_omega_rad_s=(0.0,) * 4)
    assert copied.typed == plant.typed
    assert_same_state(Plant.step(copied, state, _cmd()), copied.step(state, _cmd()))
    assert_same_state(Plant.step(plant, state, _cmd()), plant.step(state, _cmd()))


# ---------------------------------------------------------------------- random states

_CONFIGS = {
    "SIM_PAYLOAD_KG": st.sampled_from([0.0, 0.25]),
    "SIM_MOTOR_TAU_S": st.sampled_from([0.0, 0.03]),
    "SIM_DRAG_EN": st.sampled_from([0, 1]),
    "SIM_MOT_FAIL": st.integers(0, 4),
    "SIM_ARM_JAM": st.integers(0, 4),
    "SIM_BAT_FAIL": st.integers(0, 3),
    "SIM_ARM_J_SCL": st.sampled_from([1.0, 1.3]),
}
_PLANTS: dict[tuple, Plant] = {}


def _plant(params: dict) -> Plant:
    key = tuple(sorted(params.items()))
    if key not in _PLANTS:
        _PLANTS[key] = Plant(PlantConfig.from_params(params))
    return _PLANTS[key]


finite = st.floats(-3.0, 3.0, allow_nan=False)
angle = st.one_of(
    st.sampled_from([0.0, BETA_LOCK, 0.5 * math.pi, 0.004, BETA_LOCK - 0.004]),
    st.floats(-0.01, BETA_LOCK + 0.01),
)
rotor = st.one_of(
    st.floats(-10.0, 1.2 * OMEGA_MAX, allow_nan=False),
    st.sampled_from([math.nan, math.inf, OMEGA_MAX, 0.0]),
    st.sampled_from(HOVER),
)


@st.composite
def scenarios(draw):
    params = draw(st.fixed_dictionaries(_CONFIGS))
    plant = _plant(params)
    landed = draw(st.booleans())
    if landed:
        quat = level_quat(draw(st.floats(-math.pi, math.pi)))
        pos = (draw(finite), draw(finite), 0.0)
    else:
        raw = [draw(st.floats(-1.0, 1.0)) for _ in range(4)]
        norm = math.sqrt(sum(q * q for q in raw))
        quat = tuple(q / norm for q in raw) if norm > 0.1 else (1.0, 0.0, 0.0, 0.0)
        pos = (draw(finite), draw(finite), draw(st.floats(-2.0, 0.01)))
    state = dataclasses.replace(
        plant.initial_state("air"),
        t_s=draw(st.floats(0.0, 100.0)),
        pos_ned_m=pos,
        vel_ned_m_s=(draw(finite), draw(finite), draw(finite)),
        quat_wxyz=quat,
        omega_frd_rad_s=(draw(finite), draw(finite), draw(finite)),
        rotor_omega_rad_s=tuple(draw(st.floats(0.0, OMEGA_MAX)) for _ in range(4)),
        arm_angle_rad=tuple(draw(angle) for _ in range(4)),
        arm_rate_rad_s=tuple(draw(st.floats(-5.0, 5.0)) for _ in range(4)),
        landed=landed,
        ground_speed_m_s=draw(finite) if landed else 0.0,
        ground_yaw_rate_rad_s=draw(finite) if landed else 0.0,
        wheel_angle_rad=(draw(finite), draw(finite)),
        battery_soc=draw(st.floats(0.0, 1.0)),
        consumed_ah=draw(st.floats(0.0, 5.0)),
        payload_kg=draw(st.sampled_from([0.0, 0.25])),
    )
    cmd = ActuatorCommand(
        rotor_omega_rad_s=tuple(draw(rotor) for _ in range(4)),
        arm_lock_engaged=tuple(draw(st.booleans()) for _ in range(4)),
        wheel_torque_n_m=(draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0))),
        wheel_brake=draw(st.booleans()),
        gripper_closed=draw(st.booleans()),
    )
    wind = draw(st.one_of(st.just((0.0, 0.0, 0.0)), st.tuples(finite, finite, finite)))
    dt = draw(st.sampled_from([1e-3, 5e-4, 2e-3]))
    return plant, state, cmd, wind, dt


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_random_states_agree_bit_for_bit(typed, scenario) -> None:
    plant, state, cmd, wind, dt = scenario
    _both(typed, plant, state, cmd, dt, wind, n=4)
