"""Rotor clamp, lag, motor failure and the wrench with folding arms (docs/model.md 2.2, 4, 6.1)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig
from hgar_fc.sim.rotors import ZERO_QUAD, clamp_commands, rotor_geometry, rotor_wrench

OMEGA_MAX = af.TABLE_I_ROTOR.omega_max_rad_s
KT = af.TABLE_I_ROTOR.k_t_n_s2
IR = af.TABLE_I_ROTOR.rotor_inertia_kg_m2


def _cmd(omega) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )


def test_commands_are_clamped_and_bad_values_read_zero() -> None:
    assert clamp_commands((-5.0, math.nan, 500.0, 50.0), OMEGA_MAX, 0) == (
        0.0,
        0.0,
        OMEGA_MAX,
        50.0,
    )
    assert clamp_commands((10.0, 20.0, 30.0, 40.0), OMEGA_MAX, 3) == (10.0, 20.0, 0.0, 40.0)
    assert clamp_commands((math.inf,) * 4, OMEGA_MAX, 0) == (OMEGA_MAX,) * 4


def test_algebraic_rotors_follow_the_command_at_once() -> None:
    plant = Plant(PlantConfig.default())
    s = plant.step(plant.initial_state("air"), _cmd((10.0, 20.0, 30.0, 400.0)))
    assert s.rotor_omega_rad_s == (10.0, 20.0, 30.0, OMEGA_MAX)


def test_first_order_lag_is_exact() -> None:
    tau = 0.05
    plant = Plant(PlantConfig.from_params({"SIM_MOTOR_TAU_S": tau}))
    s = plant.initial_state("air")
    for _ in range(round(tau / 1e-3)):
        s = plant.step(s, _cmd((100.0, 50.0, 0.0, 0.0)))
    tau32 = np.float32(tau).item()  # the parameter is stored as a float32
    expect = 1.0 - math.exp(-s.t_s / tau32)
    assert s.rotor_omega_rad_s[0] == pytest.approx(100.0 * expect, rel=1e-12)
    assert s.rotor_omega_rad_s[1] == pytest.approx(50.0 * expect, rel=1e-12)
    assert s.rotor_omega_rad_s[2:] == (0.0, 0.0)


def test_lagged_spin_up_reacts_on_the_body_yaw() -> None:
    """With lag, -I_r s_i w_i' acts on tau_z: rotor 1 (s = +1) spinning up yaws the body left."""
    tau = 0.05
    plant = Plant(PlantConfig.from_params({"SIM_MOTOR_TAU_S": tau, "SIM_DRAG_EN": 0}))
    tau32 = np.float32(tau).item()
    s0 = dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -50.0))
    dt = 1e-6
    s = plant.step(s0, _cmd((100.0, 0.0, 0.0, 0.0)), dt)
    omega_dot0 = 100.0 / tau32
    tau_body = np.array([0.0, 0.0, -IR * omega_dot0])
    alpha = np.linalg.solve(np.array(af.mass_properties(0.0).inertia_frd_kg_m2), tau_body)
    assert np.array(s.omega_frd_rad_s) / dt == pytest.approx(alpha, rel=1e-3)
    # algebraic rotors have no such reaction
    plain = Plant(PlantConfig.from_params({"SIM_DRAG_EN": 0}))
    s = plain.step(s0, _cmd((1e-3, 0.0, 0.0, 0.0)), dt)
    assert abs(s.omega_frd_rad_s[2]) < 1e-12


def test_motor_failure_parameter_stops_that_rotor() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_MOT_FAIL": 2}))
    s = plant.step(plant.initial_state("air"), _cmd((100.0,) * 4))
    assert s.rotor_omega_rad_s == (100.0, 0.0, 100.0, 100.0)


@pytest.mark.parametrize("payload_kg", [0.0, 0.25])
def test_level_wrench_equals_the_allocation_matrix(payload_kg: float) -> None:
    mp = af.mass_properties(payload_kg)
    geom = rotor_geometry(af.HGAR, mp)
    omega = (90.0, 100.0, 80.0, 70.0)
    wrench = rotor_wrench(omega, ZERO_QUAD, (1.0,) * 4, (0.0,) * 4, geom)
    a = np.array(af.allocation_matrix(mp, af.TABLE_I_ROTOR))
    thrust, tx, ty, tz = a @ (np.array(omega) ** 2)
    assert wrench[:6] == pytest.approx((0.0, 0.0, -thrust, tx, ty, tz), rel=1e-12, abs=1e-15)
    h_r = IR * (omega[0] - omega[1] + omega[2] - omega[3])
    assert wrench[6:] == pytest.approx((0.0, 0.0, h_r), abs=1e-15)


def test_folded_rotor_thrust_is_perpendicular_to_its_arm() -> None:
    mp = af.mass_properties(0.0)
    geom = rotor_geometry(af.HGAR, mp)
    beta = math.radians(30.0)
    omega = 100.0
    thrust = KT * omega**2
    for i, (ux, uy) in enumerate(af.ROTOR_POSITION_UNIT_FRD):
        speeds = [0.0] * 4
        speeds[i] = omega
        cb = [1.0] * 4
        sb = [0.0] * 4
        cb[i], sb[i] = math.cos(beta), math.sin(beta)
        fx, fy, fz, *_ = rotor_wrench(tuple(speeds), ZERO_QUAD, tuple(cb), tuple(sb), geom)
        force = np.array([fx, fy, fz])
        assert np.linalg.norm(force) == pytest.approx(thrust)
        assert -fz == pytest.approx(thrust * math.cos(beta))  # vertical part T cos(beta)
        # horizontal part along the arm, towards the body
        assert (fx, fy) == pytest.approx(
            (-ux * thrust * math.sin(beta), -uy * thrust * math.sin(beta))
        )
        arm_dir = np.array([ux * math.cos(beta), uy * math.cos(beta), -math.sin(beta)])
        assert force @ arm_dir == pytest.approx(0.0, abs=1e-12)
