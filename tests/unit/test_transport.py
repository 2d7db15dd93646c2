"""UDP transport over real loopback sockets (ephemeral ports only), and the PX4-SITL port plan."""

from __future__ import annotations

import os
import resource
import select
import socket
import time
from collections.abc import Iterator

import pytest

from hgar_fc.mavlink.transport import (
    Address,
    EndpointSpec,
    LinkId,
    PortPlan,
    TransportError,
    UdpTransport,
    parse_address,
    readiness_wait,
)
from hgar_fc.scheduler import Scheduler, Task

ANY_LOOPBACK = Address("127.0.0.1", 0)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


RECEIVE_GUARD_S = 60.0
"""A hang guard, not a speed limit: loopback datagrams are there at once; only a stuck test
waits this long."""


def _receive_within(
    transport: UdpTransport, timeout_s: float = RECEIVE_GUARD_S
) -> list[tuple[LinkId, bytes]]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if transport.wait(deadline - time.monotonic()):
            got = transport.receive()
            if got:
                return got
    return []


@pytest.fixture
def client() -> Iterator[socket.socket]:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(RECEIVE_GUARD_S)
    yield s
    s.close()


def test_two_transports_exchange_datagrams_on_configured_links() -> None:
    with UdpTransport([EndpointSpec("a", ANY_LOOPBACK)]) as a:
        a_addr = a.local_addresses()["a"]
        with UdpTransport([EndpointSpec("b", ANY_LOOPBACK, (a_addr,))]) as b:
            b_addr = b.local_addresses()["b"]
            (b_to_a,) = b.links()
            assert b_to_a == LinkId(b_addr, a_addr)
            assert a.links() == ()
            payload = bytes(range(256)) * 2
            assert b.send(b_to_a, payload)
            assert _receive_within(a) == [(LinkId(a_addr, b_addr), payload)]
            (a_to_b,) = a.links()
            assert a.send(a_to_b, b"\xfd\x00reply")
            assert _receive_within(b) == [(b_to_a, b"\xfd\x00reply")], "reply on the same link"
            assert b.links() == (b_to_a,)
            ca, cb = a.counters(), b.counters()
            assert (ca.datagrams_in, ca.bytes_in, ca.datagrams_out) == (1, 512, 1)
            assert (cb.datagrams_out, cb.bytes_out, cb.datagrams_in) == (1, 512, 1)


def test_every_new_peer_becomes_its_own_link_and_gets_replies(client: socket.socket) -> None:
    with (
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other,
        UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK), EndpointSpec("api", ANY_LOOPBACK)]) as t,
    ):
        other.bind(("127.0.0.1", 0))
        other.settimeout(RECEIVE_GUARD_S)
        gcs, api = t.local_addresses()["gcs"], t.local_addresses()["api"]
        client.sendto(b"one", gcs)
        other.sendto(b"two", gcs)
        client.sendto(b"three", api)
        got: list[tuple[LinkId, bytes]] = []
        deadline = time.monotonic() + RECEIVE_GUARD_S  # a hang guard (three datagrams sent)
        while len(got) < 3 and time.monotonic() < deadline:
            t.wait(0.05)
            got += t.receive()
        me, him = Address(*client.getsockname()), Address(*other.getsockname())
        assert sorted((str(link), data) for link, data in got) == sorted(
            [
                (str(LinkId(gcs, me)), b"one"),
                (str(LinkId(gcs, him)), b"two"),
                (str(LinkId(api, me)), b"three"),
            ]
        )
        assert set(t.links()) == {LinkId(gcs, me), LinkId(gcs, him), LinkId(api, me)}
        assert t.send(LinkId(gcs, me), b"for you")
        assert t.send(LinkId(api, me), b"from api")
        assert t.send(LinkId(gcs, him), b"for him")
        first, src1 = client.recvfrom(100)
        second, src2 = client.recvfrom(100)
        assert {(first, src1), (second, src2)} == {(b"for you", gcs), (b"from api", api)}
        assert other.recvfrom(100) == (b"for him", gcs)
        client.sendto(b"again", gcs)
        assert _receive_within(t) == [(LinkId(gcs, me), b"again")]
        assert len(t.links()) == 3, "a known peer does not make a new link"


def test_sending_to_a_closed_port_never_raises() -> None:
    dead = Address("127.0.0.1", _free_udp_port())
    with UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK, (dead,))]) as t:
        (link,) = t.links()
        for _ in range(20):
            t.send(link, b"\xfd" + bytes(20))
            t.receive()
        assert t.receive() == []
        stranger = LinkId(Address("127.0.0.1", 1), dead)
        assert t.send(stranger, b"x") is False, "no socket of ours is bound there"
        assert t.send(link, "not bytes") is False  # type: ignore[arg-type]
        before = t.counters().send_errors
        t.close()
        assert t.send(link, b"x") is False
        assert t.receive() == []
        assert t.counters().send_errors == before + 1
        t.close()


def test_bind_failure_names_the_endpoint_and_releases_earlier_sockets() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        squatter.bind(("127.0.0.1", 0))
        taken = Address(*squatter.getsockname())
        first = Address("127.0.0.1", _free_udp_port())
        with pytest.raises(TransportError, match=rf"'api': cannot bind udp {taken}.*--instance"):
            UdpTransport([EndpointSpec("gcs", first), EndpointSpec("api", taken)])
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(first)
    with pytest.raises(TransportError, match="cannot resolve"):
        UdpTransport([EndpointSpec("gcs", Address("no such host.invalid", 1))])


def test_learned_links_are_capped_least_recently_heard_first() -> None:
    peers = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3)]
    target = Address("127.0.0.1", _free_udp_port())
    try:
        with UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK, (target,))], max_learned_links=2) as t:
            local = t.local_addresses()["gcs"]
            for p in peers:
                p.bind(("127.0.0.1", 0))
            addrs = [Address(*p.getsockname()) for p in peers]
            for i in (0, 1, 0):
                peers[i].sendto(b"hb", local)
                assert _receive_within(t) == [(LinkId(local, addrs[i]), b"hb")]
            peers[2].sendto(b"hb", local)
            assert _receive_within(t) == [(LinkId(local, addrs[2]), b"hb")]
            assert t.links() == (
                LinkId(local, target),
                LinkId(local, addrs[0]),
                LinkId(local, addrs[2]),
            ), "peer 1 was heard least recently; the configured target is kept"
            assert t.counters().forgotten_links == 1
            peers[1].sendto(b"back", local)
            assert _receive_within(t) == [(LinkId(local, addrs[1]), b"back")]
            assert LinkId(local, addrs[0]) not in t.links()
    finally:
        for p in peers:
            p.close()


def test_wait_hands_a_sub_millisecond_timeout_to_select(monkeypatch: pytest.MonkeyPatch) -> None:
    """The paced runner waits fractions of a millisecond: the timeout reaches the kernel whole,
    through select(2) (a timeval, microseconds), not epoll/poll (whole milliseconds, rounded
    up). How soon a wake-up really comes is a wall-clock figure: ``transport_wait_us`` in
    tools/bench.py."""
    asked: list[float] = []
    real_select = select.select

    def spy(r: list, w: list, x: list, timeout: float) -> tuple:
        asked.append(timeout)
        return real_select(r, w, x, timeout)

    monkeypatch.setattr(select, "select", spy)
    with UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK)]) as t:
        assert t.wait(0.0002) is False
        assert t.wait(0.0) is False and t.wait(-1.0) is False
    assert asked == [0.0002, 0.0, 0.0]


def test_readiness_beyond_fd_setsize_falls_back_to_poll_rounding_up() -> None:
    """select() cannot take a descriptor >= FD_SETSIZE (1024): a process with that many files
    open (a large swarm) waits with poll(), whose whole milliseconds are rounded up, never
    down to a busy zero-timeout spin."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and hard <= 1500:
        pytest.skip(f"the file limit ({hard}) does not reach descriptor 1500")
    if soft != resource.RLIM_INFINITY and soft <= 1500:
        resource.setrlimit(resource.RLIMIT_NOFILE, (1501, hard))
    a, b = socket.socketpair()
    high = os.dup2(a.fileno(), 1500)
    try:
        wait = readiness_wait([high])
        t0 = time.monotonic()
        assert wait(0.0002) == []
        assert time.monotonic() - t0 >= 0.0009, "0.2 ms rounded up to 1 ms, not to 0"
        b.send(b"x")
        assert wait(1.0) == [high]
    finally:
        os.close(high)
        a.close()
        b.close()


def test_wait_reports_data(client: socket.socket) -> None:
    with UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK)]) as t:
        client.sendto(b"x", t.local_addresses()["gcs"])
        assert t.wait(1.0) is True
        assert len(t.receive()) == 1
        assert t.wait(0.0) is False


def test_endpoints_description_is_one_line_per_endpoint() -> None:
    target = Address("127.0.0.1", _free_udp_port())
    with UdpTransport(
        [
            EndpointSpec("gcs", ANY_LOOPBACK, (target,), "QGroundControl"),
            EndpointSpec("l", ANY_LOOPBACK),
        ]
    ) as t:
        local = t.local_addresses()
        assert t.endpoints_description() == [
            f"gcs: udp {local['gcs']}, sending to {target} (QGroundControl)",
            f"l: udp {local['l']}, replies to its peers",
        ]


@pytest.mark.parametrize(
    ("instance", "gcs_local", "api_local", "api_remote", "sysid"),
    [
        (0, 18570, 14580, 14540, 1),
        (1, 18571, 14581, 14541, 2),
        (9, 18579, 14589, 14549, 10),
        (10, 18580, 14590, 14549, 11),
        (254, 18824, 14834, 14549, 255),
    ],
)
def test_port_plan_follows_px4_sitl(
    instance: int, gcs_local: int, api_local: int, api_remote: int, sysid: int
) -> None:
    plan = PortPlan.for_instance(instance)
    assert plan.instance == instance and plan.sysid == sysid
    gcs, api = plan.endpoints
    assert (gcs.name, gcs.bind, gcs.targets) == (
        "gcs",
        Address("127.0.0.1", gcs_local),
        (Address("127.0.0.1", 14550),),
    )
    assert (api.name, api.bind, api.targets) == (
        "api",
        Address("127.0.0.1", api_local),
        (Address("127.0.0.1", api_remote),),
    )


def test_instances_never_share_a_local_port_or_reach_the_gcs_port_on_the_api_link() -> None:
    plans = [PortPlan.for_instance(n) for n in range(255)]
    locals_ = [e.bind.port for p in plans for e in p.endpoints]
    assert len(locals_) == len(set(locals_)) == 2 * 255
    assert all(p.endpoints[1].targets[0].port != 14550 for p in plans)
    assert len({p.sysid for p in plans}) == 255


@pytest.mark.parametrize("instance", [-1, 255, True, 1.0])
def test_bad_instances_are_refused(instance: object) -> None:
    with pytest.raises(ValueError, match="instance"):
        PortPlan.for_instance(instance)  # type: ignore[arg-type]


def test_out_and_listen_extend_the_plan() -> None:
    plan = PortPlan.for_instance(
        2,
        out=[parse_address("127.0.0.1:14560"), parse_address("192.168.1.7:14550")],
        listen=[parse_address("0.0.0.0:14600")],
    )
    names = [e.name for e in plan.endpoints]
    assert names == ["gcs", "api", "out1", "listen1"]
    gcs, _, out1, listen1 = plan.endpoints
    assert gcs.targets == (Address("127.0.0.1", 14550), Address("127.0.0.1", 14560))
    assert out1.bind == Address("0.0.0.0", 0)
    assert out1.targets == (Address("192.168.1.7", 14550),)
    assert (listen1.bind, listen1.targets) == (Address("0.0.0.0", 14600), ())
    with pytest.raises(ValueError, match=r"same address: 127\.0\.0\.1:18570"):
        PortPlan.for_instance(0, listen=[parse_address("127.0.0.1:18570")])


@pytest.mark.parametrize("instance", [0, 9, 10, 254])
def test_no_default_targets_keeps_only_out_targets_and_the_binds(instance: int) -> None:
    default = PortPlan.for_instance(instance)
    out = [parse_address("127.0.0.1:14560"), parse_address("192.168.1.7:14550")]
    plan = PortPlan.for_instance(instance, out=out, default_targets=False)
    gcs, api, out1 = plan.endpoints
    assert [e.bind for e in (gcs, api)] == [e.bind for e in default.endpoints]
    assert gcs.targets == (Address("127.0.0.1", 14560),)
    assert api.targets == ()
    assert out1.targets == (Address("192.168.1.7", 14550),)
    bare = PortPlan.for_instance(instance, default_targets=False)
    assert [e.targets for e in bare.endpoints] == [(), ()]


def test_can_bind_sees_a_taken_port() -> None:
    port = _free_udp_port()
    probe = PortPlan(0, 1, (EndpointSpec("gcs", Address("127.0.0.1", port)),))
    assert probe.can_bind()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", port))
        assert not probe.can_bind()
    assert probe.can_bind()


def test_plan_with_out_target_binds_and_sends(client: socket.socket) -> None:
    target = Address(*client.getsockname())
    plan = PortPlan.for_instance(0, out=[target])
    gcs = plan.endpoints[0]
    spec = EndpointSpec(gcs.name, ANY_LOOPBACK, gcs.targets, gcs.purpose)
    with UdpTransport([spec]) as t:
        out_link = LinkId(t.local_addresses()["gcs"], target)
        assert out_link in t.links()
        assert t.send(out_link, b"telemetry")
        assert client.recvfrom(100) == (b"telemetry", t.local_addresses()["gcs"])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("127.0.0.1:14550", Address("127.0.0.1", 14550)),
        (" localhost:1 ", Address("localhost", 1)),
        ("0.0.0.0:65535", Address("0.0.0.0", 65535)),
    ],
)
def test_parse_address(text: str, expected: Address) -> None:
    assert parse_address(text) == expected


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("14550", "not HOST:PORT"),
        (":14550", "not HOST:PORT"),
        ("host:", "not a number"),
        ("host:abc", "not a number"),
        ("host:0", "outside 1..65535"),
        ("host:70000", "outside 1..65535"),
    ],
)
def test_parse_address_refuses_with_a_reason(text: str, reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        parse_address(text)


def test_paced_scheduler_waiting_on_the_transport_answers_in_the_next_tick(
    client: socket.socket,
) -> None:
    with UdpTransport([EndpointSpec("gcs", ANY_LOOPBACK)]) as t:
        gcs = t.local_addresses()["gcs"]
        handled: list[int] = []

        def client_sends_at_30ms(t_us: int) -> None:
            if t_us == 30_000:
                client.sendto(b"COMMAND_LONG", gcs)

        def mavlink_io(t_us: int) -> None:
            for link, data in t.receive():
                handled.append(t_us)
                t.send(link, data + b" ACK")

        sched = Scheduler(
            [
                Task("mavlink_io", 50, mavlink_io, runs_on_io=True),
                Task("client", 1000, client_sends_at_30ms),
            ]
        )
        sched.run_paced(1.0, wait=t.wait, ticks=50)
        assert handled == [31_000], "handled before the next tick, not at the 50 Hz slot (40 ms)"
        assert client.recvfrom(100) == (b"COMMAND_LONG ACK", gcs)
