"""The plant's parameter table and ``PlantConfig`` construction."""

from __future__ import annotations

import dataclasses

import pytest

from hgar_fc import airframe as af
from hgar_fc.params import ParamRegistry
from hgar_fc.sim import SIM_PARAM_DEFS, PlantConfig

REQUIRED = {
    "SIM_PAYLOAD_KG",
    "SIM_MOTOR_TAU_S",
    "SIM_DRAG_EN",
    "SIM_NOISE_EN",
    "SIM_ARM_J_SCL",
    "SIM_ARM_MG_SCL",
    "SIM_BAT_CAP_AH",
    "SIM_BAT_SOC0",
    "SIM_GPS_FAIL",
    "SIM_MOT_FAIL",
    "SIM_MANIP_FAULT",
}


def test_table_declares_the_required_parameters_with_metadata() -> None:
    names = [d.name for d in SIM_PARAM_DEFS]
    assert len(names) == len(set(names))
    assert REQUIRED <= set(names)
    for d in SIM_PARAM_DEFS:
        assert d.name.startswith("SIM_") and len(d.name) <= 16
        assert d.description and d.min_value <= d.default <= d.max_value
    payload = next(d for d in SIM_PARAM_DEFS if d.name == "SIM_PAYLOAD_KG")
    assert (payload.min_value, payload.max_value, payload.units) == (0.0, 0.25, "kg")
    motor_fail = next(d for d in SIM_PARAM_DEFS if d.name == "SIM_MOT_FAIL")
    assert (motor_fail.min_value, motor_fail.max_value, motor_fail.default) == (0, 4, 0)


def test_every_parameter_reaches_a_config_field() -> None:
    assert len(dataclasses.fields(PlantConfig)) == len(SIM_PARAM_DEFS)
    default = PlantConfig.default()
    for d in SIM_PARAM_DEFS:
        other = d.max_value if d.default != d.max_value else d.min_value
        changed = PlantConfig.from_params({d.name: other})
        diff = [
            f.name
            for f in dataclasses.fields(PlantConfig)
            if getattr(changed, f.name) != getattr(default, f.name)
        ]
        assert len(diff) == 1, (d.name, diff)


def test_defaults_are_paper_ideal_plus_drag_and_the_airframe_pack() -> None:
    cfg = PlantConfig.default()
    assert cfg.payload_kg == 0.0 and cfg.motor_tau_s == 0.0
    assert cfg.drag_enabled and not cfg.noise_enabled
    assert cfg.arm_inertia_scale == 1.0 and cfg.arm_gravity_scale == 1.0
    assert cfg.battery_capacity_ah == af.BATTERY.capacity_ah and cfg.battery_soc0 == 1.0
    assert (cfg.gps_fail, cfg.motor_fail, cfg.manipulator_fault) == (False, 0, False)


def test_registry_and_mapping_give_the_same_config() -> None:
    reg = ParamRegistry(SIM_PARAM_DEFS)
    assert PlantConfig.from_params(reg) == PlantConfig.default()
    assert reg.set("SIM_PAYLOAD_KG", 0.2).ok and reg.set("SIM_MOT_FAIL", 3).ok
    from_reg = PlantConfig.from_params(reg)
    assert from_reg == PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.2, "SIM_MOT_FAIL": 3})
    assert from_reg.motor_fail == 3 and isinstance(from_reg.motor_fail, int)
    assert from_reg.payload_kg == pytest.approx(0.2, rel=1e-7)


def test_foreign_names_are_ignored_and_bad_values_refused_with_reasons() -> None:
    assert PlantConfig.from_params({"MPC_XY_VEL_MAX": 3.0}) == PlantConfig.default()
    with pytest.raises(ValueError, match=r"SIM_PAYLOAD_KG.*0\.3.*outside"):
        PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.3})
    with pytest.raises(ValueError, match="SIM_MOT_FAIL"):
        PlantConfig.from_params({"SIM_MOT_FAIL": 1.5})
    with pytest.raises(ValueError, match="SIM_BOGUS"):
        PlantConfig.from_params({"SIM_BOGUS": 1.0})
