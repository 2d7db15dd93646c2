"""MAVLink frame headers read without decoding: where a frame ends, its message id and sender.

Role: docs/viewer.md 4 and 5. The viewer receives every stream a vehicle sends (about a hundred
frames a second each) and uses about half of them; pymavlink's pure-Python parser costs far more
than reading three header bytes, so the live link decodes only the frames whose message id it
wants, and the tlog reader splits a log into records by the same length fields. The layout is
MAVLink's (v2: magic 0xFD, len, incompat flags, compat flags, seq, sysid, compid, msgid 24 bit,
payload, CRC 2, signature 13 when incompat bit 0; v1: magic 0xFE, len, seq, sysid, compid, msgid,
payload, CRC 2). No CRC is checked here: the parser that decodes a frame checks it.
"""

from __future__ import annotations

V2_MAGIC = 0xFD
V1_MAGIC = 0xFE
V2_OVERHEAD = 12
V1_OVERHEAD = 8
V2_HEADER = 10
V1_HEADER = 6
V2_SIGNED = 0x01
SIGNATURE = 13


def frame_size(data: bytes, i: int) -> int:
    """Length [bytes] of the frame that starts at ``data[i]`` by its header; 0 when no frame
    header starts there (or it is cut off before its length fields)."""
    n = len(data)
    if i + 2 > n:
        return 0
    magic = data[i]
    if magic == V2_MAGIC:
        if i + 3 > n:
            return 0
        return V2_OVERHEAD + data[i + 1] + (SIGNATURE if data[i + 2] & V2_SIGNED else 0)
    if magic == V1_MAGIC:
        return V1_OVERHEAD + data[i + 1]
    return 0


def frame_ids(data: bytes, i: int) -> tuple[int, int]:
    """(message id, sender sysid) of a whole frame at ``data[i]`` (``frame_size`` > 0 and the
    header complete)."""
    if data[i] == V2_MAGIC:
        return data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16, data[i + 5]
    return data[i + 5], data[i + 3]
