"""The status contract, in process: when a command's ACK (the immediate one, or a long command's
final one) is given, the next command -- sent in the same tick, before any further firmware
update -- and the next telemetry snapshot already see every state it promised.

The vehicle runs as the emulator runs it (1 kHz ticks: firmware at 500 Hz, then physics, then the
command/telemetry side), and each case is repeated 200 times from a checkpoint (a deep copy of the
vehicle) taken a varying number of ticks before the ACK, so the command and its ACK fall after
firmware ticks and between them.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import pytest

from hgar_fc.firmware.results import CommandResult, RefusalCode, Result
from hgar_fc.firmware.types import (
    Arm,
    CancelTransform,
    Command,
    Configuration,
    Disarm,
    Land,
    LandedState,
    LongCommandFinished,
    MissionItem,
    MissionItemKind,
    MissionType,
    ModeId,
    SetMode,
    SetPayload,
    StartMission,
    Takeoff,
    TelemetrySnapshot,
    Transform,
    UploadPlan,
)
from hgar_fc.vehicle import Vehicle, build_registry

REPETITIONS = 200
SPREAD_TICKS = 7
"""A repetition starts 1..SPREAD_TICKS physics ticks before the ACK's tick."""


class Rig:
    """One vehicle in lockstep; ``tick`` is one 1 kHz scheduler tick (firmware, physics)."""

    def __init__(self, configuration: str = "air") -> None:
        self.vehicle = Vehicle(build_registry(), configuration=configuration)
        self.fw = self.vehicle.firmware
        self.t_us = 0
        self.tick()

    def tick(self) -> list:
        t = self.t_us
        if t % 2000 == 0:
            self.vehicle.firmware_tick(t)
        self.vehicle.physics_tick(t)
        self.t_us += 1000
        return self.fw.drain_events()

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds * 1000)):
            self.tick()

    def until_final(self, limit_s: float) -> LongCommandFinished:
        for _ in range(round(limit_s * 1000)):
            for ev in self.tick():
                if isinstance(ev, LongCommandFinished):
                    return ev
        raise AssertionError(f"no final answer within {limit_s} s")

    def command(self, cmd: Command) -> CommandResult:
        return self.fw.handle_command(cmd)


def _ok(result: CommandResult) -> None:
    assert result.ok, result


@dataclass(frozen=True)
class LongCase:
    """A long command: ``start`` it on the prepared rig; at its final ACK the promise holds."""

    name: str
    prepare: Callable[[], Rig]
    start: Callable[[Rig], None]
    final: Result
    promised: Callable[[TelemetrySnapshot], bool]
    probe: Command
    expect: Callable[[CommandResult], bool]


def _armed(configuration: str) -> Rig:
    rig = Rig(configuration)
    _ok(rig.command(Arm()))
    rig.run(0.1)
    return rig


def _cancel_after(seconds: float, target: Configuration) -> Callable[[Rig], None]:
    def start(rig: Rig) -> None:
        _ok(rig.command(Transform(target)))
        rig.run(seconds)
        _ok(rig.command(CancelTransform()))

    return start


LONG_CASES = [
    LongCase(
        "fold",
        lambda: _armed("air"),
        lambda rig: _ok(rig.command(Transform(Configuration.GROUND))),
        Result.ACCEPTED,
        lambda s: s.configuration is Configuration.GROUND,
        Transform(Configuration.AIR),
        lambda r: r.result is Result.IN_PROGRESS,
    ),
    LongCase(
        "unfold",
        lambda: _armed("ground"),
        lambda rig: _ok(rig.command(Transform(Configuration.AIR))),
        Result.ACCEPTED,
        lambda s: s.configuration is Configuration.AIR,
        Takeoff(1.5),
        lambda r: r.result is Result.ACCEPTED,
    ),
    LongCase(
        "fold cancelled",
        lambda: _armed("air"),
        _cancel_after(1.0, Configuration.GROUND),
        Result.CANCELLED,
        lambda s: s.configuration is Configuration.AIR,
        Takeoff(1.5),
        lambda r: r.result is Result.ACCEPTED,
    ),
    LongCase(
        "unfold cancelled",
        lambda: _armed("ground"),
        _cancel_after(1.5, Configuration.AIR),
        Result.CANCELLED,
        lambda s: s.configuration is Configuration.GROUND,
        Takeoff(1.5),
        lambda r: r.code is RefusalCode.GROUND_CONFIGURATION,
    ),
]


@pytest.mark.slow
@pytest.mark.parametrize("case", LONG_CASES, ids=[c.name for c in LONG_CASES])
def test_long_command_final_ack_and_the_next_command_see_the_same_state(case: LongCase) -> None:
    rig = case.prepare()
    case.start(rig)
    probe_run = copy.deepcopy(rig)
    final = probe_run.until_final(15.0)
    assert final.result is case.final
    final_tick = probe_run.t_us
    # Checkpoints a few ticks before the final ACK's tick.
    rig.run((final_tick - rig.t_us) / 1e6 - (SPREAD_TICKS + 1) / 1000)
    checkpoint = copy.deepcopy(rig)
    for i in range(REPETITIONS):
        run = copy.deepcopy(checkpoint)
        run.run((i % SPREAD_TICKS) / 1000)
        ev = run.until_final(1.0)
        assert ev.result is case.final, (i, ev)
        snap = run.fw.snapshot()
        assert case.promised(snap), (i, snap.configuration)
        assert not run.fw.status.transform.active
        answer = run.command(case.probe)
        assert case.expect(answer), (i, answer)


@dataclass(frozen=True)
class QuickCase:
    """A state-changing command answered at once: right after the ACK the promise holds."""

    name: str
    prepare: Callable[[], Rig]
    command: Command
    promised: Callable[[TelemetrySnapshot], bool]
    probe: Command
    expect: Callable[[CommandResult], bool]


def _flying() -> Rig:
    rig = _armed("air")
    _ok(rig.command(Takeoff(1.5)))
    rig.run(6.0)
    assert rig.fw.status.flying and rig.fw.status.mode is ModeId.HOLD
    return rig


def _with_mission() -> Rig:
    rig = _armed("air")
    plan = (MissionItem(0, MissionItemKind.TAKEOFF), MissionItem(1, MissionItemKind.LAND))
    _ok(rig.command(UploadPlan(MissionType.MISSION, plan)))
    return rig


QUICK_CASES = [
    QuickCase(
        "arm",
        lambda: Rig("air"),
        Arm(),
        lambda s: s.armed and s.prearm_ok,
        Takeoff(1.5),
        lambda r: r.result is Result.ACCEPTED,
    ),
    QuickCase(
        "disarm",
        lambda: _armed("air"),
        Disarm(),
        lambda s: not s.armed,
        Takeoff(1.5),
        lambda r: r.code is RefusalCode.NOT_ARMED,
    ),
    QuickCase(
        "takeoff",
        lambda: _armed("air"),
        Takeoff(1.5),
        lambda s: s.mode is ModeId.TAKEOFF and s.landed_state is LandedState.TAKEOFF,
        Disarm(force=False),
        lambda r: r.result is Result.ACCEPTED,
    ),
    QuickCase(
        "land",
        _flying,
        Land(),
        lambda s: s.mode is ModeId.LAND and s.landed_state is LandedState.LANDING,
        Disarm(),
        lambda r: r.code is RefusalCode.FLYING,
    ),
    QuickCase(
        "mode change",
        lambda: Rig("air"),
        SetMode(ModeId.LAND),
        lambda s: s.mode is ModeId.LAND and not s.prearm_ok,
        Arm(),
        lambda r: r.code is RefusalCode.MODE_FORBIDS_ARMING,
    ),
    QuickCase(
        "mission start",
        _with_mission,
        StartMission(),
        lambda s: s.mode is ModeId.MISSION and s.mission_active,
        UploadPlan(MissionType.MISSION, ()),
        lambda r: r.code is RefusalCode.MISSION_RUNNING,
    ),
    QuickCase(
        "set payload",
        lambda: _armed("air"),
        SetPayload(0.2),
        lambda s: abs(s.payload_kg - 0.2) < 1e-12,
        SetPayload(0.3),
        lambda r: r.code is RefusalCode.OUT_OF_RANGE,
    ),
]


@pytest.mark.parametrize("case", QUICK_CASES, ids=[c.name for c in QUICK_CASES])
def test_state_changing_command_and_the_next_command_in_the_same_tick(case: QuickCase) -> None:
    checkpoint = case.prepare()
    for i in range(REPETITIONS):
        run = copy.deepcopy(checkpoint)
        run.run((i % SPREAD_TICKS) / 1000)
        answer = run.command(case.command)
        assert answer.result is Result.ACCEPTED, (i, answer)
        assert case.promised(run.fw.snapshot()), i
        probe = run.command(case.probe)
        assert case.expect(probe), (i, probe)
