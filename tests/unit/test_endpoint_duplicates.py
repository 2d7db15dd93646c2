"""Network duplicates of a command frame are answered, never executed again (issue 10 item 3):
a link that duplicates and reorders delivers an old copy after later commands, which the
resend rule (the sender's last command only) would take for a new command."""

from __future__ import annotations

from hgar_fc.firmware.types import Arm, Disarm, Land, Takeoff
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import RECENT_COMMAND_FRAMES
from tests.unit.mavlink_helpers import of_type, quiet_setup

C = hgar


def _send(ep, gcs, frame: bytes, t_us: int):
    ep.receive(frame, t_us)
    return gcs.decode(ep.pump(t_us))


def test_a_late_copy_of_a_takeoff_after_land_is_answered_and_not_flown_again():
    ep, fw, gcs = quiet_setup()
    takeoff = gcs.command_long(C.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, 2.0)
    land = gcs.command_long(C.MAV_CMD_NAV_LAND)
    first = _send(ep, gcs, takeoff, 1000)
    _send(ep, gcs, land, 2000)
    late = _send(ep, gcs, takeoff, 3000)  # the same bytes again: a network duplicate
    assert [type(c) for c in fw.commands] == [Takeoff, Land]
    assert [a.result for a in of_type(first + late, "COMMAND_ACK")] == [C.MAV_RESULT_ACCEPTED] * 2
    assert (ep.stats.commands_executed, ep.stats.command_repeats) == (2, 1)


def test_arm_disarm_arm_still_arms_again_their_frames_differ():
    ep, fw, gcs = quiet_setup()
    for t, p1 in ((1000, 1), (2000, 0), (3000, 1)):  # QGC: confirmation 0 every time
        _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, p1), t)
    assert fw.commands == [Arm(force=False), Disarm(force=False), Arm(force=False)]
    assert ep.stats.command_repeats == 0


def test_the_memory_is_bounded_per_link():
    ep, fw, gcs = quiet_setup()
    old = gcs.command_long(C.MAV_CMD_NAV_LAND)
    _send(ep, gcs, old, 1000)
    for i in range(RECENT_COMMAND_FRAMES):  # other commands push it out
        _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND, float(i + 1)), 2000 + i)
    _send(ep, gcs, old, 100_000)
    assert len(fw.of_type(Land)) == RECENT_COMMAND_FRAMES + 2


def test_a_sender_that_never_numbers_its_frames_is_judged_on_every_command():
    """``msg.pack(mav)`` without ``mav.send`` leaves every frame at sequence 0: ARM, DISARM,
    ARM are then byte-identical ARMs and the third must arm again."""
    ep, fw, _ = quiet_setup()
    mav = hgar.MAVLink(None, 254, 190)  # not the set-up's numbering ground station

    def frame(p1: float) -> bytes:
        msg = hgar.MAVLink_command_long_message(
            1, 1, C.MAV_CMD_COMPONENT_ARM_DISARM, 0, p1, 0, 0, 0, 0, 0, 0
        )
        return msg.pack(mav)

    for t, p1 in ((1000, 1), (2000, 0), (3000, 1)):
        ep.receive(frame(p1), t)
        ep.pump(t)
    assert fw.commands == [Arm(force=False), Disarm(force=False), Arm(force=False)]
