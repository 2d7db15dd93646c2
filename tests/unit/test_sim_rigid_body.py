"""Flight dynamics of the plant against closed forms and invariants (docs/model.md 1.2, 2.1,
4.1-4.2)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.frames import euler_to_quat, quat_to_euler
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState

G = af.GRAVITY_M_S2
NO_DRAG = PlantConfig.from_params({"SIM_DRAG_EN": 0})


def _cmd(omega=(0.0, 0.0, 0.0, 0.0)) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )


def _flying(plant: Plant, z_m: float = -100.0, **fields) -> PlantState:
    base = plant.initial_state("air")
    return dataclasses.replace(base, landed=False, pos_ned_m=(0.0, 0.0, z_m), **fields)


def _run(plant: Plant, state: PlantState, cmd: ActuatorCommand, seconds: float, dt=1e-3):
    for _ in range(round(seconds / dt)):
        state = plant.step(state, cmd, dt)
    return state


def _rotation(q) -> np.ndarray:
    """Body-to-NED matrix of docs/model.md 1.2, built from the ZYX angles of the quaternion."""
    phi, theta, psi = quat_to_euler(q)
    cf, sf, ct, st, cp, sp = (
        math.cos(phi),
        math.sin(phi),
        math.cos(theta),
        math.sin(theta),
        math.cos(psi),
        math.sin(psi),
    )
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def test_free_fall_without_drag_is_the_parabola() -> None:
    plant = Plant(NO_DRAG)
    s = _flying(plant, -100.0, vel_ned_m_s=(1.5, -0.5, -2.0))
    t = 2.0
    s = _run(plant, s, _cmd(), t)
    assert s.pos_ned_m == pytest.approx(
        (1.5 * t, -0.5 * t, -100.0 - 2.0 * t + 0.5 * G * t * t), abs=1e-9
    )
    assert s.vel_ned_m_s == pytest.approx((1.5, -0.5, -2.0 + G * t), abs=1e-9)


def test_fall_with_linear_drag_follows_the_exponential_closed_form() -> None:
    plant = Plant(PlantConfig.default())
    kfx, _, kfz = af.DRAG.k_f_n_s_m
    m = af.mass_properties(0.0).mass_kg
    vx0 = 3.0
    s = _flying(plant, -1000.0, vel_ned_m_s=(vx0, 0.0, 0.0))
    t = 5.0
    s = _run(plant, s, _cmd(), t)
    v_term = m * G / kfz
    tau_z, tau_x = m / kfz, m / kfx
    assert s.vel_ned_m_s[2] == pytest.approx(v_term * (1.0 - math.exp(-t / tau_z)), rel=1e-10)
    assert s.pos_ned_m[2] == pytest.approx(
        -1000.0 + v_term * (t - tau_z * (1.0 - math.exp(-t / tau_z))), rel=1e-10
    )
    assert s.vel_ned_m_s[0] == pytest.approx(vx0 * math.exp(-t / tau_x), rel=1e-10)
    assert s.pos_ned_m[0] == pytest.approx(vx0 * tau_x * (1.0 - math.exp(-t / tau_x)), rel=1e-10)


def test_falling_at_the_terminal_speed_stays_there() -> None:
    plant = Plant(PlantConfig.default())
    m = af.mass_properties(0.0).mass_kg
    v_term = m * G / af.DRAG.k_f_n_s_m[2]
    s = _run(plant, _flying(plant, -1000.0, vel_ned_m_s=(0.0, 0.0, v_term)), _cmd(), 1.0)
    assert s.vel_ned_m_s[2] == pytest.approx(v_term, rel=1e-12)
    assert s.pos_ned_m[2] == pytest.approx(-1000.0 + v_term, rel=1e-12)


@pytest.mark.parametrize("payload_kg", [0.0, 0.25])
@pytest.mark.parametrize("drag", [0, 1])
def test_hover_speeds_hold_position_and_attitude(payload_kg: float, drag: int) -> None:
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": payload_kg, "SIM_DRAG_EN": drag}))
    s0 = _flying(plant, -10.0)
    assert s0.payload_kg == payload_kg
    s = _run(plant, s0, _cmd(af.hover_rotor_speeds(payload_kg)), 2.0)
    assert not s.landed
    drift = np.array(s.pos_ned_m) - np.array(s0.pos_ned_m)
    assert np.abs(drift).max() < 1e-9
    assert np.abs(s.euler_rad).max() < 1e-9
    assert np.abs(s.omega_frd_rad_s).max() < 1e-9


def test_hover_speeds_of_the_wrong_payload_pitch_the_nose_down() -> None:
    """The check above is sensitive: 0 g speeds with 250 g on board leave rotor 2 short."""
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.25}))
    s = _run(plant, _flying(plant, -10.0), _cmd(af.hover_rotor_speeds(0.0)), 1.0)
    assert s.euler_rad[1] < -1e-2


def test_torque_free_tumble_conserves_angular_momentum_and_energy() -> None:
    plant = Plant(NO_DRAG)
    s0 = _flying(
        plant,
        -1000.0,
        quat_wxyz=euler_to_quat((0.3, -0.2, 1.0)),
        omega_frd_rad_s=(1.0, -2.0, 0.7),
    )
    inertia = np.array(af.mass_properties(0.0).inertia_frd_kg_m2)

    def invariants(s: PlantState) -> tuple[np.ndarray, float]:
        w = np.array(s.omega_frd_rad_s)
        return _rotation(s.quat_wxyz) @ inertia @ w, 0.5 * w @ inertia @ w

    l0, e0 = invariants(s0)
    s = s0
    max_norm_error = 0.0
    for _ in range(3000):
        s = plant.step(s, _cmd())
        max_norm_error = max(max_norm_error, abs(math.sqrt(sum(c * c for c in s.quat_wxyz)) - 1))
    l1, e1 = invariants(s)
    assert np.abs(l1 - l0).max() < 1e-9 * np.linalg.norm(l0)
    assert e1 == pytest.approx(e0, rel=1e-9)
    assert max_norm_error < 1e-14
    assert np.abs(np.array(s.omega_frd_rad_s) - s0.omega_frd_rad_s).max() > 0.1  # it did tumble


# docs/model.md 2.1 table: rotor positions relative to the CG and spins, written out by hand
def _rotor_torque_closed_form(i: int, omega: float, xc: float, yc: float) -> np.ndarray:
    length = af.TABLE_I.arm_length_m
    rel = [(-xc, -length - yc), (length - xc, -yc), (-xc, length - yc), (-length - xc, -yc)][i]
    spin = [1, -1, 1, -1][i]
    thrust = af.TABLE_I_ROTOR.k_t_n_s2 * omega**2
    reaction = af.TABLE_I_ROTOR.k_d_n_m_s2 * omega**2
    return np.array([-rel[1] * thrust, rel[0] * thrust, -spin * reaction])


@pytest.mark.parametrize("rotor", [0, 1, 2, 3])
def test_single_rotor_step_gives_the_closed_form_angular_acceleration(rotor: int) -> None:
    plant = Plant(NO_DRAG)
    omega = 100.0
    cmd = [0.0, 0.0, 0.0, 0.0]
    cmd[rotor] = omega
    dt = 1e-5
    s = plant.step(_flying(plant), _cmd(cmd), dt)
    mp = af.mass_properties(0.0)
    tau = _rotor_torque_closed_form(rotor, omega, mp.cg_frd_m[0], mp.cg_frd_m[1])
    alpha = np.linalg.solve(np.array(mp.inertia_frd_kg_m2), tau)
    assert np.array(s.omega_frd_rad_s) / dt == pytest.approx(alpha, rel=1e-5, abs=1e-9)
    thrust = af.TABLE_I_ROTOR.k_t_n_s2 * omega**2
    assert s.vel_ned_m_s[2] / dt == pytest.approx(G - thrust / mp.mass_kg, rel=1e-9)


def test_gyroscopic_and_drag_terms_of_euler_equation() -> None:
    """Initial w' against I^-1 (tau - w x (I w) - w x (h_r e_z) - K_fa w), docs/model.md 4.2."""
    plant = Plant(PlantConfig.default())
    omega_b = np.array([0.4, -0.3, 0.2])
    speeds = (120.0, 60.0, 110.0, 30.0)
    dt = 1e-6
    s = plant.step(_flying(plant, omega_frd_rad_s=tuple(omega_b)), _cmd(speeds), dt)
    mp = af.mass_properties(0.0)
    inertia = np.array(mp.inertia_frd_kg_m2)
    tau = sum(_rotor_torque_closed_form(i, w, *mp.cg_frd_m[:2]) for i, w in enumerate(speeds))
    h_r = af.TABLE_I_ROTOR.rotor_inertia_kg_m2 * (speeds[0] - speeds[1] + speeds[2] - speeds[3])
    rhs = (
        tau
        - np.cross(omega_b, inertia @ omega_b)
        - np.cross(omega_b, [0.0, 0.0, h_r])
        - np.array(af.DRAG.k_fa_n_m_s_rad) * omega_b
    )
    alpha = np.linalg.solve(inertia, rhs)
    assert (np.array(s.omega_frd_rad_s) - omega_b) / dt == pytest.approx(alpha, rel=1e-4)


def test_tilted_thrust_accelerates_as_model_4_1() -> None:
    plant = Plant(NO_DRAG)
    phi, theta, psi = 0.2, -0.15, 2.0
    speeds = af.hover_rotor_speeds(0.0)
    s0 = _flying(plant, quat_wxyz=euler_to_quat((phi, theta, psi)))
    dt = 1e-3
    s = plant.step(s0, _cmd(speeds), dt)
    m = af.mass_properties(0.0).mass_kg
    thrust = af.TABLE_I_ROTOR.k_t_n_s2 * sum(w * w for w in speeds)
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    expect = (
        -thrust * (cp * st * cf + sp * sf) / m,
        -thrust * (sp * st * cf - cp * sf) / m,
        (-thrust * ct * cf + m * G) / m,
    )
    assert np.array(s.vel_ned_m_s) / dt == pytest.approx(expect, rel=1e-9, abs=1e-9)
    assert s.euler_rad == pytest.approx((phi, theta, psi), abs=1e-12)


def test_step_is_pure() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_MOTOR_TAU_S": 0.03}))
    s0 = _flying(plant, quat_wxyz=euler_to_quat((0.1, 0.2, -0.3)), omega_frd_rad_s=(0.1, 0.2, 0.3))
    copy = dataclasses.replace(s0)
    cmd = dataclasses.replace(_cmd((100.0, 90.0, 80.0, 70.0)), arm_lock_engaged=(False,) * 4)
    a = plant.step(s0, cmd)
    b = plant.step(s0, cmd)
    assert a == b
    assert s0 == copy
    assert a != s0


def test_quaternion_maps_body_to_ned_as_model_1_2() -> None:
    q = euler_to_quat((0.3, -0.4, 1.2))
    s = dataclasses.replace(Plant(NO_DRAG).initial_state("air"), quat_wxyz=q)
    assert s.euler_rad == pytest.approx((0.3, -0.4, 1.2), abs=1e-12)
    w, x, y, z = q
    r_quat = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(r_quat, _rotation(q), atol=1e-12)


def test_bad_step_size_is_refused_with_a_reason() -> None:
    plant = Plant(NO_DRAG)
    s = plant.initial_state("air")
    for bad in (0.0, -1e-3, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt_s"):
            plant.step(s, _cmd(), bad)
