"""Battery model against a hand computation of docs/model.md 3.4 momentum-theory power."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, PlantState

PACK = af.BATTERY


def _cmd(omega=(0.0,) * 4, wheels=(0.0, 0.0), brake=True) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=wheels,
        wheel_brake=brake,
        gripper_closed=True,
    )


def _hovering(plant: Plant) -> PlantState:
    return dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -10.0))


def _hand_hover_power_w(payload_kg: float) -> float:
    """P = sum T_i^1.5 / (FM sqrt(2 rho A)) / eta + avionics, from the printed constants."""
    fm, rho, area = 0.65, 1.225, 0.0730
    thrusts = [1.08e-3 * w * w for w in af.hover_rotor_speeds(payload_kg)]
    rotor = sum(t**1.5 for t in thrusts) / (fm * math.sqrt(2.0 * rho * area))
    return rotor / PACK.drive_efficiency + PACK.avionics_power_w


def _current_for(power_w: float, soc: float) -> float:
    """Solve P = (OCV - I R) I for the smaller root."""
    ocv, res = PACK.open_circuit_voltage_v(soc), PACK.internal_resistance_ohm
    return (ocv - math.sqrt(ocv * ocv - 4.0 * res * power_w)) / (2.0 * res)


@pytest.mark.parametrize("payload_kg", [0.0, 0.25])
def test_hover_current_and_soc_drop_match_the_hand_computation(payload_kg: float) -> None:
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": payload_kg}))
    cmd = _cmd(af.hover_rotor_speeds(payload_kg))
    s = plant.step(_hovering(plant), cmd)
    power = _hand_hover_power_w(payload_kg)
    assert 400.0 < power < 600.0  # momentum theory, not K_d w^3 (which would be ~0.5 W)
    assert s.current_a * s.voltage_v == pytest.approx(power, rel=1e-9)
    assert s.current_a == pytest.approx(_current_for(power, 1.0), rel=1e-9)
    ocv = PACK.open_circuit_voltage_v(1.0)
    assert s.voltage_v == pytest.approx(ocv - s.current_a * PACK.internal_resistance_ohm, rel=1e-12)
    seconds = 10.0
    for _ in range(round(seconds / 1e-3) - 1):
        s = plant.step(s, cmd)
    # the current rises as the open-circuit voltage falls with the charge: integrate the hand model
    sol = solve_ivp(
        lambda _t, y: [_current_for(power, 1.0 - y[0] / PACK.capacity_ah) / 3600.0],
        (0.0, seconds),
        [0.0],
        rtol=1e-12,
        atol=1e-15,
    )
    expected_ah = sol.y[0, -1]
    assert expected_ah > _current_for(power, 1.0) * seconds / 3600.0
    assert s.consumed_ah == pytest.approx(expected_ah, rel=1e-6)
    assert 1.0 - s.battery_soc == pytest.approx(expected_ah / PACK.capacity_ah, rel=1e-6)


def test_capacity_parameter_scales_the_soc_drop() -> None:
    cmd = _cmd(af.hover_rotor_speeds(0.0))
    drops = []
    for capacity in (5.0, 2.5):
        plant = Plant(PlantConfig.from_params({"SIM_BAT_CAP_AH": capacity}))
        s = _hovering(plant)
        for _ in range(1000):
            s = plant.step(s, cmd)
        assert (1.0 - s.battery_soc) * capacity == pytest.approx(s.consumed_ah, rel=1e-9)
        drops.append(1.0 - s.battery_soc)
    # twice the drop, and slightly more: the smaller pack's voltage sags faster
    assert 2.0 < drops[1] / drops[0] < 2.0 * (1.0 + 1e-3)


def test_initial_soc_parameter_and_idle_draw() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_BAT_SOC0": 0.5}))
    s = plant.initial_state("ground")
    assert s.battery_soc == 0.5
    s = plant.step(s, _cmd())
    ocv = PACK.open_circuit_voltage_v(0.5)
    assert s.voltage_v == pytest.approx(ocv, rel=1e-3)
    assert s.current_a * s.voltage_v == pytest.approx(PACK.avionics_power_w, rel=1e-9)


def test_driving_adds_wheel_power() -> None:
    plant = Plant(PlantConfig.default())
    s = plant.initial_state("ground")
    cmd = _cmd(wheels=(0.3, 0.3), brake=False)
    for _ in range(500):
        prev, s = s, plant.step(s, cmd)
    wheel_speed = 0.5 * (prev.wheel_omega_rad_s[0] + s.wheel_omega_rad_s[0])
    wheel_power = 2.0 * 0.3 * wheel_speed / PACK.wheel_drive_efficiency
    assert s.current_a * s.voltage_v == pytest.approx(PACK.avionics_power_w + wheel_power, rel=1e-6)


def test_open_circuit_voltage_matches_the_pack_curve() -> None:
    model = Plant(PlantConfig.default()).battery_model
    for soc in np.linspace(-0.1, 1.1, 1201):
        assert model.open_circuit_voltage_v(float(soc)) == pytest.approx(
            PACK.open_circuit_voltage_v(float(soc)), rel=1e-14
        )
