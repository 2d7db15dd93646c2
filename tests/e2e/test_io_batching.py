"""Batched I/O in lockstep (issue 16, item 3): what a client sees per vehicle second is what the
stream rates say, on every link and in the telemetry log.

The endpoint pumps its links in one batch (idle links skipped, a stream due on several links built
once) and the lockstep transport polls only when data can be there. Neither may change a
message count: over a lockstep run, the log and each of two clients must hold, per streamed
message type, exactly one message per stream interval of vehicle time, the interval read from the
``SR_*`` rate parameter.
"""

from __future__ import annotations

import math
import socket
from collections import Counter

import pytest

from hgar_fc.app import Emulator, EmulatorConfig
from hgar_fc.mavlink import streams
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.transport import Address
from tests.e2e.conftest import INSTANCES

pytestmark = pytest.mark.e2e

RUN_S = 6.0
CHUNK_TICKS = 500
MULTI = {"NAMED_VALUE_FLOAT", "EXTENDED_SYS_STATE"}
"""Builders that send several messages, or extra ones on a landed-state change: not one per
interval, so left out of the exact count."""
CONDITIONAL = {"POSITION_TARGET_GLOBAL_INT", "POSITION_TARGET_LOCAL_NED"}
"""Streams sent only while the vehicle has a setpoint to report (none on the ground here)."""


def _drain(sock: socket.socket, counts: Counter[str], mav) -> None:
    while True:
        try:
            data = sock.recv(65535)
        except BlockingIOError:
            return
        for m in mav.parse_buffer(data) or ():
            counts[m.get_type()] += 1


def _read_tlog(path) -> Counter[str]:
    mav = hgar.MAVLink(None)
    mav.robust_parsing = True
    blob = path.read_bytes()
    counts: Counter[str] = Counter()
    i = 0
    while i + 8 <= len(blob):
        i += 8  # the timestamp
        length = 12 + blob[i + 1] + (13 if blob[i + 2] & 1 else 0)
        for m in mav.parse_buffer(blob[i : i + length]) or ():
            if m.get_srcSystem() != 255:  # the vehicle's own frames, not the peers'
                counts[m.get_type()] += 1
        i += length
    return counts


def _expected(emu: Emulator, run_us: int) -> dict[str, int]:
    """Per message type: the stream times 0, I, 2I, ... below run_us, I from its SR_* rate."""
    out = {}
    for m in streams.MESSAGES:
        if m.rate is None or m.name in MULTI or m.name in CONDITIONAL:
            continue
        hz = emu.registry[m.rate.name]
        if hz > 0.0:
            interval = max(1, round(1e6 / hz))
            out[m.name] = math.ceil(run_us / interval)
    return out


def test_lockstep_message_counts_per_vehicle_second(tmp_path) -> None:
    clients = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    path = tmp_path / "run.tlog"
    config = EmulatorConfig(
        instance=INSTANCES.take(),
        lockstep=True,
        default_targets=False,
        sensors="ideal",
        tlog=path,
        epoch_unix_us=1_767_225_600_000_000,
    )
    try:
        with Emulator(config) as emu:
            gcs = Address(*emu.transport.local_addresses()["gcs"])
            gcs_mav = hgar.MAVLink(None, 255, 190)
            hb = hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(gcs_mav)
            for c in clients:
                c.bind(("127.0.0.1", 0))
                c.setblocking(False)
                c.sendto(hb, gcs)
            assert emu.transport.wait(1.0)
            received = [Counter() for _ in clients]
            parsers = [hgar.MAVLink(None) for _ in clients]
            ticks = round(RUN_S * 1000)
            while emu.scheduler.tick_count < ticks:
                emu.scheduler.run_lockstep(ticks=CHUNK_TICKS)
                for c, n, mav in zip(clients, received, parsers, strict=True):
                    _drain(c, n, mav)
            assert len(emu.links) == 2  # both clients were learned at the first tick
            expected = _expected(emu, ticks * 1000)
        logged = _read_tlog(path)
    finally:
        for c in clients:
            c.close()
    assert len(expected) >= 10
    assert {name: logged[name] for name in expected} == expected
    everything = set(expected) | MULTI | CONDITIONAL
    for n in received:
        assert {name: n[name] for name in expected} == expected
        # and every other stream reaches each client exactly as often as the log holds it
        assert {name: n[name] for name in everything} == {name: logged[name] for name in everything}
