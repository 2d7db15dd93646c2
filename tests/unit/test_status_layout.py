"""The fast loop builds ``VehicleStatus``, ``ModeInputs`` and ``Estimate`` positionally with
``tuple.__new__`` (no arity check, docs/architecture.md 2): every field must still land where its
name says. Each status of a short flight (and its estimate) has one value per field, and every
field whose annotation is a plain class (bool, int, float, str, an enum) holds a value of that
class."""

from __future__ import annotations

import typing

import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.modes.base import ModeInputs
from hgar_fc.firmware.status import VehicleStatus


def _plain_fields(cls: type) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {name: t for name, t in hints.items() if isinstance(t, type)}


def _check(value: tuple, cls: type) -> None:
    assert type(value) is cls
    assert len(value) == len(cls._fields), f"{cls.__name__}: {len(value)} values"
    for name, t in _plain_fields(cls).items():
        v = getattr(value, name)
        expected = (int, float) if t is float else t
        assert isinstance(v, expected), f"{cls.__name__}.{name} = {v!r}, not {t.__name__}"


@pytest.mark.parametrize("sensors", ["ideal", "noisy"])
def test_every_published_status_and_mode_input_has_its_fields_in_place(sensors) -> None:
    assert len(_plain_fields(VehicleStatus)) >= 10  # enough typed fields to catch a shift
    sim = Simulation(sensors=sensors)
    fw = sim.firmware
    core = fw._core  # the builder of ModeInputs (not part of the facade)
    seen = []
    tick = sim.vehicle.firmware_tick

    def record(t_us: int) -> None:
        tick(t_us)
        seen.append(fw.status)

    sim.vehicle.firmware_tick = record
    sim.run_until(lambda s: fw.status.estimator_ready, timeout_s=6.0)
    sim.arm()
    sim.takeoff(1.0)
    sim.run_for(2.0)
    for status in [*seen[:: max(1, len(seen) // 50)], seen[-1]]:
        _check(status, VehicleStatus)
        _check(status.estimate, Estimate)
    inputs = core.mode_inputs()
    assert inputs is not None
    _check(inputs, ModeInputs)
    assert inputs.armed and seen[-1].armed
