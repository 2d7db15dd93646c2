"""The per-tick receive budget (issue 10 item 8, docs/mavlink.md 2 "Load"): at most
``rx_budget_frames`` frames are handled per tick (vehicle time), links are served in turn so a
flooding peer cannot starve another link's command, what waits is served in later ticks, a full
queue drops and counts, and the counters reach the exit summary."""

from __future__ import annotations

import pytest

from hgar_fc.app import RunSummary
from hgar_fc.firmware.types import Arm
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.rx_budget import FairQueue
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type, quiet_streams

C = hgar


def test_links_are_served_in_turn_within_the_budget_of_a_tick():
    q: FairQueue[str] = FairQueue(budget=3, queue_max=100)
    for i in range(10):
        q.push("flood", f"f{i}", 0)
    q.push("gcs", "cmd", 0)
    assert list(q.serve(0)) == [("flood", "f0"), ("gcs", "cmd"), ("flood", "f1")]
    assert list(q.serve(0)) == []  # the tick's budget is spent, however often it is asked
    assert len(q) == 8
    assert list(q.serve(1000)) == [("flood", "f2"), ("flood", "f3"), ("flood", "f4")]
    assert q.counters.deferred == 3 and q.counters.served == 6


def test_the_turn_carries_over_to_the_next_tick():
    q: FairQueue[str] = FairQueue(budget=1, queue_max=100)
    for key in "abc":
        q.push(key, key + "0", 0)
        q.push(key, key + "1", 0)
    served = [key for t in range(6) for key, _ in q.serve(t * 1000)]
    assert served == ["a", "b", "c", "a", "b", "c"]


def test_a_full_queue_drops_and_counts_and_keeps_the_order():
    q: FairQueue[int] = FairQueue(budget=100, queue_max=4)
    assert [q.push("a", i, 0) for i in range(6)] == [True] * 4 + [False] * 2
    assert q.counters.dropped == 2
    assert [item for _, item in q.serve(0)] == [0, 1, 2, 3]


def test_take_all_and_forget_leave_the_other_links_queued():
    q: FairQueue[int] = FairQueue(budget=10, queue_max=10)
    q.push("a", 1, 0)
    q.push("b", 2, 0)
    q.push("a", 3, 0)
    assert q.take_all("a") == [1, 3]
    assert q.forget("b") == 1 and len(q) == 0 and list(q.serve(0)) == []


def test_bad_budget_is_refused():
    with pytest.raises(ValueError):
        FairQueue(budget=0, queue_max=1)


def _param_read(gcs: Gcs, index: int) -> bytes:
    return gcs.pack(C.MAVLink_param_request_read_message(1, 1, b"", index))


def test_a_command_is_answered_in_its_tick_while_another_link_floods():
    ep, fw = endpoint(rx_budget_frames=4, rx_queue_frames=64)
    gcs, flooder = Gcs(), Gcs(sysid=42, compid=191)
    for link, who in (("gcs", gcs), ("flood", flooder)):
        quiet_streams(ep, who, 0, link)
    fw.commands.clear()
    flood = [("flood", _param_read(flooder, i % 5)) for i in range(40)]
    arm = ("gcs", gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    ep.receive_datagrams([*flood[:20], arm, *flood[20:]], 1000)
    assert fw.commands == [Arm(force=False)]
    acks = of_type(gcs.decode(ep.pump(1000, "gcs")), "COMMAND_ACK")
    assert [a.result for a in acks] == [C.MAV_RESULT_ACCEPTED]
    answered = of_type(flooder.decode(ep.pump(1000, "flood")), "PARAM_VALUE")
    assert len(answered) == 3  # the budget of 4, one of them the command
    assert ep.rx_backlog == 37


def test_what_waits_is_served_in_later_ticks_in_order_and_counted():
    ep, _fw = endpoint(rx_budget_frames=4, rx_queue_frames=64)
    flooder = Gcs(sysid=42, compid=191)
    quiet_streams(ep, flooder, 0, "flood")
    ep.receive_datagrams([("flood", _param_read(flooder, i % 5)) for i in range(10)], 1000)
    indices = []
    t = 1000
    while True:
        indices += [m.param_index for m in flooder.decode(ep.pump(t, "flood"))]
        if not ep.rx_backlog:
            break
        t += 1000
        ep.receive_datagrams((), t)
    assert t == 3000  # 4 + 4 + 2 frames over three ticks
    assert indices == [i % 5 for i in range(10)]
    assert ep.rx_budget.deferred == 6 and ep.rx_budget.dropped == 0


def test_a_flood_beyond_the_queue_is_dropped_counted_and_reported_in_the_summary():
    ep, _fw = endpoint(rx_budget_frames=4, rx_queue_frames=8)
    flooder = Gcs(sysid=42, compid=191)
    quiet_streams(ep, flooder, 0, "flood")
    heartbeat = ("flood", Gcs(sysid=7).heartbeat(C.MAV_TYPE_QUADROTOR))
    ep.receive_datagrams([("flood", _param_read(flooder, 1)) for _ in range(20)], 1000)
    ep.receive_datagrams([heartbeat], 1000)
    assert ep.rx_budget.dropped == 20 - 8  # all 20 arrive before the 4 of the tick are served
    line = ep.stats.rx_line(ep.rx_budget)
    assert "heartbeat not from a GCS 1" in line
    assert "dropped (queue full) 12" in line
    summary = RunSummary(1.0, 1.0, 1.0, 0.1, 0, 0, 0, 1000, 0, 0, 1, 1, 1, 1, rx=line)
    assert summary.line().endswith(line)


def test_receive_outside_the_budget_handles_what_the_link_has_queued_first():
    ep, _fw = endpoint(rx_budget_frames=1, rx_queue_frames=64)
    flooder = Gcs(sysid=42, compid=191)
    quiet_streams(ep, flooder, 0, "flood")
    ep.receive_datagrams([("flood", _param_read(flooder, i)) for i in range(3)], 1000)
    ep.receive(_param_read(flooder, 3), 1000, "flood")
    values = flooder.decode(ep.pump(1000, "flood"))
    assert [m.param_index for m in values] == [0, 1, 2, 3] and ep.rx_backlog == 0
