"""The one MAVLink framer: CRC-checked frames cut out of a byte stream (docs/mavlink.md 1).

Role: every place that turns bytes into frames uses ``split_frames`` -- the endpoint for what it
receives, the telemetry log for whatever it is given -- so a frame the endpoint would reject for
its checksum can never end up in a log. MAVLink 1 and 2 frames, signed or not, are recognised by
their start marker and length fields and kept only when the X.25 CRC over header and payload,
with the dialect's CRC_EXTRA of the message id, matches; an unknown message id has no CRC_EXTRA
and is no frame. Garbage, truncated frames and bad CRCs cost at most the bad bytes: a candidate
that fails is skipped by one byte and the scan resumes, so the next good frame is never lost.
No units; no docs/model.md equation.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from fastcrc.crc16 import mcrf4xx

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.typed_kernel import find_typed_kernel

STX_V2 = 0xFD
STX_V1 = 0xFE
HEADER_V2 = 10
HEADER_V1 = 6
SIGNATURE_LEN = 13
IFLAG_SIGNED = 0x01


def _crc_extras() -> dict[int, bytes]:
    return {msg_id: bytes((cls.crc_extra,)) for msg_id, cls in hgar.mavlink_map.items()}


_CRC_EXTRAS = _crc_extras()
"""CRC_EXTRA of each message id, as the one byte the X.25 CRC accumulates last."""
_CRC_INIT = 0xFFFF


_crc: Callable[[bytes | bytearray, int], int] = mcrf4xx
"""X.25 (CRC-16/MCRF4XX) continued from a previous value: the C function pymavlink's own
``x25crc`` wraps (fastcrc, a pymavlink dependency), called directly rather than through an
``x25crc`` object per frame (docs/mavlink.md 2, "Load")."""


_INCOMPLETE = -1
_INVALID = 0


def _candidate(buf: bytes | bytearray, pos: int) -> int:
    """Length of the CRC-valid frame starting at ``buf[pos]`` (a start marker), or ``_INVALID``
    (impossible header, unknown message id, bad CRC) or ``_INCOMPLETE`` (needs more bytes)."""
    n = len(buf) - pos
    if buf[pos] == STX_V2:
        if n < HEADER_V2:
            return _INCOMPLETE
        plen = buf[pos + 1]
        iflags = buf[pos + 2]
        if iflags & ~IFLAG_SIGNED:
            return _INVALID
        hdr = HEADER_V2
        total = hdr + plen + 2 + (SIGNATURE_LEN if iflags & IFLAG_SIGNED else 0)
        msg_id = buf[pos + 7] | (buf[pos + 8] << 8) | (buf[pos + 9] << 16)
    else:
        if n < HEADER_V1:
            return _INCOMPLETE
        plen = buf[pos + 1]
        hdr = HEADER_V1
        total = hdr + plen + 2
        msg_id = buf[pos + 5]
    if n < total:
        return _INCOMPLETE
    extra = _CRC_EXTRAS.get(msg_id)
    if extra is None:
        return _INVALID
    end = pos + hdr + plen
    crc = _crc(extra, _crc(buf[pos + 1 : end], _CRC_INIT))
    return total if crc == buf[end] | (buf[end + 1] << 8) else _INVALID


def is_whole_frame(data: bytes | bytearray) -> bool:
    """True when ``data`` is exactly one CRC-valid frame, nothing before or after it: what a
    MAVLink client sends in nearly every datagram. ``split_frames(data)`` would give the same
    frame; this is the receive path's shortcut for it (docs/performance.md 2.1)."""
    return (data[0] == STX_V2 or data[0] == STX_V1) and _candidate(data, 0) == len(data)


def _later_frame(buf: bytes | bytearray, pos: int) -> int:
    """Start of the first complete valid frame after ``pos``, or -1."""
    q = _next_marker(buf, pos + 1)
    while q < len(buf):
        if _candidate(buf, q) > 0:
            return q
        q = _next_marker(buf, q + 1)
    return -1


def split_frames(buf: bytes | bytearray) -> tuple[list[bytes], int, int]:
    """Cut CRC-valid MAVLink frames out of ``buf``.

    Returns (frames, bytes consumed, bytes skipped). A candidate that cannot be a frame is skipped
    by one byte so the scan finds the next real one. An incomplete candidate at the end waits for
    more bytes -- unless a complete valid frame follows it, which proves it was garbage (a
    truncated datagram, or noise that looks like a header), so it never stalls later frames.
    """
    frames: list[bytes] = []
    n = len(buf)
    pos = 0
    skipped = 0
    while pos < n:
        b = buf[pos]
        if b != STX_V2 and b != STX_V1:
            nxt = _next_marker(buf, pos + 1)
            skipped += nxt - pos
            pos = nxt
            continue
        size = _candidate(buf, pos)
        if size > 0:
            frames.append(bytes(buf[pos : pos + size]))
            pos += size
        elif size == _INVALID:
            pos += 1
            skipped += 1
        else:
            later = _later_frame(buf, pos)
            if later < 0:
                break
            skipped += later - pos
            pos = later
    return frames, pos, skipped


def _next_marker(buf: bytes | bytearray, start: int) -> int:
    a = buf.find(STX_V2, start)
    b = buf.find(STX_V1, start)
    if a < 0:
        return b if b >= 0 else len(buf)
    return a if b < 0 or a < b else b


_BYTES = tuple(bytes((i,)) for i in range(256))
"""``_BYTES[i]`` is the one byte ``i``: a sequence number or a CRC_EXTRA, without a ``bytes``
call per frame."""


def restamp(frames: list[bytes], seq: int) -> list[bytes]:
    """Unsigned MAVLink 2 ``frames`` numbered from sequence number ``seq`` (modulo 256), each
    CRC recomputed: byte for byte what the sender's packer gives for the same messages at those
    sequence numbers (the CRC covers the header). The endpoint packs a stream message once per
    tick and restamps those frames for each further link, in one call per link
    (docs/performance.md 2.1). The specification: the compiled path runs its typed kernel,
    ``framing_typed.restamp`` (``restamp_frames``)."""
    crc, extras, init, seq_bytes = _crc, _CRC_EXTRAS, _CRC_INIT, _BYTES
    out = []
    for frame in frames:
        body = frame[1:4] + seq_bytes[seq] + frame[5 : HEADER_V2 + frame[1]]
        msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
        out.append(b"\xfd" + body + crc(extras[msg_id], crc(body, init)).to_bytes(2, "little"))
        seq = (seq + 1) & 0xFF
    return out


_framing_typed = find_typed_kernel("hgar_fc.mavlink.framing_typed")
restamp_frames: Callable[[list[bytes], int], list[bytes]] = (
    restamp if _framing_typed is None else _framing_typed.restamp
)
"""What the endpoint restamps with: ``restamp``, or its typed kernel on the compiled path."""


def payload(frame: bytes | bytearray, min_len: int) -> bytes:
    """The payload of a frame, zero-extended to ``min_len`` (MAVLink 2 trims trailing zeros)."""
    hdr = HEADER_V2 if frame[0] == STX_V2 else HEADER_V1
    body = bytes(frame[hdr : hdr + frame[1]])
    return body + bytes(max(0, min_len - len(body)))


_HEADER_V2 = struct.Struct("<BBBBBBBHB")
"""STX, payload length, incompat and compat flags, sequence, system, component, id (24 bits)."""


class UnsignedSender:
    """``MAVLink.send`` for a link that does not sign: the same frames, packed without
    pymavlink's per-frame Python (a header object, a byte-by-byte loop stripping trailing
    zeros, an X.25 object): about a fifth of the CPU per frame (docs/performance.md 2).

    Each message class still builds its own payload (its generated ``pack`` or ours, in
    ``params``, ``ftp`` and ``logs``); they all hand it to ``MAVLink_message._pack``, which this
    sender stands in for on the message it sends. What ``_pack`` does for an unsigned MAVLink 2
    frame, done here: trailing zero bytes of the payload cut (at least one byte kept), the
    header with the sender's sequence number and ids, the CRC over both and the message's
    CRC_EXTRA. ``tests/unit/test_unsigned_sender.py`` compares it with pymavlink for every
    message of the dialect."""

    __slots__ = ("_id", "mav")

    def __init__(self, mav: Any) -> None:
        """``mav``: the link's pymavlink ``MAVLink`` (its ``file``, sequence and counters)."""
        if mav.signing.sign_outgoing:
            raise ValueError("a signing link packs with pymavlink (its signature)")
        self.mav = mav
        self._id = 0

    def send(self, msg: Any) -> None:
        mav = self.mav
        self._id = msg._header.msgId
        msg._pack = self._frame  # the instance attribute is what the class's ``pack`` calls
        try:
            buf = msg.pack(mav)
        finally:
            del msg._pack
        mav.file.write(buf)
        mav.seq = (mav.seq + 1) % 256
        mav.total_packets_sent += 1
        mav.total_bytes_sent += len(buf)

    def _frame(
        self, mav: Any, crc_extra: int, payload: bytes, force_mavlink1: bool = False
    ) -> bytes:
        if force_mavlink1:
            raise ValueError("an unsigned sender packs MAVLink 2 frames only")
        body = payload.rstrip(b"\0") or payload[:1]
        msg_id = self._id
        head = _HEADER_V2.pack(
            STX_V2, len(body), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent,
            msg_id & 0xFFFF, msg_id >> 16,
        )  # fmt: skip
        frame = head + body
        crc = _crc(_BYTES[crc_extra], _crc(frame[1:], _CRC_INIT))
        return frame + crc.to_bytes(2, "little")
