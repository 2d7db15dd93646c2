"""The endpoint in front of the real firmware (``Vehicle``: plant + sensors + ``Firmware``), for
the behaviour that depends on it: arming refusals, the fold's IN_PROGRESS -> ACCEPTED, cancel."""

from __future__ import annotations

import itertools

import pytest

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import MavlinkEndpoint
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import Vehicle, build_registry
from tests.unit.mavlink_helpers import Gcs, of_type, texts

ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM
FOLD = hgar.MAV_CMD_HGAR_TRANSFORM
MAV_RESULT_CANCELLED = 6  # upstream common.xml; newer than pymavlink 2.4.50


class Rig:
    """Lockstep: physics 1 kHz, firmware 500 Hz, endpoint pumped every tick."""

    def __init__(self, configuration: str = "air") -> None:
        self.vehicle = Vehicle(build_registry(LINK_PARAMS), configuration=configuration)
        self.ep = MavlinkEndpoint(self.vehicle.firmware)
        self.gcs = Gcs()
        self.t_us = 0

    def send(self, frame: bytes) -> None:
        self.ep.receive(frame, self.t_us)

    def run(self, seconds: float) -> list:
        msgs = []
        end = self.t_us + round(seconds * 1e6)
        v = self.vehicle
        while self.t_us < end:
            t = self.t_us
            v.physics_tick(t)
            if t % 2000 == 0:
                v.firmware_tick(t)
            msgs += [(t, m) for m in self.gcs.decode(self.ep.pump(t))]
            self.t_us += 1000
        return msgs


def _acks(timed):
    return [(t, m.result, m.progress) for t, m in timed if m.get_type() == "COMMAND_ACK"]


def _msgs(timed):
    return [m for _, m in timed]


def test_before_the_first_update_streams_wait_and_commands_are_answered():
    rig = Rig()
    rig.send(rig.gcs.command_long(ARM, 1))
    replies = rig.gcs.decode(rig.ep.pump(0))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_TEMPORARILY_REJECTED
    assert texts(replies) == ["Arming denied: no sensor data yet"]
    assert of_type(replies, "HEARTBEAT") == []
    assert rig.ep.stats.handler_errors == 0
    assert of_type(_msgs(rig.run(1.0)), "HEARTBEAT")


def test_arming_refused_by_the_mode_then_forced():
    rig = Rig()
    rig.run(0.5)
    rig.send(rig.gcs.command_long(hgar.MAV_CMD_DO_SET_MODE, 1, 4, 6))  # PX4 AUTO/LAND
    rig.send(rig.gcs.command_long(ARM, 1))
    timed = rig.run(0.1)
    assert [r for _, r, _ in _acks(timed)] == [hgar.MAV_RESULT_ACCEPTED, hgar.MAV_RESULT_DENIED]
    assert "Arming denied: arming not allowed in Land mode" in texts(_msgs(timed))
    rig.send(rig.gcs.command_long(ARM, 1, 21196))
    timed = rig.run(0.1)
    assert [r for _, r, _ in _acks(timed)] == [hgar.MAV_RESULT_ACCEPTED]
    hb = of_type(_msgs(rig.run(1.0)), "HEARTBEAT")[-1]
    assert hb.base_mode & hgar.MAV_MODE_FLAG_SAFETY_ARMED


def _arm(rig: Rig) -> None:
    rig.run(0.5)
    rig.send(rig.gcs.command_long(ARM, 1))
    assert [r for _, r, _ in _acks(rig.run(0.1))] == [hgar.MAV_RESULT_ACCEPTED]


def test_fold_in_progress_then_accepted_and_ground_configuration():
    rig = Rig("air")
    _arm(rig)
    t0 = rig.t_us
    rig.send(rig.gcs.command_long(FOLD, hgar.HGAR_CONFIGURATION_GROUND))
    timed = rig.run(10.0)
    acks = _acks(timed)
    progress = [(t, p) for t, r, p in acks if r == hgar.MAV_RESULT_IN_PROGRESS]
    finals = [(t, r) for t, r, _ in acks if r != hgar.MAV_RESULT_IN_PROGRESS]
    assert finals and finals == [finals[0]] and finals[0][1] == hgar.MAV_RESULT_ACCEPTED
    assert progress[0][0] == t0  # the immediate answer
    periods = [b[0] - a[0] for a, b in itertools.pairwise(progress)]
    assert periods and all(p == 500_000 for p in periods)  # about 2 Hz
    values = [p for _, p in progress]
    assert values == sorted(values) and values[-1] > 80
    assert finals[0][0] > progress[-1][0]
    statuses = [m for m in _msgs(timed) if m.get_type() == "HGAR_STATUS"]
    assert statuses[0].configuration == hgar.HGAR_CONFIGURATION_TRANSFORMING_TO_GROUND
    assert statuses[-1].configuration == hgar.HGAR_CONFIGURATION_GROUND
    assert statuses[-1].arm_lock == 0b1111
    assert any("stage B" in text for text in texts(_msgs(timed)))


@pytest.mark.parametrize(
    ("start", "target", "promised"),
    [
        ("air", hgar.HGAR_CONFIGURATION_GROUND, hgar.HGAR_CONFIGURATION_GROUND),
        ("ground", hgar.HGAR_CONFIGURATION_AIR, hgar.HGAR_CONFIGURATION_AIR),
    ],
)
def test_the_promised_state_arrives_before_the_final_ack(start, target, promised):
    """A client that reads its latest HGAR_STATUS / HEARTBEAT / EXTENDED_SYS_STATE when the final
    ACK arrives sees the finished transform, not a state one stream period old."""
    rig = Rig(start)
    _arm(rig)
    rig.send(rig.gcs.command_long(FOLD, target))
    timed = rig.run(10.0)
    msgs = _msgs(timed)
    final = next(
        i
        for i, m in enumerate(msgs)
        if m.get_type() == "COMMAND_ACK" and m.result != hgar.MAV_RESULT_IN_PROGRESS
    )
    assert msgs[final].result == hgar.MAV_RESULT_ACCEPTED
    before = msgs[:final]
    latest = {m.get_type(): m for m in before}
    assert latest["HGAR_STATUS"].configuration == promised
    assert latest["HGAR_STATUS"].arm_lock == 0b1111
    assert latest["HEARTBEAT"].base_mode & hgar.MAV_MODE_FLAG_SAFETY_ARMED
    assert latest["EXTENDED_SYS_STATE"].landed_state == hgar.MAV_LANDED_STATE_ON_GROUND
    # and sent in the same tick as the ACK, immediately before it
    t_final = timed[final][0]
    assert [m.get_type() for t, m in timed[final - 3 : final] if t == t_final] == [
        "HEARTBEAT",
        "EXTENDED_SYS_STATE",
        "HGAR_STATUS",
    ]


def test_cancelled_fold_returns_cancelled():
    rig = Rig("air")
    _arm(rig)
    rig.send(rig.gcs.command_long(FOLD, hgar.HGAR_CONFIGURATION_GROUND))
    rig.run(1.2)
    rig.send(rig.gcs.command_cancel(FOLD))
    timed = rig.run(6.0)
    finals = [r for _, r, _ in _acks(timed) if r != hgar.MAV_RESULT_IN_PROGRESS]
    assert finals == [MAV_RESULT_CANCELLED]
    last = [m for m in _msgs(timed) if m.get_type() == "HGAR_STATUS"][-1]
    assert last.configuration == hgar.HGAR_CONFIGURATION_AIR


@pytest.mark.parametrize("configuration", ["air", "ground"])
def test_fold_request_while_disarmed_is_denied_with_the_firmware_reason(configuration):
    rig = Rig(configuration)
    rig.run(0.5)
    rig.send(rig.gcs.command_long(FOLD, hgar.HGAR_CONFIGURATION_GROUND))
    timed = rig.run(0.1)
    assert [r for _, r, _ in _acks(timed)] == [hgar.MAV_RESULT_DENIED]
    assert any(text.startswith("Transform refused") for text in texts(_msgs(timed)))


def test_full_parameter_table_of_the_vehicle():
    rig = Rig()
    rig.send(rig.gcs.pack(hgar.MAVLink_param_request_list_message(1, 1)))
    values = of_type(_msgs(rig.run(2.0)), "PARAM_VALUE")
    n = len(rig.vehicle.registry)
    assert n > len(LINK_PARAMS)
    assert sorted(v.param_index for v in values) == list(range(n))
    assert {v.param_count for v in values} == {n}
