"""The status contract over UDP, in lockstep: the emulator (``hgar_fc.app.Emulator``) on real
loopback sockets, ticked one scheduler tick at a time. A GCS socket sends a command, ticks until
its COMMAND_ACK (the immediate one, or a long command's final one) arrives, and at once sends a
request for the telemetry that shows the promise and the next command; one tick later both
answers must already reflect what the first command promised. The tick after an ACK is the
one without a firmware update, so the probe is judged on the status of the ACK's tick -- the
window where the unfold's ACK used to be followed by a takeoff judged on a stale configuration.

One vehicle per command kind, each case repeated 200 times (``REPETITIONS``), the cancelled fold
and unfold included -- except the full fold and the full unfold, ``FULL_TRANSFORM_REPETITIONS``
each: one costs a whole transformation, about 5 s of vehicle time and 1.2 s of CPU here, so 200
of each would add about 8 minutes to the serial CI run (its budget is 15 minutes in all). Their
final ACK is repeated 200 times in process, from checkpoints
(tests/integration/test_status_contract.py). The full fold and the full unfold each get their
own vehicle, booted in the configuration the transformation starts from; between repetitions it
is rebooted (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: firmware and plant back to their boot state in a
few ticks), so a repetition costs one transformation, not a transformation there and one back.
Each repetition starts its command a different number of ticks after the previous answer
(``_stagger``), so the commands land on both phases of the 500 Hz firmware tick; with exact
sensors in lockstep the repetitions would otherwise be identical runs. The telemetry streams are
off (SET_MESSAGE_INTERVAL -1 for each): every probe asks for the message it judges, and a stream
frame per tick only costs time.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator

import pytest

from hgar_fc.app import Emulator, EmulatorConfig
from hgar_fc.dialect import mavlink as hgar
from hgar_fc.mavlink.streams import STREAMED_IDS
from hgar_fc.mavlink.transport import TransportError
from tests.e2e.conftest import INSTANCES

pytestmark = pytest.mark.e2e

REPETITIONS = 200
FULL_TRANSFORM_REPETITIONS = 20
"""Full folds, and full unfolds, over UDP (see the module docstring): every start phase of
``_stagger`` four times."""
ARRIVAL_GUARD_S = 60.0
"""Hang guard of a datagram's arrival on loopback (there at once; only a stuck test waits)."""
STAGGER_TICKS = 5
"""Repetition k waits k mod STAGGER_TICKS ticks before its command (odd and even ticks)."""
ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM
TRANSFORM = hgar.MAV_CMD_HGAR_TRANSFORM
GROUND, AIR = hgar.HGAR_CONFIGURATION_GROUND, hgar.HGAR_CONFIGURATION_AIR
ACCEPTED, IN_PROGRESS = hgar.MAV_RESULT_ACCEPTED, hgar.MAV_RESULT_IN_PROGRESS
DENIED, TEMPORARILY_REJECTED = hgar.MAV_RESULT_DENIED, hgar.MAV_RESULT_TEMPORARILY_REJECTED
CANCELLED = 6  # MAV_RESULT_CANCELLED, newer than pymavlink 2.4.50's common.xml
PX4_AUTO, PX4_TAKEOFF, PX4_LAND, PX4_LOITER, PX4_MISSION = 4, 2, 6, 3, 4
BIND_ATTEMPTS = 5
"""Instances tried when a probed-free one is bound by a parallel worker before this test."""
FORCE_DISARM = 21196
"""COMPONENT_ARM_DISARM param2: disarm even in the air (a takeoff that just began)."""


class Link:
    """A ground station on a socket, talking to one in-process emulator it ticks itself."""

    def __init__(self, configuration: str) -> None:
        for attempt in range(BIND_ATTEMPTS):
            config = EmulatorConfig(
                instance=INSTANCES.take(),
                lockstep=True,
                configuration=configuration,
                default_targets=False,
                sensors="ideal",  # exact and ready at once, as the suite's other vehicles
            )
            try:
                self.emu = Emulator(config)
                break
            except TransportError:
                # another xdist worker bound the probed instance first: take the next one, as
                # the plugin's vehicles do
                if attempt == BIND_ATTEMPTS - 1:
                    raise
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.vehicle = self.emu.transport.local_addresses()["gcs"]
        self.mav = hgar.MAVLink(None, 255, 190)
        self.parser = hgar.MAVLink(None)
        self.send(hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3))
        self.ticks(20)
        for msg_id in sorted(STREAMED_IDS):  # probes ask for what they judge (module docstring)
            assert self.ack(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1).result == ACCEPTED
        self.ticks(5)

    def close(self) -> None:
        self.sock.close()
        self.emu.close()

    def send(self, *msgs) -> None:
        self.sock.sendto(b"".join(m.pack(self.mav) for m in msgs), self.vehicle)
        assert self.emu.transport.wait(ARRIVAL_GUARD_S)

    def _read(self) -> list:
        out = []
        while True:
            try:
                data = self.sock.recv(65535)
            except BlockingIOError:
                return out
            out += self.parser.parse_buffer(data) or []

    def ticks(self, n: int) -> list:
        out = []
        for _ in range(n):
            self.emu.scheduler.tick()
            out += self._read()
        return out

    def until(self, found: Callable[[object], bool], limit_ticks: int) -> list:
        """Tick until a message satisfies ``found``; every message read in that tick."""
        for _ in range(limit_ticks):
            self.emu.scheduler.tick()
            msgs = self._read()
            if any(found(m) for m in msgs):
                return msgs
        raise AssertionError(f"no answer within {limit_ticks} ticks")

    def command(self, command: int, *params: float) -> hgar.MAVLink_command_long_message:
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        return hgar.MAVLink_command_long_message(self.emu.sysid, 1, command, 0, *p)

    def ack(self, command: int, *params: float, final: bool = False, limit: int = 8000):
        """Send a command; the ACK (the final one with ``final``)."""
        self.send(self.command(command, *params))
        return self.answer(command, final, limit)

    def answer(self, command: int, final: bool = False, limit: int = 8000):
        def done(m) -> bool:
            return (
                m.get_type() == "COMMAND_ACK"
                and m.command == command
                and not (final and m.result == IN_PROGRESS)
            )

        return next(m for m in self.until(done, limit) if done(m))

    def request(self, ask: int):
        """REQUEST_MESSAGE(``ask``): the message, as the next tick sends it."""
        self.send(self.command(hgar.MAV_CMD_REQUEST_MESSAGE, ask))
        (shown,) = [m for m in self.ticks(1) if m.get_msgId() == ask]
        return shown

    def probe(self, command: int, *params: float, ask: int) -> tuple:
        """In the tick after an ACK: REQUEST_MESSAGE(``ask``), then ``command``, in one datagram;
        the telemetry (what the ACK left) and the command's answer."""
        request = self.command(hgar.MAV_CMD_REQUEST_MESSAGE, ask)
        self.send(request, self.command(command, *params))
        msgs = self.ticks(1)
        acks = [m for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == command]
        shown = [m for m in msgs if m.get_msgId() == ask]
        assert len(acks) == 1 and len(shown) == 1, [m.get_type() for m in msgs]
        return acks[0], shown[0]


@pytest.fixture
def link() -> Iterator[Callable[[str], Link]]:
    made: list[Link] = []

    def make(configuration: str = "air") -> Link:
        made.append(Link(configuration))
        return made[-1]

    yield make
    for lk in made:
        lk.close()


STATUS = hgar.MAVLINK_MSG_ID_HGAR_STATUS
HEARTBEAT = hgar.MAVLINK_MSG_ID_HEARTBEAT


def _stagger(lk: Link, k: int) -> None:
    """Repetition k starts k mod STAGGER_TICKS ticks later (see the module docstring)."""
    lk.ticks(k % STAGGER_TICKS)


def _armed(hb) -> bool:
    return bool(hb.base_mode & hgar.MAV_MODE_FLAG_SAFETY_ARMED)


def _px4(hb) -> tuple[int, int]:
    return (hb.custom_mode >> 16) & 0xFF, (hb.custom_mode >> 24) & 0xFF


def test_arm_and_disarm_then_the_next_command(link) -> None:
    lk = link("air")
    for k in range(REPETITIONS):
        _stagger(lk, k)
        assert lk.ack(ARM, 1).result == ACCEPTED
        ack, hb = lk.probe(TRANSFORM, AIR, ask=HEARTBEAT)  # judged armed: already in AIR
        assert ack.result == ACCEPTED and _armed(hb)
        assert lk.ack(ARM, 0).result == ACCEPTED
        ack, hb = lk.probe(TRANSFORM, AIR, ask=HEARTBEAT)  # judged disarmed
        assert ack.result == DENIED and not _armed(hb)


def test_mode_changes_then_the_next_command(link) -> None:
    lk = link("air")
    mode_flag = hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    for k in range(REPETITIONS):
        _stagger(lk, k)
        assert lk.ack(hgar.MAV_CMD_DO_SET_MODE, mode_flag, PX4_AUTO, PX4_LAND).result == ACCEPTED
        ack, hb = lk.probe(ARM, 1, ask=HEARTBEAT)  # Land forbids arming
        assert ack.result == DENIED and _px4(hb) == (PX4_AUTO, PX4_LAND)
        assert lk.ack(hgar.MAV_CMD_DO_SET_MODE, mode_flag, PX4_AUTO, PX4_LOITER).result == ACCEPTED
        ack, hb = lk.probe(ARM, 1, ask=HEARTBEAT)  # Hold allows it
        assert ack.result == ACCEPTED and _px4(hb) == (PX4_AUTO, PX4_LOITER)
        assert lk.ack(ARM, 0).result == ACCEPTED


def test_takeoff_and_land_then_the_next_command(link) -> None:
    lk = link("air")
    nan = float("nan")
    for k in range(REPETITIONS):
        _stagger(lk, k)
        assert lk.ack(ARM, 1).result == ACCEPTED
        assert lk.ack(hgar.MAV_CMD_NAV_TAKEOFF, *[nan] * 7).result == ACCEPTED
        ack, hb = lk.probe(hgar.MAV_CMD_NAV_LAND, ask=HEARTBEAT)  # seen in Takeoff
        assert ack.result == ACCEPTED and _px4(hb) == (PX4_AUTO, PX4_TAKEOFF)
        ack, hb = lk.probe(ARM, 0, FORCE_DISARM, ask=HEARTBEAT)  # seen in Land
        assert ack.result == ACCEPTED and _px4(hb) == (PX4_AUTO, PX4_LAND)
        assert lk.ack(hgar.MAV_CMD_DO_SET_MODE, 1, PX4_AUTO, PX4_LOITER).result == ACCEPTED


def test_set_payload_then_the_next_telemetry(link) -> None:
    lk = link("air")
    for i in range(REPETITIONS):
        _stagger(lk, i)
        kg = 0.05 + 0.001 * i
        assert lk.ack(hgar.MAV_CMD_HGAR_SET_PAYLOAD, kg).result == ACCEPTED
        ack, st = lk.probe(hgar.MAV_CMD_HGAR_SET_PAYLOAD, 1.0, ask=STATUS)
        assert ack.result == DENIED and st.payload == pytest.approx(kg)


def test_mission_start_then_the_next_command(link) -> None:
    lk = link("air")
    plan = [
        hgar.MAVLink_mission_item_int_message(
            lk.emu.sysid, 1, seq, hgar.MAV_FRAME_MISSION, cmd, 0, 1, *p, 0, 0, 0.0, 0
        )
        for seq, (cmd, p) in enumerate(
            [
                (hgar.MAV_CMD_NAV_DELAY, (30.0, -1, -1, -1)),
                (hgar.MAV_CMD_NAV_DELAY, (5.0, -1, -1, -1)),
            ]
        )
    ]
    lk.send(hgar.MAVLink_mission_count_message(lk.emu.sysid, 1, len(plan), 0))
    for item in plan:
        lk.until(lambda m: m.get_type() == "MISSION_REQUEST_INT", 200)
        lk.send(item)
    (done,) = [
        m
        for m in lk.until(lambda m: m.get_type() == "MISSION_ACK", 200)
        if m.get_type() == "MISSION_ACK"
    ]
    assert done.type == hgar.MAV_MISSION_ACCEPTED
    for k in range(REPETITIONS):
        _stagger(lk, k)
        assert lk.ack(hgar.MAV_CMD_MISSION_START, 0).result == ACCEPTED
        ack, hb = lk.probe(hgar.MAV_CMD_DO_SET_MODE, 1, PX4_AUTO, PX4_LOITER, ask=HEARTBEAT)
        assert ack.result == ACCEPTED and _px4(hb) == (PX4_AUTO, PX4_MISSION)


@pytest.mark.parametrize(("configuration", "target"), [("air", GROUND), ("ground", AIR)])
def test_transform_cancel_final_ack_then_the_next_command(link, configuration, target) -> None:
    lk = link(configuration)
    start = AIR if target == GROUND else GROUND
    assert lk.ack(ARM, 1).result == ACCEPTED
    for k in range(REPETITIONS):
        _stagger(lk, k)
        assert lk.ack(TRANSFORM, target).result == IN_PROGRESS
        lk.send(hgar.MAVLink_command_cancel_message(lk.emu.sysid, 1, TRANSFORM))
        assert lk.answer(TRANSFORM, final=True).result == CANCELLED
        ack, st = lk.probe(TRANSFORM, start, ask=STATUS)  # already there: done at once
        assert ack.result == ACCEPTED and st.configuration == start


def _reboot(lk: Link, booted: int) -> None:
    """Disarmed: reboot to the boot state, then arm again (retried while it boots)."""
    assert lk.ack(hgar.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == ACCEPTED
    for _ in range(100):
        if lk.ack(ARM, 1).result == ACCEPTED:
            break
        lk.ticks(2)
    else:
        raise AssertionError("the rebooted vehicle never accepted arming")
    assert lk.request(STATUS).configuration == booted


@pytest.mark.parametrize(("configuration", "target"), [("air", GROUND), ("ground", AIR)])
def test_full_transform_final_ack_then_takeoff(link, configuration, target) -> None:
    lk = link(configuration)
    booted = AIR if target == GROUND else GROUND
    nan = float("nan")
    assert lk.ack(ARM, 1).result == ACCEPTED
    for k in range(FULL_TRANSFORM_REPETITIONS):
        lk.send(hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3))
        _stagger(lk, k)
        assert lk.ack(TRANSFORM, target, final=True).result == ACCEPTED
        ack, st = lk.probe(hgar.MAV_CMD_NAV_TAKEOFF, *[nan] * 7, ask=STATUS)
        assert st.configuration == target
        if target == GROUND:
            assert ack.result == DENIED  # folded: the takeoff is judged on GROUND
            assert lk.ack(ARM, 0).result == ACCEPTED
        else:
            assert ack.result == ACCEPTED  # unfolded: judged on AIR, one tick after the ACK
            ack, _ = lk.probe(ARM, 0, FORCE_DISARM, ask=STATUS)  # stop it where it began
            assert ack.result == ACCEPTED
        _reboot(lk, booted)
