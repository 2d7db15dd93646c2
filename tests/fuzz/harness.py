"""The fuzz harness: a real vehicle behind the sans-IO endpoint, hostile input, invariants.

Role: issue 10 item 1. One ``Campaign`` feeds a fixed number of inputs, drawn by a seeded
``random.Random`` (``wire.FrameGen``), into ``MavlinkEndpoint`` in front of the real firmware and
plant (``hgar_fc.vehicle.Vehicle``), ticking the vehicle in lockstep (1 kHz physics, 500 Hz
firmware, as the scheduler runs them: docs/architecture.md 2) so that the firmware state moves.
The same harness serves the CI test (``test_fuzz_fast.py``) and the coverage-guided developer
tool (``tools/fuzz_atheris.py``).

Input kinds (``Kind``): CRC-valid MAVLink 2 frames of every dialect message with extreme fields,
MAVLink 1 frames, signed frames with junk signatures, truncated frames, bad CRCs, random bytes,
and valid requests of a ground station in random order (arm, takeoff, land, transform and its
cancel, mission/fence/rally uploads, parameter sets, mode changes, repositions, payload,
gripper, failure injection, reboot) with runs of vehicle ticks between them.

Invariants and when they are checked:

- no exception escapes ``receive``/``pump`` and none is contained either
  (``EndpointStats.faults`` stays empty): after every input;
- parameters, stored plans (mission, fence, rally) and home change only by a valid request that
  may change them (``Allowance``: a PARAM_SET naming that parameter, a plan message of that
  plan type, an arming or a reboot for home, the failure injection for its ``SIM_*`` fault):
  after every input that may change one of them, and for the inputs that may change nothing
  (damaged frames, random bytes, messages without such a handler) at the next such check, at
  every tick and at the end of every batch -- any change there is a failure, so the check is as
  strong, only its blame is per batch;
- plant state and actuator command are finite: after every tick (only ticks change them);
- the signed vehicle accepts no junk-signed or unsigned frame except HEARTBEAT/RADIO_STATUS and
  changes nothing: after every input fed to it;
- a benign command (MAV_CMD_REQUEST_MESSAGE of HEARTBEAT or AUTOPILOT_VERSION, alternately) from
  a probe link is still ACKed ACCEPTED: at the end of every batch.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import operator
import random
import struct
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from hgar_fc.firmware.parameters import GAIN_LOOPS
from hgar_fc.firmware.types import MissionType
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
from hgar_fc.mavlink.framing import split_frames
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.mavlink.signing import SigningConfig
from hgar_fc.mavlink.streams import MESSAGES
from hgar_fc.params import ParamType
from hgar_fc.vehicle import DEFAULT_ORIGIN, Vehicle, build_registry
from tests.fuzz import wire

SYSID, COMPID = 1, 1
SIGNING_KEY = hashlib.sha256(b"hgar fuzz").digest()
EPOCH_UNIX_US = 1_767_225_600_000_000
"""2026-01-01 UTC: the signed vehicle's UNIX time at t = 0 (its signing clock)."""
BATCH = 256
"""Inputs between two benign probes."""
TICK_EVERY = 10
"""One 1 ms vehicle tick after every TICK_EVERY inputs, besides the waits of valid requests."""
VEHICLE_S_PER_1000_INPUTS = 0.25
"""Vehicle time a run spends per 1000 inputs (the ticks after inputs and the waits after valid
requests together): 25 s for 100,000 inputs, enough for several take-offs, landings and
transformations, while ticks (about 0.2 ms of CPU each) stay a small part of the run."""


class Kind(Enum):
    """Input kinds, with the counts printed per run."""

    FIELDS = "crc-valid v2 frame, fuzzed fields"
    MAVLINK1 = "crc-valid MAVLink 1 frame"
    SIGNED_JUNK = "signed frame, junk signature"
    TRUNCATED = "truncated frame"
    BAD_CRC = "bad CRC"
    RANDOM = "random bytes"
    VALID = "valid request (sequence)"
    SIGNED_VEHICLE = "to the signed vehicle"


WEIGHTS: dict[Kind, float] = {
    Kind.FIELDS: 0.46,
    Kind.MAVLINK1: 0.08,
    Kind.SIGNED_JUNK: 0.05,
    Kind.TRUNCATED: 0.09,
    Kind.BAD_CRC: 0.09,
    Kind.RANDOM: 0.07,
    Kind.VALID: 0.06,
    Kind.SIGNED_VEHICLE: 0.10,
}
"""Share of each kind in a run (drawn per input)."""

ALL_PLANS = frozenset(MissionType)
_PRESET_GAINS = frozenset(f"HGAR_{loop}_{k}" for loop, _ in GAIN_LOOPS for k in ("KP", "KD"))
_FAULT_PARAMS = frozenset({"SIM_GPS_FAIL", "SIM_MOT_FAIL", "SIM_ARM_JAM", "SIM_BAT_FAIL"})
"""The plant faults MAV_CMD_INJECT_FAILURE sets, one per unit (docs/mavlink.md 3.2)."""
_UNSIGNED_OK = frozenset({hgar.MAVLINK_MSG_ID_HEARTBEAT, hgar.MAVLINK_MSG_ID_RADIO_STATUS})


@dataclass(frozen=True, slots=True)
class Allowance:
    """What one input may change, if it is a valid request (docs/mavlink.md 3.2-3.4, 7.1)."""

    params: frozenset[str] = frozenset()
    plans: frozenset[MissionType] = frozenset()
    home: bool = False

    @property
    def any(self) -> bool:
        return bool(self.params or self.plans or self.home)


NOTHING = Allowance()


def _addressed(values: dict[str, Any]) -> bool:
    ts = values.get("target_system", values.get("target", 0))
    tc = values.get("target_component", 0)
    return ts in (0, SYSID) and tc in (0, COMPID)


def _param_name(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("ascii", "replace")


def _plan_types(mission_type: int) -> frozenset[MissionType]:
    if mission_type == hgar.MAV_MISSION_TYPE_ALL:
        return ALL_PLANS
    return frozenset(t for t in MissionType if t.value == mission_type)


_PLAN_MESSAGES = frozenset(
    {
        hgar.MAVLINK_MSG_ID_MISSION_COUNT,
        hgar.MAVLINK_MSG_ID_MISSION_ITEM_INT,
        hgar.MAVLINK_MSG_ID_MISSION_ITEM,
        hgar.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
    }
)
_COMMAND_MESSAGES = frozenset({hgar.MAVLINK_MSG_ID_COMMAND_LONG, hgar.MAVLINK_MSG_ID_COMMAND_INT})


def allowance(msg_id: int, values: dict[str, Any]) -> Allowance:
    """What a message with these field values may change if the vehicle accepts it.

    Written from the documented rules, not from the code under test: a PARAM_SET changes the
    parameter it names (HGAR_GAIN_PRESET also writes the preset's gains, docs/parameters.md); a
    plan message changes the plan of its type (MISSION_CLEAR_ALL of type ALL every plan); an
    arming or a reboot sets home; MAV_CMD_INJECT_FAILURE sets its SIM_* fault (docs/mavlink.md
    7.2). Nothing else changes any of them."""
    if not _addressed(values):
        return NOTHING
    if msg_id == hgar.MAVLINK_MSG_ID_PARAM_SET:
        name = _param_name(values["param_id"])
        extra = _PRESET_GAINS if name == "HGAR_GAIN_PRESET" else frozenset()
        return Allowance(params=frozenset({name}) | extra)
    if msg_id in _PLAN_MESSAGES:
        return Allowance(plans=_plan_types(values.get("mission_type", 0)))
    if msg_id in _COMMAND_MESSAGES:
        command, p1 = values["command"], values["param1"]
        if command == hgar.MAV_CMD_COMPONENT_ARM_DISARM and p1 == 1.0:
            return Allowance(home=True)
        if command == hgar.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN and p1 == 1.0:
            return Allowance(home=True)
        if command == hgar.MAV_CMD_INJECT_FAILURE:
            return Allowance(params=_FAULT_PARAMS)
    return NOTHING


_DECODER = hgar.MAVLink(None, 254, 1)


def allowance_of(datagram: bytes) -> Allowance:
    """What the frames in a datagram may change, from their decoded fields: the union of their
    ``allowance``s (for inputs chosen outside the generator: hypothesis, atheris)."""
    frames, _, _ = split_frames(bytearray(datagram))
    params: set[str] = set()
    plans: set[MissionType] = set()
    home = False
    for frame in frames:
        try:
            msg = _DECODER.decode(bytearray(frame))
        except Exception:  # the endpoint refuses it too
            continue
        values = msg.to_dict()
        if isinstance(values.get("param_id"), str):
            values["param_id"] = values["param_id"].encode("ascii", "replace")
        a = allowance(msg.get_msgId(), values)
        params |= a.params
        plans |= a.plans
        home = home or a.home
    return Allowance(frozenset(params), frozenset(plans), home)


def finite(obj: Any) -> bool:
    """Every float in ``obj`` (a dataclass, tuple or scalar, nested) is finite.

    One sum of every number: NaN or +-inf anywhere makes it non-finite (finite plant values
    cannot overflow a double), so one ``isfinite`` decides, at C speed for flat tuples."""
    return math.isfinite(_sum(obj))


def _sum(obj: Any) -> float:
    t = type(obj)
    if t is float or t is int or t is bool:
        return obj
    if t is tuple or t is list:
        try:
            return sum(obj)
        except TypeError:
            return sum(map(_sum, obj))
    if dataclasses.is_dataclass(obj):
        return _sum(_getter(t)(obj))
    if isinstance(obj, int | float):  # IntEnum and the like
        return obj
    return 0.0


_GETTERS: dict[type, Callable[[Any], tuple[Any, ...]]] = {}


def _getter(cls: type) -> Callable[[Any], tuple[Any, ...]]:
    getter = _GETTERS.get(cls)
    if getter is None:
        names = [f.name for f in dataclasses.fields(cls)]
        if len(names) == 1:
            one = operator.attrgetter(names[0])
            getter = _GETTERS[cls] = lambda obj: (one(obj),)
        else:
            getter = _GETTERS[cls] = operator.attrgetter(*names)
    return getter


def _state_name(s: Any) -> str:
    """A short name of the vehicle state for the coverage line (mode, armed, flying, ...)."""
    parts = [s.mode.name.lower(), "armed" if s.armed else "disarmed"]
    if s.flying:
        parts.append("flying")
    if s.transform.active:
        parts.append("transforming")
    elif s.configuration.name != "AIR":
        parts.append(s.configuration.name.lower())
    if s.failsafe:
        parts.append("failsafe")
    return " ".join(parts)


SUMMARY: list[str] = []
"""Count lines of this session's fuzz runs, printed in pytest's terminal summary
(``tests/fuzz/conftest.py``): output written during a test is captured."""


def write_report(request: Any, lines: list[str]) -> None:
    """Keep a fuzz run's count lines for the terminal summary; print them too (shown with
    ``-s`` and in a failure's captured output)."""
    SUMMARY.extend(lines)
    for line in lines:
        print(line)


class InvariantError(AssertionError):
    """An invariant failed; the message says which input (kind, index, seed) and what."""


@dataclass
class Observed:
    """What may change only by a valid request."""

    params: tuple[float, ...]
    plans: dict[MissionType, tuple[Any, ...]]
    home: tuple[Any, ...]

    def changes(self, other: Observed, names: tuple[str, ...]) -> Allowance:
        params = frozenset(
            n for n, a, b in zip(names, self.params, other.params, strict=True) if a != b
        )
        plans = frozenset(t for t in MissionType if self.plans.get(t, ()) != other.plans.get(t, ()))
        return Allowance(params, plans, self.home != other.home)


class Rig:
    """One vehicle and its endpoint in lockstep; ``tick`` is one 1 kHz scheduler tick."""

    LINKS = ("gcs", "fuzz", "probe")

    def __init__(self, signing: bool = False) -> None:
        self.registry = build_registry(LINK_PARAMS)
        self.vehicle = Vehicle(self.registry)
        config = EndpointConfig(
            sysid=SYSID,
            compid=COMPID,
            epoch_unix_us=EPOCH_UNIX_US,
            signing=SigningConfig(SIGNING_KEY) if signing else None,
            unix_clock_us=(lambda: EPOCH_UNIX_US) if signing else None,
        )
        self.endpoint = MavlinkEndpoint(self.vehicle.firmware, config, reboot=self.vehicle.reboot)
        self.names = tuple(d.name for d, _ in self.registry.items())
        self.t_us = 0
        self.ticks = 0
        self.home_pending = True
        """The firmware sets home at its first valid estimate after a boot (docs/mavlink.md
        6.2): a tick may change home only while this holds."""
        self._firmware = self.vehicle.firmware
        for link in self.LINKS:
            self.endpoint.add_link(link, 0)
        self.tick()
        self.tick()

    def observe(self) -> Observed:
        fw = self.vehicle.firmware
        status = fw.status
        return Observed(
            tuple(self.registry._values),  # the raw list: this runs after most inputs
            fw.store.plans(),
            (status.home_ned_m, status.home_yaw_rad),
        )

    def tick(self) -> None:
        v, t = self.vehicle, self.t_us
        if t % 2000 == 0:
            v.firmware_tick(t)
        v.physics_tick(t)
        ep = self.endpoint
        ep.pump(t, "gcs")  # the link of the valid requests: its telemetry every tick
        if self.ticks % 50 == 0:
            ep.pump(t, "fuzz")
        self.t_us += 1000
        self.ticks += 1
        if v.firmware is not self._firmware:  # rebooted: home comes again from the estimate
            self._firmware = v.firmware
            self.home_pending = True

    def feed(self, data: bytes, link: str) -> list[bytes]:
        out = self.endpoint.receive(data, self.t_us, link)
        self.endpoint.pump(self.t_us, link)
        return out


# --------------------------------------------------------------------------- valid requests


_PX4_MODES = ((3, 0), (2, 0), (4, 3), (4, 2), (4, 6), (4, 5), (4, 4), (6, 0))
"""(main, sub) of every mode of docs/mavlink.md 4.1."""


class Requests:
    """A ground station's valid requests, packed by pymavlink, each with what it may change."""

    def __init__(self, rng: random.Random, registry: Any) -> None:
        self.rng = rng
        self.mav = hgar.MAVLink(None, 255, 190)
        self.defs = [d for d, _ in registry.items()]
        self.steps: tuple[Callable[[], list[tuple[bytes, Allowance]]], ...] = (
            self.heartbeat,
            self.arm,
            self.arm,
            self.disarm,
            self.takeoff,
            self.takeoff,
            self.land,
            self.rtl,
            self.set_mode,
            self.set_mode_message,
            self.reposition,
            self.change_altitude,
            self.transform,
            self.transform,
            self.cancel_transform,
            self.upload,
            self.upload,
            self.mission_start,
            self.param_set,
            self.param_set,
            self.payload,
            self.gripper,
            self.inject_gps,
            self.reboot,
            self.stream_request,
        )

    def _pack(self, msg: Any) -> bytes:
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return data

    def _long(self, command: int, *p: float) -> bytes:
        params = [*p, *([0.0] * (7 - len(p)))]
        return self._pack(hgar.MAVLink_command_long_message(SYSID, COMPID, command, 0, *params))

    def next(self) -> list[tuple[bytes, Allowance]]:
        return self.rng.choice(self.steps)()

    def heartbeat(self) -> list[tuple[bytes, Allowance]]:
        hb = hgar.MAVLink_heartbeat_message(
            hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
        )
        return [(self._pack(hb), NOTHING)]

    def arm(self) -> list[tuple[bytes, Allowance]]:
        # Forced now and then: after a forced disarm aborted a transformation only a forced
        # arming (then a transform) brings the arms back to a full configuration (7.1).
        force = 21196 if self.rng.random() < 0.25 else 0
        return [(self._long(hgar.MAV_CMD_COMPONENT_ARM_DISARM, 1, force), Allowance(home=True))]

    def disarm(self) -> list[tuple[bytes, Allowance]]:
        force = 21196 if self.rng.random() < 0.2 else 0
        return [(self._long(hgar.MAV_CMD_COMPONENT_ARM_DISARM, 0, force), NOTHING)]

    def takeoff(self) -> list[tuple[bytes, Allowance]]:
        alt = (
            math.nan
            if self.rng.random() < 0.5
            else DEFAULT_ORIGIN.alt_amsl_m + self.rng.uniform(1, 4)
        )
        return [
            (
                self._long(hgar.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt),
                NOTHING,
            )
        ]

    def land(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_NAV_LAND), NOTHING)]

    def rtl(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_NAV_RETURN_TO_LAUNCH), NOTHING)]

    def set_mode(self) -> list[tuple[bytes, Allowance]]:
        main, sub = self.rng.choice(_PX4_MODES)
        return [(self._long(hgar.MAV_CMD_DO_SET_MODE, 1, main, sub), NOTHING)]

    def set_mode_message(self) -> list[tuple[bytes, Allowance]]:
        main, sub = self.rng.choice(_PX4_MODES)
        msg = hgar.MAVLink_set_mode_message(SYSID, 1, main << 16 | sub << 24)
        return [(self._pack(msg), NOTHING)]

    def _near_home_e7(self) -> tuple[int, int]:
        r = self.rng
        return (
            round(DEFAULT_ORIGIN.lat_deg * 1e7) + r.randint(-300, 300),
            round(DEFAULT_ORIGIN.lon_deg * 1e7) + r.randint(-300, 300),
        )

    def reposition(self) -> list[tuple[bytes, Allowance]]:
        x, y = self._near_home_e7()
        z = self.rng.choice((0.0, self.rng.uniform(1, 5)))
        msg = hgar.MAVLink_command_int_message(
            SYSID,
            COMPID,
            hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            hgar.MAV_CMD_DO_REPOSITION,
            0,
            0,
            -1,
            0,
            0,
            math.nan,
            x,
            y,
            z,
        )
        return [(self._pack(msg), NOTHING)]

    def change_altitude(self) -> list[tuple[bytes, Allowance]]:
        alt = DEFAULT_ORIGIN.alt_amsl_m + self.rng.uniform(1, 5)
        return [(self._long(hgar.MAV_CMD_DO_CHANGE_ALTITUDE, alt, hgar.MAV_FRAME_GLOBAL), NOTHING)]

    def transform(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_HGAR_TRANSFORM, self.rng.choice((1, 2))), NOTHING)]

    def cancel_transform(self) -> list[tuple[bytes, Allowance]]:
        payload = struct.pack("<HBB", hgar.MAV_CMD_HGAR_TRANSFORM, SYSID, COMPID)
        spec = wire.SPECS[hgar.MAVLINK_MSG_ID_COMMAND_CANCEL]
        self.mav.seq = (self.mav.seq + 1) % 256
        return [(wire.frame_v2(spec, payload, self.mav.seq, 255, 190), NOTHING)]

    def upload(self) -> list[tuple[bytes, Allowance]]:
        """MISSION_COUNT and every item in order (the vehicle requests exactly these)."""
        r = self.rng
        mtype = r.choice(
            (MissionType.MISSION, MissionType.MISSION, MissionType.FENCE, MissionType.RALLY)
        )
        if mtype is MissionType.MISSION:
            kinds = [hgar.MAV_CMD_NAV_TAKEOFF]
            kinds += [hgar.MAV_CMD_NAV_WAYPOINT] * r.randint(0, 4)
            kinds += [r.choice((hgar.MAV_CMD_NAV_LAND, hgar.MAV_CMD_NAV_RETURN_TO_LAUNCH))]
        elif mtype is MissionType.FENCE:
            kinds = [hgar.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION]
        else:
            kinds = [hgar.MAV_CMD_NAV_RALLY_POINT] * r.randint(1, 3)
        allow = Allowance(plans=frozenset({mtype}))
        out = [
            (
                self._pack(hgar.MAVLink_mission_count_message(SYSID, COMPID, len(kinds), mtype)),
                allow,
            )
        ]
        for seq, command in enumerate(kinds):
            x, y = self._near_home_e7()
            p1 = 50.0 if command == hgar.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION else 0.0
            item = hgar.MAVLink_mission_item_int_message(
                SYSID, COMPID, seq, hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command,
                0, 1, p1, 0, 0, math.nan, x, y, r.uniform(1, 4), mtype,
            )  # fmt: skip
            out.append((self._pack(item), allow))
        return out

    def mission_start(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_MISSION_START, 0, 0), NOTHING)]

    def param_set(self) -> list[tuple[bytes, Allowance]]:
        """A PARAM_SET of any parameter to a value inside its declared range and type."""
        r = self.rng
        d = r.choice(self.defs)
        if d.choices:
            value: float = r.choice(d.choices)[0]
        elif d.ptype is ParamType.INT32:
            value = r.randint(int(d.min_value), int(d.max_value))
        else:
            value = r.uniform(d.min_value, d.max_value)
        if d.ptype is ParamType.INT32:  # byte-wise encoding (docs/mavlink.md 3.3)
            wire_value = struct.unpack("<f", struct.pack("<i", int(value)))[0]
            ptype = hgar.MAV_PARAM_TYPE_INT32
        else:
            wire_value, ptype = value, hgar.MAV_PARAM_TYPE_REAL32
        msg = hgar.MAVLink_param_set_message(SYSID, COMPID, d.name.encode(), wire_value, ptype)
        extra = _PRESET_GAINS if d.name == "HGAR_GAIN_PRESET" else frozenset()
        return [(self._pack(msg), Allowance(params=frozenset({d.name}) | extra))]

    def payload(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_HGAR_SET_PAYLOAD, self.rng.uniform(0, 0.25)), NOTHING)]

    def gripper(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_DO_GRIPPER, 1, self.rng.choice((0, 1))), NOTHING)]

    def inject_gps(self) -> list[tuple[bytes, Allowance]]:
        """Failure injection on (SYS_FAILURE_EN 1), then the GPS off or back."""
        on = self.rng.random() < 0.5
        ftype = hgar.FAILURE_TYPE_OFF if on else hgar.FAILURE_TYPE_OK
        enable = hgar.MAVLink_param_set_message(
            SYSID, COMPID, b"SYS_FAILURE_EN", struct.unpack("<f", struct.pack("<i", 1))[0],
            hgar.MAV_PARAM_TYPE_INT32,
        )  # fmt: skip
        return [
            (self._pack(enable), Allowance(params=frozenset({"SYS_FAILURE_EN"}))),
            (
                self._long(hgar.MAV_CMD_INJECT_FAILURE, hgar.FAILURE_UNIT_SENSOR_GPS, ftype, 0),
                Allowance(params=_FAULT_PARAMS),
            ),
        ]

    def reboot(self) -> list[tuple[bytes, Allowance]]:
        return [(self._long(hgar.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1), Allowance(home=True))]

    def stream_request(self) -> list[tuple[bytes, Allowance]]:
        msg_id = self.rng.choice([m.msg_id for m in MESSAGES])
        if self.rng.random() < 0.5:
            return [(self._long(hgar.MAV_CMD_REQUEST_MESSAGE, msg_id), NOTHING)]
        interval = self.rng.choice((-1.0, 0.0, 20_000.0, 1e6))
        return [(self._long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval), NOTHING)]


# --------------------------------------------------------------------------- the campaign


@dataclass
class Report:
    """Counts of one run."""

    seed: int
    inputs: Counter[Kind] = field(default_factory=Counter)
    valid_requests: int = 0
    changes: Counter[str] = field(default_factory=Counter)
    probes: int = 0
    ticks: int = 0
    states: Counter[str] = field(default_factory=Counter)
    """Vehicle time [ms] spent in each state (sampled every 64 ticks)."""
    elapsed_s: float = 0.0
    messages: set[int] = field(default_factory=set)
    """Ids of the dialect messages sent as CRC-valid frames with fuzzed fields."""

    @property
    def total(self) -> int:
        return sum(self.inputs.values())

    def lines(self) -> list[str]:
        out = [
            f"fuzz seed {self.seed}: {self.total} inputs in {self.elapsed_s:.1f} s wall, "
            f"{self.ticks / 1000:.1f} s vehicle time, {self.probes} benign probes ACKed, "
            f"{len(self.messages)} of the dialect's {len(wire.SPECS)} messages fuzzed"
        ]
        out += [f"  {k.value:<34} {self.inputs[k]:>7}" for k in Kind]
        out.append(
            "  valid requests among them "
            f"{self.valid_requests}; changes by valid requests: "
            + ", ".join(f"{k} {n}" for k, n in sorted(self.changes.items()))
        )
        out.append(
            "  vehicle time by state: "
            + ", ".join(f"{k} {n / 1000:.1f} s" for k, n in self.states.most_common())
        )
        return out


class Campaign:
    """``run(count)`` feeds ``count`` inputs and raises ``InvariantError`` at the first failure."""

    def __init__(self, seed: int) -> None:
        self.seed = seed
        self.rng = random.Random(seed)
        self.rig = Rig()
        self.signed = Rig(signing=True)
        names = self.rig.names
        self.gen = wire.FrameGen(self.rng, SYSID, COMPID, param_names=names)
        self.requests = Requests(self.rng, self.rig.registry)
        self.report = Report(seed)
        self.specs = tuple(wire.SPECS.values())
        self.v1_specs = tuple(wire.SPECS[i] for i in wire.V1_IDS)
        self.kinds = tuple(WEIGHTS)
        self.weights = tuple(WEIGHTS.values())
        self.baseline = self.rig.observe()
        self.signed_baseline = self.signed.observe()
        self._probe_mav = hgar.MAVLink(None, 250, 191)
        self._probe_rx = hgar.MAVLink(None, 254, 1)
        self._probe_n = 0
        self._where: tuple[str, int, bytes] = ("start", 0, b"")
        self.n = 0
        """Inputs fed so far."""
        self._tick_budget = 0.0
        self._quiet_probe_link()

    # ------------------------------------------------------------------ checks

    def _fail(self, what: str) -> None:
        label, n, data = self._where
        raise InvariantError(
            f"{what} (at {label}, input {n}: {data.hex()}; HGAR_FUZZ_SEED={self.seed} reproduces)"
        )

    def _settle(self, allow: Allowance, what: str) -> Allowance:
        """Compare with the baseline: any change must be allowed; then re-baseline. Returns
        what changed."""
        now = self.rig.observe()
        changed = self.baseline.changes(now, self.rig.names)
        bad_params = changed.params - allow.params
        bad_plans = changed.plans - allow.plans
        if bad_params or bad_plans or (changed.home and not allow.home):
            self._fail(
                f"{what} changed params {sorted(bad_params)} plans {sorted(bad_plans)} "
                f"home {changed.home and not allow.home}"
            )
        for n in changed.params:
            self.report.changes["param " + n.split("_")[0] + "_*"] += 1
        for t in changed.plans:
            self.report.changes[f"plan {t.name.lower()}"] += 1
        if changed.home:
            self.report.changes["home"] += 1
        self.baseline = now
        return changed

    def _contained(self) -> None:
        for rig in (self.rig, self.signed):
            faults = rig.endpoint.stats.faults
            if faults:
                self._fail(f"contained faults {dict(faults)}")

    def tick(self, n: int = 1) -> None:
        rig = self.rig
        for _ in range(n):
            rig.tick()
            v = rig.vehicle
            if not finite(v.state) or not finite(v.command):
                self._fail(f"non-finite plant state or actuator command: {v.state} {v.command}")
            if rig.home_pending:
                self._settle(Allowance(home=True), "a tick (home at the first estimate)")
                est = v.firmware.status.estimate
                rig.home_pending = est is None or not est.valid
            elif rig.ticks % 64 == 0:
                self._settle(NOTHING, "a tick")
            if rig.ticks % 64 == 0:
                self.report.states[_state_name(v.firmware.status)] += 64
        self.report.ticks = rig.ticks

    def probe(self) -> None:
        """A benign command on the probe link is still ACKed ACCEPTED."""
        rig = self.rig
        self._probe_n += 1
        msg_id = (
            hgar.MAVLINK_MSG_ID_HEARTBEAT
            if self._probe_n % 2
            else hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION
        )
        self.tick(2)  # a firmware update has run, also after a reboot
        msg = hgar.MAVLink_command_long_message(
            SYSID, COMPID, hgar.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0
        )
        data = msg.pack(self._probe_mav)
        self._probe_mav.seq = (self._probe_mav.seq + 1) % 256
        rig.endpoint.receive(data, rig.t_us, "probe")
        frames = rig.endpoint.pump(rig.t_us, "probe")
        acks = [
            self._probe_rx.decode(bytearray(f))
            for f in frames
            if f[0] == wire.STX_V2 and f[7] == hgar.MAVLINK_MSG_ID_COMMAND_ACK and f[8] == f[9] == 0
        ]
        answers = [
            a.result
            for a in acks
            if a.command == hgar.MAV_CMD_REQUEST_MESSAGE and a.target_system == 250
        ]
        if answers != [hgar.MAV_RESULT_ACCEPTED]:
            self._fail(f"benign REQUEST_MESSAGE {msg_id} answered {answers}")
        self.report.probes += 1

    def _quiet_probe_link(self) -> None:
        rig = self.rig
        for m in MESSAGES:
            if m.rate is not None:
                msg = hgar.MAVLink_command_long_message(
                    SYSID, COMPID, hgar.MAV_CMD_SET_MESSAGE_INTERVAL, 0, m.msg_id, -1, 0, 0, 0, 0, 0
                )
                rig.endpoint.receive(msg.pack(self._probe_mav), rig.t_us, "probe")
        rig.endpoint.pump(rig.t_us, "probe")

    # ------------------------------------------------------------------ inputs

    def _fuzz_frame(self, kind: Kind) -> tuple[bytes, Allowance]:
        gen, r = self.gen, self.rng
        if kind is Kind.MAVLINK1:
            spec = r.choice(self.v1_specs)
            values, frame = gen.v1_frame(spec)
            return frame, allowance(spec.msg_id, values)
        spec = r.choice(self.specs)
        if kind is Kind.SIGNED_JUNK:
            values, frame = gen.signed_junk(spec)
            return frame, allowance(spec.msg_id, values)
        values, frame = gen.fields_frame(spec)
        if kind is Kind.FIELDS:
            self.report.messages.add(spec.msg_id)
            return frame, allowance(spec.msg_id, values)
        if kind is Kind.TRUNCATED:
            return gen.truncated(frame), NOTHING
        return gen.bad_crc(frame), NOTHING

    def one(self, kind: Kind) -> None:
        """Feed one input of ``kind`` (a valid-request step may be several frames)."""
        rig = self.rig
        if kind is Kind.SIGNED_VEHICLE:
            self._signed_one()
            return
        if kind is Kind.VALID:
            for data, allow in self.requests.next():
                self._where = ("valid request", self.n, data)
                rig.feed(data, "gcs")
                self._contained()
                self._settle(allow, "a valid request")
                self.report.inputs[kind] += 1
                self.report.valid_requests += 1
                self.n += 1
                if self.rng.random() < 0.25 and rig.ticks < self._tick_budget:
                    self.tick(self.rng.choice((20, 200, 1000, 3000)))
            return
        if kind is Kind.RANDOM:
            data, allow = self.gen.random_bytes(), NOTHING
        else:
            data, allow = self._fuzz_frame(kind)
        self._where = (kind.name, self.n, data)
        rig.feed(data, "fuzz")
        self._contained()
        if allow.any:
            self._settle(allow, "a fuzzed frame")
        self.report.inputs[kind] += 1
        self.n += 1

    def _signed_one(self) -> None:
        """A junk-signed or unsigned frame to the signed vehicle: dropped unless HEARTBEAT or
        RADIO_STATUS, and nothing changes (docs/mavlink.md 3.8)."""
        gen, r = self.gen, self.rng
        spec = r.choice(self.specs)
        _, frame = gen.signed_junk(spec) if r.random() < 0.5 else gen.fields_frame(spec)
        if r.random() < 0.2:
            spec = r.choice(self.v1_specs)
            _, frame = gen.v1_frame(spec)
        self._where = ("input to the signed vehicle", self.n, frame)
        accepted = self.signed.endpoint.receive(frame, self.signed.t_us, "fuzz")
        for f in accepted:
            # A junk signature gives no more than no signature: HEARTBEAT and RADIO_STATUS
            # are let through either way, so a peer without the key is still seen.
            msg_id = f[5] if f[0] == wire.STX_V1 else f[7] | f[8] << 8 | f[9] << 16
            if msg_id not in _UNSIGNED_OK:
                self._fail(f"signed vehicle accepted {spec.name} without a valid signature")
        self.report.inputs[Kind.SIGNED_VEHICLE] += 1
        self.n += 1

    def _signed_settle(self) -> None:
        now = self.signed.observe()
        changed = self.signed_baseline.changes(now, self.signed.names)
        if changed.any:
            self._fail(f"signed vehicle changed {changed} on unauthenticated input")

    def batches(self, count: int) -> Iterator[None]:
        """Feed ``count`` inputs; yields after every batch (for progress and tooling)."""
        t0 = time.perf_counter()
        since_tick = 0
        per_input = VEHICLE_S_PER_1000_INPUTS  # ms of vehicle time per input
        while self.n < count:
            end = min(count, self.n + BATCH)
            while self.n < end:
                self._tick_budget = per_input * self.n
                kind = self.rng.choices(self.kinds, self.weights)[0]
                self.one(kind)
                since_tick += 1
                if since_tick >= TICK_EVERY:
                    since_tick = 0
                    self.tick()
            self._where = ("end of the batch", self.n, b"")
            self._settle(NOTHING, "the inputs of this batch")
            self._signed_settle()
            self.probe()
            self.report.elapsed_s = time.perf_counter() - t0
            yield

    def run(self, count: int) -> Report:
        for _ in self.batches(count):
            pass
        return self.report

    def feed_bytes(self, data: bytes, allow: Allowance = NOTHING) -> None:
        """One input chosen outside (tools/fuzz_atheris.py), with what its frames may change:
        fed, checked like every input, ticked and probed on the same schedule (counted with
        the random bytes)."""
        self._where = ("external input", self.n, data)
        self.rig.feed(data, "fuzz")
        self._contained()
        self._settle(allow, "an external input")
        self.report.inputs[Kind.RANDOM] += 1
        self.n += 1
        if self.n % TICK_EVERY == 0:
            self.tick()
        if self.n % BATCH == 0:
            self.probe()
