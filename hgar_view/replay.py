"""Replay of a telemetry log: the fleet as it was at any time of a ``.tlog``.

Role: docs/viewer.md 5. A tlog (pymavlink's ``mavlogfile`` format, what ``hgar-fc --tlog`` writes)
is a sequence of records: a big-endian uint64 timestamp [us since the UNIX epoch] followed by one
MAVLink 1 or 2 frame. ``read_tlog`` splits it into (timestamp, frame) pairs by the frames' length
fields; frames are decoded (CRC checked) only when applied, so a long log costs its bytes, not a
decoded object per message. Log time t [s] is measured from the first record.

``Replay`` keeps a keyframe (a deep copy of the ``Fleet``) every ``KEYFRAME_S`` of log time, built
in one pass on load; ``seek(t)`` restores the keyframe at or before t and applies the records up
to t, and moving forward applies only the new records, so playing costs what the log holds per
frame and a jump costs at most ``KEYFRAME_S`` of records. A record is applied when its timestamp
is <= t. Liveness uses log time, so a vehicle that stopped sending in the log shows as lost.
"""

from __future__ import annotations

import copy
import os
import struct
from bisect import bisect_right
from dataclasses import dataclass

from hgar_view.dialect import hgar
from hgar_view.telemetry import Fleet
from hgar_view.wire import frame_size

KEYFRAME_S = 5.0
_STAMP = struct.Struct(">Q")


class TlogError(ValueError):
    """A file that is not a telemetry log."""


@dataclass(frozen=True)
class Tlog:
    """The records of one log: parallel lists of times [s from the first record] and frames."""

    path: str
    t_s: list[float]
    frames: list[bytes]
    start_unix_us: int
    skipped_bytes: int

    @property
    def duration_s(self) -> float:
        return self.t_s[-1] if self.t_s else 0.0


def read_tlog(path: str | os.PathLike[str]) -> Tlog:
    """Read a whole tlog. Bytes that are not a record (a torn last record) are skipped and
    counted; a file with no record at all raises ``TlogError``."""
    with open(path, "rb") as f:
        data = f.read()
    n = len(data)
    i = 0
    stamps: list[int] = []
    frames: list[bytes] = []
    skipped = 0
    while i + 8 + 2 <= n:
        size = frame_size(data, i + 8)
        if size == 0:
            i += 1
            skipped += 1
            continue
        end = i + 8 + size
        if end > n:
            break
        stamps.append(_STAMP.unpack_from(data, i)[0])
        frames.append(data[i + 8 : end])
        i = end
    skipped += n - i
    if not frames:
        raise TlogError(f"{os.fspath(path)}: no MAVLink record in {n} bytes")
    start = stamps[0]
    return Tlog(os.fspath(path), [(s - start) * 1e-6 for s in stamps], frames, start, skipped)


class Replay:
    """The fleet at a log time (see the module docstring). Not thread-safe: one caller."""

    def __init__(self, log: Tlog, keyframe_s: float = KEYFRAME_S) -> None:
        self.log = log
        self._mav = hgar.MAVLink(None, 255, 0)
        self._mav.robust_parsing = True
        self.fleet = Fleet()
        self._next = 0
        """Index of the first record not applied to ``fleet``."""
        self.t_s = 0.0
        self.bad_frames = 0
        self._keys: list[tuple[float, int, Fleet]] = [(0.0, 0, copy.deepcopy(self.fleet))]
        due = keyframe_s
        for k, t in enumerate(log.t_s):
            if t >= due:
                self._keys.append((log.t_s[k - 1], k, copy.deepcopy(self.fleet)))
                due = t + keyframe_s
            self._apply(k)
        self._next = len(log.frames)
        self.seek(0.0)

    @property
    def duration_s(self) -> float:
        return self.log.duration_s

    def _apply(self, k: int) -> None:
        try:
            msgs = self._mav.parse_buffer(self.log.frames[k]) or ()
        except Exception:  # a corrupt frame in a log is skipped, as mavlogdump does
            self.bad_frames += 1
            return
        t = self.log.t_s[k]
        for msg in msgs:
            if msg.get_type() != "BAD_DATA":
                self.fleet.feed(msg, t)

    def seek(self, t_s: float) -> Fleet:
        """The fleet with every record of time <= t_s applied (t clamped to the log)."""
        t = min(max(t_s, 0.0), self.duration_s)
        end = bisect_right(self.log.t_s, t)
        if end < self._next:
            i = bisect_right([key[0] for key in self._keys], t) - 1
            _, start, fleet = self._keys[max(i, 0)]
            self.fleet = copy.deepcopy(fleet)
            self._next = start
        for k in range(self._next, end):
            self._apply(k)
        self._next = max(self._next, end)
        self.t_s = t
        return self.fleet
