"""Telemetry log writer: the standard ``.tlog`` format that mavlogdump.py and MAVExplorer read.

Role: records MAVLink frames of both directions to a file, for ``--tlog FILE``. No docs/model.md
equation; the format is pymavlink's ``mavlogfile``: each frame preceded by its time as a
big-endian uint64 count of microseconds since the UNIX epoch. ``write_frames`` logs whole frames
(the composition root gives it what the endpoint accepted and what it sent); ``write`` cuts a
buffer into frames with the endpoint's own CRC-checked framer (``framing.split_frames``) first, so
the log never holds a frame the endpoint would reject; bytes that are not a valid frame, and a
truncated last frame, are dropped and counted.

Time is passed in: the composition root gives ``epoch_us + t_us`` (an epoch taken once at start
plus the simulation clock), so a lockstep log has simulated spacing. The caller decides when to
``flush()`` (a slow scheduler task). A write failure (disk full) never reaches the flight loop:
logging stops, ``error`` says why.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable

from hgar_fc.mavlink.framing import split_frames

_TIMESTAMP = struct.Struct(">Q")
_TIMESTAMP_MAX = (1 << 64) - 1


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
        """Bytes given to ``write`` that were not whole, CRC-valid MAVLink frames."""
        return self._dropped

    @property
    def error(self) -> str | None:
        """Why logging stopped (an OS error while writing), or None while healthy."""
        return self._error

    def write(self, data: bytes, timestamp_us: int) -> int:
        """Log every CRC-valid frame in ``data`` at ``timestamp_us`` [us since the UNIX epoch].

        Returns the number of frames logged (0 once closed or after a write error).
        """
        frames, consumed, skipped = split_frames(data)
        self._dropped += skipped + len(data) - consumed
        return self.write_frames(frames, timestamp_us)

    def write_frames(self, frames: Iterable[bytes], timestamp_us: int) -> int:
        """Log whole, already validated frames at ``timestamp_us`` [us since the UNIX epoch].

        Returns the number of frames logged (0 once closed or after a write error).
        """
        if not 0 <= timestamp_us <= _TIMESTAMP_MAX:
            raise ValueError(f"tlog timestamp {timestamp_us} us is outside 0..2**64-1")
        if self._file is None or self._error is not None:
            return 0
        frames = list(frames)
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
