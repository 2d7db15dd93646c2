"""Benchmarks of the file services (docs/mavlink.md 3.9, 3.11): the CPU cost of serving a file.

A 1 MiB log is streamed through the sans-IO FTP server (BurstReadFile) and the log protocol
(LOG_REQUEST_DATA) into a pymavlink packer, pump by pump, as the endpoint does every tick; the
figures are the wall time per pump (2 frames each) and the bytes per CPU second that the server
could serve if nothing else ran. The link's own cap is 478 kB/s (FTP) and 180 kB/s (LOG_DATA) of
vehicle time, so these figures say how much of a tick the transfer costs.
"""

from __future__ import annotations

import struct
import tempfile
import time
from pathlib import Path
from typing import Any

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.ftp import Directory, FtpConfig, FtpServer, Opcode
from hgar_fc.mavlink.logs import LogService, LogStore

_SIZE = 1 << 20
_HDR = struct.Struct("<HBBBBBBI")


class _Sink:
    def __init__(self) -> None:
        self.frames = 0

    def write(self, data: bytes) -> None:
        self.frames += 1


def _decoded(msg: Any) -> Any:
    """``msg`` as the endpoint sees it: packed by a ground station, decoded (source ids set)."""
    gcs = hgar.MAVLink(None, 255, 190)
    return hgar.MAVLink(None, 1, 1).decode(bytearray(msg.pack(gcs)))


def _ftp_request(opcode: int, seq: int, session: int, data: bytes, size: int) -> Any:
    payload = _HDR.pack(seq, session, opcode, size, 0, 0, 0, 0) + data
    return _decoded(hgar.MAVLink_file_transfer_protocol_message(0, 1, 1, payload.ljust(251, b"\0")))


def _stream(pump: Any, done: Any) -> tuple[float, int]:
    pumps = 0
    t0 = time.perf_counter_ns()
    while not done():
        pump(pumps * 1000)
        pumps += 1
    return (time.perf_counter_ns() - t0) / 1e3, pumps


def bench_file_services() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "big.tlog"
        log.write_bytes(bytes(range(256)) * (_SIZE // 256))
        store = LogStore(Path(tmp))
        sink = _Sink()
        send = hgar.MAVLink(sink, 1, 1).send

        # one burst for the whole file (the default asks the client again every 64 KiB)
        server = FtpServer(
            Directory({"log": store.ftp_directory()}), 1, 1, FtpConfig(burst_bytes=2 * _SIZE)
        )
        server.handle("l", _ftp_request(Opcode.OPEN_FILE_RO, 1, 0, b"log/big.tlog", 12), 0, send)
        server.handle("l", _ftp_request(Opcode.BURST_READ_FILE, 2, 0, b"", 239), 0, send)
        ftp_us, ftp_pumps = _stream(
            lambda t: server.pump("l", t, send), lambda: "l" not in server.active
        )

        logs = LogService(store, 1, 1)
        request = _decoded(hgar.MAVLink_log_request_data_message(1, 1, 1, 0, 0xFFFFFFFF))
        logs.on_request_data("l", request, 0, send)
        log_us, log_pumps = _stream(
            lambda t: logs.pump("l", t, send), lambda: "l" not in logs.active
        )
    return {
        "ftp_burst_pump_us": ftp_us / ftp_pumps,
        "ftp_burst_cpu_mb_s": _SIZE / ftp_us,
        "log_data_pump_us": log_us / log_pumps,
        "log_data_cpu_mb_s": _SIZE / log_us,
    }


BENCHMARKS = {"file_services": bench_file_services}
