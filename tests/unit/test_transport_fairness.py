"""The learned-link table is fair to ground stations (issue 10 item 6): a link that carried GCS
traffic is never pushed out by heartbeat-only newcomers while it is heard; the hold is on an
injected clock, so nothing here depends on wall-clock speed."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import pytest

from hgar_fc.mavlink.transport import (
    GCS_LINK_HOLD_S,
    Address,
    EndpointSpec,
    LinkId,
    UdpTransport,
)

CAP = 4


class FakeClock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


@pytest.fixture
def peers() -> Iterator[list[socket.socket]]:
    socks = []
    for _ in range(12):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    yield socks
    for s in socks:
        s.close()


def _send(t: UdpTransport, sock: socket.socket) -> list[LinkId]:
    """One datagram from ``sock``; the links it arrived on (empty: not learned)."""
    sock.sendto(b"hb", t.local_addresses()["gcs"])
    deadline = time.monotonic() + 5.0  # a guard against a lost loopback datagram, not a bound
    while not t.wait(0.05):
        assert time.monotonic() < deadline, "datagram never arrived"
    return [link for link, _ in t.receive()]


def _addr(sock: socket.socket) -> Address:
    return Address(*sock.getsockname())


def test_a_protected_link_outlives_a_flood_of_newcomers(peers):
    clock = FakeClock()
    with UdpTransport(
        [EndpointSpec("gcs", Address("127.0.0.1", 0))], max_learned_links=CAP, clock_s=clock
    ) as t:
        (gcs,) = _send(t, peers[0])
        t.protect(gcs)
        for p in peers[1:]:  # 11 strangers through a table of 4
            clock.now_s += 0.5
            assert len(_send(t, p)) == 1
        assert gcs in t.links()
        assert t.counters().forgotten_links == len(peers[1:]) - (CAP - 1)
        forgotten = t.take_forgotten()
        assert [f.remote for f in forgotten] == [_addr(p) for p in peers[1 : 1 + len(forgotten)]]
        assert t.take_forgotten() == []


def test_a_full_table_of_heard_ground_stations_refuses_newcomers_until_one_falls_silent(peers):
    clock = FakeClock()
    with UdpTransport(
        [EndpointSpec("gcs", Address("127.0.0.1", 0))], max_learned_links=CAP, clock_s=clock
    ) as t:
        links = [_send(t, p)[0] for p in peers[:CAP]]
        for link in links:
            t.protect(link)
        assert _send(t, peers[CAP]) == []  # nobody silent: the newcomer is refused
        assert t.counters().refused_peers == 1
        clock.now_s += GCS_LINK_HOLD_S / 2
        for p in peers[1:CAP]:
            _send(t, p)  # all but the first heard again
        clock.now_s += GCS_LINK_HOLD_S / 2 + 0.1  # the first: silent for longer than the hold
        (new,) = _send(t, peers[CAP])
        assert links[0] not in t.links() and new in t.links()
        assert t.take_forgotten() == [links[0]]


def test_unprotected_links_go_least_recently_heard_first(peers):
    clock = FakeClock()
    with UdpTransport(
        [EndpointSpec("gcs", Address("127.0.0.1", 0))], max_learned_links=2, clock_s=clock
    ) as t:
        a, b = (_send(t, p)[0] for p in peers[:2])
        _send(t, peers[0])  # a heard again: b is the least recently heard
        (c,) = _send(t, peers[2])
        assert set(t.links()) == {a, c}
        assert t.take_forgotten() == [b]


def test_runs_of_one_peer_in_one_read_learn_and_evict_as_single_datagrams_do(peers):
    """A flood comes as runs of one peer's datagrams, which ``receive`` looks up once per run:
    the links, the evictions and the refusals must be those of the datagrams one by one."""
    clock = FakeClock()
    with UdpTransport(
        [EndpointSpec("gcs", Address("127.0.0.1", 0))], max_learned_links=2, clock_s=clock
    ) as t:
        dest = t.local_addresses()["gcs"]
        a, b, c = peers[:3]
        order = [a, a, a, b, b, c, c, a, b]
        for sock in order:
            sock.sendto(b"hb", dest)
        got = []
        deadline = time.monotonic() + 5.0  # a guard against a slow machine, not a bound
        while len(got) < len(order):
            assert time.monotonic() < deadline, f"{len(got)} of {len(order)} datagrams"
            t.wait(0.05)
            got += t.receive()
        assert [link.remote for link, _ in got] == [_addr(s) for s in order]
        # a and b learned; c takes a's place (a heard before b's last), a then b's (b heard
        # before c), b then c's: the table ends with a and b, and forgot a, b, c in turn
        assert [f.remote for f in t.take_forgotten()] == [_addr(a), _addr(b), _addr(c)]
        assert {link.remote for link in t.links()} == {_addr(a), _addr(b)}
        assert t.counters().refused_peers == 0
        # every link protected, nobody silent for the hold: a newcomer's run is refused once
        # per datagram, as separate datagrams would be
        for link in t.links():
            t.protect(link)
        for _ in range(3):
            peers[3].sendto(b"hb", dest)
        seen: list = []
        while t.counters().refused_peers < 3:
            assert time.monotonic() < deadline + 5.0, "datagrams never arrived"
            t.wait(0.05)
            seen += t.receive()
        assert seen == []
