"""Header pre-filter: what a CRC-valid frame is for, read from its bytes, before any decode.

Role: the cheap first look of the receive path (docs/mavlink.md 2, "Load"). A pymavlink decode
(header unpack, a second CRC, payload unpack, a message object) is most of the cost of a
received message, so a frame the vehicle would decode only to do nothing is recognised from
its header and payload bytes and counted instead:

* ``NO_HANDLER``: a message id the vehicle has no handler for;
* ``OTHER_SYSTEM``: a message with a ``target_system`` (or MANUAL_CONTROL's ``target``) that is
  neither 0 (broadcast) nor the vehicle's sysid -- every handler of such a message checks that
  field first and ignores the message (``MavlinkEndpoint._for_us``; the component is left to
  the handlers, which know which messages check it);
* ``NOT_GCS_HEARTBEAT``: a HEARTBEAT whose ``type`` is not MAV_TYPE_GCS: the heartbeat handler
  acts only on a ground station's (``heartbeat.is_gcs_heartbeat``);

everything else is ``HANDLE`` (decoded and dispatched). The byte offsets come from the
dialect's own wire layout (each message's ``unpacker`` format, fields in wire order), so they
cannot disagree with pymavlink's decode. MAVLink 2 trims trailing zero bytes of a payload: a
field beyond the frame's payload length is 0, as pymavlink's zero-extension makes it. MAVLink 1
frames have the same payload layout after a 6-byte header. The caller has checked the CRC
(``framing.split_frames``), so the header fields are what the sender sent.
No units; no docs/model.md equation.
"""

from __future__ import annotations

import enum
import re
import struct
from collections.abc import Iterable

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.framing import HEADER_V1, HEADER_V2, STX_V2


class RxClass(enum.IntEnum):
    """What the pre-filter found a frame to be (``HANDLE``: decode and dispatch it)."""

    HANDLE = 0
    NO_HANDLER = 1
    OTHER_SYSTEM = 2
    NOT_GCS_HEARTBEAT = 3


SKIP_REASONS = {
    RxClass.NO_HANDLER: "no handler",
    RxClass.OTHER_SYSTEM: "for another system",
    RxClass.NOT_GCS_HEARTBEAT: "heartbeat not from a GCS",
}
"""Names of the classes that are counted, not decoded, as the exit summary prints them."""

_FIELD = re.compile(r"(\d*)([a-zA-Z?])")
_TARGET_FIELDS = ("target_system", "target")


def field_offsets(cls: type) -> dict[str, int]:
    """Payload byte offset of each field of a pymavlink message class, in wire order."""
    fmt = cls.unpacker.format
    fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
    tokens = _FIELD.findall(fmt.lstrip("<>=!@"))
    if len(tokens) != len(cls.ordered_fieldnames):
        raise ValueError(f"{cls.msgname}: format {fmt!r} does not match its fields")
    offsets: dict[str, int] = {}
    pos = 0
    for name, (count, code) in zip(cls.ordered_fieldnames, tokens, strict=True):
        offsets[name] = pos
        pos += struct.calcsize(f"<{count}{code}")
    return offsets


def target_offsets(msg_ids: Iterable[int]) -> dict[int, int]:
    """Payload offset of the target system field of each of ``msg_ids`` that has one."""
    out = {}
    for msg_id in msg_ids:
        cls = hgar.mavlink_map[msg_id]
        offsets = field_offsets(cls)
        for name in _TARGET_FIELDS:
            if name in offsets:
                out[msg_id] = offsets[name]
                break
    return out


_HEARTBEAT_TYPE = field_offsets(hgar.MAVLink_heartbeat_message)["type"]


class HeaderFilter:
    """Classifies CRC-valid frames for one vehicle (sysid) and its set of handled message ids."""

    __slots__ = ("_handled", "_sysid", "_targets")

    def __init__(self, sysid: int, handled: Iterable[int]) -> None:
        self._sysid = sysid
        self._handled = frozenset(handled)
        self._targets = target_offsets(self._handled)

    def classify(self, frame: bytes) -> RxClass:
        """The class of one CRC-valid MAVLink 1 or 2 frame (module docstring)."""
        if frame[0] == STX_V2:
            msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
            hdr = HEADER_V2
        else:
            msg_id = frame[5]
            hdr = HEADER_V1
        if msg_id not in self._handled:
            return RxClass.NO_HANDLER
        plen = frame[1]
        if msg_id == hgar.MAVLINK_MSG_ID_HEARTBEAT:
            kind = frame[hdr + _HEARTBEAT_TYPE] if _HEARTBEAT_TYPE < plen else 0
            return RxClass.HANDLE if kind == hgar.MAV_TYPE_GCS else RxClass.NOT_GCS_HEARTBEAT
        offset = self._targets.get(msg_id)
        if offset is not None and offset < plen:
            target = frame[hdr + offset]
            if target != 0 and target != self._sysid:
                return RxClass.OTHER_SYSTEM
        return RxClass.HANDLE
