"""Telemetry log writer: the standard ``.tlog`` format that mavlogdump.py and MAVExplorer read.

Role: records MAVLink frames of both directions to a file, for ``--tlog FILE``. No MODEL.md
equation; the format is pymavlink's ``mavlogfile``: each frame preceded by its time as a
big-endian uint64 count of microseconds since the UNIX epoch. One timestamp per frame, so a
buffer holding several frames (an endpoint's output, a datagram) is split on the frames' length
fields first; checksums are not verified here (readers skip bad frames); bytes that are not a
frame, and a truncated last frame, are dropped and counted.

Time is passed in: the composition root gives ``epoch_us + t_us`` (an epoch taken once at start
plus the simulation clock), so a lockstep log has simulated spacing. The caller decides when to
``flush()`` (a slow scheduler task). A write failure (disk full) never reaches the flight loop:
logging stops, ``error`` says why.
"""

from __future__ import annotations

import os
import struct

MAVLINK2_MAGIC = 0xFD
MAVLINK1_MAGIC = 0xFE
_V2_OVERHEAD = 12
"""Header 10 bytes (magic, len, incompat, compat, seq, sysid, compid, msgid x3) + CRC 2."""
_V1_OVERHEAD = 8
"""Header 6 bytes (magic, len, seq, sysid, compid, msgid) + CRC 2."""
_V2_SIGNED_FLAG = 0x01
_V2_SIGNATURE_LEN = 13
_TIMESTAMP = struct.Struct(">Q")
_TIMESTAMP_MAX = (1 << 64) - 1


def split_frames(data: bytes) -> tuple[list[bytes], int]:
    """Split concatenated MAVLink 1/2 frames; returns (frames, bytes dropped as noise/truncated)."""
    frames: list[bytes] = []
    n = len(data)
    i = 0
    dropped = 0
    while i < n:
        magic = data[i]
        if magic == MAVLINK2_MAGIC and i + 2 < n:
            size = _V2_OVERHEAD + data[i + 1]
            if data[i + 2] & _V2_SIGNED_FLAG:
                size += _V2_SIGNATURE_LEN
        elif magic == MAVLINK1_MAGIC and i + 1 < n:
            size = _V1_OVERHEAD + data[i + 1]
        else:
            size = 0
        if size and i + size <= n:
            frames.append(bytes(data[i : i + size]))
            i += size
            continue
        # Not a frame start (or one that does not fit): resynchronise on the next magic byte.
        nxt = _next_magic(data, i + 1)
        dropped += nxt - i
        i = nxt
    return frames, dropped


def _next_magic(data: bytes, start: int) -> int:
    a = data.find(MAVLINK2_MAGIC, start)
    b = data.find(MAVLINK1_MAGIC, start)
    candidates = [p for p in (a, b) if p >= 0]
    return min(candidates) if candidates else len(data)


class TlogWriter:
    """Append timestamped MAVLink frames to a new ``.tlog`` file (truncated on open)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        self._file = open(self.path, "wb")
        self._frames = 0
        self._dropped = 0
        self._error: str | None = None

    @property
    def frames_written(self) -> int:
        return self._frames

    @property
    def bytes_dropped(self) -> int:
        """Bytes given to ``write`` that were not whole MAVLink frames."""
        return self._dropped

    @property
    def error(self) -> str | None:
        """Why logging stopped (an OS error while writing), or None while healthy."""
        return self._error

    def write(self, data: bytes, timestamp_us: int) -> int:
        """Log every frame in ``data`` at ``timestamp_us`` [us since the UNIX epoch].

        Returns the number of frames logged (0 once closed or after a write error).
        """
        if not 0 <= timestamp_us <= _TIMESTAMP_MAX:
            raise ValueError(f"tlog timestamp {timestamp_us} us is outside 0..2**64-1")
        if self._file is None or self._error is not None:
            return 0
        frames, dropped = split_frames(data)
        self._dropped += dropped
        if not frames:
            return 0
        stamp = _TIMESTAMP.pack(timestamp_us)
        out = self._file.write
        try:
            for frame in frames:
                out(stamp)
                out(frame)
        except OSError as exc:
            self._fail(exc)
            return 0
        self._frames += len(frames)
        return len(frames)

    def flush(self) -> None:
        """Push buffered frames to the OS (call from a slow task)."""
        if self._file is None or self._error is not None:
            return
        try:
            self._file.flush()
        except OSError as exc:
            self._fail(exc)

    def close(self) -> None:
        """Flush and close; later writes are ignored."""
        if self._file is None:
            return
        self.flush()
        try:
            self._file.close()
        except OSError as exc:
            self._error = self._error or f"closing {self.path}: {exc.strerror or exc}"
        self._file = None

    def _fail(self, exc: OSError) -> None:
        self._error = f"writing {self.path}: {exc.strerror or exc}; telemetry log stopped"

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
