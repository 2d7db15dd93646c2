"""Fuzzed datagrams over UDP against a running ``hgar-fc --lockstep`` (issue 10 item 1).

The smaller run of the fuzzing: the generator of ``tests/fuzz/wire.py`` sends every kind of
hostile frame that asks for no change (CRC-valid frames of every dialect message with extreme
fields, MAVLink 1, junk signatures, truncated frames, bad CRCs, random bytes; frames that are
valid requests to change a parameter, a plan or home are left out, the in-process run covers
them) from a socket of its own, while a ground station on another link checks that a benign
command is still ACKed after every batch. At the end every parameter is unchanged, home is
where it was, the process is still running and its exit summary reports no contained fault.
The vehicle runs on free ports as every e2e vehicle does
(docs/testing.md#ports-no-clash-and-no-qgroundcontrol).
"""

from __future__ import annotations

import math
import os
import random
import socket
from collections import Counter

import pytest

from ground_station.client import mavlink
from tests.e2e.conftest import start_vehicle
from tests.fuzz import wire
from tests.fuzz.harness import COMPID, SYSID, allowance, write_report

pytestmark = pytest.mark.e2e

COUNT = int(os.environ.get("HGAR_FUZZ_UDP_COUNT", "10000"))
BATCH = 500
SEED = int(os.environ.get("HGAR_FUZZ_SEED", "102026"))


def _inputs(rng: random.Random, count: int):
    gen = wire.FrameGen(rng, SYSID, COMPID)
    specs = tuple(wire.SPECS.values())
    v1 = tuple(wire.SPECS[i] for i in wire.V1_IDS)
    made = 0
    while made < count:
        kind = rng.choice(("fields", "fields", "v1", "signed", "truncated", "bad crc", "random"))
        if kind == "random":
            yield kind, gen.random_bytes()
            made += 1
            continue
        spec = rng.choice(v1 if kind == "v1" else specs)
        make = {"v1": gen.v1_frame, "signed": gen.signed_junk}.get(kind, gen.fields_frame)
        values, frame = make(spec)
        if allowance(spec.msg_id, values).any:
            continue  # a valid request to change something: the in-process run checks those
        if kind == "truncated":
            frame = gen.truncated(frame)
        elif kind == "bad crc":
            frame = gen.bad_crc(frame)
        yield kind, frame
        made += 1


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_fuzzed_datagrams_over_udp_change_nothing_and_the_vehicle_answers(request) -> None:
    vehicle = start_vehicle("--lockstep")
    try:
        gcs = vehicle.client()
        before = gcs.fetch_all_params().values
        home = gcs.home_amsl_m()
        counts: Counter[str] = Counter()
        probes = 0
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as fuzz:
            fuzz.bind(("127.0.0.1", 0))
            dest = ("127.0.0.1", vehicle.gcs_port)
            for i, (kind, data) in enumerate(_inputs(random.Random(SEED), COUNT), start=1):
                fuzz.sendto(data, dest)
                counts[kind] += 1
                if i % BATCH == 0:
                    ack = gcs.command_long(
                        mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
                    )
                    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, (i, ack)
                    probes += 1
        after = gcs.fetch_all_params().values
        changed = sorted(n for n in before if not _same(before[n], after.get(n, math.nan)))
        assert changed == [], changed
        assert gcs.home_amsl_m() == home
        assert vehicle.running
        gcs.close()
    finally:
        vehicle.stop()
    summary = vehicle.summary
    line = (
        f"fuzz over UDP (seed {SEED}): {sum(counts.values())} datagrams "
        + ", ".join(f"{k} {n}" for k, n in sorted(counts.items()))
        + f"; {probes} benign probes ACKed; vehicle: {summary.split('), ', 1)[-1]}"
    )
    write_report(request, [line])
    assert "faults contained" not in summary, summary
    assert sum(counts.values()) == COUNT
