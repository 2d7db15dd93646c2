"""Containment (issue 10 item 7): an exception raised inside a handler is caught at the endpoint,
logged with its traceback at debug level, counted by kind, announced once by STATUSTEXT, and the
real firmware behind the endpoint keeps flying: a fault injected in a hover leaves it holding."""

from __future__ import annotations

import logging
import math

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.missions import MissionService
from tests.unit.mavlink_helpers import of_type, texts
from tests.unit.test_endpoint_firmware import ARM, Rig, _msgs

KIND = "MISSION_COUNT handler: ZeroDivisionError"
ANNOUNCEMENT = f"Internal error in {KIND}; contained, vehicle continues"


def _boom(*_args, **_kw):
    return 1 / 0


def _hovering_rig() -> Rig:
    rig = Rig()
    rig.run(1.0)
    rig.send(rig.gcs.command_long(ARM, 1))
    rig.send(rig.gcs.command_long(hgar.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 6), math.nan))
    rig.run(12.0)
    return rig


def test_a_fault_injected_in_flight_is_contained_and_the_vehicle_holds(monkeypatch, caplog):
    rig = _hovering_rig()
    fw = rig.vehicle.firmware
    before = fw.snapshot()
    assert before.armed and before.pos_ned_m[2] < -2.0, before.pos_ned_m  # airborne
    monkeypatch.setattr(MissionService, "on_count", _boom)
    mission_count = hgar.MAVLink_mission_count_message(1, 1, 3, 0)
    with caplog.at_level(logging.DEBUG, logger="hgar_fc.mavlink.endpoint"):
        rig.send(rig.gcs.pack(mission_count))
        timed = rig.run(0.5)
        rig.send(rig.gcs.pack(mission_count))
        rig.send(rig.gcs.command_long(hgar.MAV_CMD_REQUEST_MESSAGE, 148))
        timed += rig.run(5.0)
    said = texts(_msgs(timed))
    assert said.count(ANNOUNCEMENT) == 1
    assert rig.ep.stats.faults == {KIND: 2}
    debug = [r for r in caplog.records if r.levelno == logging.DEBUG and r.exc_info]
    assert len(debug) == 2 and debug[0].exc_info[0] is ZeroDivisionError
    acks = [m for m in of_type(_msgs(timed), "COMMAND_ACK") if m.command == 512]
    assert [a.result for a in acks] == [hgar.MAV_RESULT_ACCEPTED]  # a benign command still works
    after = fw.snapshot()
    assert after.armed
    drift = math.dist(after.pos_ned_m, before.pos_ned_m)
    assert drift < 0.5, (before.pos_ned_m, after.pos_ned_m)


def test_a_firmware_exception_is_answered_failed_and_counted(monkeypatch):
    rig = Rig()
    rig.run(0.5)
    monkeypatch.setattr(type(rig.vehicle.firmware), "handle_command", _boom)
    rig.send(rig.gcs.command_long(ARM, 1))
    timed = rig.run(0.1)
    (ack,) = [m for m in of_type(_msgs(timed), "COMMAND_ACK") if m.command == ARM]
    assert ack.result == hgar.MAV_RESULT_FAILED
    assert rig.ep.stats.faults == {"firmware Arm: ZeroDivisionError": 1}
