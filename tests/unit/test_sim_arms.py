"""Fold mechanism of the plant: eq. 46, inelastic stops, locks, model-error knobs
(docs/model.md 6)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig
from hgar_fc.sim.arms import ArmModel, step_arm

ARM = ArmModel.from_mechanism(af.ARM)
DT = 1e-3
BETA_LOCK = af.ARM.beta_lock_rad
T_MAX = af.THRUST_MAX_N


def _run_arm(model: ArmModel, beta: float, rate: float, pin: bool, thrust: float, seconds: float):
    held = False
    history = []
    for _ in range(round(seconds / DT)):
        beta, rate, held, _ = step_arm(model, beta, rate, pin, (thrust, thrust, thrust), DT)
        history.append((beta, rate))
    return beta, rate, held, history


def test_arm_released_at_lock_angle_falls_to_the_flat_stop_and_stays() -> None:
    beta, rate, held, history = _run_arm(ARM, BETA_LOCK, 0.0, False, 0.0, 3.0)
    assert (beta, rate, held) == (0.0, 0.0, False)
    # before the impact, eq. 46 with no thrust conserves 1/2 J beta'^2 + M_g sin(beta)
    j, mg = ARM.inertia_kg_m2, ARM.gravity_moment_n_m
    e0 = mg * math.sin(BETA_LOCK)
    falling = [(b, r) for b, r in history if b > 0.0]
    assert len(falling) > 100
    for b, r in falling:
        assert 0.5 * j * r * r + mg * math.sin(b) == pytest.approx(e0, rel=1e-9)
    # the impact speed is the closed form sqrt(2 M_g sin(beta_lock) / J), less one step of fall
    assert -falling[-1][1] == pytest.approx(math.sqrt(2.0 * e0 / j), rel=0.02)
    # inelastic: no rebound after the first contact
    first_contact = len(falling)
    assert all(b == 0.0 and r == 0.0 for b, r in history[first_contact:])


@pytest.mark.parametrize("beta_deg", [0.0, 40.0, 70.0])
def test_hold_thrust_holds_the_arm(beta_deg: float) -> None:
    beta0 = math.radians(beta_deg)
    hold = ARM.gravity_moment_n_m * math.cos(beta0) / ARM.l1_m
    assert hold == pytest.approx(af.ARM.hold_thrust_n(beta0))
    beta, rate, _, _ = _run_arm(ARM, beta0, 0.0, False, hold, 2.0)
    assert beta == pytest.approx(beta0, abs=1e-9) and abs(rate) < 1e-9


def test_more_than_hold_thrust_raises_the_arm_off_the_flat_stop() -> None:
    hold = ARM.gravity_moment_n_m / ARM.l1_m
    beta, rate, _, _ = _run_arm(ARM, 0.0, 0.0, False, 1.05 * hold, 0.5)
    assert beta > 0.0 and rate > 0.0
    beta, rate, _, _ = _run_arm(ARM, 0.0, 0.0, False, 0.95 * hold, 0.5)
    assert (beta, rate) == (0.0, 0.0)


@pytest.mark.parametrize("thrust", [0.0, 0.5, T_MAX])
def test_arm_resting_at_90_degrees_never_comes_down(thrust: float) -> None:
    """docs/model.md 6.3: at 90 deg gravity gives no moment and thrust >= 0 only pushes it up."""
    model = dataclasses.replace(ARM, beta_lock_rad=math.pi / 2)
    beta, rate, _, _ = _run_arm(model, math.pi / 2, 0.0, False, thrust, 10.0)
    assert beta == math.pi / 2 and rate == 0.0


def test_arm_at_the_85_degree_stop_can_be_lowered_by_gravity() -> None:
    beta, _, _, _ = _run_arm(ARM, BETA_LOCK, 0.0, False, 0.0, 0.1)
    assert beta < BETA_LOCK - math.radians(0.5)


@pytest.mark.parametrize("beta0", [0.0, BETA_LOCK])
@pytest.mark.parametrize("thrust", [0.0, T_MAX])
def test_locks_hold_against_thrust(beta0: float, thrust: float) -> None:
    beta, rate, held, _ = _run_arm(ARM, beta0, 0.0, True, thrust, 1.0)
    assert (beta, rate, held) == (beta0, 0.0, True)


def test_pin_away_from_a_stop_holds_nothing_until_the_arm_is_seated() -> None:
    beta0 = math.radians(40.0)
    beta, rate, held, _ = step_arm(ARM, beta0, 0.0, True, (0.0, 0.0, 0.0), DT)
    assert not held and beta < beta0 and rate < 0.0
    beta, rate, held, _ = _run_arm(ARM, beta0, 0.0, True, 0.0, 2.0)
    assert held and rate == 0.0 and 0.0 <= beta <= af.ARM.seat_tolerance_rad


def test_model_error_scales_change_the_true_arm() -> None:
    heavy = Plant(PlantConfig.from_params({"SIM_ARM_J_SCL": 1.2, "SIM_ARM_MG_SCL": 1.2}))
    model = heavy.arm_model
    assert model.inertia_kg_m2 == pytest.approx(1.2 * af.ARM.inertia_kg_m2)
    assert model.gravity_moment_n_m == pytest.approx(1.2 * af.ARM.gravity_moment_n_m)
    beta0 = math.radians(40.0)
    nominal_hold = af.ARM.hold_thrust_n(beta0)
    a_nominal = ARM.acceleration(BETA_LOCK, 0.0)
    only_j = ArmModel.from_mechanism(af.ARM, inertia_scale=1.2)
    only_mg = ArmModel.from_mechanism(af.ARM, gravity_scale=1.2)
    assert only_j.acceleration(BETA_LOCK, 0.0) == pytest.approx(a_nominal / 1.2)
    assert only_mg.acceleration(BETA_LOCK, 0.0) == pytest.approx(a_nominal * 1.2)
    # the hold thrust the firmware computes from the airframe no longer holds the heavier arm
    beta, _, _, _ = _run_arm(model, beta0, 0.0, False, nominal_hold, 0.5)
    assert beta < beta0 - math.radians(1.0)
    true_hold = model.gravity_moment_n_m * math.cos(beta0) / model.l1_m  # 1.2 as a float32
    assert true_hold == pytest.approx(1.2 * nominal_hold)
    beta, _, _, _ = _run_arm(model, beta0, 0.0, False, true_hold, 0.5)
    assert beta == pytest.approx(beta0, abs=1e-9)


def test_plant_moves_only_the_unlocked_arm_whose_rotor_pushes() -> None:
    plant = Plant(PlantConfig.default())
    s = plant.initial_state("air")
    thrust = 1.3 * af.ARM.hold_thrust_n(0.0)
    omega = math.sqrt(thrust / af.TABLE_I_ROTOR.k_t_n_s2)
    cmd = ActuatorCommand(
        rotor_omega_rad_s=(0.0, omega, 0.0, omega),
        arm_lock_engaged=(True, False, False, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )
    for _ in range(300):
        s = plant.step(s, cmd)
    beta = s.arm_angle_rad
    assert beta[0] == 0.0 and beta[2] == 0.0  # no thrust: rests on the flat stop
    assert beta[1] > math.radians(1.0)  # unlocked and pushed: rises
    assert beta[3] == 0.0  # pushed but locked
    assert s.arm_locked == (True, False, False, True)
    assert s.landed  # 2 x 2.6 N lifts nothing


def test_plant_arm_reaches_the_closed_form_fold_rate() -> None:
    """Constant thrust from the flat stop: J beta'' = T L1 - M_g cos(beta), energy closed form."""
    plant = Plant(PlantConfig.default())
    s = plant.initial_state("air")
    thrust = 2.0 * af.ARM.hold_thrust_n(0.0)
    omega = math.sqrt(thrust / af.TABLE_I_ROTOR.k_t_n_s2)
    cmd = ActuatorCommand(
        rotor_omega_rad_s=(omega, 0.0, omega, 0.0),
        arm_lock_engaged=(False, True, False, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )
    j, mg, l1 = ARM.inertia_kg_m2, ARM.gravity_moment_n_m, ARM.l1_m
    for _ in range(200):
        s = plant.step(s, cmd)
        b, r = s.arm_angle_rad[0], s.arm_rate_rad_s[0]
        if b > 0.0:
            assert 0.5 * j * r * r == pytest.approx(thrust * l1 * b - mg * math.sin(b), rel=1e-8)
    assert s.arm_angle_rad[0] == s.arm_angle_rad[2] > 0.0


def _quintic(t: float, duration: float, q0: float, q1: float) -> tuple[float, float, float]:
    tau = min(max(t / duration, 0.0), 1.0)
    dq = q1 - q0
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    return q0 + dq * s, dq * sd, dq * sdd


def _fold_with_eq47(gains: af.PdGains, true_arm: ArmModel) -> tuple[float, float, float]:
    """Raise 0 -> 85 deg in 2 s with the eq. 47 law on the airframe model at 500 Hz.

    Returns (final angle, max tracking error, max thrust) in degrees, degrees, newtons.
    """
    j, mg, l1 = af.ARM.inertia_kg_m2, af.ARM.gravity_moment_n_m, af.ARM.l1_m
    duration = af.ARM.reference_duration_s
    beta, rate, thrust = 0.0, 0.0, 0.0
    max_err = max_thrust = 0.0
    for k in range(round(duration / DT)):
        t = k * DT
        ref, ref_rate, ref_acc = _quintic(t, duration, 0.0, BETA_LOCK)
        max_err = max(max_err, abs(ref - beta))
        if k % 2 == 0:
            u = ref_acc + gains.kp * (ref - beta) + gains.kd * (ref_rate - rate)
            thrust = min(max((j * u + mg * math.cos(beta)) / l1, 0.0), T_MAX)
            max_thrust = max(max_thrust, thrust)
        beta, rate, _, _ = step_arm(true_arm, beta, rate, False, (thrust,) * 3, DT)
    return math.degrees(beta), math.degrees(max_err), max_thrust


def test_fold_reproduces_the_model_section_8_figures() -> None:
    """docs/model.md 6.3 and 8: exact model, and a +20 % J_arm and M_g error under both gain
    sets."""
    _, err, thrust = _fold_with_eq47(af.PAPER.gains.arm, ARM)
    assert err < 0.15 and thrust == pytest.approx(2.11, abs=0.01)  # no clamping at 0 or T_max
    heavy = ArmModel.from_mechanism(af.ARM, 1.2, 1.2)
    final, _, _ = _fold_with_eq47(af.PAPER.gains.arm, heavy)
    assert final == pytest.approx(70.0, abs=0.5)  # stuck 15 deg short (slow pole 0.41 1/s)
    final, err, _ = _fold_with_eq47(af.DEFAULT.gains.arm, heavy)
    assert final == pytest.approx(84.6, abs=0.1) and err == pytest.approx(4.3, abs=0.1)
