"""Clients of a lockstep vehicle get a receive buffer sized for it (docs/connecting.md): the
ground-station client's UDP connection and every UDP connection MAVProxy opens through
``hgar_fc.mavlink.mavutil_setup``, so that the telemetry of a vehicle many times faster than real
time waits in the kernel while a Python thread does not run instead of being dropped."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from hgar_fc.mavlink import mavutil_setup
from hgar_fc.mavlink.mavutil_setup import CLIENT_RX_BUFFER_BYTES, enlarge_receive_buffer

RMEM_MAX = Path("/proc/sys/net/core/rmem_max")


def _granted(requested: int) -> int:
    """What Linux reports for SO_RCVBUF after asking for ``requested``: twice the request
    (its bookkeeping overhead), capped at twice net.core.rmem_max."""
    if not RMEM_MAX.exists():
        pytest.skip("not Linux: the granted size is the platform's")
    return 2 * min(requested, int(RMEM_MAX.read_text()))


def _rcvbuf(sock: socket.socket) -> int:
    return sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)


def test_a_udp_connection_gets_the_larger_buffer() -> None:
    mavutil = mavutil_setup.use_hgar_dialect()
    conn = mavutil.mavlink_connection("udpout:127.0.0.1:9", dialect="hgar")
    try:
        enlarge_receive_buffer(conn)
        assert _rcvbuf(conn.port) == _granted(CLIENT_RX_BUFFER_BYTES)
    finally:
        conn.close()


def test_a_connection_without_a_udp_socket_is_left_alone(tmp_path) -> None:
    mavutil = mavutil_setup.use_hgar_dialect()
    log = tmp_path / "empty.tlog"
    log.write_bytes(b"")
    conn = mavutil.mavlink_connection(str(log), dialect="hgar")
    try:
        enlarge_receive_buffer(conn)  # a log file: nothing to size, no error
    finally:
        conn.close()


def test_mavproxys_udp_connections_get_the_larger_buffer() -> None:
    from pymavlink import mavutil

    mavutil_setup._udp_with_large_buffers()
    mavutil_setup._udp_with_large_buffers()  # idempotent: wrapped once
    conn = mavutil.mavudp("127.0.0.1:9", input=False)
    try:
        assert _rcvbuf(conn.port) >= _granted(CLIENT_RX_BUFFER_BYTES)
    finally:
        conn.close()
