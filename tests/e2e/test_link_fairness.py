"""Link fairness (issue 10 item 6): 300 heartbeat-only strangers flood a real-time vehicle's GCS
port, 10 times its 32-entry link table, while an idle ground station (its heartbeat once a
second, one stream override) keeps its link, its 50 Hz ATTITUDE and its override.

The stream is judged in vehicle time (``time_boot_ms`` of each ATTITUDE): a kept link gets
every 20 ms sample, an evicted one loses seconds of them and comes back at the default rate.
"""

from __future__ import annotations

import itertools
import socket
import threading
import time

import pytest

from hgar_fc.mavlink.mavutil_setup import register_hgar_dialect
from hgar_fc.mavlink.transport import MAX_LEARNED_LINKS

hgar = register_hgar_dialect()
pytestmark = pytest.mark.e2e

STRANGERS = 300
FLOOD_VEHICLE_MS = 3000
"""Vehicle time the flood lasts, judged by the ATTITUDE stamps (a real-time vehicle on a loaded
machine runs slower than the wall clock, so a wall-time flood would be shorter in vehicle time)."""
FLOOD_GUARD_S = 120.0
"""Wall seconds after which the flood stops whatever the vehicle time: a hang guard only."""
ATTITUDE_US = 20_000
GCS_SYSID = 255


def _heartbeat(mav, mav_type=hgar.MAV_TYPE_GCS) -> bytes:
    return hgar.MAVLink_heartbeat_message(
        mav_type, hgar.MAV_AUTOPILOT_INVALID, 0, 0, hgar.MAV_STATE_ACTIVE, 3
    ).pack(mav)


def _flood(port: int, stop: threading.Event, served: set[int]) -> None:
    """Each stranger heartbeats about once a second (an onboard computer, say), as its own
    peer; ``served`` collects the strangers the vehicle sent anything to."""
    socks = []
    for i in range(STRANGERS):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        socks.append((i, s, hgar.MAVLink(None, 2 + i % 200, 191)))
    try:
        while not stop.is_set():
            t0 = time.monotonic()
            for i, s, mav in socks:
                s.sendto(_heartbeat(mav, hgar.MAV_TYPE_ONBOARD_CONTROLLER), ("127.0.0.1", port))
                try:
                    while s.recv(65535):
                        served.add(i)
                except BlockingIOError:
                    pass
            stop.wait(max(0.0, 1.0 - (time.monotonic() - t0)))
    finally:
        for _, s, _ in socks:
            s.close()


class _Gcs:
    """An idle ground station on a raw socket: heartbeat each second, parse everything."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.dest = ("127.0.0.1", port)
        self.mav = hgar.MAVLink(None, GCS_SYSID, hgar.MAV_COMP_ID_MISSIONPLANNER)
        self.sysid: int | None = None
        self.attitude_ms: list[int] = []
        self.intervals: list[tuple[int, int]] = []
        self.acks: list[int] = []
        self._last_hb = 0.0

    def send(self, msg) -> None:
        self.sock.sendto(msg.pack(self.mav), self.dest)

    def command(self, command: int, *params: float) -> None:
        p = [*params, *([0.0] * (7 - len(params)))]
        self.send(hgar.MAVLink_command_long_message(self.sysid or 0, 1, command, 0, *p))

    def spin(self, until) -> None:
        while not until():
            if time.monotonic() - self._last_hb >= 1.0:
                self.sock.sendto(_heartbeat(self.mav), self.dest)
                self._last_hb = time.monotonic()
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for m in self.mav.parse_buffer(data) or ():
                kind = m.get_type()
                if kind == "HEARTBEAT" and m.get_srcComponent() == 1:
                    self.sysid = m.get_srcSystem()
                elif kind == "ATTITUDE":
                    self.attitude_ms.append(m.time_boot_ms)
                elif kind == "MESSAGE_INTERVAL":
                    self.intervals.append((m.message_id, m.interval_us))
                elif kind == "COMMAND_ACK":
                    self.acks.append(m.command)


def test_an_idle_ground_station_keeps_its_link_streams_and_override_through_a_flood(launch):
    v = launch("--speedup", "1")
    gcs = _Gcs(v.gcs_port)
    guard = time.monotonic() + 60.0  # a hang guard only
    gcs.spin(lambda: gcs.sysid is not None or time.monotonic() > guard)
    assert gcs.sysid is not None
    gcs.command(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, hgar.MAVLINK_MSG_ID_ATTITUDE, ATTITUDE_US)
    gcs.spin(lambda: len(gcs.attitude_ms) > 50 or time.monotonic() > guard)
    start = len(gcs.attitude_ms)

    stop, served = threading.Event(), set()
    flood = threading.Thread(target=_flood, args=(v.gcs_port, stop, served))
    flood.start()
    flood_guard = time.monotonic() + FLOOD_GUARD_S
    try:
        gcs.spin(
            lambda: (
                (
                    len(gcs.attitude_ms) > start
                    and gcs.attitude_ms[-1] - gcs.attitude_ms[start] >= FLOOD_VEHICLE_MS
                )
                or time.monotonic() > flood_guard
            )
        )
    finally:
        stop.set()
        flood.join()
    gcs.command(hgar.MAV_CMD_GET_MESSAGE_INTERVAL, hgar.MAVLINK_MSG_ID_ATTITUDE)
    guard = time.monotonic() + 60.0
    gcs.spin(lambda: gcs.intervals or time.monotonic() > guard)
    v.stop()

    assert len(served) > MAX_LEARNED_LINKS  # the strangers did churn through the table
    during = gcs.attitude_ms[start:]
    gaps = [b - a for a, b in itertools.pairwise(during)]
    span_ms = during[-1] - during[0]
    assert span_ms >= FLOOD_VEHICLE_MS  # seconds of flood in vehicle time
    assert len(during) - 1 == span_ms // (ATTITUDE_US // 1000)  # every 20 ms sample arrived
    assert set(gaps) == {ATTITUDE_US // 1000}
    assert gcs.intervals == [(hgar.MAVLINK_MSG_ID_ATTITUDE, ATTITUDE_US)]  # override kept
