"""Carried payload and the CG-state shift when it changes (docs/model.md 3.2)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.frames import euler_to_quat, quat_to_euler
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, Sensors
from hgar_fc.sim.payload import shifted_cg_position

CG_0 = np.array(af.mass_properties(0.0).cg_frd_m)
CG_250 = np.array(af.mass_properties(0.25).cg_frd_m)


def _cmd(gripper_closed: bool, omega=(0.0,) * 4) -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=tuple(omega),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=gripper_closed,
    )


def _rotation(q) -> np.ndarray:
    phi, theta, psi = quat_to_euler(q)
    rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    ry = np.array(
        [[np.cos(theta), 0, np.sin(theta)], [0, 1, 0], [-np.sin(theta), 0, np.cos(theta)]]
    )
    rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_shift_is_r_times_the_cg_change() -> None:
    q = euler_to_quat((0.3, -0.2, 2.0))
    pos = (1.0, 2.0, -3.0)
    out = shifted_cg_position(pos, q, tuple(CG_250), tuple(CG_0), landed=False)
    assert np.array(out) == pytest.approx(np.array(pos) + _rotation(q) @ (CG_0 - CG_250), abs=1e-15)
    landed = shifted_cg_position(
        (1.0, 2.0, 0.0), euler_to_quat((0, 0, 2.0)), (0, 0, 0), (0, 0, 1), True
    )
    assert landed[2] == 0.0


def test_opening_the_gripper_in_flight_drops_the_object_and_moves_the_cg_state() -> None:
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.25}))
    q = euler_to_quat((0.1, 0.2, -1.0))
    s0 = dataclasses.replace(
        plant.initial_state("air"), landed=False, pos_ned_m=(0.0, 0.0, -10.0), quat_wxyz=q
    )
    assert s0.payload_kg == 0.25
    dt = 1e-9  # so that the motion during the step is negligible against the 7.5 mm shift
    s = plant.step(s0, _cmd(False), dt)
    assert s.payload_kg == 0.0 and not s.gripper_closed
    shift = _rotation(q) @ (CG_0 - CG_250)
    assert np.linalg.norm(shift) > 7e-3
    assert np.array(s.pos_ned_m) - s0.pos_ned_m == pytest.approx(shift, abs=1e-12)
    # the carried mass follows the gripper: closed again, SIM_PAYLOAD_KG is carried again
    s2 = plant.step(s, _cmd(True), dt)
    assert s2.payload_kg == 0.25
    assert np.array(s2.pos_ned_m) == pytest.approx(s0.pos_ned_m, abs=1e-12)


def test_landed_payload_change_shifts_the_cg_horizontally_and_the_load_cell_reads_it() -> None:
    cfg = PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.25})
    plant = Plant(cfg)
    s0 = plant.initial_state("ground", yaw_rad=0.8)
    sensors = Sensors(cfg, 0.0, 0.0, 0.0, np.random.default_rng(0))
    assert sensors.sample(s0, 0).gripper_force_n == pytest.approx(0.25 * af.GRAVITY_M_S2)
    s = plant.step(s0, _cmd(False))
    shift = _rotation(s0.quat_wxyz) @ (CG_0 - CG_250)
    assert np.array(s.pos_ned_m[:2]) == pytest.approx(shift[:2], abs=1e-15)
    assert s.pos_ned_m[2] == 0.0
    frame = sensors.sample(s, 0)
    assert frame.gripper_force_n == 0.0 and not frame.gripper_closed


def test_reconfigured_payload_parameter_is_carried_from_the_next_step() -> None:
    plant = Plant(PlantConfig.default())
    s = plant.initial_state("ground")
    assert s.payload_kg == 0.0
    plant.reconfigure(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.15}))
    s = plant.step(s, _cmd(True))
    assert s.payload_kg == pytest.approx(0.15, rel=1e-6)
    assert plant.models(s.payload_kg) is plant.models(s.payload_kg)  # cached per payload


def test_hover_after_the_payload_change_needs_the_new_hover_speeds() -> None:
    """The plant really uses the new mass properties: 0 g hover speeds hold after a drop."""
    plant = Plant(PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.25}))
    s = dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -10.0))
    s = plant.step(s, _cmd(False, af.hover_rotor_speeds(0.0)), 1e-9)
    start = np.array(s.pos_ned_m)
    for _ in range(1000):
        s = plant.step(s, _cmd(False, af.hover_rotor_speeds(0.0)))
    assert np.abs(np.array(s.pos_ned_m) - start).max() < 1e-9
    assert np.abs(s.euler_rad).max() < 1e-9
