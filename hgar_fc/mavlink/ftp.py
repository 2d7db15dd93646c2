"""MAVLink FTP server (FILE_TRANSFER_PROTOCOL, message 110) over a read-only virtual file system.

Role: docs/mavlink.md 3.9. Sans-IO: requests come in as decoded messages with the link they
arrived on and the time ``t_us``; replies go out through the ``send`` callable the endpoint
passes; streamed bursts are paced by ``pump``. No docs/model.md equation applies.

The payload layout is the MAVLink FTP specification's (the one PX4 and QGroundControl use), a
12-byte header then up to 239 data bytes, little-endian::

    0-1 seq_number  2 session  3 opcode  4 size  5 req_opcode  6 burst_complete  7 padding
    8-11 offset     12.. data[size]

Rules, as PX4's server and the specification have them:

* a reply (ACK 128 or NAK 129) carries ``seq_number + 1`` of its request and the request's
  opcode in ``req_opcode``; a NAK carries the error code in data[0] (size 1);
* a request byte-for-byte equal to the previous request of the same link is a resend (the
  reply was lost on a lossy link): the stored reply is sent again and nothing is re-executed;
* BurstReadFile streams ACKs (``req_opcode`` BurstReadFile, sequence numbers counting on from
  the request's) of at most ``size`` bytes each (1 ... 239; 0: 239) from the offset, at most
  ``burst_frames_per_pump`` frames per ``pump`` so that telemetry keeps flowing, until
  ``burst_bytes`` were sent (that last frame has ``burst_complete`` 1 and the client asks for
  the next burst) or the end of the file, answered with NAK EOF at offset = file size;
* writes of every kind (create, write, remove, mkdir, rmdir, truncate, rename, open for
  writing) are NAK FileProtected: the file system is read-only; unknown opcodes (including
  MAVProxy's ListDirectoryWithTime extension) are NAK UnknownCommand;
* CalcFileCRC32 is the CRC-32 that PX4, ArduPilot and MAVSDK use: the reflected 0xEDB88320
  polynomial of zlib with neither the initial nor the final inversion (``ftp_crc32``).

Sessions are per link (a link is a peer), at most ``max_sessions`` open; an open session that
has been idle for ``session_idle_us`` is closed to make room for a new one. A file's size and
contents are fixed when it is opened (a growing telemetry log reads as of its open).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Protocol

from hgar_fc.mavlink.dialect import hgar

HEADER = struct.Struct("<HBBBBBxI")
"""seq_number, session, opcode, size, req_opcode, burst_complete, (padding), offset."""
HEADER_LEN = HEADER.size
PAYLOAD_LEN = 251
"""FILE_TRANSFER_PROTOCOL.payload is uint8_t[251]."""
DATA_MAX = PAYLOAD_LEN - HEADER_LEN
"""239 data bytes per message."""


class Opcode(IntEnum):
    """FTP opcodes (MAVLink FTP specification)."""

    NONE = 0
    TERMINATE_SESSION = 1
    RESET_SESSIONS = 2
    LIST_DIRECTORY = 3
    OPEN_FILE_RO = 4
    READ_FILE = 5
    CREATE_FILE = 6
    WRITE_FILE = 7
    REMOVE_FILE = 8
    CREATE_DIRECTORY = 9
    REMOVE_DIRECTORY = 10
    OPEN_FILE_WO = 11
    TRUNCATE_FILE = 12
    RENAME = 13
    CALC_FILE_CRC32 = 14
    BURST_READ_FILE = 15
    ACK = 128
    NAK = 129


class FtpError(IntEnum):
    """NAK error codes (data[0] of a NAK)."""

    NONE = 0
    FAIL = 1
    FAIL_ERRNO = 2
    INVALID_DATA_SIZE = 3
    INVALID_SESSION = 4
    NO_SESSIONS_AVAILABLE = 5
    EOF = 6
    UNKNOWN_COMMAND = 7
    FILE_EXISTS = 8
    FILE_PROTECTED = 9
    FILE_NOT_FOUND = 10


_WRITES = frozenset(
    {
        Opcode.CREATE_FILE,
        Opcode.WRITE_FILE,
        Opcode.REMOVE_FILE,
        Opcode.CREATE_DIRECTORY,
        Opcode.REMOVE_DIRECTORY,
        Opcode.OPEN_FILE_WO,
        Opcode.TRUNCATE_FILE,
        Opcode.RENAME,
    }
)
"""Opcodes that would change the file system: all FileProtected."""

_CRC_CHUNK = 65536


def ftp_crc32(data: bytes, crc: int = 0) -> int:
    """CRC-32 of MAVLink FTP's CalcFileCRC32 (PX4 ``crc32part``): zlib's table, no inversions.

    zlib computes ``~update(~crc, data)``; starting it from ``~crc`` and inverting its result
    gives the plain table update. ``crc`` continues a running value over several chunks.
    """
    return zlib.crc32(data, crc ^ 0xFFFFFFFF) ^ 0xFFFFFFFF


@dataclass(frozen=True)
class FtpPacket:
    """One FTP payload: the header fields and the data bytes."""

    seq: int
    session: int
    opcode: int
    size: int
    req_opcode: int
    burst_complete: int
    offset: int
    data: bytes = b""

    def pack(self) -> bytes:
        """The 251-byte FILE_TRANSFER_PROTOCOL payload (zero padded)."""
        head = HEADER.pack(
            self.seq & 0xFFFF,
            self.session,
            self.opcode,
            self.size,
            self.req_opcode,
            self.burst_complete,
            self.offset & 0xFFFFFFFF,
        )
        return (head + self.data).ljust(PAYLOAD_LEN, b"\0")

    @classmethod
    def unpack(cls, payload: bytes) -> FtpPacket:
        """Decode a payload (shorter payloads are zero-extended, as MAVLink 2 trims zeros)."""
        raw = bytes(payload).ljust(PAYLOAD_LEN, b"\0")
        seq, session, opcode, size, req, burst, offset = HEADER.unpack_from(raw)
        data = raw[HEADER_LEN : HEADER_LEN + min(size, DATA_MAX)]
        return cls(seq, session, opcode, size, req, burst, offset, data)


# --------------------------------------------------------------------------- file system


class FileHandle(Protocol):
    """An open file: its size fixed at open, random-access reads."""

    size: int

    def read(self, offset: int, count: int) -> bytes: ...

    def close(self) -> None: ...


class BytesHandle:
    """A file whose whole contents were produced at open (the generated files)."""

    def __init__(self, data: bytes) -> None:
        self._data = data
        self.size = len(data)

    def read(self, offset: int, count: int) -> bytes:
        return self._data[offset : offset + count]

    def close(self) -> None:
        self._data = b""


@dataclass(frozen=True)
class Entry:
    """A directory entry: a file (with its size now) or a directory."""

    name: str
    is_dir: bool
    size: int = 0


class Node(Protocol):
    """A path's target in the virtual file system."""

    def entries(self) -> Sequence[Entry] | None:
        """The directory's entries; None for a file."""
        ...

    def open(self, query: str) -> FileHandle | None:
        """Open for reading (``query``: the text after '?'); None for a directory."""
        ...


@dataclass(frozen=True)
class GeneratedFile:
    """A file produced by a function of its query string (parameters, metadata)."""

    produce: Callable[[str], bytes]

    def entries(self) -> None:
        return None

    def open(self, query: str) -> FileHandle:
        return BytesHandle(self.produce(query))


@dataclass
class Directory:
    """A directory of named nodes, or of nodes listed by a function (the log directory)."""

    children: dict[str, Any] = field(default_factory=dict)
    lister: Callable[[], dict[str, Any]] | None = None
    """Name -> node, asked at every listing and lookup (files that come and go)."""

    def nodes(self) -> dict[str, Any]:
        if self.lister is None:
            return self.children
        return {**self.children, **self.lister()}

    def entries(self) -> list[Entry]:
        out = []
        for name, node in self.nodes().items():
            if node.entries() is not None:
                out.append(Entry(name, True))
            else:
                out.append(Entry(name, False, node_size(node)))
        return out

    def open(self, query: str) -> None:
        return None


def node_size(node: Any) -> int:
    """A file's size for a listing (the generated files are generated for it)."""
    size = getattr(node, "size_now", None)
    if size is not None:
        return int(size())
    handle = node.open("")
    try:
        return handle.size
    finally:
        handle.close()


def split_path(path: str) -> tuple[list[str] | None, str]:
    """(path components, query) of an FTP path; None components for a path leaving the root.

    Leading slashes, empty components and '.' are dropped, so a log path with a leading slash,
    "log//a.tlog" and "log/./a.tlog" name the same file; '..' is refused (nothing outside
    the tree is served).
    """
    path, _, query = path.partition("?")
    parts = [p for p in path.split("/") if p not in ("", ".")]
    if ".." in parts:
        return None, query
    return parts, query


def lookup(root: Directory, path: str) -> tuple[Any | None, str]:
    """The node at ``path`` (None: not found) and its query string."""
    parts, query = split_path(path)
    if parts is None:
        return None, query
    node: Any = root
    for part in parts:
        if node.entries() is None:
            return None, query
        node = node.nodes().get(part)
        if node is None:
            return None, query
    return node, query


def list_payload(entries: Sequence[Entry], first: int) -> tuple[bytes, int]:
    """ListDirectory data from entry ``first`` on: as many whole entries as fit in 239 bytes.

    Each entry is 'D' + name + NUL for a directory, 'F' + name + TAB + size + NUL for a file
    (PX4's encoding). Returns (data, number of entries in it).
    """
    out = bytearray()
    count = 0
    for e in entries[first:]:
        text = f"D{e.name}" if e.is_dir else f"F{e.name}\t{e.size}"
        raw = text.encode("ascii", "replace") + b"\0"
        if len(out) + len(raw) > DATA_MAX:
            break
        out += raw
        count += 1
    return bytes(out), count


# --------------------------------------------------------------------------- server


@dataclass
class _Session:
    handle: FileHandle
    last_used_us: int


@dataclass
class _Burst:
    session: int
    offset: int
    seq: int
    chunk: int
    sent: int
    target: tuple[int, int]


@dataclass
class _LinkFtp:
    sessions: dict[int, _Session] = field(default_factory=dict)
    last_request: bytes | None = None
    last_reply: Any = None
    burst: _Burst | None = None


@dataclass(frozen=True)
class FtpConfig:
    """Tuning of the server (sessions, burst pacing)."""

    max_sessions: int = 4
    session_idle_us: int = 10_000_000
    """An open session idle this long is closed when a new one needs its place."""
    burst_frames_per_pump: int = 2
    """Burst frames per link per pump (1 kHz): 2 x 239 B = 478 kB/s of vehicle time."""
    burst_bytes: int = 65_536
    """Bytes in one burst before ``burst_complete`` asks the client for the next."""


Send = Callable[[Any], None]


class FtpServer:
    """The FTP server of one vehicle: per-link sessions over one read-only tree."""

    def __init__(
        self, root: Directory, sysid: int, compid: int, config: FtpConfig | None = None
    ) -> None:
        self.root = root
        self._sysid = sysid
        self._compid = compid
        self.config = config or FtpConfig()
        self._links: dict[Hashable, _LinkFtp] = {}
        self.active: set[Hashable] = set()
        """Links that may have a burst streaming: the endpoint pumps only these (a set lookup
        per link and tick when nothing streams)."""
        self._ops: dict[int, Callable[[_LinkFtp, FtpPacket, int], FtpPacket]] = {
            Opcode.NONE: self._op_none,
            Opcode.TERMINATE_SESSION: self._op_terminate,
            Opcode.RESET_SESSIONS: self._op_reset,
            Opcode.LIST_DIRECTORY: self._op_list,
            Opcode.OPEN_FILE_RO: self._op_open,
            Opcode.READ_FILE: self._op_read,
            Opcode.CALC_FILE_CRC32: self._op_crc,
        }

    # ----------------------------------------------------------------- endpoint hooks

    def handle(self, link: Hashable, msg: Any, t_us: int, send: Send) -> None:
        """A FILE_TRANSFER_PROTOCOL message received on ``link``."""
        if msg.target_system not in (0, self._sysid) or msg.target_component not in (
            0,
            self._compid,
        ):
            return
        raw = bytes(msg.payload)
        state = self._links.get(link)
        if state is None:
            state = self._links[link] = _LinkFtp()
        target = (msg.get_srcSystem(), msg.get_srcComponent())
        req = FtpPacket.unpack(raw)
        if req.opcode == Opcode.BURST_READ_FILE:
            # A burst's answer is the stream itself: a repeat restarts it from its offset.
            state.last_request = None
            nak = self._start_burst(state, req, target, t_us)
            if nak is not None:
                send(self._message(nak, target))
            else:
                self.active.add(link)
            return
        if raw == state.last_request and state.last_reply is not None:
            send(state.last_reply)
            return
        reply = self._message(self.execute(state, req, t_us), target)
        state.last_request = raw
        state.last_reply = reply
        send(reply)

    def pump(self, link: Hashable, t_us: int, send: Send) -> None:
        """Stream the next frames of ``link``'s burst, if one runs."""
        state = self._links.get(link)
        if state is None or state.burst is None:
            self.active.discard(link)
            return
        burst = state.burst
        session = state.sessions.get(burst.session)
        if session is None:
            state.burst = None
            return
        session.last_used_us = t_us
        cfg = self.config
        handle = session.handle
        for _ in range(cfg.burst_frames_per_pump):
            if burst.offset >= handle.size:
                nak = _nak(burst.seq, burst.session, Opcode.BURST_READ_FILE, FtpError.EOF)
                send(self._message(_at(nak, burst.offset), burst.target))
                state.burst = None
                return
            data = handle.read(burst.offset, burst.chunk)
            burst.sent += len(data)
            done = burst.sent >= cfg.burst_bytes
            packet = FtpPacket(
                burst.seq,
                burst.session,
                Opcode.ACK,
                len(data),
                Opcode.BURST_READ_FILE,
                1 if done else 0,
                burst.offset,
                data,
            )
            send(self._message(packet, burst.target))
            burst.seq = (burst.seq + 1) & 0xFFFF
            burst.offset += len(data)
            if done:
                state.burst = None
                return

    def forget(self, link: Hashable) -> None:
        """The link is gone: close its sessions."""
        self.active.discard(link)
        state = self._links.pop(link, None)
        if state is not None:
            for s in state.sessions.values():
                s.handle.close()

    # ----------------------------------------------------------------- requests

    def execute(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        """The reply to one (non-burst) request."""
        if req.size > DATA_MAX:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.INVALID_DATA_SIZE)
        op = self._ops.get(req.opcode)
        if op is None:
            code = FtpError.FILE_PROTECTED if req.opcode in _WRITES else FtpError.UNKNOWN_COMMAND
            return _nak(req.seq + 1, req.session, req.opcode, code)
        try:
            return op(state, req, t_us)
        except OSError:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.FAIL)

    def _ack(self, req: FtpPacket, data: bytes = b"", session: int | None = None) -> FtpPacket:
        return FtpPacket(
            req.seq + 1,
            req.session if session is None else session,
            Opcode.ACK,
            len(data),
            req.opcode,
            0,
            req.offset,
            data,
        )

    def _op_none(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        return self._ack(req)

    def _op_terminate(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        session = state.sessions.pop(req.session, None)
        if session is None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.INVALID_SESSION)
        session.handle.close()
        if state.burst is not None and state.burst.session == req.session:
            state.burst = None
        return self._ack(req)

    def _op_reset(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        for s in state.sessions.values():
            s.handle.close()
        state.sessions.clear()
        state.burst = None
        return self._ack(req)

    def _op_list(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        node, _ = lookup(self.root, _text(req.data))
        entries = None if node is None else node.entries()
        if entries is None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.FILE_NOT_FOUND)
        data, count = list_payload(entries, req.offset)
        if count == 0:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.EOF)
        return self._ack(req, data)

    def _op_open(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        node, query = lookup(self.root, _text(req.data))
        if node is None or node.entries() is not None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.FILE_NOT_FOUND)
        sid = self._free_session(state, req.session, t_us)
        if sid is None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.NO_SESSIONS_AVAILABLE)
        handle = node.open(query)
        state.sessions[sid] = _Session(handle, t_us)
        return self._ack(req, struct.pack("<I", handle.size), session=sid)

    def _free_session(self, state: _LinkFtp, wanted: int, t_us: int) -> int | None:
        """A session id for a new open: the one the request carries when it is free (MAVProxy
        picks its own and expects it back, as ArduPilot's server does), else the lowest free one
        (QGC and MAVSDK take whatever the ACK says, as from PX4)."""
        cfg = self.config
        if len(state.sessions) >= cfg.max_sessions:
            stale = [
                sid
                for sid, s in state.sessions.items()
                if t_us - s.last_used_us >= cfg.session_idle_us
            ]
            if not stale:
                return None
            state.sessions.pop(stale[0]).handle.close()
        if wanted not in state.sessions:
            return wanted
        return next(i for i in range(256) if i not in state.sessions)

    def _op_read(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        session = state.sessions.get(req.session)
        if session is None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.INVALID_SESSION)
        session.last_used_us = t_us
        if req.offset >= session.handle.size:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.EOF)
        count = req.size if 0 < req.size <= DATA_MAX else DATA_MAX
        return self._ack(req, session.handle.read(req.offset, count))

    def _op_crc(self, state: _LinkFtp, req: FtpPacket, t_us: int) -> FtpPacket:
        node, query = lookup(self.root, _text(req.data))
        if node is None or node.entries() is not None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.FILE_NOT_FOUND)
        handle = node.open(query)
        try:
            crc = 0
            for offset in range(0, handle.size, _CRC_CHUNK):
                crc = ftp_crc32(handle.read(offset, _CRC_CHUNK), crc)
        finally:
            handle.close()
        return self._ack(req, struct.pack("<I", crc))

    def _start_burst(
        self, state: _LinkFtp, req: FtpPacket, target: tuple[int, int], t_us: int
    ) -> FtpPacket | None:
        """Set up the stream; a NAK when it cannot start."""
        session = state.sessions.get(req.session)
        if session is None:
            return _nak(req.seq + 1, req.session, req.opcode, FtpError.INVALID_SESSION)
        session.last_used_us = t_us
        chunk = req.size if 0 < req.size <= DATA_MAX else DATA_MAX
        state.burst = _Burst(req.session, req.offset, (req.seq + 1) & 0xFFFF, chunk, 0, target)
        return None

    def _message(self, packet: FtpPacket, target: tuple[int, int]) -> Any:
        return FtpMessage(0, target[0], target[1], packet.pack())


class FtpMessage(hgar.MAVLink_file_transfer_protocol_message):
    """FILE_TRANSFER_PROTOCOL whose payload is packed as bytes in one step.

    pymavlink's generated ``pack`` passes the 251 payload bytes one by one (about 200 us a frame
    here, which a 2-frame burst tick cannot afford); the wire layout is the same: the three
    uint8 targets, then the payload (``_pack`` adds the header, trims trailing zeros, signs).
    """

    def pack(self, mav: Any, force_mavlink1: bool = False) -> bytes:
        head = bytes((self.target_network, self.target_system, self.target_component))
        return self._pack(mav, self.crc_extra, head + self.payload, force_mavlink1=force_mavlink1)


def _nak(seq: int, session: int, req_opcode: int, code: FtpError) -> FtpPacket:
    return FtpPacket(seq & 0xFFFF, session, Opcode.NAK, 1, req_opcode, 0, 0, bytes((code,)))


def _at(packet: FtpPacket, offset: int) -> FtpPacket:
    return FtpPacket(
        packet.seq,
        packet.session,
        packet.opcode,
        packet.size,
        packet.req_opcode,
        packet.burst_complete,
        offset,
        packet.data,
    )


def _text(data: bytes) -> str:
    """A path from request data: up to the first NUL, ASCII (undecodable bytes replaced)."""
    return data.split(b"\0", 1)[0].decode("ascii", "replace")


def directory(children: Iterable[tuple[str, Any]]) -> Directory:
    """A fixed directory from (name, node) pairs."""
    return Directory(dict(children))
