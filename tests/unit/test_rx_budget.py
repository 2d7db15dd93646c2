"""The per-tick receive budget (issue 10 item 8, docs/mavlink.md 2 "Load"): at most
``rx_budget_frames`` frames are handled per tick (vehicle time), links are served in turn so a
flooding peer cannot starve another link's command, what waits is served in later ticks, a full
queue drops and counts, and the counters reach the exit summary."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.app import RunSummary
from hgar_fc.firmware.types import Arm
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import RX_HANDLE_COST
from hgar_fc.mavlink.rx_budget import FairQueue
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type, quiet_streams

C = hgar


def _one(_item) -> int:
    return 1


def test_links_are_served_in_turn_within_the_budget_of_a_tick():
    q: FairQueue[str] = FairQueue(budget=3, queue_max=100)
    for i in range(10):
        q.push("flood", f"f{i}", 0)
    q.push("gcs", "cmd", 0)
    assert list(q.serve(0, _one)) == [("flood", "f0"), ("gcs", "cmd"), ("flood", "f1")]
    assert list(q.serve(0, _one)) == []  # the tick's budget is spent, however often it is asked
    assert len(q) == 8
    assert list(q.serve(1000, _one)) == [("flood", "f2"), ("flood", "f3"), ("flood", "f4")]
    assert q.counters.deferred == 3 and q.counters.served == 6


def test_the_turn_carries_over_to_the_next_tick():
    q: FairQueue[str] = FairQueue(budget=1, queue_max=100)
    for key in "abc":
        q.push(key, key + "0", 0)
        q.push(key, key + "1", 0)
    served = [key for t in range(6) for key, _ in q.serve(t * 1000, _one)]
    assert served == ["a", "b", "c", "a", "b", "c"]


def test_costly_items_take_more_of_the_budget_and_the_last_may_overdraw():
    q: FairQueue[int] = FairQueue(budget=5, queue_max=100)
    for cost in (4, 4, 4, 1):
        q.push("a", cost, 0)
    assert [item for _, item in q.serve(0, lambda c: c)] == [4, 4]  # 4 leaves 1, the next overdraws
    assert [item for _, item in q.serve(1000, lambda c: c)] == [4, 1]


def test_parts_pushed_in_front_keep_the_links_order_and_turn():
    q: FairQueue[str] = FairQueue(budget=100, queue_max=100)
    q.push("a", "datagram1", 0)
    q.push("a", "datagram2", 0)
    q.push("b", "datagram", 0)
    out = []
    for key, item in q.serve(0, _one):
        out.append(item if key == "a" else "b:" + item)
        if item == "datagram1":
            q.push_front("a", ["frame1a", "frame1b"], 0)
    assert out == ["datagram1", "b:datagram", "frame1a", "frame1b", "datagram2"]


def test_a_full_queue_drops_and_counts_and_keeps_the_order():
    q: FairQueue[int] = FairQueue(budget=100, queue_max=4)
    assert [q.push("a", i, 0) for i in range(6)] == [True] * 4 + [False] * 2
    assert q.counters.dropped == 2
    assert [item for _, item in q.serve(0, _one)] == [0, 1, 2, 3]


def test_the_byte_bound_drops_and_serving_makes_room_again():
    q: FairQueue[bytes] = FairQueue(budget=1, queue_max=100, bytes_max=10)
    assert [q.push("a", b"x" * 4, 0, 4) for _ in range(3)] == [True, True, False]
    assert q.counters.dropped == 1
    ((key, item),) = q.serve(0, _one)
    q.release(key, len(item))
    assert q.push("a", b"y" * 6, 0, 6) and not q.push("a", b"z", 0, 1)


def test_take_all_and_forget_leave_the_other_links_queued():
    q: FairQueue[int] = FairQueue(budget=10, queue_max=10)
    q.push("a", 1, 0)
    q.push("b", 2, 0)
    q.push("a", 3, 0)
    assert q.take_all("a") == [1, 3]
    assert q.forget("b") == 1 and len(q) == 0 and list(q.serve(0, _one)) == []


class _PerItemModel:
    """The queueing rule item by item, written out here (the spec ``push_all`` must match for
    a run): an empty queue takes any item, a queue of ``queue_max`` items none, and an item
    whose bytes would pass ``bytes_max`` is refused while later smaller ones may fit."""

    def __init__(self, queue_max: int, bytes_max: int | None) -> None:
        self.queue_max, self.bytes_max = queue_max, bytes_max
        self.queues: dict[str, list[str]] = {}
        self.bytes: dict[str, int] = {}
        self.dropped = 0

    def push(self, key: str, item: str, size: int) -> None:
        q = self.queues.get(key, [])
        held = self.bytes.get(key, 0)
        if q and (
            len(q) >= self.queue_max
            or (self.bytes_max is not None and held + size > self.bytes_max)
        ):
            self.dropped += 1
            return
        self.queues[key] = [*q, item]
        self.bytes[key] = held + size


@settings(max_examples=200, deadline=None)
@given(
    runs=st.lists(
        st.tuples(
            st.sampled_from("abc"),
            st.lists(st.integers(min_value=0, max_value=120), min_size=1, max_size=30),
        ),
        max_size=12,
    ),
    queue_max=st.integers(min_value=1, max_value=20),
    bytes_max=st.none() | st.integers(min_value=1, max_value=400),
)
def test_a_run_is_queued_as_its_items_one_by_one(runs, queue_max, bytes_max):
    q: FairQueue[str] = FairQueue(budget=1000, queue_max=queue_max, bytes_max=bytes_max)
    model = _PerItemModel(queue_max, bytes_max)
    for r, (key, sizes) in enumerate(runs):
        items = [f"{key}{r}.{i}" for i in range(len(sizes))]
        for item, size in zip(items, sizes, strict=True):
            model.push(key, item, size)
        q.push_all(key, items, sizes, 0)
    assert q.counters.dropped == model.dropped
    assert len(q) == sum(len(v) for v in model.queues.values())
    # round robin from the first link queued: the model's links in their first push's order
    served: dict[str, list[str]] = {}
    for key, item in q.serve(0, _one):
        served.setdefault(key, []).append(item)
    assert served == model.queues
    assert list(served) == list(model.queues)


def test_bad_budget_is_refused():
    with pytest.raises(ValueError):
        FairQueue(budget=0, queue_max=1)


def _param_read(gcs: Gcs, index: int) -> bytes:
    return gcs.pack(C.MAVLink_param_request_read_message(1, 1, b"", index))


def _flooded(budget: int = 16, queue: int = 64):
    ep, fw = endpoint(rx_budget_frames=budget, rx_queue_datagrams=queue)
    gcs, flooder = Gcs(), Gcs(sysid=42, compid=191)
    for link, who in (("gcs", gcs), ("flood", flooder)):
        quiet_streams(ep, who, 0, link)
    fw.commands.clear()
    return ep, fw, gcs, flooder


def test_a_command_is_answered_in_its_tick_while_another_link_floods():
    ep, fw, gcs, flooder = _flooded()
    flood = [("flood", _param_read(flooder, i % 5)) for i in range(40)]
    arm = ("gcs", gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    ep.receive_datagrams([*flood[:20], arm, *flood[20:]], 1000)
    assert fw.commands == [Arm(force=False)]
    acks = of_type(gcs.decode(ep.pump(1000, "gcs")), "COMMAND_ACK")
    assert [a.result for a in acks] == [C.MAV_RESULT_ACCEPTED]
    answered = of_type(flooder.decode(ep.pump(1000, "flood")), "PARAM_VALUE")
    assert 1 <= len(answered) < 40 and ep.rx_backlog > 0


def test_handled_frames_per_tick_are_bounded_and_what_waits_comes_later_in_order():
    budget = 16
    ep, _fw, _gcs, flooder = _flooded(budget)
    ep.receive_datagrams([("flood", _param_read(flooder, i % 5)) for i in range(40)], 1000)
    per_tick, indices = [], []
    t = 1000
    while True:
        values = of_type(flooder.decode(ep.pump(t, "flood")), "PARAM_VALUE")
        per_tick.append(len(values))
        indices += [m.param_index for m in values]
        if not ep.rx_backlog:
            break
        t += 1000
        ep.receive_datagrams((), t)
    # Each handled frame costs 1 (its datagram) + RX_HANDLE_COST; the last may overdraw.
    assert max(per_tick) <= -(-budget // (1 + RX_HANDLE_COST))
    assert indices == [i % 5 for i in range(40)]
    assert ep.rx_budget.deferred > 0 and ep.rx_budget.dropped == 0


def test_a_flood_beyond_the_queue_is_dropped_counted_and_reported_in_the_summary():
    ep, _fw, _gcs, flooder = _flooded(queue=8)
    heartbeat = ("flood", Gcs(sysid=7).heartbeat(C.MAV_TYPE_QUADROTOR))
    ep.receive_datagrams([("flood", _param_read(flooder, 1)) for _ in range(20)], 1000)
    assert ep.rx_budget.dropped == 20 - 8  # all 20 arrive before the tick's budget is served
    for t in range(2000, 20000, 1000):
        ep.receive_datagrams([heartbeat] if t == 2000 else (), t)
    line = ep.stats.rx_line(ep.rx_budget)
    assert "heartbeat not from a GCS 1" in line
    assert "dropped (queue full) 12" in line
    summary = RunSummary(1.0, 1.0, 1.0, 0.1, 0, 0, 0, 1000, 0, 0, 1, 1, 1, 1, rx=line)
    assert summary.line().endswith(line)


def test_receive_outside_the_budget_handles_what_the_link_has_queued_first():
    ep, _fw, _gcs, flooder = _flooded(budget=1)
    ep.receive_datagrams([("flood", _param_read(flooder, i)) for i in range(3)], 1000)
    ep.receive(_param_read(flooder, 3), 1000, "flood")
    values = flooder.decode(ep.pump(1000, "flood"))
    assert [m.param_index for m in values] == [0, 1, 2, 3] and ep.rx_backlog == 0
