"""MAV_CMD_INJECT_FAILURE (PX4's failure injection) mapped onto the plant's ``SIM_*`` faults.

Role: issue 9 item 6, docs/mavlink.md 3.2. As on PX4 the command is refused unless
``SYS_FAILURE_EN`` is 1. A (FAILURE_UNIT, FAILURE_TYPE) pair is served when the plant models it,
by setting the fault parameter a ground station could set itself, so there is one switch per
fault and PARAM_REQUEST_READ shows the state:

  ========================  ==============  ==============================================
  unit                      type            parameter
  ========================  ==============  ==============================================
  SENSOR_GPS                OFF / OK        SIM_GPS_FAIL 1 / 0 (the receiver loses its fix)
  SYSTEM_MOTOR, instance n  OFF / OK        SIM_MOT_FAIL n / 0 (rotor n gives no thrust)
  SYSTEM_SERVO, instance n  STUCK / OK      SIM_ARM_JAM n / 0 (fold arm n jams where it is)
  SYSTEM_BATTERY            OFF / STUCK     SIM_BAT_FAIL 1 / 2 (the monitor reads 0 V, 0 %,
                            / OK            as PX4 SITL's battery failure / readings freeze)
  ========================  ==============  ==============================================

param3 is the instance (PX4: 0 = all): a motor or arm failure needs one of 1..4, since the plant
models one failed rotor and one jammed arm; the one battery is instance 0 or 1. The HGAR's fold
arms are its servos (each is moved by its rotor's thrust and held by a lock pin), so a servo that
is STUCK is a jammed arm hinge; the transformation sequencer then faults as on the robot
(docs/model.md 6). SIM_BAT_FAIL 3 (the pack cut: no power at all) has no FAILURE_TYPE and is set
as a parameter. Other pairs are answered UNSUPPORTED with the reason. No equation here; the
faults' effects are the plant's (docs/parameters.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from hgar_fc.firmware.types import CommandResult, Result
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.link_params import SYS_FAILURE_EN
from hgar_fc.params import ParamRegistry

_OK = hgar.FAILURE_TYPE_OK
_ROTORS = 4

INSTANCE = -1
"""A ``_Fault.values`` entry meaning "the instance number" (1 ... ``instances``)."""


@dataclass(frozen=True)
class _Fault:
    param: str
    values: dict[int, int]
    """FAILURE_TYPE -> parameter value (INSTANCE: the instance); OK always clears (0)."""
    instances: int
    """Instances 1..N name one unit; 0 means "the unit" only when N is 1."""
    kind: str
    """What the instance numbers, for refusals."""


FAULTS: dict[int, _Fault] = {
    hgar.FAILURE_UNIT_SENSOR_GPS: _Fault("SIM_GPS_FAIL", {hgar.FAILURE_TYPE_OFF: 1}, 1, "GPS"),
    hgar.FAILURE_UNIT_SYSTEM_MOTOR: _Fault(
        "SIM_MOT_FAIL", {hgar.FAILURE_TYPE_OFF: INSTANCE}, _ROTORS, "Motor"
    ),
    hgar.FAILURE_UNIT_SYSTEM_SERVO: _Fault(
        "SIM_ARM_JAM", {hgar.FAILURE_TYPE_STUCK: INSTANCE}, _ROTORS, "Arm"
    ),
    hgar.FAILURE_UNIT_SYSTEM_BATTERY: _Fault(
        "SIM_BAT_FAIL", {hgar.FAILURE_TYPE_OFF: 1, hgar.FAILURE_TYPE_STUCK: 2}, 1, "Battery"
    ),
}
"""FAILURE_UNIT -> the SIM_* fault parameter that models it."""


def _name(enum: str, value: int) -> str:
    entry = hgar.enums[enum].get(value)
    return entry.name.removeprefix(f"{enum}_") if entry is not None else str(value)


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
        return CommandResult(
            Result.UNSUPPORTED, f"No simulated {_name('FAILURE_UNIT', unit)} failure"
        )
    if ftype != _OK and ftype not in fault.values:
        served = "/".join(_name("FAILURE_TYPE", t) for t in fault.values)
        return CommandResult(
            Result.UNSUPPORTED, f"{_name('FAILURE_UNIT', unit)}: only {served} and OK"
        )
    value = fault.values.get(ftype, 0)
    if fault.instances > 1 and value == INSTANCE:
        if not 1 <= instance <= fault.instances:
            return CommandResult(
                Result.DENIED, f"{fault.kind} instance {instance} not 1..{fault.instances}"
            )
        value = instance
    elif fault.instances == 1 and instance not in (0, 1):
        return CommandResult(Result.DENIED, f"{fault.kind} instance {instance} not 0 or 1")
    result = registry.set(fault.param, value)
    if not result.ok:
        return CommandResult(Result.FAILED, result.reason)
    return CommandResult(Result.ACCEPTED)
