"""MAV_CMD_INJECT_FAILURE (PX4's failure injection) mapped onto the plant's ``SIM_*`` faults.

Role: issue 9 item 6. As on PX4 the command is refused unless ``SYS_FAILURE_EN`` is 1. A
(FAILURE_UNIT, FAILURE_TYPE) pair is served when the plant models it, by setting the fault
parameter a ground station could set itself, so there is one switch per fault and
PARAM_REQUEST_READ shows the state:

  ========================  ==============  ==========================================
  unit                      type            parameter
  ========================  ==============  ==========================================
  SENSOR_GPS                OFF / OK        SIM_GPS_FAIL 1 / 0 (the receiver loses its fix)
  SYSTEM_MOTOR, instance n  OFF / OK        SIM_MOT_FAIL n / 0 (rotor n gives no thrust)
  ========================  ==============  ==========================================

param3 is the instance (PX4: 0 = all): a motor failure needs one rotor 1..4, since the plant
models one failed rotor. Other units and types (battery, servo/arm jam, stuck or garbage
readings) have no plant model yet and are answered UNSUPPORTED with the reason. No equation
here; the faults' effects are the plant's (its SIM_* parameters, docs/parameters.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from hgar_fc.firmware.types import CommandResult, Result
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.link_params import SYS_FAILURE_EN
from hgar_fc.params import ParamRegistry

_OK = hgar.FAILURE_TYPE_OK
_OFF = hgar.FAILURE_TYPE_OFF
_ROTORS = 4


@dataclass(frozen=True)
class _Fault:
    param: str
    per_instance: bool
    """The parameter holds the instance (1..4) instead of 1."""


FAULTS: dict[int, _Fault] = {
    hgar.FAILURE_UNIT_SENSOR_GPS: _Fault("SIM_GPS_FAIL", False),
    hgar.FAILURE_UNIT_SYSTEM_MOTOR: _Fault("SIM_MOT_FAIL", True),
}
"""FAILURE_UNIT -> the SIM_* fault parameter that models it."""


def _unit_name(unit: int) -> str:
    entry = hgar.enums["FAILURE_UNIT"].get(unit)
    return entry.name.removeprefix("FAILURE_UNIT_") if entry is not None else str(unit)


def inject_failure(
    registry: ParamRegistry, unit_f: float, type_f: float, instance_f: float
) -> CommandResult:
    """Apply MAV_CMD_INJECT_FAILURE (param1 unit, param2 type, param3 instance)."""
    if registry.get(SYS_FAILURE_EN.name) != 1:
        return CommandResult(Result.DENIED, "Failure injection off (SYS_FAILURE_EN 0)")
    if not all(v == v and float(v).is_integer() for v in (unit_f, type_f, instance_f)):
        return CommandResult(Result.DENIED, "Failure unit/type/instance must be integers")
    unit, ftype, instance = int(unit_f), int(type_f), int(instance_f)
    fault = FAULTS.get(unit)
    if fault is None:
        return CommandResult(Result.UNSUPPORTED, f"No simulated {_unit_name(unit)} failure")
    if ftype not in (_OK, _OFF):
        return CommandResult(Result.UNSUPPORTED, f"{_unit_name(unit)}: only OFF and OK")
    if fault.per_instance and ftype == _OFF and not 1 <= instance <= _ROTORS:
        return CommandResult(Result.DENIED, f"Motor instance {instance} not 1..{_ROTORS}")
    value = 0 if ftype == _OK else (instance if fault.per_instance else 1)
    result = registry.set(fault.param, value)
    if not result.ok:
        return CommandResult(Result.FAILED, result.reason)
    return CommandResult(Result.ACCEPTED)
