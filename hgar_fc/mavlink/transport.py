"""Non-blocking UDP transport: the vehicle's sockets, its links, and the PX4-SITL port plan.

Role: moves datagrams between the MAVLink endpoint (sans-IO bytes) and the network, and nothing
more: it does not parse MAVLink. It implements docs/mavlink.md section 2 (links and ports); no
docs/model.md
equation. Sockets live here and in the scheduler only (docs/architecture.md 5). IPv4 only.

Links. A link is (local socket, remote address). Configured targets are links from the start;
every new peer that writes to one of our sockets becomes a link, and its replies go back to its
address from the socket it used (so each client gets its own streams). Learned links are capped
(``MAX_LEARNED_LINKS``), so restarted clients on new ephemeral ports do not accumulate;
configured targets are never forgotten. The table is fair to ground stations (docs/mavlink.md 2,
"Link table"): a link the endpoint saw carry GCS traffic (``protect``: commands, parameter or
mission transfers, stream requests) is never pushed out by a newcomer while it was heard within
``GCS_LINK_HOLD_S``. When the table is full, a newcomer takes the place of the least recently
heard unprotected link; when every link is protected, of the least recently heard protected one
silent for longer than the hold; otherwise the newcomer is not learned (counted in
``refused_peers``). Forgotten links are handed to the caller at once (``take_forgotten``).

Port plan (PX4 SITL convention, ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink and rcS), for
``--instance N``:

  =========  ===================  ===========================================  ===============
  endpoint   bound on (local)     sends to                                     used by
  =========  ===================  ===========================================  ===============
  gcs        127.0.0.1:18570+N    127.0.0.1:14550 (the same for every N)       QGroundControl
  api        127.0.0.1:14580+N    127.0.0.1:14540+N for N <= 9, 14549 above    MAVSDK, scripts
  =========  ===================  ===========================================  ===============

and sysid = 1 + N (rcS: ``param set MAV_SYS_ID $((px4_instance+1))``). All vehicles share the GCS
port 14550; QGC tells them apart by sysid. PX4 clamps the API port at 14549 from instance 10 on so
that 14540 + N never reaches QGC's 14550; we do the same. Instances 0..254 (sysid 1..255).

``--no-default-targets`` (``default_targets=False``) leaves out the two default targets, 14550 and
14540+N: the vehicle then sends only to ``--out`` targets and to peers that wrote to it first, so
a QGroundControl or MAVSDK open on the same machine never sees it (test vehicles, CI).

``--out HOST:PORT`` adds a target: on a loopback host it is sent from the GCS socket; on any other
host from an extra socket bound on 0.0.0.0 with an ephemeral port (a loopback-bound socket cannot
reach another host, and naming a remote host is the user's opt-in). ``--listen HOST:PORT`` binds
an extra socket with no targets; ``0.0.0.0`` exposes it on every interface (opt-in).

Errors. Sending never raises: ECONNREFUSED on loopback when nobody listens is normal, and every
OS error is counted and ignored. Binding fails with ``TransportError`` naming the endpoint, the
address and a hint. Only this module and the scheduler read the wall clock.
"""

from __future__ import annotations

import ipaddress
import math
import select
import socket
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from hgar_fc.typed_kernel import find_typed_kernel

LOOPBACK_HOST = "127.0.0.1"
WILDCARD_HOST = "0.0.0.0"

GCS_LOCAL_PORT_BASE = 18570
"""PX4 ``udp_gcs_port_local``: the vehicle's GCS socket is bound on this + N."""
GCS_REMOTE_PORT = 14550
"""QGroundControl's autoconnect port; PX4's default remote port, shared by every instance."""
API_LOCAL_PORT_BASE = 14580
"""PX4 ``udp_offboard_port_local``: the API/offboard socket is bound on this + N."""
API_REMOTE_PORT_BASE = 14540
"""PX4 ``udp_offboard_port_remote``: MAVSDK's default ``udpin://:14540``, sent to at this + N."""
API_REMOTE_PORT_CLAMP = 14549
"""PX4 uses this API port for every instance from ``API_CLAMP_FROM_INSTANCE`` on."""
API_CLAMP_FROM_INSTANCE = 10
MAX_INSTANCE = 254
"""sysid = 1 + N must fit MAVLink's 1..255."""

MAX_LEARNED_LINKS = 32
"""Peers that wrote to us and are remembered; beyond it the least recently heard is dropped."""
RX_BUFFER_BYTES = 4 << 20
"""Socket receive buffer asked for (the kernel caps it at net.core.rmem_max): a burst of
thousands of commands per second waits there for the next tick instead of being dropped."""
PROC_NET_UDP = "/proc/net/udp"
"""Linux: per-socket counters, the last column being datagrams the kernel dropped."""
GCS_LINK_HOLD_S = 10.0
"""A protected link heard within this wall time [s] is never forgotten for a newcomer (ten GCS
heartbeat periods: an idle QGroundControl is heard every second)."""
MAX_DATAGRAMS_PER_SOCKET = 512
"""Per socket and ``receive()`` call, so that a flooding peer cannot starve the loop."""
LOCKSTEP_POLL_GAP_S = 100e-6
"""``receive_due``: the shortest wall time between two readiness polls of a lockstep run. A
lockstep tick takes a few microseconds of wall time, so a poll per tick would be one syscall per
few microseconds for datagrams that come at most every few hundred; data a ``wait`` saw, or that
came after the gap, is read at the next tick as before. Vehicle time is not involved: what a
client receives per vehicle second does not change."""
_RECV_BUFFER_BYTES = 65535
_FD_SETSIZE = 1024


def recv_batch(
    sock: socket.socket, view: memoryview, limit: int
) -> tuple[list[tuple[tuple[str, int], bytes]], int]:
    """The datagrams waiting on the non-blocking ``sock``: ((host, port), bytes) in arrival
    order, and how many receive errors were met; at most ``limit`` tries, each one
    ``recvfrom_into`` (into ``view``) that gives one datagram (an empty one is left out) or one
    error (counted, as ECONNREFUSED from an earlier send is), until the socket is empty.

    The specification: on the compiled path ``udp_typed.recv_batch`` replaces it, with the same
    result from one ``recvmmsg(2)`` per 32 datagrams and one address tuple per peer
    (docs/performance.md 2.1)."""
    out: list[tuple[tuple[str, int], bytes]] = []
    errors = 0
    recvfrom_into = sock.recvfrom_into
    for _ in range(limit):
        try:
            n, addr = recvfrom_into(view)
        except BlockingIOError:
            break
        except OSError:
            errors += 1
            continue
        if n:
            out.append((addr, bytes(view[:n])))
    return out, errors


_udp_typed = find_typed_kernel("hgar_fc.mavlink.udp_typed")
_recv_batch = recv_batch if _udp_typed is None else _udp_typed.recv_batch
"""What ``UdpTransport.receive`` reads with: the spec, or its typed kernel (compiled path)."""


def size_udp_receive_buffer(sock: object, nbytes: int) -> bool:
    """Ask for an ``nbytes`` receive buffer on ``sock`` if it is a UDP socket (the kernel caps
    it at net.core.rmem_max); False, and nothing changed, for anything else or on an OS error
    (the default buffer then only loses data sooner). Clients use it
    (``mavutil_setup.enlarge_receive_buffer``); this module is where sockets are set up."""
    if not isinstance(sock, socket.socket) or sock.type != socket.SOCK_DGRAM:
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, nbytes)
    except OSError:
        return False
    return True


class TransportError(OSError):
    """A socket could not be set up; the message names the endpoint, address and a hint."""


class Address(NamedTuple):
    """An IPv4 host and UDP port; a tuple, so it goes to the socket API unchanged."""

    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.host}:{self.port}"


def parse_address(text: str) -> Address:
    """Parse ``HOST:PORT`` (port 1..65535); raises ValueError with the reason (argparse-ready)."""
    host, sep, port_text = text.strip().rpartition(":")
    if not sep or not host:
        raise ValueError(f"{text!r} is not HOST:PORT (for example 127.0.0.1:14550)")
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"{text!r}: port {port_text!r} is not a number") from None
    if not 1 <= port <= 65535:
        raise ValueError(f"{text!r}: port {port} is outside 1..65535")
    return Address(host, port)


def is_loopback_host(host: str) -> bool:
    """True for ``localhost`` and 127.0.0.0/8 literals (no name lookup: plans are pure data)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class LinkId(NamedTuple):
    """One conversation: our socket's bound address and the peer's address.

    A tuple, like ``Address``, so that its hash is computed in C: the receive path looks a
    link up several times per datagram (docs/performance.md 2.1), and a dataclass's generated
    ``__hash__`` is a Python call each time."""

    local: Address
    remote: Address

    def __str__(self) -> str:
        return f"{self.local} <-> {self.remote}"


@dataclass(frozen=True, slots=True)
class EndpointSpec:
    """A socket to bind and the targets it sends to from the start."""

    name: str
    bind: Address
    """Local address; port 0 picks an ephemeral port."""
    targets: tuple[Address, ...] = ()
    purpose: str = ""
    """Who is expected on the other side, for the start-up lines."""


@dataclass(frozen=True, slots=True)
class PortPlan:
    """Endpoints and sysid of one vehicle instance (see the module docstring for the offsets)."""

    instance: int
    sysid: int
    endpoints: tuple[EndpointSpec, ...]

    @classmethod
    def for_instance(
        cls,
        instance: int = 0,
        *,
        out: Iterable[Address] = (),
        listen: Iterable[Address] = (),
        host: str = LOOPBACK_HOST,
        default_targets: bool = True,
    ) -> PortPlan:
        """The PX4-SITL plan for ``--instance N``, plus ``--out`` targets and ``--listen``;
        ``default_targets=False`` drops the 14550 and 14540+N targets (``--no-default-targets``)."""
        if isinstance(instance, bool) or not isinstance(instance, int):
            raise ValueError(f"instance must be an integer, got {instance!r}")
        if not 0 <= instance <= MAX_INSTANCE:
            raise ValueError(f"instance {instance} is outside 0..{MAX_INSTANCE} (sysid = 1 + N)")
        api_remote = (
            API_REMOTE_PORT_BASE + instance
            if instance < API_CLAMP_FROM_INSTANCE
            else API_REMOTE_PORT_CLAMP
        )
        out = tuple(out)
        local_out = tuple(a for a in out if is_loopback_host(a.host))
        remote_out = tuple(a for a in out if not is_loopback_host(a.host))
        if default_targets:
            gcs_default = (Address(LOOPBACK_HOST, GCS_REMOTE_PORT),)
            api_default = (Address(LOOPBACK_HOST, api_remote),)
            gcs_purpose = "QGroundControl autoconnect" + (" and --out targets" if local_out else "")
            api_purpose = "MAVSDK / offboard API"
        else:
            gcs_default = api_default = ()
            gcs_purpose = ("--out targets; " if local_out else "") + "--no-default-targets"
            api_purpose = "--no-default-targets"
        endpoints = [
            EndpointSpec(
                "gcs",
                Address(host, GCS_LOCAL_PORT_BASE + instance),
                (*gcs_default, *local_out),
                gcs_purpose,
            ),
            EndpointSpec(
                "api", Address(host, API_LOCAL_PORT_BASE + instance), api_default, api_purpose
            ),
        ]
        endpoints += [
            EndpointSpec(f"out{i}", Address(WILDCARD_HOST, 0), (a,), "--out to another host")
            for i, a in enumerate(remote_out, 1)
        ]
        endpoints += [
            EndpointSpec(f"listen{i}", a, (), "--listen: any peer that writes becomes a link")
            for i, a in enumerate(listen, 1)
        ]
        binds = [e.bind for e in endpoints if e.bind.port != 0]
        clashes = sorted({str(b) for b in binds if binds.count(b) > 1})
        if clashes:
            raise ValueError(f"two endpoints would bind the same address: {', '.join(clashes)}")
        return cls(instance=instance, sysid=1 + instance, endpoints=tuple(endpoints))

    def can_bind(self) -> bool:
        """True when every fixed local address of the plan is free to bind right now: a probe
        (another process may still take one before the vehicle binds it), used to pick an
        unused instance number."""
        for spec in self.endpoints:
            if spec.bind.port == 0:
                continue
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
                try:
                    sock.bind(spec.bind)
                except OSError:
                    return False
        return True


@dataclass(frozen=True, slots=True)
class TransportCounters:
    """Traffic and error counts since the transport was opened."""

    datagrams_in: int
    bytes_in: int
    datagrams_out: int
    bytes_out: int
    send_errors: int
    """Sends refused by the OS (no listener, unreachable, buffer full, unknown link)."""
    recv_errors: int
    links: int
    forgotten_links: int
    """Learned links dropped to stay within MAX_LEARNED_LINKS."""
    refused_peers: int = 0
    """Datagrams of new peers not learned: the table was full of protected links."""


@dataclass(slots=True)
class _Endpoint:
    spec: EndpointSpec
    sock: socket.socket
    local: Address
    targets: tuple[Address, ...]
    peers: dict[tuple[str, int], LinkId] = field(default_factory=dict)


def _resolve(host: str, port: int, what: str) -> Address:
    try:
        info = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)
    except (OSError, UnicodeError) as exc:
        raise TransportError(f"{what}: cannot resolve host {host!r}: {exc}") from None
    ip, resolved_port = info[0][4][:2]
    return Address(ip, resolved_port)


class UdpTransport:
    """Non-blocking UDP sockets for a set of endpoints, with per-peer links."""

    def __init__(
        self,
        endpoints: Sequence[EndpointSpec],
        *,
        max_learned_links: int = MAX_LEARNED_LINKS,
        clock_s: Callable[[], float] = time.monotonic,
    ) -> None:
        """``clock_s``: the monotonic clock of the protection hold [s] (injectable for tests)."""
        if max_learned_links < 0:
            raise ValueError(f"max_learned_links must be >= 0, got {max_learned_links}")
        self._max_learned = max_learned_links
        self._clock_s = clock_s
        self._protected: dict[LinkId, float] = {}
        """Learned links that carried GCS traffic -> wall time last heard [s]."""
        self._forgotten_links: list[LinkId] = []
        self._refused = 0
        self._endpoints: list[_Endpoint] = []
        self._sock_by_local: dict[tuple[str, int], socket.socket] = {}
        self._links: dict[LinkId, None] = {}
        self._learned: dict[LinkId, int] = {}
        self._heard_seq = 0
        self._buf = bytearray(_RECV_BUFFER_BYTES)
        self._view = memoryview(self._buf)
        # The self-pipe (socketpair) that ends a wait at once: ``wake()`` writes it, and so does
        # the C-level signal handler once ``wakeup_fd`` is given to ``signal.set_wakeup_fd``.
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self.woken = False
        """The last ``wait`` ended because of ``wake()`` or a signal."""
        self._closed = False
        self._datagrams_in = 0
        self._bytes_in = 0
        self._datagrams_out = 0
        self._bytes_out = 0
        self._send_errors = 0
        self._recv_errors = 0
        self._forgotten = 0
        try:
            for spec in endpoints:
                self._open(spec)
        except BaseException:
            self.close()
            raise
        self._wake_fd = self._wake_r.fileno()
        self._ep_of_fd = {ep.sock.fileno(): ep for ep in self._endpoints}
        self._wait_ready = readiness_wait([self._wake_fd, *self._ep_of_fd])
        # The zero-timeout readiness poll of every receive: epoll where there is one (a third of
        # select()'s cost, and its millisecond rounding does not matter at timeout 0), over the
        # endpoint sockets only (``wait`` drains the wake-up pipe).
        self._poller: select.epoll | None = None
        if hasattr(select, "epoll"):
            self._poller = select.epoll()
            for fd in self._ep_of_fd:
                self._poller.register(fd, select.EPOLLIN)
        self._last_poll_ns = 0
        self._seen_ready = False

    def _open(self, spec: EndpointSpec) -> None:
        what = f"endpoint {spec.name!r}"
        bind = _resolve(spec.bind.host, spec.bind.port, what)
        targets = [_resolve(t.host, t.port, f"{what} target {t}") for t in spec.targets]
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setblocking(False)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RX_BUFFER_BYTES)
            sock.bind(bind)
        except OSError as exc:
            sock.close()
            hint = " (another vehicle on this instance? try --instance N)"
            raise TransportError(
                f"{what}: cannot bind udp {bind}: {exc.strerror or exc}{hint}"
            ) from None
        local = Address(*sock.getsockname()[:2])
        ep = _Endpoint(spec, sock, local, tuple(dict.fromkeys(targets)))
        self._endpoints.append(ep)
        self._sock_by_local[local] = sock
        for target in ep.targets:
            link = LinkId(local, target)
            ep.peers[target] = link
            self._links[link] = None

    def links(self) -> tuple[LinkId, ...]:
        """Known links: configured targets first, then peers in the order they first wrote."""
        return tuple(self._links)

    def local_addresses(self) -> dict[str, Address]:
        """Bound address of each endpoint by name (ephemeral ports resolved)."""
        return {ep.spec.name: ep.local for ep in self._endpoints}

    def endpoints_description(self) -> list[str]:
        """One line per endpoint for the start-up banner."""
        lines = []
        for ep in self._endpoints:
            targets = [str(t) for t in ep.targets]
            sends = f", sending to {', '.join(targets)}" if targets else ", replies to its peers"
            purpose = f" ({ep.spec.purpose})" if ep.spec.purpose else ""
            lines.append(f"{ep.spec.name}: udp {ep.local}{sends}{purpose}")
        return lines

    def receive(self) -> list[tuple[LinkId, bytes]]:
        """Every datagram waiting on every socket, with its link; never blocks, never raises."""
        out: list[tuple[LinkId, bytes]] = []
        if self._closed:
            return out
        view = self._view
        learned = self._learned
        protected = self._protected
        now_s = self._clock_s() if protected else 0.0
        self._last_poll_ns = time.perf_counter_ns()
        self._seen_ready = False
        # One readiness poll is cheaper than a failing recvfrom (an exception) on every socket.
        if self._poller is not None:
            ep_of_fd = self._ep_of_fd
            ready = [ep_of_fd[fd] for fd, _ in self._poller.poll(0)]
        else:  # the wake-up pipe has no endpoint: ``wait`` drains it
            ep_of_fd = self._ep_of_fd
            ready = [ep_of_fd[fd] for fd in self._wait_ready(0.0) if fd in ep_of_fd]
        append = out.append
        for ep in ready:
            got, errors = _recv_batch(ep.sock, view, MAX_DATAGRAMS_PER_SOCKET)
            if errors:
                self._recv_errors += errors
            peers = ep.peers
            last_addr: object = None
            link: LinkId | None = None
            known = False
            # A run of one peer's datagrams (a flood's) is looked up once: the links are only
            # learned, forgotten or protected when the address changes (a peer refused a place
            # tries again with each datagram, as before).
            for addr, data in got:
                if link is None or addr != last_addr:
                    last_addr = addr
                    link = peers.get(addr)
                    if link is None:
                        link = self._learn(ep, addr)
                    known = link in learned
                    if known and link in protected:
                        protected[link] = now_s
                if link is None:
                    continue
                if known:
                    self._heard_seq += 1
                    learned[link] = self._heard_seq
                self._datagrams_in += 1
                self._bytes_in += len(data)
                append((link, data))
        return out

    def receive_due(self, gap_s: float = LOCKSTEP_POLL_GAP_S) -> list[tuple[LinkId, bytes]]:
        """``receive()`` when data can be there: a ``wait`` saw it, or ``gap_s`` of wall time
        passed since the last poll; otherwise nothing, without a syscall (lockstep's per-tick
        receive)."""
        if not self._seen_ready and time.perf_counter_ns() - self._last_poll_ns < gap_s * 1e9:
            return []
        return self.receive()

    def _learn(self, ep: _Endpoint, addr: tuple[str, int]) -> LinkId | None:
        if self._max_learned == 0:
            return None
        if len(self._learned) >= self._max_learned:
            stale = self._evictable()
            if stale is None:
                self._refused += 1
                return None
            self.forget(stale)
        link = LinkId(ep.local, Address(*addr[:2]))
        ep.peers[link.remote] = link
        self._links[link] = None
        self._learned[link] = self._heard_seq
        return link

    def _evictable(self) -> LinkId | None:
        """The link a newcomer may replace (module docstring), or None."""
        learned = self._learned
        protected = self._protected
        plain = [link for link in learned if link not in protected]
        if plain:
            return min(plain, key=learned.__getitem__)
        if not protected:
            return None
        quiet = min(protected, key=protected.__getitem__)
        if self._clock_s() - protected[quiet] > GCS_LINK_HOLD_S:
            return quiet
        return None

    def protect(self, link: LinkId) -> None:
        """``link`` carries GCS traffic: keep it against newcomers while it is heard."""
        if link in self._learned:
            self._protected[link] = self._clock_s()

    def forget(self, link: LinkId) -> None:
        """Drop a learned link (configured targets stay); the caller hears of it in
        ``take_forgotten``."""
        if self._learned.pop(link, None) is None:
            return
        self._protected.pop(link, None)
        self._links.pop(link, None)
        for ep in self._endpoints:
            if ep.local == link.local:
                ep.peers.pop(link.remote, None)
        self._forgotten += 1
        self._forgotten_links.append(link)

    def take_forgotten(self) -> list[LinkId]:
        """Links forgotten since the last call (empty, cheaply, when none)."""
        if not self._forgotten_links:
            return []
        out, self._forgotten_links = self._forgotten_links, []
        return out

    def send(self, link: LinkId, data: bytes) -> bool:
        """Send one datagram on a link; False (and counted) on any error, never raises."""
        sock = self._sock_by_local.get(link.local)
        if sock is None or self._closed:
            self._send_errors += 1
            return False
        try:
            sock.sendto(data, link.remote)
        except (OSError, TypeError, ValueError):
            self._send_errors += 1
            return False
        self._datagrams_out += 1
        self._bytes_out += len(data)
        return True

    def wait(self, timeout_s: float) -> bool:
        """Block up to ``timeout_s`` until a socket is readable (True) or ``wake()`` or a signal
        ends the wait (False, ``woken`` set); False on timeout."""
        self.woken = False
        if self._closed:
            if timeout_s > 0.0:
                time.sleep(timeout_s)
            return False
        ready = self._wait_ready(timeout_s if timeout_s > 0.0 else 0.0)
        if not ready:
            return False
        data = False
        for fd in ready:
            if fd == self._wake_fd:
                self._drain_wakeups()
            else:
                data = True
        if data:
            self._seen_ready = True
        return data

    @property
    def wakeup_fd(self) -> int:
        """File descriptor for ``signal.set_wakeup_fd``: a signal then ends ``wait`` at once."""
        return self._wake_w.fileno()

    def wake(self) -> None:
        """End the current (or the next) ``wait`` at once; safe from a signal handler and from
        another thread."""
        try:
            self._wake_w.send(b"\0")
        except OSError:  # full (a wake-up is pending anyway) or closed
            pass

    def _drain_wakeups(self) -> None:
        self.woken = True
        try:
            while self._wake_r.recv(256):
                pass
        except OSError:
            pass

    def receive_buffer_bytes(self) -> int:
        """The smallest receive buffer the kernel granted an endpoint socket [bytes]."""
        return min(
            (ep.sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) for ep in self._endpoints),
            default=0,
        )

    def kernel_drops(self) -> int | None:
        """Datagrams the kernel dropped on our sockets (receive buffer full), from
        /proc/net/udp; None where that is not available. Read at exit, not in the hot loop."""
        if self._closed:
            return getattr(self, "_final_drops", None)
        ports = {ep.local.port for ep in self._endpoints}
        try:
            with open(PROC_NET_UDP) as f:
                lines = f.read().splitlines()[1:]
        except OSError:
            return None
        drops = 0
        for line in lines:
            cols = line.split()
            if len(cols) >= 13 and int(cols[1].rsplit(":", 1)[1], 16) in ports:
                drops += int(cols[-1])
        return drops

    def counters(self) -> TransportCounters:
        return TransportCounters(
            datagrams_in=self._datagrams_in,
            bytes_in=self._bytes_in,
            datagrams_out=self._datagrams_out,
            bytes_out=self._bytes_out,
            send_errors=self._send_errors,
            recv_errors=self._recv_errors,
            links=len(self._links),
            forgotten_links=self._forgotten,
            refused_peers=self._refused,
        )

    def close(self) -> None:
        """Close every socket; later calls to any method are harmless no-ops."""
        if self._closed:
            return
        self._final_drops = self.kernel_drops()  # the sockets' counters vanish with them
        self._closed = True
        poller = getattr(self, "_poller", None)
        if poller is not None:
            poller.close()
        for ep in self._endpoints:
            ep.sock.close()
        self._wake_r.close()
        self._wake_w.close()

    def __enter__(self) -> UdpTransport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ReadinessGroup:
    """One readiness wait over the sockets of several transports (a swarm's paced runner).

    ``wait(timeout_s)`` blocks until a socket of any member is readable, or a member's ``wake()``
    or a signal on its ``wakeup_fd`` ends it, and returns the indices of the members with data
    (each such transport's next ``receive_due`` then polls); an empty list after the timeout or a
    wake-up. One system call for the whole group (``readiness_wait``).
    """

    def __init__(self, transports: Sequence[UdpTransport]) -> None:
        self._members = tuple(transports)
        self._member_of: dict[int, int] = {}
        """File descriptor -> member index; -1 - index for a member's wake-up pipe."""
        for i, t in enumerate(self._members):
            for ep in t._endpoints:
                self._member_of[ep.sock.fileno()] = i
            self._member_of[t._wake_fd] = -1 - i
        self._wait_ready = readiness_wait(list(self._member_of))

    def wait(self, timeout_s: float) -> list[int]:
        fds = self._wait_ready(timeout_s if timeout_s > 0.0 else 0.0)
        if not fds:
            return []
        member_of = self._member_of
        ready: set[int] = set()
        for fd in fds:
            i = member_of[fd]
            if i < 0:
                self._members[-1 - i]._drain_wakeups()
            else:
                ready.add(i)
        for i in ready:
            self._members[i]._seen_ready = True
        return sorted(ready)

    def close(self) -> None:
        """Nothing to release (the members own their sockets); kept for symmetry."""


def readiness_wait(fds: Sequence[int]) -> Callable[[float], list[int]]:
    """``wait(timeout_s)``: block up to ``timeout_s`` [s] until one of ``fds`` is readable; the
    readable ones (empty on timeout).

    select(2) itself, not the ``selectors`` module, whose Python layer (keys, events, maps per
    call) cost more than the system call in every paced tick (docs/performance.md 5): select()
    takes a timeval, so a sub-millisecond wait reaches the kernel whole, where poll and epoll
    round it up to a whole millisecond. File descriptors beyond select()'s FD_SETSIZE fall back
    to poll(), rounding up.
    """
    fd_list = list(fds)
    if all(fd < _FD_SETSIZE for fd in fd_list):
        sel = select.select
        empty: list[int] = []

        def wait(timeout_s: float) -> list[int]:
            return sel(fd_list, empty, empty, timeout_s)[0]

        return wait
    poller = select.poll()
    for fd in fd_list:
        poller.register(fd, select.POLLIN)
    poll = poller.poll

    def wait_poll(timeout_s: float) -> list[int]:
        return [fd for fd, _ in poll(math.ceil(timeout_s * 1000.0))]

    return wait_poll
