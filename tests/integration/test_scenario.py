"""The issue's in-process scenario: drive 5 m folded, unfold, take off to 3 m, fly 10 m, land,
fold and drive back -- once as direct commands and once as one mission plan."""

from __future__ import annotations

import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.types import (
    Configuration,
    LongCommandFinished,
    MissionCurrentChanged,
    MissionItem,
    MissionItemKind,
    MissionItemReached,
    ModeId,
    Result,
    StatusEvent,
)

pytestmark = pytest.mark.slow
K = MissionItemKind


def _check_flight_leg(sim: Simulation, log_from_s: float) -> None:
    log = sim.log
    leg = log.t_s >= log_from_s
    altitude = -log.pos_ned_m[leg, 2]
    assert altitude.max() == pytest.approx(3.0, abs=0.05)
    assert log.pos_ned_m[leg, 0].max() == pytest.approx(15.0, abs=0.1)


def test_scenario_as_direct_commands() -> None:
    sim = Simulation(configuration="ground", log_rate_hz=20)
    sim.arm()
    sim.drive_to(5.0, 0.0)
    sim.run_until(lambda s: sim.firmware.status.drive_reached_target is not None, timeout_s=15.0)
    assert sim.state.pos_ned_m[0] == pytest.approx(5.0, abs=0.06)
    assert sim.state.configuration == "ground" and sim.state.landed
    sim.run_for(0.5)
    sim.transform("air")
    sim.run_until(lambda s: s.configuration == "air", timeout_s=15.0)
    t_flight = sim.t_s
    sim.takeoff(3.0)
    sim.run_until(lambda s: s.mode == "Hold" and not s.landed, timeout_s=20.0)
    sim.goto(15.0, 0.0, 3.0)
    sim.run_until(lambda s: abs(s.pos_ned_m[0] - 15.0) < 0.05, timeout_s=30.0)
    sim.land()
    sim.run_until(lambda s: s.landed, timeout_s=30.0)
    _check_flight_leg(sim, t_flight)
    assert not sim.state.hard_landing
    sim.run_for(0.5)
    sim.transform("ground")
    sim.run_until(lambda s: s.configuration == "ground", timeout_s=15.0)
    sim.run_for(0.5)
    sim.drive_to(0.0, 0.0)
    sim.run_until(
        lambda s: sim.firmware.status.drive_reached_target == (0.0, 0.0),
        timeout_s=40.0,
    )
    final = sim.state
    assert final.pos_ned_m[:2] == pytest.approx((0.0, 0.0), abs=0.06)
    assert final.configuration == "ground" and final.armed
    finished = [e for e in sim.events() if isinstance(e, LongCommandFinished)]
    assert [f.result for f in finished] == [Result.ACCEPTED, Result.ACCEPTED]


def test_scenario_as_one_mission() -> None:
    plan = (
        MissionItem(0, K.WAYPOINT, (5.0, 0.0, 0.0)),
        MissionItem(1, K.TRANSFORM, value=float(Configuration.AIR)),
        MissionItem(2, K.TAKEOFF, (5.0, 0.0, -3.0)),
        MissionItem(3, K.WAYPOINT, (15.0, 0.0, -3.0)),
        MissionItem(4, K.LAND),
        MissionItem(5, K.TRANSFORM, value=float(Configuration.GROUND)),
        MissionItem(6, K.WAYPOINT, (0.0, 0.0, 0.0)),
    )
    sim = Simulation(configuration="ground", log_rate_hz=20)
    sim.upload_mission(plan)
    sim.arm()
    sim.start_mission()
    events = []
    end = sim.t_s + 120.0
    while sim.t_s < end:
        sim.run_for(0.5)
        events.extend(sim.events())
        if any(isinstance(e, StatusEvent) and e.text == "Mission complete" for e in events):
            break
    reached = [e.seq for e in events if isinstance(e, MissionItemReached)]
    assert reached == list(range(len(plan)))
    current = [e.seq for e in events if isinstance(e, MissionCurrentChanged)]
    assert current == sorted(current) and current[-1] == len(plan) - 1
    _check_flight_leg(sim, 0.0)
    final = sim.state
    assert final.configuration == "ground" and final.landed and final.armed
    assert final.pos_ned_m[:2] == pytest.approx((0.0, 0.0), abs=0.06)
    assert sim.firmware.status.mode is ModeId.HOLD
    assert not any(isinstance(e, StatusEvent) and "failed" in e.text for e in events)
