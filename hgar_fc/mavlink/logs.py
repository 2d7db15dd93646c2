"""The vehicle's recorded logs: the log directory, and the MAVLink log protocol that serves it.

Role: docs/mavlink.md 3.11. The logs are the telemetry logs (``.tlog``) in the directory of the
run's ``--tlog`` file: the one being written and the earlier ones beside it, oldest first
(by modification time, then name), with ids 1 ... N in that order (id 0 is "no log", as the
protocol uses it when ``num_logs`` is 0). The same files are listed under ``log/`` by the FTP
server (``LogStore.ftp_directory``).

Protocol (sans-IO, per link, as PX4's ``MavlinkLogHandler``):

* LOG_REQUEST_LIST (start, end) -> one LOG_ENTRY per log with ``start <= id <= end`` (``end``
  0xFFFF: to the last), each with ``num_logs``, ``last_log_num``, ``time_utc`` (the file's
  modification time, UNIX s) and ``size`` [bytes]; with no logs one LOG_ENTRY with id 0 and
  ``num_logs`` 0, so a client is not left waiting;
* LOG_REQUEST_DATA (id, ofs, count) -> LOG_DATA of 90 bytes each (the last one shorter) from
  ``ofs`` for ``count`` bytes or to the end of the file (whose size is fixed when the request
  comes: a growing tlog reads as of then); at or past the end one LOG_DATA with count 0 says
  "end". At most ``data_frames_per_pump`` frames per link per pump, so telemetry keeps
  flowing; a new request replaces the running one;
* LOG_REQUEST_END stops the transfer; LOG_ERASE is refused (the logs are the user's files:
  read-only over the link) with a STATUSTEXT reason.

No docs/model.md equation; files are read here, the directory is handed over by the
composition root.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.ftp import Directory

LOG_DATA_LEN = 90
"""LOG_DATA.data is uint8_t[90]."""
LOG_SUFFIX = ".tlog"
_ID_ALL = 0xFFFF
_COUNT_ALL = 0xFFFFFFFF
ERASE_REFUSED = "Log erase refused: logs are read-only"


@dataclass(frozen=True)
class LogFile:
    """One recorded log: its id, path, size [bytes] and modification time [UNIX s]."""

    log_id: int
    path: Path
    size: int
    time_utc: int


class DiskHandle:
    """An open log file with its size fixed at open (FTP ``FileHandle``)."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, "rb")
        self.size = os.fstat(self._file.fileno()).st_size

    def read(self, offset: int, count: int) -> bytes:
        if self._file is None or offset >= self.size:
            return b""
        self._file.seek(offset)
        return self._file.read(min(count, self.size - offset))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


@dataclass(frozen=True)
class DiskFile:
    """An FTP node for a file on disk."""

    path: Path

    def entries(self) -> None:
        return None

    def open(self, query: str) -> DiskHandle:
        return DiskHandle(self.path)

    def size_now(self) -> int:
        try:
            return self.path.stat().st_size
        except OSError:
            return 0


class LogStore:
    """The log directory: the tlogs in it, oldest first. Empty without a directory."""

    def __init__(self, directory: Path | None = None, flush: Callable[[], None] | None = None):
        self.directory = directory
        self._flush = flush
        """Flush of the log being written, so a listing or download sees its latest frames."""

    def logs(self) -> list[LogFile]:
        """Every ``.tlog`` file of the directory with its id (1 = oldest); [] when unreadable.

        Symbolic links are not logs: nothing outside the directory is served."""
        if self.directory is None:
            return []
        if self._flush is not None:
            self._flush()
        found = []
        try:
            with os.scandir(self.directory) as it:
                for e in it:
                    if e.name.endswith(LOG_SUFFIX) and e.is_file(follow_symlinks=False):
                        st = e.stat()
                        found.append((st.st_mtime, e.name, st.st_size))
        except OSError:
            return []
        found.sort()
        return [
            LogFile(i + 1, self.directory / name, size, int(mtime))
            for i, (mtime, name, size) in enumerate(found)
        ]

    def ftp_directory(self) -> Directory:
        """The FTP ``log/`` directory: the same files, by name."""
        return Directory(lister=lambda: {f.path.name: DiskFile(f.path) for f in self.logs()})


@dataclass
class _Transfer:
    log_id: int
    handle: DiskHandle
    offset: int
    end: int
    last_len: int | None = None
    """Bytes in the last LOG_DATA sent (None: none yet)."""


@dataclass
class _LinkLogs:
    transfer: _Transfer | None = None
    listing: list[Any] = field(default_factory=list)
    """LOG_ENTRY messages still to send (paced like the data)."""


Send = Callable[[Any], None]
Notify = Callable[[str], None]


class LogService:
    """LOG_REQUEST_LIST / LOG_REQUEST_DATA / LOG_REQUEST_END / LOG_ERASE for one vehicle."""

    def __init__(
        self, store: LogStore, sysid: int, compid: int, data_frames_per_pump: int = 2
    ) -> None:
        self.store = store
        self._sysid = sysid
        self._compid = compid
        self.data_frames_per_pump = data_frames_per_pump
        """LOG_DATA frames per link per pump (1 kHz): 2 x 90 B = 180 kB/s of vehicle time."""
        self._links: dict[Hashable, _LinkLogs] = {}
        self.active: set[Hashable] = set()
        """Links that may have entries or data to send: the endpoint pumps only these."""

    def _for_us(self, msg: Any) -> bool:
        return msg.target_system in (0, self._sysid) and msg.target_component in (
            0,
            self._compid,
        )

    def _state(self, link: Hashable) -> _LinkLogs:
        state = self._links.get(link)
        if state is None:
            state = self._links[link] = _LinkLogs()
        return state

    def on_request_list(self, link: Hashable, msg: Any, t_us: int, send: Send) -> None:
        if not self._for_us(msg):
            return
        logs = self.store.logs()
        state = self._state(link)
        self.active.add(link)
        if not logs:
            state.listing = [hgar.MAVLink_log_entry_message(0, 0, 0, 0, 0)]
            return
        last = logs[-1].log_id
        end = last if msg.end == _ID_ALL else msg.end
        state.listing = [
            hgar.MAVLink_log_entry_message(f.log_id, len(logs), last, f.time_utc, f.size)
            for f in logs
            if msg.start <= f.log_id <= end
        ]

    def on_request_data(self, link: Hashable, msg: Any, t_us: int, send: Send) -> None:
        if not self._for_us(msg):
            return
        state = self._state(link)
        self._end(state)
        found = next((f for f in self.store.logs() if f.log_id == msg.id), None)
        if found is None:
            send(_log_data(msg.id, msg.ofs, b""))
            return
        try:
            handle = DiskHandle(found.path)
        except OSError:
            send(_log_data(msg.id, msg.ofs, b""))
            return
        count = handle.size if msg.count == _COUNT_ALL else msg.count
        end = min(handle.size, msg.ofs + count)
        state.transfer = _Transfer(msg.id, handle, msg.ofs, end)
        self.active.add(link)

    def on_request_end(self, link: Hashable, msg: Any, t_us: int, send: Send) -> None:
        if self._for_us(msg):
            self._end(self._state(link))

    def on_erase(self, link: Hashable, msg: Any, t_us: int, notify: Notify) -> None:
        if self._for_us(msg):
            notify(ERASE_REFUSED)

    def pump(self, link: Hashable, t_us: int, send: Send) -> None:
        """The next LOG_ENTRY or LOG_DATA frames of ``link``."""
        state = self._links.get(link)
        if state is None or (state.transfer is None and not state.listing):
            self.active.discard(link)
            return
        budget = self.data_frames_per_pump
        while state.listing and budget > 0:
            send(state.listing.pop(0))
            budget -= 1
        tr = state.transfer
        while tr is not None and budget > 0:
            if tr.offset >= tr.end:
                # End of the file: a short last chunk already says so; after a full one (or
                # none) a LOG_DATA with count 0 does. A range that ends inside the file ends
                # with its last chunk.
                if tr.end >= tr.handle.size and tr.last_len in (None, LOG_DATA_LEN):
                    send(_log_data(tr.log_id, tr.offset, b""))
                self._end(state)
                return
            data = tr.handle.read(tr.offset, min(LOG_DATA_LEN, tr.end - tr.offset))
            if not data:  # the file shrank under us: end here
                tr.end = tr.offset
                continue
            send(_log_data(tr.log_id, tr.offset, data))
            tr.offset += len(data)
            tr.last_len = len(data)
            budget -= 1

    def forget(self, link: Hashable) -> None:
        self.active.discard(link)
        state = self._links.pop(link, None)
        if state is not None:
            self._end(state)

    @staticmethod
    def _end(state: _LinkLogs) -> None:
        if state.transfer is not None:
            state.transfer.handle.close()
            state.transfer = None


_LOG_DATA_HEAD = struct.Struct("<IHB")
"""LOG_DATA wire order: ofs (uint32), id (uint16), count (uint8), then data[90]."""


class LogDataMessage(hgar.MAVLink_log_data_message):
    """LOG_DATA packed from its bytes in one step (pymavlink's generated ``pack`` passes the 90
    data bytes one by one, about 100 us a frame here); the same wire bytes."""

    def pack(self, mav: Any, force_mavlink1: bool = False) -> bytes:
        head = _LOG_DATA_HEAD.pack(self.ofs, self.id, self.count)
        return self._pack(mav, self.crc_extra, head + self.data, force_mavlink1=force_mavlink1)


def _log_data(log_id: int, offset: int, data: bytes) -> Any:
    return LogDataMessage(log_id, offset, len(data), data.ljust(LOG_DATA_LEN, b"\0"))
