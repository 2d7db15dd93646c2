"""Lift-off, touchdown and folded-arm thrust of the plant (docs/model.md 4.4, 6.1)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hgar_fc import airframe as af
from hgar_fc.frames import euler_to_quat
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState

G = af.GRAVITY_M_S2
OMEGA_MAX = af.TABLE_I_ROTOR.omega_max_rad_s
NO_DRAG = PlantConfig.from_params({"SIM_DRAG_EN": 0})


def _cmd(omega, brake: bool = True, locks=(True, True, True, True)) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=locks,
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=brake,
        gripper_closed=True,
    )


def _run(plant: Plant, s: PlantState, cmd: ActuatorCommand, seconds: float) -> PlantState:
    for _ in range(round(seconds / 1e-3)):
        s = plant.step(s, cmd)
    return s


def _scaled_hover(thrust_ratio: float):
    return tuple(w * math.sqrt(thrust_ratio) for w in af.hover_rotor_speeds(0.0))


def test_no_lift_off_below_the_weight() -> None:
    plant = Plant(NO_DRAG)
    s = _run(plant, plant.initial_state("air"), _cmd(_scaled_hover(0.999)), 1.0)
    assert s.landed
    assert s.pos_ned_m == (0.0, 0.0, 0.0) and s.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert s.quat_wxyz == (1.0, 0.0, 0.0, 0.0)


def test_lift_off_above_the_weight_climbs_at_the_closed_form_rate() -> None:
    plant = Plant(NO_DRAG)
    s = plant.step(plant.initial_state("air"), _cmd(_scaled_hover(1.01)))
    assert not s.landed
    s = _run(plant, s, _cmd(_scaled_hover(1.01)), 0.999)
    assert s.vel_ned_m_s[2] == pytest.approx(-0.01 * G * 1.0, rel=1e-9)
    assert s.pos_ned_m[2] == pytest.approx(-0.5 * 0.01 * G * 1.0, rel=1e-9)
    assert abs(s.pos_ned_m[0]) < 1e-12 and abs(s.euler_rad[1]) < 1e-12


def test_folded_rotors_at_full_speed_do_not_lift_the_body() -> None:
    plant = Plant(NO_DRAG)
    s = _run(plant, plant.initial_state("ground"), _cmd((OMEGA_MAX,) * 4), 1.0)
    assert s.landed and s.pos_ned_m == (0.0, 0.0, 0.0)
    # the same speeds flat would lift it at more than 2 g
    s = plant.step(plant.initial_state("air"), _cmd((OMEGA_MAX,) * 4))
    assert not s.landed


def test_folded_rotor_thrust_points_along_the_arm_towards_the_body() -> None:
    """Rotor 2 (front) folded at 85 deg pushes the unbraked robot backwards (docs/model.md 6.1)."""
    plant = Plant(NO_DRAG)
    s = plant.initial_state("ground")
    s = _run(plant, s, _cmd((0.0, OMEGA_MAX, 0.0, 0.0), brake=False), 0.5)
    assert s.landed
    assert s.ground_speed_m_s < -0.05 and s.pos_ned_m[0] < 0.0
    # and rotor 4 (rear) pushes it forward
    s = _run(plant, plant.initial_state("ground"), _cmd((0.0, 0.0, 0.0, OMEGA_MAX), False), 0.5)
    assert s.ground_speed_m_s > 0.05


def test_folded_arms_in_flight_give_only_cos_beta_of_their_thrust() -> None:
    plant = Plant(NO_DRAG)
    s0 = dataclasses.replace(plant.initial_state("ground"), landed=False, pos_ned_m=(0, 0, -50.0))
    dt = 1e-4
    s = plant.step(s0, _cmd((OMEGA_MAX,) * 4), dt)
    m = af.mass_properties(0.0).mass_kg
    vertical = 4.0 * af.THRUST_MAX_N * math.cos(af.ARM.beta_lock_rad)
    assert s.vel_ned_m_s[2] / dt == pytest.approx(G - vertical / m, rel=1e-9)
    assert abs(s.vel_ned_m_s[0]) < 1e-12 and abs(s.vel_ned_m_s[1]) < 1e-12  # opposite arms cancel


@pytest.mark.parametrize(("height_m", "hard"), [(0.03, False), (0.2, True)])
def test_touchdown_zeroes_the_state_and_flags_hard_landings(height_m: float, hard: bool) -> None:
    plant = Plant(NO_DRAG)
    s = dataclasses.replace(
        plant.initial_state("air"),
        landed=False,
        pos_ned_m=(1.0, 2.0, -height_m),
        vel_ned_m_s=(0.3, 0.0, 0.0),
        quat_wxyz=euler_to_quat((0.05, -0.03, 0.7)),
        omega_frd_rad_s=(0.0, 0.0, 0.0),
    )
    steps = 0
    while not s.landed:
        s = plant.step(s, _cmd((0.0,) * 4))
        steps += 1
        assert steps < 1000
    assert s.touchdown_speed_m_s == pytest.approx(math.sqrt(2.0 * G * height_m), abs=G * 1e-3)
    assert s.hard_landing is hard
    assert s.pos_ned_m[2] == 0.0
    assert s.vel_ned_m_s == (0.0, 0.0, 0.0) and s.omega_frd_rad_s == (0.0, 0.0, 0.0)
    roll, pitch, yaw = s.euler_rad
    assert (roll, pitch) == (0.0, 0.0) and yaw == pytest.approx(0.7, abs=1e-3)
    # latched: a later gentle hop keeps the flag and records the new touchdown speed
    s = _run(plant, s, _cmd(_scaled_hover(1.05)), 0.2)
    assert not s.landed
    while not s.landed:
        s = plant.step(s, _cmd((0.0,) * 4))
    assert s.hard_landing is hard
    assert 0.0 < s.touchdown_speed_m_s < af.HGAR.hard_landing_speed_m_s
