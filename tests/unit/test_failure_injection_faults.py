"""The injected faults of issue 9 item 6 and their plant effects: a jammed fold arm (the
transformation sequencer reports the fault), the battery monitor off or stuck, the pack cut
(docs/mavlink.md 3.2, docs/parameters.md SIM_ARM_JAM / SIM_BAT_FAIL). MAV_CMD_INJECT_FAILURE
goes through the endpoint to the real firmware and plant, in lockstep vehicle time."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.failure_injection import inject_failure
from hgar_fc.sim import Plant, PlantConfig
from hgar_fc.sim.sensors import Sensors
from tests.unit.mavlink_helpers import of_type, texts
from tests.unit.test_endpoint_firmware import Rig

INJECT = hgar.MAV_CMD_INJECT_FAILURE
ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM
FOLD = hgar.MAV_CMD_HGAR_TRANSFORM


def _ack(msgs, command):
    return [m.result for m in of_type(msgs, "COMMAND_ACK") if m.command == command]


def _inject(rig: Rig, unit: int, ftype: int, instance: int) -> list:
    rig.send(rig.gcs.command_long(INJECT, unit, ftype, instance))
    return [m for _, m in rig.run(0.002)]


@pytest.fixture
def rig() -> Rig:
    r = Rig("air")
    r.vehicle.registry.set("SYS_FAILURE_EN", 1)
    r.run(3.0)  # the estimator settles (arming needs it)
    return r


def test_jammed_arm_faults_the_fold_and_names_the_arm(rig: Rig) -> None:
    msgs = _inject(rig, hgar.FAILURE_UNIT_SYSTEM_SERVO, hgar.FAILURE_TYPE_STUCK, 2)
    assert _ack(msgs, INJECT) == [hgar.MAV_RESULT_ACCEPTED]
    assert rig.vehicle.registry["SIM_ARM_JAM"] == 2
    rig.send(rig.gcs.command_long(ARM, 1))
    assert _ack([m for _, m in rig.run(0.01)], ARM) == [hgar.MAV_RESULT_ACCEPTED]
    rig.send(rig.gcs.command_long(FOLD, hgar.HGAR_CONFIGURATION_GROUND))
    msgs = [m for _, m in rig.run(15.0)]
    finals = [r for r in _ack(msgs, FOLD) if r != hgar.MAV_RESULT_IN_PROGRESS]
    assert finals == [hgar.MAV_RESULT_FAILED]
    failed = [t for t in texts(msgs) if t.startswith("Transform failed")]
    assert failed and "arm 2" in failed[0], texts(msgs)
    status = of_type(msgs, "HGAR_STATUS")[-1]
    assert status.arm_angle[1] == 0.0  # the jammed arm never left the flat stop
    assert status.arm_angle[0] > math.radians(80.0)  # arms 1 and 3 folded in stage A
    assert status.transform_phase == hgar.HGAR_TRANSFORM_PHASE_FAULT


def test_battery_off_reads_empty_and_refuses_arming_then_ok_restores(rig: Rig) -> None:
    msgs = _inject(rig, hgar.FAILURE_UNIT_SYSTEM_BATTERY, hgar.FAILURE_TYPE_OFF, 0)
    assert _ack(msgs, INJECT) == [hgar.MAV_RESULT_ACCEPTED]
    assert rig.vehicle.registry["SIM_BAT_FAIL"] == 1
    msgs = [m for _, m in rig.run(1.5)]
    bat = of_type(msgs, "BATTERY_STATUS")[-1]
    assert bat.voltages[0] == 0 and bat.battery_remaining == 0
    rig.send(rig.gcs.command_long(ARM, 1))
    msgs = [m for _, m in rig.run(0.01)]
    assert _ack(msgs, ARM) == [hgar.MAV_RESULT_DENIED]
    assert "Arming denied: battery critical" in texts(msgs)
    _inject(rig, hgar.FAILURE_UNIT_SYSTEM_BATTERY, hgar.FAILURE_TYPE_OK, 0)
    bat = of_type([m for _, m in rig.run(1.5)], "BATTERY_STATUS")[-1]
    assert bat.voltages[0] > 20_000 and bat.battery_remaining > 90  # a full 6S pack again


@pytest.mark.parametrize(
    ("unit", "ftype", "instance", "result"),
    [
        (hgar.FAILURE_UNIT_SYSTEM_SERVO, hgar.FAILURE_TYPE_STUCK, 5, hgar.MAV_RESULT_DENIED),
        (hgar.FAILURE_UNIT_SYSTEM_SERVO, hgar.FAILURE_TYPE_OFF, 1, hgar.MAV_RESULT_UNSUPPORTED),
        (hgar.FAILURE_UNIT_SYSTEM_BATTERY, hgar.FAILURE_TYPE_WRONG, 0, hgar.MAV_RESULT_UNSUPPORTED),
        (hgar.FAILURE_UNIT_SYSTEM_BATTERY, hgar.FAILURE_TYPE_OFF, 2, hgar.MAV_RESULT_DENIED),
        (hgar.FAILURE_UNIT_SENSOR_GYRO, hgar.FAILURE_TYPE_OFF, 0, hgar.MAV_RESULT_UNSUPPORTED),
    ],
)
def test_refusals_have_a_short_reason(rig: Rig, unit, ftype, instance, result):
    """DENIED is explained by one STATUSTEXT (docs/mavlink.md 3.2); every reason, UNSUPPORTED's
    included, fits one STATUSTEXT (50 characters)."""
    msgs = _inject(rig, unit, ftype, instance)
    assert _ack(msgs, INJECT) == [result]
    reason = inject_failure(rig.vehicle.registry, unit, ftype, instance).reason
    assert reason and len(reason) <= 50
    if result == hgar.MAV_RESULT_DENIED:
        assert texts(msgs) == [reason]
        assert [m.id for m in of_type(msgs, "STATUSTEXT")] == [0]
    assert rig.vehicle.registry["SIM_ARM_JAM"] == 0 and rig.vehicle.registry["SIM_BAT_FAIL"] == 0


# ----------------------------------------------------------------------------- plant, sensors


def _hover_cmd(omega: float) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=(omega,) * 4,
        arm_lock_engaged=(True,) * 4,
        wheel_torque_n_m=(0.5, 0.5),
        wheel_brake=False,
        gripper_closed=True,
    )


def test_jammed_arm_does_not_move_under_thrust_while_the_others_rise() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_ARM_JAM": 3}))
    s = plant.initial_state("air")
    thrust = 1.5 * af.ARM.hold_thrust_n(0.0)
    omega = math.sqrt(thrust / af.TABLE_I_ROTOR.k_t_n_s2)
    cmd = dataclasses.replace(_hover_cmd(omega), arm_lock_engaged=(False,) * 4, wheel_brake=True)
    for _ in range(300):
        s = plant.step(s, cmd)
    beta = s.arm_angle_rad
    assert beta[2] == 0.0 and s.arm_rate_rad_s[2] == 0.0
    assert all(b > math.radians(1.0) for i, b in enumerate(beta) if i != 2)


def test_cut_pack_stops_rotors_and_reads_zero_volts() -> None:
    cfg = PlantConfig.from_params({"SIM_MOTOR_TAU_S": 0.02})
    plant = Plant(cfg)
    s = plant.initial_state("air")
    hover = 0.9 * af.TABLE_I_ROTOR.omega_max_rad_s
    for _ in range(200):
        s = plant.step(s, _hover_cmd(hover))
    assert min(s.rotor_omega_rad_s) > 0.5 * hover and s.voltage_v > 20.0
    soc = s.battery_soc
    plant.reconfigure(dataclasses.replace(cfg, battery_fault=type(cfg.battery_fault)(3)))
    for _ in range(300):  # 15 time constants
        s = plant.step(s, _hover_cmd(hover))
    assert max(s.rotor_omega_rad_s) < 1e-3 * hover
    assert (s.voltage_v, s.current_a, s.battery_soc) == (0.0, 0.0, soc)
    assert s.ground_speed_m_s == 0.0 or abs(s.ground_speed_m_s) < 0.05


def test_stuck_monitor_freezes_and_off_reads_empty() -> None:
    cfg = PlantConfig.default()
    plant = Plant(cfg)
    sensors = Sensors(cfg, 47.0, 8.0, 488.0, np.random.default_rng(0))
    s0 = plant.initial_state("air")
    s1 = dataclasses.replace(s0, voltage_v=20.0, current_a=30.0, battery_soc=0.5)
    stuck = dataclasses.replace(cfg, battery_fault=type(cfg.battery_fault)(2))
    sensors.reconfigure(stuck)
    frozen = sensors.sample(s0, 0).battery
    assert sensors.sample(s1, 1000).battery == frozen
    assert frozen.voltage_v == s0.voltage_v
    sensors.reconfigure(cfg)
    assert sensors.sample(s1, 2000).battery.voltage_v == 20.0
    sensors.reconfigure(dataclasses.replace(cfg, battery_fault=type(cfg.battery_fault)(1)))
    off = sensors.sample(s1, 3000).battery
    assert (off.voltage_v, off.current_a, off.remaining_frac) == (0.0, 0.0, 0.0)
