"""Parameter protocol: PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET -> PARAM_VALUE.

Role: docs/mavlink.md 3 "Parameter protocol", served from the vehicle's one ``ParamRegistry``.
Encoding is byte-wise (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE, as PX4): an INT32 value
travels as its own four bytes in the float field, a REAL32 value as itself. PARAM_VALUE frames are
packed from those bytes directly, because a round trip through a Python float would quiet the
signalling-NaN bit patterns of some integers; incoming PARAM_SET values are read from the raw
payload for the same reason.

What PX4 does, and we do (src/modules/mavlink/mavlink_parameters.cpp): a full list is paced over
successive calls rather than sent in one burst; PARAM_SET of a known name is always answered by a
PARAM_VALUE carrying the value now held, so a refused set echoes the unchanged value. A refusal is
also answered as the parameter protocol's PARAM_ERROR (development.xml) says -- VALUE_OUT_OF_RANGE
for a value the registry refuses, DOES_NOT_EXIST for an unknown name or index -- so a client that
knows PARAM_ERROR (MAVSDK) fails at once instead of retrying to a timeout, and by a STATUSTEXT
with the registry's reason for the operator. An unknown name or index gets no PARAM_VALUE (there
is no value to echo). No docs/model.md equation applies; units are the parameters' own.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.params import ParamDef, ParamRegistry, ParamType

_VALUE_FORMATS: dict[int, str] = {
    hgar.MAV_PARAM_TYPE_UINT8: "<B",
    hgar.MAV_PARAM_TYPE_INT8: "<b",
    hgar.MAV_PARAM_TYPE_UINT16: "<H",
    hgar.MAV_PARAM_TYPE_INT16: "<h",
    hgar.MAV_PARAM_TYPE_UINT32: "<I",
    hgar.MAV_PARAM_TYPE_INT32: "<i",
    hgar.MAV_PARAM_TYPE_REAL32: "<f",
}
"""Byte-wise decoding of the 4-byte value field, by the MAV_PARAM_TYPE the sender declared."""

_NO_PARAM = hgar.MAV_PARAM_ERROR_DOES_NOT_EXIST
_OUT_OF_RANGE = hgar.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
"""PARAM_ERROR codes: the dialect has no TYPE_MISMATCH, so a value of an unsupported param_type
is out of range too (the STATUSTEXT says which)."""

_PARAM_VALUE_TAIL = struct.Struct("<HH16sB")
"""PARAM_VALUE wire order after the 4-byte value: param_count, param_index, param_id, type."""


def encode_value(ptype: ParamType, value: float) -> bytes:
    """The four wire bytes of ``value`` (INT32 bits, or an IEEE single)."""
    if ptype is ParamType.INT32:
        return struct.pack("<i", int(value))
    return struct.pack("<f", float(value))


def decode_value(wire_type: int, raw4: bytes) -> float | None:
    """The number carried in a 4-byte value field, or None for a type that does not fit in it."""
    fmt = _VALUE_FORMATS.get(wire_type)
    if fmt is None:
        return None
    return struct.unpack_from(fmt, raw4, 0)[0]


class BytewiseParamValue(hgar.MAVLink_param_value_message):
    """PARAM_VALUE packed from the exact value bytes instead of a float."""

    def __init__(self, name: str, raw4: bytes, ptype: int, count: int, index: int) -> None:
        super().__init__(
            name.encode("ascii"), struct.unpack("<f", raw4)[0], ptype, count, index & 0xFFFF
        )
        self._raw4 = raw4

    def pack(self, mav: Any, force_mavlink1: bool = False) -> bytes:
        payload = self._raw4 + _PARAM_VALUE_TAIL.pack(
            self.param_count, self.param_index, self._param_id_raw, self.param_type
        )
        return self._pack(mav, self.crc_extra, payload, force_mavlink1=force_mavlink1)


@dataclass
class ParamListCursor:
    """Progress of one link's PARAM_REQUEST_LIST answer (mutable per-link state)."""

    next_index: int = -1
    """Index of the next PARAM_VALUE to send; -1 when no list is being sent."""
    last_sent_us: int = -(2**62)


@dataclass(frozen=True)
class ParamRefusal:
    """Why a PARAM_SET or PARAM_REQUEST_READ failed: the PARAM_ERROR code and the reason text."""

    param_id: str
    param_index: int
    """-1 when the request named the parameter (PARAM_ERROR.param_index)."""
    error: int
    """MAV_PARAM_ERROR_*."""
    reason: str

    def message(self, target_system: int, target_component: int) -> Any:
        """PARAM_ERROR addressed to the requester."""
        return hgar.MAVLink_param_error_message(
            target_system,
            target_component,
            self.param_id.encode("ascii", errors="replace")[:16],
            max(-1, min(self.param_index, 32767)),
            self.error,
        )


@dataclass(frozen=True)
class SetOutcome:
    """What a PARAM_SET produced: the PARAM_VALUE to send (None for an unknown name) and why a
    set was refused (None when it was applied)."""

    reply: BytewiseParamValue | None
    refusal: ParamRefusal | None
    changed: bool


class ParamProtocol:
    """Answers the parameter microservice from ``registry``; stateless apart from the cursors."""

    def __init__(self, registry: ParamRegistry, interval_us: int, burst: int) -> None:
        self._registry = registry
        self._interval_us = interval_us
        self._burst = burst

    def _message(self, d: ParamDef, index: int) -> BytewiseParamValue:
        reg = self._registry
        return BytewiseParamValue(
            d.name, encode_value(d.ptype, reg.get(d.name)), int(d.ptype), len(reg), index
        )

    def start_list(self, cursor: ParamListCursor) -> None:
        """PARAM_REQUEST_LIST: (re)start from index 0 on the next ``pump``."""
        cursor.next_index = 0

    def read(self, name: str, index: int) -> BytewiseParamValue | ParamRefusal:
        """PARAM_REQUEST_READ by name (index -1) or by index: the reply, or why there is none."""
        reg = self._registry
        if index >= 0:
            d = reg.by_index(index)
            if d is None:
                return ParamRefusal(
                    "", index, _NO_PARAM, f"[pm] unknown param index {index} (count {len(reg)})"
                )
            return self._message(d, index)
        i = reg.index_of(name)
        if i is None:
            return ParamRefusal(name, -1, _NO_PARAM, f"[pm] unknown param: {name}")
        return self._message(reg.definition(name), i)

    def set(self, name: str, wire_type: int, raw4: bytes) -> SetOutcome:
        """PARAM_SET: apply if valid; answer with the value now held either way."""
        reg = self._registry
        i = reg.index_of(name)
        if i is None:
            return SetOutcome(
                None, ParamRefusal(name, -1, _NO_PARAM, f"[pm] unknown param: {name}"), False
            )
        d = reg.definition(name)
        value = decode_value(wire_type, raw4)
        refusal: ParamRefusal | None = None
        changed = False
        if value is None:
            refusal = ParamRefusal(
                name, i, _OUT_OF_RANGE, f"{name}: unsupported param_type {wire_type}"
            )
        else:
            before = reg.get(name)
            result = reg.set(name, value)
            if result.ok:
                changed = reg.get(name) != before
            else:
                refusal = ParamRefusal(name, i, _OUT_OF_RANGE, result.reason or f"{name}: refused")
        return SetOutcome(self._message(d, i), refusal, changed)

    def pump(self, cursor: ParamListCursor, t_us: int) -> list[BytewiseParamValue]:
        """The next few PARAM_VALUEs of a running list: at most ``burst`` per call and, over
        time, one per ``interval_us``, so a list never floods the link."""
        if cursor.next_index < 0:
            return []
        elapsed = t_us - cursor.last_sent_us
        if elapsed < self._interval_us:
            return []
        n = min(self._burst, elapsed // self._interval_us)
        reg = self._registry
        total = len(reg)
        out: list[BytewiseParamValue] = []
        i = cursor.next_index
        while n > 0 and i < total:
            d = reg.by_index(i)
            if d is not None:
                out.append(self._message(d, i))
            i += 1
            n -= 1
        cursor.next_index = i if i < total else -1
        cursor.last_sent_us = t_us
        return out
