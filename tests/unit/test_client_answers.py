"""The ground-station client correlates each COMMAND_ACK with the request that caused it: a late
ACK of an earlier request never completes a new one; ACKs to another ground station are ignored.
A scripted vehicle answers over an in-memory connection; time is its ``time_boot_ms``."""

from __future__ import annotations

import threading
import time
from collections import deque

from ground_station.client import Client
from hgar_fc.dialect import mavlink as hgar

ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM


class ScriptedVehicle:
    """A pymavlink-like connection: what the client writes is parsed; ``answer`` decides."""

    def __init__(self) -> None:
        self.mav = hgar.MAVLink(self, 255, 190)
        self._vehicle = hgar.MAVLink(None, 1, 1)
        self._parser = hgar.MAVLink(None)
        self._queue: deque = deque()
        self._lock = threading.Lock()
        self._t_ms = 0
        self.received: list = []
        self.silent = False
        self.results: deque[int] = deque()
        self.push(hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_QUADROTOR, 12, 0, 0, 3, 3))

    def push(self, msg) -> None:
        frame = msg.pack(self._vehicle)
        with self._lock:
            self._queue.extend(self._parser.parse_buffer(frame) or [])

    def ack(self, command: int, result: int, target_system: int = 255) -> None:
        self.push(hgar.MAVLink_command_ack_message(command, result, 0, 0, target_system, 190))

    def write(self, data: bytes) -> None:  # the client's MAVLink.send
        for msg in self._parser.parse_buffer(data) or []:
            if msg.get_type() == "COMMAND_LONG":
                self.received.append(msg)
                if not self.silent and self.results:
                    self.ack(msg.command, self.results.popleft())

    def recv_match(self, blocking: bool = True, timeout: float = 0.0):
        with self._lock:
            if self._queue:
                return self._queue.popleft()
        time.sleep(0.001)
        self._t_ms += 20  # vehicle time runs 20 ms per poll
        return self._parser.parse_buffer(
            hgar.MAVLink_system_time_message(0, self._t_ms).pack(self._vehicle)
        )[0]

    def close(self) -> None:
        pass


def _client(vehicle: ScriptedVehicle) -> Client:
    client = Client(vehicle, stall_timeout_s=30.0)
    client.wait_ready(10.0)
    return client


def test_a_late_ack_of_an_earlier_request_does_not_answer_a_new_one() -> None:
    vehicle = ScriptedVehicle()
    with _client(vehicle) as client:
        vehicle.silent = True
        try:
            client.command_long(ARM, 1, timeout_s=1.0)
        except Exception as exc:
            assert "no COMMAND_ACK" in str(exc)
        copies = len(vehicle.received)
        assert copies >= 2  # resent every 0.5 s of vehicle time
        for _ in range(copies):  # the late answers of every copy: ACCEPTED
            vehicle.ack(ARM, hgar.MAV_RESULT_ACCEPTED)
        vehicle.silent = False
        vehicle.results.append(hgar.MAV_RESULT_DENIED)
        ack = client.command_long(ARM, 0, timeout_s=3.0)
        assert ack.result == hgar.MAV_RESULT_DENIED


def test_acks_to_another_ground_station_are_ignored() -> None:
    vehicle = ScriptedVehicle()
    with _client(vehicle) as client:
        vehicle.ack(ARM, hgar.MAV_RESULT_ACCEPTED, target_system=245)  # MAVSDK's ACK
        vehicle.results.append(hgar.MAV_RESULT_TEMPORARILY_REJECTED)
        ack = client.command_long(ARM, 1, timeout_s=3.0)
        assert ack.result == hgar.MAV_RESULT_TEMPORARILY_REJECTED
