"""Fuzzing the sans-IO endpoint in front of the real firmware, in process (issue 10 item 1).

Hypothesis generates batches of inputs: CRC-valid MAVLink 2 frames of every message the dialect
defines with extreme fields (NaN, +-inf, huge, zero and negative values, empty and full strings,
any target, any enum value), random bytes, truncated frames, frames with a bad CRC, MAVLink 1
frames, and valid commands in random order. After every input: no exception escaped, plant and
actuator state hold no NaN/inf, and parameters, plans and home changed only as a valid request
in the input's own frames may change them (``harness.allowance_of``: a PARAM_SET names the
parameter, a plan message its plan type, an arming or a reboot moves home); after every batch a
benign command is still ACKed. The counts are printed in the terminal summary.
This file is the structured, shrinking part of the fuzzing: a failure here shrinks to a minimal
batch. The issue's volume (100,000 inputs per CI run) is ``test_fuzz_fast.py``, with a plain
seeded generator that is about a hundred times faster per input than hypothesis.
"""

from __future__ import annotations

import math
import os
import re
import struct
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import MavlinkEndpoint
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import Vehicle, build_registry
from tests.fuzz.harness import allowance_of, finite, write_report
from tests.unit.mavlink_helpers import Gcs, of_type

EXAMPLES = int(os.environ.get("HGAR_FUZZ_EXAMPLES", "15"))
"""Batches per run. Hypothesis generates about 20 to 80 inputs per second on the shared CI
machine, so the default keeps this file near 30 s; raise it with HGAR_FUZZ_EXAMPLES for a longer
run (the volume is ``test_fuzz_fast.py``'s)."""
BATCH_MAX = 80
INPUTS_REQUIRED = EXAMPLES * (BATCH_MAX // 2)
"""Every generated input was fed (the minimum batch size times the batches)."""
TICK_EVERY = 16
"""One millisecond of vehicle time (physics, firmware at 500 Hz) every TICK_EVERY inputs."""

COUNTS: Counter[str] = Counter()

# test_fuzz_counts reads what the other tests of this module fed: under pytest-xdist they must run
# in one worker (the suite runs with --dist loadgroup).
pytestmark = pytest.mark.xdist_group("fuzz_endpoint")

_MSG_IDS = sorted(hgar.mavlink_map)
_FIELD = re.compile(r"(\d*)([a-zA-Z?])")

_EXTREME_F = (math.nan, math.inf, -math.inf, 0.0, -0.0, 3.4e38, -3.4e38, 1e-45, 1.0, -1.0)
_INT_LIMITS = {
    "b": (-128, 127),
    "B": (0, 255),
    "h": (-32768, 32767),
    "H": (0, 65535),
    "i": (-(2**31), 2**31 - 1),
    "I": (0, 2**32 - 1),
    "q": (-(2**63), 2**63 - 1),
    "Q": (0, 2**64 - 1),
}


def _field_strategy(count: str, code: str) -> st.SearchStrategy[bytes]:
    n = int(count) if count else 1
    if code == "s" or code == "c":
        return st.one_of(st.just(b""), st.just(b"\xff" * n), st.binary(max_size=n)).map(
            lambda b, n=n: b.ljust(n, b"\0")[:n]
        )
    if code in "fd":
        one = st.one_of(st.sampled_from(_EXTREME_F), st.floats(width=32 if code == "f" else 64))
        fmt = "<" + code
        return st.lists(one, min_size=n, max_size=n).map(
            lambda vs, fmt=fmt: b"".join(struct.pack(fmt, v) for v in vs)
        )
    lo, hi = _INT_LIMITS[code]
    one = st.one_of(st.sampled_from((lo, hi, 0, 1, -1 if lo < 0 else 2)), st.integers(lo, hi))
    fmt = "<" + code
    return st.lists(one, min_size=n, max_size=n).map(
        lambda vs, fmt=fmt: b"".join(struct.pack(fmt, v) for v in vs)
    )


def _payload_strategy(msg_id: int) -> st.SearchStrategy[bytes]:
    fmt = hgar.mavlink_map[msg_id].unpacker.format.lstrip("<")
    parts = [_field_strategy(c, k) for c, k in _FIELD.findall(fmt)]
    return st.tuples(*parts).map(b"".join)


_PAYLOADS = {i: _payload_strategy(i) for i in _MSG_IDS}


def _frame(msg_id: int, payload: bytes, seq: int, sysid: int, compid: int, v1: bool) -> bytes:
    extra = hgar.mavlink_map[msg_id].crc_extra
    if v1:
        head = bytes((0xFE, len(payload), seq & 0xFF, sysid, compid, msg_id & 0xFF))
    else:
        payload = payload.rstrip(b"\0") or b"\0"  # MAVLink 2 trims trailing zeros
        head = bytes((0xFD, len(payload), 0, 0, seq & 0xFF, sysid, compid)) + msg_id.to_bytes(
            3, "little"
        )
    crc = hgar.x25crc(head[1:] + payload)
    crc.accumulate(bytes((extra,)))
    return head + payload + struct.pack("<H", crc.crc)


@st.composite
def _crc_valid(draw, v1: bool = False):
    ids = [i for i in _MSG_IDS if i < 256] if v1 else _MSG_IDS
    msg_id = draw(st.sampled_from(ids))
    payload = draw(_PAYLOADS[msg_id])
    sysid = draw(st.sampled_from((255, 245, 1, 0, 200)))
    return (
        "v1" if v1 else "frame",
        msg_id,
        _frame(msg_id, payload, draw(st.integers(0, 255)), sysid, 190, v1),
    )


@st.composite
def _damaged(draw):
    _kind, msg_id, frame = draw(_crc_valid())
    if draw(st.booleans()):
        cut = draw(st.integers(1, len(frame) - 1))
        return ("truncated", msg_id, frame[:cut])
    i = draw(st.integers(len(frame) - 2, len(frame) - 1))
    return ("bad_crc", msg_id, frame[:i] + bytes((frame[i] ^ 0x5A,)) + frame[i + 1 :])


_GCS = Gcs()
_NAN = math.nan
_VALID_COMMANDS = (
    (hgar.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,)),
    (hgar.MAV_CMD_COMPONENT_ARM_DISARM, (0.0,)),
    (hgar.MAV_CMD_NAV_TAKEOFF, (_NAN,) * 7),
    (hgar.MAV_CMD_NAV_LAND, ()),
    (hgar.MAV_CMD_NAV_RETURN_TO_LAUNCH, ()),
    (hgar.MAV_CMD_HGAR_TRANSFORM, (1.0,)),
    (hgar.MAV_CMD_HGAR_TRANSFORM, (0.0,)),
    (hgar.MAV_CMD_DO_SET_MODE, (1.0, 4.0, 3.0)),
    (hgar.MAV_CMD_DO_CHANGE_ALTITUDE, (5.0,)),
    (hgar.MAV_CMD_MISSION_START, ()),
    (hgar.MAV_CMD_REQUEST_MESSAGE, (148.0,)),
    (hgar.MAV_CMD_SET_MESSAGE_INTERVAL, (33.0, 100_000.0)),
)


@st.composite
def _valid_command(draw):
    command, params = draw(st.sampled_from(_VALID_COMMANDS))
    return ("command", hgar.MAVLINK_MSG_ID_COMMAND_LONG, _GCS.command_long(command, *params))


_INPUT = st.one_of(
    _crc_valid(),
    _crc_valid(),
    _crc_valid(v1=True),
    _damaged(),
    st.binary(min_size=1, max_size=300).map(lambda b: ("random", -1, b)),
    _valid_command(),
)


class _Rig:
    def __init__(self) -> None:
        self.vehicle = Vehicle(build_registry(LINK_PARAMS))
        self.ep = MavlinkEndpoint(self.vehicle.firmware)
        self.t_us = 0
        self.inputs = 0
        self.probe = Gcs(sysid=250)
        self.tick()

    def tick(self) -> None:
        v = self.vehicle
        v.physics_tick(self.t_us)
        if self.t_us % 2000 == 0:
            v.firmware_tick(self.t_us)
        self.ep.pump(self.t_us)
        self.t_us += 1000

    def params(self) -> tuple[float, ...]:
        return tuple(v for _, v in self.vehicle.registry.items())

    def observed(self):
        snap = self.vehicle.firmware.snapshot()
        return snap.plans, snap.home_ned_m, snap.origin


RIG: _Rig | None = None


def _rig() -> _Rig:
    global RIG
    if RIG is None:
        RIG = _Rig()
    return RIG


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
    derandomize=True,
)
@given(st.lists(_INPUT, min_size=BATCH_MAX // 2, max_size=BATCH_MAX))
def test_fuzzed_inputs_keep_every_invariant(batch) -> None:
    rig = _rig()
    ep, v = rig.ep, rig.vehicle
    for kind, msg_id, data in batch:
        params, (plans, home, origin) = rig.params(), rig.observed()
        ep.receive(data, rig.t_us)  # raises nothing, or the test fails here
        ep.pump(rig.t_us)
        COUNTS[kind] += 1
        rig.inputs += 1
        if rig.inputs % TICK_EVERY == 0:
            rig.tick()
        assert finite(v.state), v.state
        assert finite(v.command), v.command
        allowed = allowance_of(data)  # what a valid request in these bytes may change
        new_params = rig.params()
        if new_params != params:
            names = [d.name for d, _ in v.registry.items()]
            changed = {n for n, a, b in zip(names, params, new_params, strict=True) if a != b}
            assert changed <= allowed.params, (changed, kind, msg_id)
            COUNTS["param changes (by PARAM_SET/command)"] += 1
        new_plans, new_home, new_origin = rig.observed()
        if new_plans != plans:
            changed_plans = {
                t for t in set(plans) | set(new_plans) if plans.get(t) != new_plans.get(t)
            }
            assert changed_plans <= allowed.plans, (changed_plans, kind, msg_id)
        if (new_home, new_origin) != (home, origin):
            assert allowed.home, (kind, msg_id)
    probe = rig.probe
    ep.receive(probe.command_long(hgar.MAV_CMD_REQUEST_MESSAGE, 148), rig.t_us)
    acks = [
        a
        for a in of_type(probe.decode(ep.pump(rig.t_us)), "COMMAND_ACK")
        if a.command == hgar.MAV_CMD_REQUEST_MESSAGE and a.target_system == 250
    ]
    assert [a.result for a in acks] == [hgar.MAV_RESULT_ACCEPTED]
    COUNTS["benign probes ACKed"] += 1


def test_fuzz_counts(request) -> None:
    inputs = sum(
        n
        for k, n in COUNTS.items()
        if k in {"frame", "v1", "truncated", "bad_crc", "random", "command"}
    )
    faults = RIG.ep.stats.faults if RIG is not None else {}
    line = (
        f"fuzz: {inputs} inputs ("
        + ", ".join(f"{k} {n}" for k, n in sorted(COUNTS.items()))
        + f"), contained faults {dict(faults)}, vehicle time {RIG.t_us / 1e6 if RIG else 0:.1f} s"
    )
    write_report(request, [line])
    assert inputs >= INPUTS_REQUIRED
