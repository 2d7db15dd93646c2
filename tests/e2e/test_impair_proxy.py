"""The impairment proxy's relay over loopback (tools/impair.py): datagrams go both ways between a
client and a vehicle address, each direction does what its Impairment says, and a fixed client
(QGroundControl's 14550) is reached from a learned vehicle."""

from __future__ import annotations

import socket

import pytest

from hgar_fc.mavlink.transport import Address
from tools.impair import Impairment, ImpairmentProxy

pytestmark = pytest.mark.e2e

N = 100
N_TWICE = 50
"""Datagrams sent at once to be duplicated: twice as many wait unread, within a default
receive buffer (net.core.rmem_max may cap the 4 MiB asked for)."""


def _udp() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)  # 400 datagrams wait unread
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)  # a guard against a lost datagram, not a speed bound
    return s


def _drain(sock: socket.socket, quiet_s: float = 0.3) -> list[bytes]:
    sock.settimeout(quiet_s)
    out = []
    try:
        while True:
            out.append(sock.recv(65535))
    except TimeoutError:
        return out


def test_relays_both_ways_in_order_without_impairment():
    vehicle, client = _udp(), _udp()
    with ImpairmentProxy(vehicle=Address(*vehicle.getsockname())).start() as proxy:
        for i in range(N):
            client.sendto(b"up%d" % i, proxy.client_address)
        ups = [vehicle.recvfrom(100) for _ in range(N)]
        assert [d for d, _ in ups] == [b"up%d" % i for i in range(N)]
        for i in range(N):
            vehicle.sendto(b"down%d" % i, ups[0][1])  # reply to where the proxy wrote from
        assert [client.recv(100) for _ in range(N)] == [b"down%d" % i for i in range(N)]
        assert proxy.up.stats.received == proxy.down.stats.received == N


def test_each_direction_applies_its_own_impairment():
    vehicle, client = _udp(), _udp()
    with ImpairmentProxy(
        vehicle=Address(*vehicle.getsockname()),
        up=Impairment(duplicate=1.0),
        down=Impairment(loss=1.0),
    ).start() as proxy:
        for i in range(N_TWICE):
            client.sendto(b"%d" % i, proxy.client_address)
        got = _drain(vehicle)
        assert sorted(got) == sorted([b"%d" % i for i in range(N_TWICE)] * 2)  # each one twice
        vehicle.sendto(b"lost", proxy.vehicle_side_address)
        assert _drain(client) == []
        assert proxy.down.stats.lost == 1


def test_a_fixed_client_is_reached_from_a_learned_vehicle():
    qgc, vehicle = _udp(), _udp()
    with ImpairmentProxy(client=Address(*qgc.getsockname())).start() as proxy:
        vehicle.sendto(b"heartbeat", proxy.vehicle_side_address)
        data, src = qgc.recvfrom(100)
        assert data == b"heartbeat"
        qgc.sendto(b"command", src)
        assert vehicle.recv(100) == b"command"
