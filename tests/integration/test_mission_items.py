"""Mission store validation and the item kinds the scenario test does not fly."""

from __future__ import annotations

import math

import pytest

from hgar_fc import CommandRefusedError, Simulation
from hgar_fc.firmware.plans import MissionStore
from hgar_fc.firmware.results import RefusalCode
from hgar_fc.firmware.types import (
    MissionItem,
    MissionItemKind,
    MissionItemReached,
    MissionType,
    PayloadSource,
    StatusEvent,
    UploadPlan,
)

K = MissionItemKind


@pytest.mark.parametrize(
    ("mission_type", "items", "reason"),
    [
        (MissionType.MISSION, (MissionItem(1, K.WAYPOINT, (0.0, 0.0, -2.0)),), "sequence number"),
        (MissionType.FENCE, (MissionItem(0, K.WAYPOINT, (0.0, 0.0, -2.0)),), "not valid"),
        (MissionType.RALLY, (MissionItem(0, K.TAKEOFF),), "not valid"),
        (MissionType.MISSION, (MissionItem(0, K.WAYPOINT, (math.nan, 0.0, -2.0)),), "non-finite"),
        (MissionType.MISSION, (MissionItem(0, K.DELAY, value=math.inf),), "non-finite"),
    ],
)
def test_invalid_plans_are_refused_and_the_old_plan_stays(mission_type, items, reason) -> None:
    store = MissionStore()
    good = (
        (MissionItem(0, K.RALLY_POINT, (1.0, 2.0, -3.0)),)
        if mission_type is MissionType.RALLY
        else ()
    )
    if good:
        assert store.replace(mission_type, good) is None
    refusal = store.replace(mission_type, items)
    assert refusal is not None and refusal.code is RefusalCode.INVALID_PLAN
    assert reason in refusal.text
    assert store.get(mission_type) == good


def test_fence_and_rally_plans_are_stored_beside_the_mission() -> None:
    sim = Simulation()
    fence = (MissionItem(0, K.FENCE_CIRCLE_INCLUSION, (0.0, 0.0, 0.0), value=50.0),)
    rally = (MissionItem(0, K.RALLY_POINT, (10.0, 0.0, -5.0)),)
    sim.command(UploadPlan(MissionType.FENCE, fence))
    sim.command(UploadPlan(MissionType.RALLY, rally))
    plans = sim.firmware.snapshot().plans
    assert plans[MissionType.FENCE] == fence and plans[MissionType.RALLY] == rally
    assert plans[MissionType.MISSION] == ()


def _run_to_completion(sim: Simulation, timeout_s: float) -> list:
    events: list = []
    end = sim.t_s + timeout_s
    while sim.t_s < end:
        sim.run_for(0.25)
        events.extend(sim.events())
        if any(isinstance(e, StatusEvent) and e.text == "Mission complete" for e in events):
            return events
    raise AssertionError(f"mission did not complete; events: {events[-5:]}")


def test_ground_mission_with_delay_speed_payload_and_gripper_items() -> None:
    sim = Simulation(configuration="ground", payload_kg=0.1, believed_payload_kg=0.0)
    plan = (
        MissionItem(0, K.GRIPPER, value=0.0),  # release: nothing carried
        MissionItem(1, K.CHANGE_SPEED, value=0.3),
        MissionItem(2, K.WAYPOINT, (1.5, 0.0, 0.0)),
        MissionItem(3, K.DELAY, value=2.0),
        MissionItem(4, K.GRIPPER, value=1.0),  # grab: the force sensor measures 0.1 kg
        MissionItem(5, K.SET_PAYLOAD, value=0.2),
        MissionItem(6, K.LOITER_TIME, value=1.0),
    )
    sim.upload_mission(plan)
    sim.arm()
    sim.start_mission()
    t0 = sim.t_s
    events = _run_to_completion(sim, 30.0)
    reached = [e for e in events if isinstance(e, MissionItemReached)]
    assert [e.seq for e in reached] == list(range(len(plan)))
    # CHANGE_SPEED 0.3 m/s capped the drive
    assert max(abs(v) for v in sim.log.vel_ned_m_s[:, 0]) <= 0.31
    assert sim.state.pos_ned_m[0] == pytest.approx(1.5, abs=0.06)
    assert sim.t_s - t0 >= 2.0 + 1.0 + 1.5 / 0.3  # delay + loiter + the slow drive
    # the last payload word is the SET_PAYLOAD item's; the grab before it measured 0.1 kg
    assert sim.firmware.status.payload.payload_kg == pytest.approx(0.2)
    assert sim.firmware.status.payload.source is PayloadSource.COMMANDED
    texts = [e.text for e in events if isinstance(e, StatusEvent)]
    assert any("payload 0.100 kg from force sensor" in t for t in texts)


def test_takeoff_item_fails_the_mission_in_ground_configuration() -> None:
    sim = Simulation(configuration="ground")
    sim.upload_mission((MissionItem(0, K.TAKEOFF, (0.0, 0.0, -2.0)),))
    sim.arm()
    sim.start_mission()
    sim.run_for(0.5)
    texts = [e.text for e in sim.events() if isinstance(e, StatusEvent)]
    assert any(
        "Mission item 0 failed: takeoff item while not in flight configuration" in t for t in texts
    )
    assert sim.state.mode == "Hold" and sim.state.landed


def test_start_mission_without_a_plan_is_refused() -> None:
    sim = Simulation()
    with pytest.raises(CommandRefusedError, match="no mission uploaded"):
        sim.start_mission()
