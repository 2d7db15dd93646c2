"""The typed receive kernel against its specification, ``transport.recv_batch``
(docs/performance.md 2.1).

Two loopback sockets get the same datagrams from the same senders, in the same order; one is
read by ``transport.recv_batch`` (the spec, one ``recvfrom_into`` per try), the other by
``udp_typed.recv_batch`` (``recvmmsg``, 32 datagrams per system call). Both must give the same
(address, bytes) list and the same error count, also when the per-call limit cuts a backlog,
when datagrams of every size up to the largest UDP payload are mixed with empty ones, and when a
socket reports an error. Loaded from the kernel cache whatever path this process runs; skips
without a built cache, and fails instead under ``HGAR_FC_KERNEL=compiled``.
"""

from __future__ import annotations

import random
import select
import socket
import time
from collections.abc import Iterator

import pytest

from hgar_fc.mavlink import transport
from tests.unit.typed_kernel_helpers import load_or_skip

MODULE = "hgar_fc.mavlink.udp_typed"
UDP_MAX_PAYLOAD = 65507
"""The largest datagram IPv4 carries: 65,535 minus the IP and UDP headers."""


@pytest.fixture(scope="module")
def typed():
    return load_or_skip(MODULE, "receive")


def _receiver() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    return s


@pytest.fixture
def pair() -> Iterator[tuple[socket.socket, socket.socket, list[socket.socket]]]:
    """A receiver for each path and three senders."""
    spec, fast = _receiver(), _receiver()
    senders = []
    for _ in range(3):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
        senders.append(s)
    yield spec, fast, senders
    for s in (spec, fast, *senders):
        s.close()


def _readable(sock: socket.socket) -> bool:
    return bool(select.select([sock], [], [], 0.05)[0])


def _send_both(
    spec: socket.socket, fast: socket.socket, plan: list[tuple[socket.socket, bytes]]
) -> None:
    for sender, data in plan:
        sender.sendto(data, spec.getsockname())
        sender.sendto(data, fast.getsockname())
    # Loopback delivers in the sending call; waiting until both are readable only guards
    # against a slow machine (it bounds nothing).
    deadline = time.monotonic() + 5.0
    for sock in (spec, fast):
        while not _readable(sock):
            assert time.monotonic() < deadline, "datagrams never arrived"


def _chunks(plan: list, bytes_max: int = 48_000) -> Iterator[list]:
    """``plan`` cut so that each part fits the smallest receive buffer a kernel grants (its
    default, 208 KiB, counts each datagram's overhead too): nothing is dropped."""
    part: list = []
    size = 0
    for entry in plan:
        if part and (size + len(entry[1]) > bytes_max or len(part) >= 40):
            yield part
            part, size = [], 0
        part.append(entry)
        size += len(entry[1])
    if part:
        yield part


def _read_all(read, sock: socket.socket, view: memoryview, limit: int) -> list:
    calls = []
    while True:
        got, errors = read(sock, view, limit)
        if not got and not errors:
            return calls
        calls.append((got, errors))


def _address_of(sock: socket.socket) -> tuple[str, int]:
    return sock.getsockname()


def test_the_same_datagrams_from_the_same_peers_in_the_same_order(typed, pair) -> None:
    spec, fast, senders = pair
    rng = random.Random(7)
    sizes = [1, 2, 279, 280, 1400, 9000, 65535 - 28 - 1, UDP_MAX_PAYLOAD, 0, 0, 17]
    sizes += [rng.choice([0, rng.randrange(1, 300), rng.randrange(300, 9000)]) for _ in range(150)]
    # runs of one sender (a flood) and interleaved senders, as a vehicle sees them
    plan = []
    for i, n in enumerate(sizes):
        sender = senders[0] if i % 40 < 25 else senders[rng.randrange(3)]
        plan.append((sender, rng.randbytes(n)))
    view = memoryview(bytearray(65535))
    for part in _chunks(plan):
        _send_both(spec, fast, part)
        expected = _read_all(transport.recv_batch, spec, view, 512)
        got = _read_all(typed.recv_batch, fast, view, 512)
        assert got == expected
        [(datagrams, errors)] = got
        assert errors == 0
        # what was sent, empty datagrams left out
        assert datagrams == [(_address_of(s), data) for s, data in part if data]


def test_the_limit_counts_tries_and_leaves_the_rest_queued(typed, pair) -> None:
    spec, fast, senders = pair
    plan = [(senders[i % 2], bytes([i]) * (1 + i % 50)) for i in range(100)]
    plan[10] = (senders[0], b"")  # an empty datagram uses a try and gives nothing
    _send_both(spec, fast, plan)
    view = memoryview(bytearray(65535))
    expected = _read_all(transport.recv_batch, spec, view, 40)
    got = _read_all(typed.recv_batch, fast, view, 40)
    assert got == expected
    assert [len(d) for d, _ in got] == [39, 40, 20]


def test_one_address_tuple_per_peer(typed, pair) -> None:
    spec, fast, senders = pair
    plan = [(senders[i % 3], b"x%d" % i) for i in range(90)]
    _send_both(spec, fast, plan)
    got, _ = typed.recv_batch(fast, memoryview(bytearray(65535)), 512)
    by_peer: dict[tuple[str, int], set[int]] = {}
    for addr, _ in got:
        by_peer.setdefault(addr, set()).add(id(addr))
    assert len(by_peer) == 3
    assert all(len(ids) == 1 for ids in by_peer.values())
    assert set(by_peer) == {_address_of(s) for s in senders}


def test_an_error_is_counted_and_the_next_datagram_still_read(typed) -> None:
    """A connected socket that sent to a closed port gets ECONNREFUSED on its next receive;
    both paths count it and go on reading."""
    results = []
    for read in (transport.recv_batch, typed.recv_batch):
        closed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        closed.bind(("127.0.0.1", 0))
        dead = closed.getsockname()
        closed.close()  # nobody listens there now
        sock = _receiver()
        peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.connect(dead)
            sock.send(b"ping")  # answered by an ICMP port unreachable
            deadline = time.monotonic() + 5.0
            while not _readable(sock):
                assert time.monotonic() < deadline, "no error reported"
            first = read(sock, memoryview(bytearray(65535)), 512)
            # the socket still reads: reconnect it to a live peer and receive from it
            peer.bind(("127.0.0.1", 0))
            sock.connect(peer.getsockname())
            peer.sendto(b"after", sock.getsockname())
            while not _readable(sock):
                assert time.monotonic() < deadline, "datagram never arrived"
            second = read(sock, memoryview(bytearray(65535)), 512)
            results.append((first, second, peer.getsockname()))
        finally:
            sock.close()
            peer.close()
    (spec_first, spec_second, spec_peer), (fast_first, fast_second, fast_peer) = results
    assert spec_first == ([], 1) and fast_first == ([], 1)
    assert spec_second == ([(spec_peer, b"after")], 0)
    assert fast_second == ([(fast_peer, b"after")], 0)


def test_the_transport_reads_through_the_kernel_of_its_path(typed) -> None:
    from hgar_fc import kernel

    if kernel.active() == "compiled":
        assert transport._recv_batch is typed.recv_batch
    else:
        assert transport._recv_batch is transport.recv_batch
