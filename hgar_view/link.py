"""The viewer's MAVLink connections: UDP sockets read by the render loop, a GCS heartbeat per peer.

Role: docs/viewer.md 4. A ``Connection`` is one UDP socket:

* ``udpout:HOST:PORT`` sends to a vehicle's port (``hgar-fc`` instance N listens for ground
  stations on 18570+N, docs/mavlink.md 2); the vehicle learns the viewer from its first heartbeat
  and streams to it, exactly as it does for pymavlink and MAVSDK clients.
* ``udpin:HOST:PORT`` binds and receives what vehicles send there (``hgar-fc --out HOST:PORT``);
  every sender address becomes a peer that gets heartbeats and requests.

Several vehicles on one socket are told apart by sysid (``telemetry.Fleet``). Each peer has its
own ``MAVLink`` parser (sequence numbers are per sender). For each vehicle the viewer asks, once,
for POSITION_TARGET_LOCAL_NED at ``TARGET_RATE_HZ`` (a vehicle that does not produce it answers
UNSUPPORTED and nothing changes) and downloads the mission whenever MISSION_CURRENT names a plan
size other than the one held (MISSION_REQUEST_LIST -> COUNT -> REQUEST_INT x n -> ITEM_INT ->
ACK), retrying a silent step after ``MISSION_RETRY_S``. The viewer never commands the vehicle.

This module reads the wall clock: it is a ground-side client (like ground_station), not part of
the vehicle. Its sockets end with ``close()``.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hgar_view.dialect import hgar
from hgar_view.telemetry import HANDLERS, Fleet, MissionPoint, VehicleTrack
from hgar_view.wire import V1_MAGIC, V2_MAGIC, frame_ids, frame_size

LOG = logging.getLogger("hgar-view")

GCS_SYSID = 255
GCS_COMPID = hgar.MAV_COMP_ID_MISSIONPLANNER
HEARTBEAT_PERIOD_S = 1.0
TARGET_RATE_HZ = 10.0
MISSION_RETRY_S = 1.5
RECV_BUFFER_BYTES = 1 << 20
"""Receive buffer asked for each socket (the kernel caps it at net.core.rmem_max)."""
MISSION_TRIES = 3
RECV_BYTES = 65535
_ACTIVE = hgar.MAV_STATE_ACTIVE
DEFAULT_HOST = "127.0.0.1"
VEHICLE_GCS_PORT_BASE = 18570
"""``hgar-fc --instance N`` receives ground stations on 18570 + N (docs/mavlink.md 2)."""
WANTED_IDS: frozenset[int] = frozenset(
    getattr(hgar, f"MAVLINK_MSG_ID_{name}")
    for name in (*HANDLERS, "MISSION_COUNT", "MISSION_ITEM_INT")
)
"""Message ids the viewer decodes: what the fleet reads, and the mission download's answers."""
_ATTITUDE = hgar.MAVLINK_MSG_ID_ATTITUDE
V2_MAGIC_BYTE = bytes([V2_MAGIC])
V1_MAGIC_BYTE = bytes([V1_MAGIC])
_ESC_STATUS = hgar.MAVLINK_MSG_ID_ESC_STATUS


def _next_magic(data: bytes, i: int) -> int:
    """Index of the first MAVLink magic byte at or after ``i`` (``len(data)`` when none)."""
    v2 = data.find(V2_MAGIC_BYTE, i)
    v1 = data.find(V1_MAGIC_BYTE, i)
    if v2 < 0:
        return v1 if v1 >= 0 else len(data)
    return v2 if v1 < 0 else min(v1, v2)


class LinkError(ValueError):
    """A connection string that cannot be used."""


@dataclass(frozen=True)
class Endpoint:
    """A parsed connection string: ``mode`` is ``udpout`` or ``udpin``."""

    mode: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.mode}:{self.host}:{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    """``udpout:HOST:PORT`` / ``udpin:HOST:PORT`` (``udp:`` means udpin, as in pymavlink)."""
    mode, sep, rest = text.partition(":")
    if not sep or mode not in ("udpout", "udpin", "udp"):
        raise LinkError(f"{text!r}: expected udpout:HOST:PORT or udpin:HOST:PORT")
    host, sep, port_text = rest.rpartition(":")
    try:
        port = int(port_text)
    except ValueError:
        raise LinkError(f"{text!r}: {port_text!r} is not a port number") from None
    if not sep or not 0 < port < 65536:
        raise LinkError(f"{text!r}: expected HOST:PORT with a port in 1..65535")
    return Endpoint("udpin" if mode == "udp" else mode, host or "0.0.0.0", port)


def instance_endpoint(instance: int, host: str = DEFAULT_HOST) -> Endpoint:
    """The ground-station port of ``hgar-fc --instance N`` on ``host``."""
    return Endpoint("udpout", host, VEHICLE_GCS_PORT_BASE + instance)


@dataclass
class _MissionDownload:
    """One vehicle's download in progress (count -1: waiting for MISSION_COUNT)."""

    count: int = -1
    items: dict[int, Any] = field(default_factory=dict)
    sent_s: float = 0.0
    tries: int = 0


@dataclass
class _Vehicle:
    """Per-vehicle requests of one peer."""

    asked_target: bool = False
    download: _MissionDownload | None = None
    failed_total: int = -1
    """The plan size whose download gave up; tried again when MISSION_CURRENT changes it."""


class _Peer:
    """One address we exchange frames with: its parser and when it last got a heartbeat."""

    def __init__(self, addr: tuple[str, int]) -> None:
        self.addr = addr
        self.mav = hgar.MAVLink(None, GCS_SYSID, GCS_COMPID)
        self.mav.robust_parsing = True
        self.heartbeat_s = -1e9
        self.vehicles: dict[int, _Vehicle] = {}


class Connection:
    """One UDP socket of the viewer (see the module docstring)."""

    def __init__(self, endpoint: Endpoint) -> None:
        self.endpoint = endpoint
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        with contextlib.suppress(OSError):
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECV_BUFFER_BYTES)
        self.peers: dict[tuple[str, int], _Peer] = {}
        try:
            if endpoint.mode == "udpin":
                self.sock.bind((endpoint.host, endpoint.port))
            else:
                addr = socket.getaddrinfo(endpoint.host, endpoint.port, socket.AF_INET)[0][4]
                self.peers[addr] = _Peer(addr)
                self.sock.bind(("0.0.0.0", 0))
        except OSError as exc:
            self.sock.close()
            raise LinkError(f"{endpoint}: {exc.strerror or exc}") from None

    def send(self, peer: _Peer, msg: Any) -> None:
        with contextlib.suppress(OSError):  # an unreachable vehicle is not the viewer's failure
            self.sock.sendto(msg.pack(peer.mav), peer.addr)

    def close(self) -> None:
        self.sock.close()


class LiveSource:
    """Receives from every connection into ``fleet`` (under ``lock``) when ``advance`` is called.

    There is no receive thread: the render loop calls ``advance`` once a frame (25 times a
    second), which reads every datagram waiting on the sockets, decodes the wanted frames, feeds
    the fleet under one turn of the lock and sends what is due (heartbeats, requests). A vehicle
    sends a hundred and more frames a second in 50 or more datagrams; waking for each would cost
    more than reading them, and a frame shows the state as of its own start either way. The
    sockets' receive buffers (``RECV_BUFFER_BYTES`` asked) hold seconds of ten vehicles' streams.
    """

    def __init__(
        self,
        endpoints: list[Endpoint],
        fleet: Fleet,
        lock: threading.Lock,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.fleet = fleet
        self.lock = lock
        self._clock = clock
        self.connections = [Connection(e) for e in endpoints]
        self.frames_in = 0
        self.frames_skipped = 0
        """Frames left undecoded (not wanted, see ``_decode``)."""
        self.frames_bad = 0
        """Wanted frames that did not decode (bad CRC or length), torn frames and runs of bytes
        that start none."""

    def now_s(self) -> float:
        return self._clock()

    def advance(self, dt_wall_s: float) -> None:
        """Receive what came since the last call and send what is due (see the class)."""
        self.receive(self._clock())

    def receive(self, now: float) -> None:
        for c in self.connections:
            self._drain(c, now)
            self._periodic(c, now)

    def close(self) -> None:
        for c in self.connections:
            c.close()

    def _drain(self, conn: Connection, now: float) -> None:
        """Read every datagram waiting on the socket, decode the wanted frames, then apply them
        all under one turn of the lock."""
        received: list[tuple[_Peer, list[Any]]] = []
        while True:
            try:
                data, addr = conn.sock.recvfrom(RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break  # ICMP port unreachable from a vehicle not (yet) running
            peer = conn.peers.get(addr)
            if peer is None:
                if conn.endpoint.mode != "udpin":
                    continue  # udpout talks to its one vehicle only
                peer = conn.peers[addr] = _Peer(addr)
            msgs = self._decode(peer.mav, data)
            if msgs:
                received.append((peer, msgs))
        if not received:
            return
        with self.lock:
            for peer, msgs in received:
                for msg in msgs:
                    self.frames_in += 1
                    track = self.fleet.feed(msg, now)
                    if track is not None:
                        self._on_vehicle_message(conn, peer, track, msg, now)

    def _decode(self, mav: Any, data: bytes) -> list[Any]:
        """The wanted frames of a datagram, decoded (``WANTED_IDS``; ATTITUDE only until the
        vehicle's quaternion came, ESC_STATUS only until its HGAR_STATUS came). Frames are cut by
        their headers (``hgar_view.wire``): a header read is nearly free, pymavlink's decoding the
        viewer's largest cost per frame, so only wanted frames are decoded (and CRC-checked), each
        by ``mav.decode`` on its own bytes rather than through the byte-wise parser. A byte that
        starts no frame, a torn frame or a wanted frame that fails to decode (bad CRC or length)
        is stepped over to the next magic byte, as a parser resynchronises on garbage."""
        out: list[Any] = []
        i, n = 0, len(data)
        tracks = self.fleet.tracks
        while i < n:
            size = frame_size(data, i)
            if size == 0 or i + size > n:
                self.frames_bad += 1
                i = _next_magic(data, i + 1)
                continue
            msg_id, sysid = frame_ids(data, i)
            if msg_id in WANTED_IDS:
                track = tracks.get(sysid)
                if track is None or not (
                    (msg_id == _ATTITUDE and track.quaternion_seen)
                    or (msg_id == _ESC_STATUS and track.hgar_seen)
                ):
                    try:
                        out.append(mav.decode(bytearray(data[i : i + size])))
                    except Exception:  # pymavlink raises MAVError and others on a bad frame
                        self.frames_bad += 1
                        i = _next_magic(data, i + 1)
                        continue
                else:
                    self.frames_skipped += 1
            else:
                self.frames_skipped += 1
            i += size
        return out

    def _periodic(self, conn: Connection, now: float) -> None:
        for peer in conn.peers.values():
            if now - peer.heartbeat_s >= HEARTBEAT_PERIOD_S:
                peer.heartbeat_s = now
                conn.send(
                    peer,
                    hgar.MAVLink_heartbeat_message(
                        hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID, 0, 0, _ACTIVE, 3
                    ),
                )
            for sysid, v in peer.vehicles.items():
                d = v.download
                if d is not None and now - d.sent_s >= MISSION_RETRY_S:
                    if d.tries >= MISSION_TRIES:
                        with self.lock:
                            track = self.fleet.tracks.get(sysid)
                            v.failed_total = track.mission_total if track else -1
                        v.download = None
                        LOG.info("mission download from sysid %d gave up", sysid)
                    else:
                        with self.lock:
                            self._mission_step(conn, peer, sysid, v, now)

    # ------------------------------------------------------------------ per-vehicle requests

    def _on_vehicle_message(
        self, conn: Connection, peer: _Peer, track: VehicleTrack, msg: Any, now: float
    ) -> None:
        if msg.get_srcSystem() != track.sysid:
            return
        v = peer.vehicles.get(track.sysid)
        if v is None:
            v = peer.vehicles[track.sysid] = _Vehicle()
        mtype = msg.get_type()
        if not v.asked_target and mtype == "HEARTBEAT":
            v.asked_target = True
            conn.send(
                peer,
                hgar.MAVLink_command_long_message(
                    track.sysid,
                    msg.get_srcComponent(),
                    hgar.MAV_CMD_SET_MESSAGE_INTERVAL,
                    0,
                    hgar.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
                    1e6 / TARGET_RATE_HZ,
                    0,
                    0,
                    0,
                    0,
                    0,
                ),
            )
        elif mtype == "MISSION_CURRENT":
            if (
                v.download is None
                and track.mission_wanted()
                and track.mission_total != (v.failed_total)
            ):
                v.download = _MissionDownload()
                self._mission_step(conn, peer, track.sysid, v, now)
        elif mtype == "MISSION_COUNT" and v.download is not None:
            if getattr(msg, "mission_type", 0) == hgar.MAV_MISSION_TYPE_MISSION:
                v.download.count = msg.count
                v.download.tries = 0
                self._mission_step(conn, peer, track.sysid, v, now)
        elif mtype == "MISSION_ITEM_INT" and v.download is not None:
            v.download.items[msg.seq] = msg
            v.download.tries = 0
            self._mission_step(conn, peer, track.sysid, v, now)

    def _mission_step(
        self, conn: Connection, peer: _Peer, sysid: int, v: _Vehicle, now: float
    ) -> None:
        """Ask for what the download misses next; finish it with MISSION_ACK when complete."""
        d = v.download
        assert d is not None
        d.sent_s = now
        d.tries += 1
        mission = hgar.MAV_MISSION_TYPE_MISSION
        if d.count < 0:
            conn.send(peer, hgar.MAVLink_mission_request_list_message(sysid, 1, mission))
            return
        missing = [s for s in range(d.count) if s not in d.items]
        if missing:
            conn.send(peer, hgar.MAVLink_mission_request_int_message(sysid, 1, missing[0], mission))
            return
        conn.send(
            peer,
            hgar.MAVLink_mission_ack_message(sysid, 1, hgar.MAV_MISSION_ACCEPTED, mission, 0),
        )
        track = self.fleet.tracks.get(sysid)  # the caller holds the lock
        if track is not None:
            track.mission = [MissionPoint.of(d.items[s]) for s in range(d.count)]
        v.download = None
