"""Every command in every vehicle state gets its documented answer (issue 10 item 2).

One table-driven test over ``command_matrix.TABLE`` (commands x states). Each state is reached
once through the sans-IO endpoint in lockstep (``matrix_rig.BUILDERS``) and checked to hold;
every command is then sent to a copy of that vehicle in the same tick, and its COMMAND_ACK
result, the reason of a refusal (the STATUSTEXT that follows it) and, for an accepted command,
its promised effect are compared with the table.
"""

from __future__ import annotations

import functools
import math

import pytest

from hgar_fc.firmware.types import Configuration, ModeId
from tests.integration.command_matrix import (
    COMMANDS,
    EFFECTS,
    TABLE,
    TRANSFORM_EFFECTS,
    Effect,
    R,
    Row,
)
from tests.integration.matrix_rig import BUILDERS, SENDERS, MatrixRig, Reached, checkpoint
from tools import gen_command_matrix

_MODES = {
    Effect.MODE_TAKEOFF: ModeId.TAKEOFF,
    Effect.MODE_LAND: ModeId.LAND,
    Effect.MODE_RETURN: ModeId.RETURN,
    Effect.MODE_POSITION: ModeId.POSITION,
    Effect.MODE_HOLD: ModeId.HOLD,
    Effect.MODE_ALTITUDE: ModeId.ALTITUDE,
    Effect.MODE_MISSION: ModeId.MISSION,
}
_TARGETS = {
    "reposition 3 m north, 2 m up": (0, 3.0),
    "reposition 3 m north on the ground": (0, 3.0),
    "change altitude 3 m": (2, -3.0),
}
"""(axis, value) of the held target each of these commands sets: north 3 m, or 3 m up."""


@functools.cache
def _state(name: str) -> Reached:
    reached = BUILDERS[name]()
    assert reached.holds(reached.rig.status), f"state {name!r} does not hold"
    return reached


def _holds(effect: Effect, row: Row, rig: MatrixRig, before: object) -> bool:
    s = rig.status
    if effect in _MODES:
        return s.mode is _MODES[effect]
    if effect is Effect.TARGET_SET:
        axis, value = _TARGETS[row.command]
        target = s.position_target_ned_m
        return target is not None and math.isclose(target[axis], value, abs_tol=0.05)
    checks = {
        Effect.ARMED: lambda: s.armed,
        Effect.DISARMED: lambda: not s.armed,
        Effect.PAYLOAD: lambda: math.isclose(s.payload.payload_kg, 0.1, abs_tol=1e-6),
        Effect.GRAB_STARTED: lambda: s.gripper_busy,
        Effect.MISSION_ITEM_1: lambda: s.mission_current_seq == 1,
        Effect.TRANSFORMING_TO_GROUND: lambda: (
            s.transform.active and s.transform.target is Configuration.GROUND
        ),
        Effect.TRANSFORMING_TO_AIR: lambda: (
            s.transform.active and s.transform.target is Configuration.AIR
        ),
        Effect.GROUND: lambda: s.configuration is Configuration.GROUND,
        Effect.AIR: lambda: s.configuration is Configuration.AIR,
        Effect.REBOOTED: lambda: rig.vehicle.firmware is not before,
    }
    return checks[effect]()


@pytest.mark.slow
@pytest.mark.parametrize("row", TABLE, ids=[f"{r.command} | {r.state}" for r in TABLE])
def test_command_in_state_gets_the_documented_answer(row: Row) -> None:
    reached = _state(row.state)
    rig = checkpoint(reached)
    assert reached.holds(rig.status), row.state
    before = rig.vehicle.firmware
    answer = rig.command(SENDERS[row.command](rig))
    said = " | ".join(answer.texts)
    assert R(answer.result) is row.result, f"{R(answer.result).name}: {said}"
    if row.result in (R.DENIED, R.TEMPORARILY_REJECTED, R.FAILED):
        assert any(row.reason in t for t in answer.texts), said
        return
    effects = EFFECTS.get(row.command, ())
    if row.command in TRANSFORM_EFFECTS:
        effects = (TRANSFORM_EFFECTS[row.command][row.result],)
    for effect in effects:
        assert _holds(effect, row, rig, before), f"accepted but not {effect.value}"


def test_the_matrix_in_docs_mavlink_md_is_the_tested_table() -> None:
    assert gen_command_matrix.main(["--check"]) == 0, "run python tools/gen_command_matrix.py"
    section = gen_command_matrix.render()
    for command, how, _default, _by_state in COMMANDS:
        assert f"| {command} | {how} |" in section
