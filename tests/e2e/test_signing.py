"""Signing against the running emulator (docs/mavlink.md 3.8): a captured signed ARM replayed from
the same or another UDP source port, and an unsigned ARM, cannot arm a signed vehicle; signed
commands work in --lockstep and --speedup runs; the exit summary counts the drops per reason."""

from __future__ import annotations

import socket
import time

import pytest

from ground_station.client import mavlink
from tests.e2e.conftest import VehicleProcess

KEY = bytes(range(1, 33))
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
WAIT_S = 60.0
"""Hang guard of a raw socket's wait for an answer; a passing test never waits this long."""
"""Generous bound for one reply over loopback on a loaded machine (not a speed requirement)."""


class RawPeer:
    """A UDP socket of its own (its own source port) with a pymavlink packer, signed or not."""

    def __init__(self, v: VehicleProcess, key: bytes | None, sysid: int = 255) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.dest = ("127.0.0.1", v.gcs_port)
        self.target = v.sysid
        self.mav = mavlink.MAVLink(None, sysid, 190)
        self.rx = mavlink.MAVLink(None, 254, 1)
        self.rx.robust_parsing = True
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.timestamp = (time.time_ns() // 1000 - 1_420_070_400_000_000) // 10

    def pack(self, msg) -> bytes:
        frame = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return frame

    def command(self, command: int, *params: float) -> bytes:
        p = [*params, *([0.0] * (7 - len(params)))]
        return self.pack(mavlink.MAVLink_command_long_message(self.target, 1, command, 0, *p))

    def send(self, frame: bytes) -> None:
        self.sock.sendto(frame, self.dest)

    def hello(self) -> None:
        """A heartbeat, so the vehicle learns this port, and the first of its telemetry."""
        self.send(self.pack(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)))
        self.next_message("HEARTBEAT")

    def next_message(self, mtype: str, pred=lambda m: True):
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            for m in self.rx.parse_buffer(data) or ():
                if m.get_type() == mtype and pred(m):
                    return m
        raise AssertionError(f"no {mtype} within {WAIT_S} s")

    def ack(self, command: int):
        return self.next_message("COMMAND_ACK", lambda m: m.command == command)

    def armed_after_probe(self) -> bool:
        """Armed state after everything sent before: a probe's ACK, then the next HEARTBEAT."""
        self.send(self.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148))
        self.ack(mavlink.MAV_CMD_REQUEST_MESSAGE)
        hb = self.next_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1)
        return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def close(self) -> None:
        self.sock.close()


@pytest.mark.parametrize("timing", [("--lockstep",), ("--speedup", "4")], ids=["lockstep", "x4"])
def test_replayed_and_unsigned_arms_cannot_arm_a_signed_vehicle(launch, timing) -> None:
    v = launch("--signing-key", KEY.hex(), *timing)
    gcs, attacker, plain = RawPeer(v, KEY), RawPeer(v, None), RawPeer(v, None)
    try:
        gcs.hello()
        attacker.hello()  # an unsigned HEARTBEAT is let through: the port is learned
        plain.send(plain.command(ARM, 1))
        assert not gcs.armed_after_probe()  # unsigned ARM dropped

        captured = gcs.command(ARM, 1)
        gcs.send(captured)
        assert gcs.ack(ARM).result == mavlink.MAV_RESULT_ACCEPTED
        gcs.send(gcs.command(ARM, 0))  # disarm, a fresh stamp
        assert gcs.ack(ARM).result == mavlink.MAV_RESULT_ACCEPTED
        assert not gcs.armed_after_probe()

        gcs.send(captured)  # the same port
        attacker.send(captured)  # another source port
        assert not gcs.armed_after_probe()
    finally:
        for p in (gcs, attacker, plain):
            p.close()
    assert v.stop() == 0
    assert "signing drops: unsigned 1, bad signature 0, replayed 2, stale 0" in v.summary
