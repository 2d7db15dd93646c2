"""Fast, seeded generators of MAVLink input for the fuzz harness (issue 10 item 1).

Role: plain-Python generation of hostile input at about 10 us per frame, so that one CI run feeds
well over 100,000 inputs (hypothesis costs milliseconds per example; it keeps the structured,
shrinking part in ``test_fuzz_endpoint.py``). Everything comes from one ``random.Random`` passed
in, so a seed reproduces a run exactly.

The field layout of every message is built from the dialect's own declarations
(``hgar_fc/mavlink/dialect``: each message class's field names, C types, wire order, array
lengths and enums), not from a second copy: a message added to ``hgar.xml`` is fuzzed with no
change here. Frames are packed by hand (header, payload, X.25 CRC with the message's CRC extra,
docs/mavlink.md 1.1), so the generator can also make what pymavlink refuses to pack: NaN and
+-inf floats, integers at and beyond their limits, strings without a terminator, out-of-range
enum values, wrong targets, MAVLink 1 frames, junk signatures, truncations and bad CRCs.
"""

from __future__ import annotations

import math
import random
import struct
from dataclasses import dataclass
from enum import Enum

from hgar_fc.mavlink.dialect import hgar

STX_V1 = 0xFE
STX_V2 = 0xFD
IFLAG_SIGNED = 0x01
SIGNATURE_LEN = 13
"""link id (1), timestamp (6), signature (6)."""

F32_MAX = 3.4028234663852886e38
EXTREME_FLOATS = (
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    F32_MAX,
    -F32_MAX,
    1e30,
    -1e6,
    1.4e-45,
    1.0,
    -1.0,
)
"""Floats every float field is tried with (all representable as float32)."""

_C_TYPES = {
    "float": "f",
    "double": "d",
    "char": "s",
    "int8_t": "b",
    "uint8_t": "B",
    "uint8_t_mavlink_version": "B",
    "int16_t": "h",
    "uint16_t": "H",
    "int32_t": "i",
    "uint32_t": "I",
    "int64_t": "q",
    "uint64_t": "Q",
}
_INT_LIMITS = {
    "b": (-(2**7), 2**7 - 1),
    "B": (0, 2**8 - 1),
    "h": (-(2**15), 2**15 - 1),
    "H": (0, 2**16 - 1),
    "i": (-(2**31), 2**31 - 1),
    "I": (0, 2**32 - 1),
    "q": (-(2**63), 2**63 - 1),
    "Q": (0, 2**64 - 1),
}


def int_range(c_type: str) -> tuple[int, int]:
    """The smallest and largest value of a MAVLink integer field type (``uint16_t``, ...)."""
    return _INT_LIMITS[_C_TYPES[c_type]]


_F32 = struct.Struct("<f")
_F64 = struct.Struct("<d")


class Role(Enum):
    """What a field means to the generator."""

    PLAIN = "plain"
    TARGET_SYSTEM = "target_system"
    TARGET_COMPONENT = "target_component"
    PARAM_ID = "param_id"


@dataclass(frozen=True, slots=True)
class FieldSpec:
    """One field in wire order: struct code, array length (0: scalar), enum values."""

    name: str
    code: str
    count: int
    role: Role
    enum_values: tuple[int, ...]
    pool: tuple[int, ...]
    """Values drawn most often: the enum's values (three times), just past its end, the
    type's limits, 0, 1, 2 and -1."""


@dataclass(frozen=True, slots=True)
class MessageSpec:
    """One dialect message: id, name, CRC extra, fields in wire order, the payload struct."""

    msg_id: int
    name: str
    crc_extra: int
    fields: tuple[FieldSpec, ...]
    packer: struct.Struct


def _role(name: str) -> Role:
    if name in ("target_system", "target"):
        return Role.TARGET_SYSTEM
    if name == "target_component":
        return Role.TARGET_COMPONENT
    if name == "param_id":
        return Role.PARAM_ID
    return Role.PLAIN


def _pool(code: str, enum_values: tuple[int, ...]) -> tuple[int, ...]:
    if code not in _INT_LIMITS:
        return ()
    lo, hi = _INT_LIMITS[code]
    limits = (lo, hi, 0, 1, 2, -1 if lo < 0 else hi - 1)
    if not enum_values:
        return limits
    past = tuple(min(hi, enum_values[-1] + k) for k in (1, 2))
    return enum_values * 3 + past + limits


def _spec(cls: type) -> MessageSpec:
    """The wire layout of a pymavlink message class, from its declared names and C types."""
    by_name = dict(zip(cls.fieldnames, cls.fieldtypes, strict=True))
    enums = cls.fieldenums_by_name
    fields = []
    fmt = "<"
    for name, count in zip(cls.ordered_fieldnames, cls.array_lengths, strict=True):
        code = _C_TYPES[by_name[name]]
        values: tuple[int, ...] = ()
        if name in enums and enums[name] in hgar.enums and code in _INT_LIMITS:
            lo, hi = _INT_LIMITS[code]
            values = tuple(sorted(v for v in hgar.enums[enums[name]] if lo <= v <= hi))
        fields.append(FieldSpec(name, code, count, _role(name), values, _pool(code, values)))
        fmt += f"{count or ''}{code}" if code != "s" else f"{max(count, 1)}s"
    return MessageSpec(cls.id, cls.msgname, cls.crc_extra, tuple(fields), struct.Struct(fmt))


SPECS: dict[int, MessageSpec] = {i: _spec(c) for i, c in sorted(hgar.mavlink_map.items())}
"""Every message the dialect defines, by id."""

V1_IDS: tuple[int, ...] = tuple(i for i in SPECS if i < 256)
"""Messages a MAVLink 1 frame can carry (8-bit ids)."""


def crc16(data: bytes, crc_extra: int) -> int:
    """X.25 CRC of ``data`` (the frame after the start byte) and the CRC extra (MAVLink 1.1)."""
    crc = hgar.x25crc(data)
    crc.accumulate(bytes((crc_extra,)))
    return crc.crc


def frame_v2(
    spec: MessageSpec,
    payload: bytes,
    seq: int,
    sysid: int,
    compid: int,
    signature: bytes | None = None,
) -> bytes:
    """A CRC-valid MAVLink 2 frame; ``signature`` (13 bytes) sets the signed flag."""
    iflags = IFLAG_SIGNED if signature is not None else 0
    head = bytes((STX_V2, len(payload), iflags, 0, seq & 0xFF, sysid, compid)) + (
        spec.msg_id.to_bytes(3, "little")
    )
    crc = crc16(head[1:] + payload, spec.crc_extra)
    frame = head + payload + crc.to_bytes(2, "little")
    return frame if signature is None else frame + signature


def frame_v1(spec: MessageSpec, payload: bytes, seq: int, sysid: int, compid: int) -> bytes:
    """A CRC-valid MAVLink 1 frame (8-bit message id, no trimming)."""
    head = bytes((STX_V1, len(payload), seq & 0xFF, sysid, compid, spec.msg_id))
    return head + payload + crc16(head[1:] + payload, spec.crc_extra).to_bytes(2, "little")


class FrameGen:
    """Seeded generator of field values and frames aimed at one vehicle (sysid/compid)."""

    def __init__(
        self,
        rng: random.Random,
        sysid: int = 1,
        compid: int = 1,
        param_names: tuple[str, ...] = (),
    ) -> None:
        self.rng = rng
        self.sysid = sysid
        self.compid = compid
        self.param_names = param_names
        self.seq = 0

    # ------------------------------------------------------------------ field values

    def _float(self, code: str) -> float:
        r = self.rng
        x = r.random()
        if x < 0.3:
            return EXTREME_FLOATS[int(x * (len(EXTREME_FLOATS) / 0.3))]
        if x < 0.45:  # any bit pattern: NaN payloads, subnormals, huge exponents
            if code == "f":
                return _F32.unpack(r.getrandbits(32).to_bytes(4, "little"))[0]
            return _F64.unpack(r.getrandbits(64).to_bytes(8, "little"))[0]
        if x < 0.75:
            return float(int(x * 1400.0) - 630)  # small integers: ids, modes, items, metres
        return (x - 0.875) * 8e4

    def _int(self, code: str, f: FieldSpec) -> int:
        r = self.rng
        x = r.random()
        if f.role is Role.TARGET_SYSTEM and x < 0.8:
            return self.sysid if x < 0.6 else 0
        if f.role is Role.TARGET_COMPONENT and x < 0.8:
            return self.compid if x < 0.6 else 0
        if x < 0.8:
            pool = f.pool
            return pool[int(x * 1.25 * len(pool))]
        lo, hi = _INT_LIMITS[code]
        return lo + r.getrandbits(64) % (hi - lo + 1)

    def _string(self, f: FieldSpec) -> bytes:
        r = self.rng
        n = max(f.count, 1)
        x = r.random()
        if f.role is Role.PARAM_ID and self.param_names and x < 0.6:
            return r.choice(self.param_names).encode()
        if x < 0.25:
            return b""
        if x < 0.45:
            return bytes((r.choice((0x41, 0xFF, 0x80)),)) * n  # over-long: no terminator
        return bytes(r.randint(1, 255) for _ in range(r.randint(0, n)))

    def values(self, spec: MessageSpec) -> dict[str, object]:
        """Fuzzed values of every field, by name (arrays as lists, strings as bytes)."""
        out: dict[str, object] = {}
        for f in spec.fields:
            if f.code == "s":
                out[f.name] = self._string(f)
            elif f.code in "fd":
                if f.count:
                    out[f.name] = [self._float(f.code) for _ in range(f.count)]
                else:
                    out[f.name] = self._float(f.code)
            elif f.count > 8 and f.code in "bB" and self.rng.random() < 0.8:
                raw = self.rng.randbytes(f.count)  # bulk data: any bytes, cheaply
                out[f.name] = (
                    list(raw) if f.code == "B" else [b - 256 if b > 127 else b for b in raw]
                )
            elif f.count:
                out[f.name] = [self._int(f.code, f) for _ in range(f.count)]
            else:
                out[f.name] = self._int(f.code, f)
        return out

    def payload(self, spec: MessageSpec, values: dict[str, object], trim: bool = True) -> bytes:
        """The packed payload; MAVLink 2 trims trailing zeros (at least one byte stays)."""
        flat: list[object] = []
        for f in spec.fields:
            v = values[f.name]
            if isinstance(v, list):
                flat.extend(v)
            else:
                flat.append(v)
        data = spec.packer.pack(*flat)
        return (data.rstrip(b"\0") or b"\0") if trim else data

    # ------------------------------------------------------------------ frames

    def sender(self) -> tuple[int, int]:
        """A sender: mostly ground stations, sometimes the vehicle's own ids or nonsense."""
        r = self.rng
        if r.random() < 0.8:
            return r.choice(((255, 190), (245, 190), (250, 1)))
        return r.randint(0, 255), r.randint(0, 255)

    def _next_seq(self) -> int:
        self.seq = (self.seq + 1) & 0xFF
        return self.seq

    def fields_frame(self, spec: MessageSpec) -> tuple[dict[str, object], bytes]:
        """A CRC-valid MAVLink 2 frame of ``spec`` with fuzzed fields, and the values used."""
        values = self.values(spec)
        sysid, compid = self.sender()
        trim = self.rng.random() < 0.8
        return values, frame_v2(
            spec, self.payload(spec, values, trim), self._next_seq(), sysid, compid
        )

    def v1_frame(self, spec: MessageSpec) -> tuple[dict[str, object], bytes]:
        values = self.values(spec)
        sysid, compid = self.sender()
        payload = self.payload(spec, values, trim=False)
        return values, frame_v1(spec, payload[:255], self._next_seq(), sysid, compid)

    def signed_junk(self, spec: MessageSpec) -> tuple[dict[str, object], bytes]:
        """A CRC-valid signed frame whose signature is random bytes."""
        values = self.values(spec)
        sysid, compid = self.sender()
        sig = self.rng.randbytes(SIGNATURE_LEN)
        return values, frame_v2(
            spec, self.payload(spec, values), self._next_seq(), sysid, compid, signature=sig
        )

    def truncated(self, frame: bytes) -> bytes:
        return frame[: self.rng.randint(1, len(frame) - 1)]

    def bad_crc(self, frame: bytes) -> bytes:
        """The frame with one byte of its payload or CRC changed (never the start byte)."""
        r = self.rng
        i = r.randint(max(1, len(frame) - 4), len(frame) - 1) if r.random() < 0.5 else None
        if i is None:
            i = r.randint(10 if frame[0] == STX_V2 else 6, len(frame) - 1)
        return frame[:i] + bytes((frame[i] ^ r.randint(1, 255),)) + frame[i + 1 :]

    def random_bytes(self) -> bytes:
        """Garbage; a third start with a MAVLink start byte so the framer parses a header."""
        r = self.rng
        data = r.randbytes(r.randint(1, 300))
        if r.random() < 0.33:
            data = bytes((r.choice((STX_V1, STX_V2)),)) + data
        return data
