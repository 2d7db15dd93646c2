"""A loopback UDP impairment proxy: loss, bursts, duplication, reordering and delay, seeded.

Role: put a bad radio link between a ground station and hgar-fc on one machine (this kernel has
no netem, and tests run unprivileged in a private network namespace), for the e2e tests of lossy
links and for developers who want to see how QGroundControl, MAVSDK or a script copes
(docs/testing.md, "Lossy links: the impairment proxy"). It relays datagrams and never parses
MAVLink.

Two sockets. The *client side* socket is where ground stations write (``--listen``), or, with
``--client HOST:PORT``, the socket that sends to one fixed client (QGroundControl listening on
14550). The *vehicle side* socket sends to ``--vehicle HOST:PORT``, or is bound on
``--vehicle-side HOST:PORT`` and learns the vehicle from its first datagram (a vehicle started
with ``--out`` to it). A peer that is not fixed is the last address heard on that socket (one
client at a time).

Each direction ("up": client to vehicle, "down": vehicle to client) has its own ``Impairment``
and its own ``random.Random`` seeded from ``seed`` and the direction's name, and every datagram
draws the same six numbers whatever happens to it, so the k-th datagram of a direction meets the
same fate for a given seed, whatever the other direction carried. Fate of one datagram, in this
order:

1. burst loss (Gilbert-Elliott): in the good state a datagram starts a burst with probability
   ``burst`` and is lost; in a burst the burst ends with probability ``1 / burst_len`` (that
   datagram goes on to step 2), else it is lost too, so a burst loses ``burst_len`` datagrams on
   average (1 + a geometric count of mean ``burst_len - 1``);
2. otherwise it is lost with probability ``loss``;
3. otherwise it is sent twice with probability ``duplicate``;
4. each copy waits ``delay_s`` plus a uniform ``0 .. jitter_s``, and, with probability
   ``reorder``, ``reorder_s`` more, so later datagrams overtake it.

Delays are wall-clock (it is a network): against a lockstep vehicle a delay is worth more vehicle
time than it says. Counters per direction (``DirectionStats``) are printed by the command line
every ``--report-s`` and at exit.

Command line (Ctrl-C stops it)::

    python tools/impair.py --listen 127.0.0.1:14551 --vehicle 127.0.0.1:18570 \
        --loss 0.2 --duplicate 0.05 --reorder 0.1 --seed 1

then connect the client to udpout:127.0.0.1:14551. For QGroundControl, which listens on 14550::

    hgar-fc --no-default-targets --out 127.0.0.1:14560
    python tools/impair.py --vehicle-side 127.0.0.1:14560 --client 127.0.0.1:14550 --loss 0.2

A value ``UP,DOWN`` sets the two directions apart (``--loss 0,0.3`` loses only downlink).
"""

from __future__ import annotations

import argparse
import heapq
import random
import selectors
import socket
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hgar_fc.mavlink.transport import Address, parse_address

_MAX_DATAGRAM = 65535
ANY_LOOPBACK_PORT = Address("127.0.0.1", 0)
_IDLE_WAIT_S = 0.05


@dataclass(frozen=True)
class Impairment:
    """What one direction does to its datagrams (probabilities 0..1, times in wall seconds)."""

    loss: float = 0.0
    burst: float = 0.0
    """Probability that a datagram in the good state starts a burst of losses."""
    burst_len: float = 1.0
    """Mean number of datagrams lost in one burst (>= 1)."""
    duplicate: float = 0.0
    reorder: float = 0.0
    reorder_s: float = 0.02
    """Extra wait of a reordered datagram [s]."""
    delay_s: float = 0.0
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("loss", "burst", "duplicate", "reorder"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability 0..1, got {value}")
        for name in ("reorder_s", "delay_s", "jitter_s"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0 s")
        if not self.burst_len >= 1.0:
            raise ValueError(f"burst_len must be >= 1 datagram, got {self.burst_len}")


NO_IMPAIRMENT = Impairment()


@dataclass
class DirectionStats:
    """Datagrams of one direction (mutable counters)."""

    received: int = 0
    lost: int = 0
    """Lost at random (``loss``)."""
    burst_lost: int = 0
    duplicated: int = 0
    reordered: int = 0
    sent: int = 0
    no_peer: int = 0
    """Datagrams with nowhere to go yet (the other side not heard from)."""

    def line(self) -> str:
        return (
            f"in {self.received}, lost {self.lost} + burst {self.burst_lost}, "
            f"duplicated {self.duplicated}, reordered {self.reordered}, out {self.sent}"
            + (f", no peer {self.no_peer}" if self.no_peer else "")
        )


class Channel:
    """The fate of each datagram of one direction (no sockets: see the module docstring)."""

    def __init__(self, impairment: Impairment, seed: int, name: str) -> None:
        self.impairment = impairment
        self.stats = DirectionStats()
        self._rng = random.Random(f"{seed}:{name}")
        self._in_burst = False

    def fate(self) -> tuple[float, ...]:
        """Delays [s] of the copies to send of the next datagram: () lost, (d,) one, (d1, d2)
        duplicated."""
        imp = self.impairment
        st = self.stats
        st.received += 1
        r = self._rng.random
        r_burst, r_loss, r_dup = r(), r(), r()
        reorders = (r() < imp.reorder, r() < imp.reorder)
        jitter = r()
        if self._in_burst:
            if r_burst >= 1.0 / imp.burst_len:
                st.burst_lost += 1
                return ()
            self._in_burst = False  # this datagram is the first after the burst
        elif r_burst < imp.burst:
            self._in_burst = imp.burst_len > 1.0
            st.burst_lost += 1
            return ()
        if r_loss < imp.loss:
            st.lost += 1
            return ()
        copies = 2 if r_dup < imp.duplicate else 1
        st.duplicated += copies - 1
        base = imp.delay_s + jitter * imp.jitter_s
        delays = []
        for k in range(copies):
            if reorders[k]:
                st.reordered += 1
                delays.append(base + imp.reorder_s)
            else:
                delays.append(base)
        return tuple(delays)


@dataclass(slots=True)
class _Side:
    sock: socket.socket
    peer: Address | None
    fixed: bool


class ImpairmentProxy:
    """The relay: ``start()`` a thread (tests) or ``serve_forever()`` (command line); ``close()``.

    ``listen`` is the client-side bind address (port 0: ephemeral, see ``client_address``);
    ``client`` a fixed client to send to; ``vehicle`` the vehicle's address, or ``vehicle_side``
    a bind address where the vehicle's datagrams come in.
    """

    def __init__(
        self,
        *,
        listen: Address = ANY_LOOPBACK_PORT,
        vehicle: Address | None = None,
        vehicle_side: Address = ANY_LOOPBACK_PORT,
        client: Address | None = None,
        up: Impairment = NO_IMPAIRMENT,
        down: Impairment = NO_IMPAIRMENT,
        seed: int = 0,
    ) -> None:
        self.up = Channel(up, seed, "up")
        self.down = Channel(down, seed, "down")
        self._client = _Side(self._bind(listen), client, client is not None)
        self._vehicle = _Side(self._bind(vehicle_side), vehicle, vehicle is not None)
        self._selector = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._selector.register(self._client.sock, selectors.EVENT_READ, "up")
        self._selector.register(self._vehicle.sock, selectors.EVENT_READ, "down")
        self._selector.register(self._wake_r, selectors.EVENT_READ, None)
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._order = 0
        self._stop = False
        self._thread: threading.Thread | None = None

    @staticmethod
    def _bind(address: Address) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setblocking(False)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        sock.bind(address)
        return sock

    @property
    def client_address(self) -> Address:
        """Where clients write (the client-side socket)."""
        return Address(*self._client.sock.getsockname()[:2])

    @property
    def vehicle_side_address(self) -> Address:
        return Address(*self._vehicle.sock.getsockname()[:2])

    def start(self) -> ImpairmentProxy:
        self._thread = threading.Thread(target=self.serve_forever, name="impair", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        """Relay until ``close()`` (from another thread) or Ctrl-C."""
        while not self._stop:
            queue = self._queue
            timeout = _IDLE_WAIT_S
            if queue:
                timeout = min(timeout, max(0.0, queue[0][0] - time.monotonic()))
            for key, _ in self._selector.select(timeout):
                if key.data is None:
                    self._drain(self._wake_r)
                else:
                    self._read(key.data)
            now = time.monotonic()
            while queue and queue[0][0] <= now:
                _, _, direction, data = heapq.heappop(queue)
                self._send(direction, data)

    @staticmethod
    def _drain(sock: socket.socket) -> None:
        try:
            while sock.recv(4096):
                pass
        except BlockingIOError:
            pass

    def _read(self, direction: str) -> None:
        side = self._client if direction == "up" else self._vehicle
        channel = self.up if direction == "up" else self.down
        while True:
            try:
                data, addr = side.sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue  # ICMP errors of an earlier send: nothing to relay
            if not side.fixed:
                side.peer = Address(*addr[:2])
            now = time.monotonic()
            for delay in channel.fate():
                if delay == 0.0 and not self._queue:
                    self._send(direction, data)
                else:
                    self._order += 1
                    heapq.heappush(self._queue, (now + delay, self._order, direction, data))

    def _send(self, direction: str, data: bytes) -> None:
        # Up leaves by the vehicle-side socket to the vehicle, down by the client side.
        if direction == "up":
            out, channel = self._vehicle, self.up
        else:
            out, channel = self._client, self.down
        if out.peer is None:
            channel.stats.no_peer += 1
            return
        try:
            out.sock.sendto(data, out.peer)
            channel.stats.sent += 1
        except OSError:
            channel.stats.no_peer += 1

    def close(self) -> None:
        """Stop the relay and close the sockets (idempotent)."""
        if self._stop:
            return
        self._stop = True
        try:
            self._wake_w.send(b"x")
        except OSError:
            pass
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._selector.close()
        for sock in (self._client.sock, self._vehicle.sock, self._wake_r, self._wake_w):
            sock.close()

    def report(self) -> str:
        return f"up: {self.up.stats.line()}; down: {self.down.stats.line()}"

    def __enter__(self) -> ImpairmentProxy:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r} is not VALUE or UP,DOWN")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    return (values[0], values[-1])


def _address(text: str) -> Address:
    try:
        return parse_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="impair", description=__doc__.splitlines()[0], epilog="VALUE or UP,DOWN per option"
    )
    parser.add_argument("--listen", type=_address, default=ANY_LOOPBACK_PORT)
    parser.add_argument("--client", type=_address, help="fixed client (QGC: 127.0.0.1:14550)")
    parser.add_argument("--vehicle", type=_address, help="the vehicle's address")
    parser.add_argument(
        "--vehicle-side",
        type=_address,
        default=ANY_LOOPBACK_PORT,
        help="bind for the vehicle",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--report-s", type=float, default=5.0, help="counters every S s (0: off)")
    for f in fields(Impairment):
        parser.add_argument(
            "--" + f.name.replace("_", "-"), type=_pair, default=(f.default, f.default)
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.vehicle is None and args.vehicle_side.port == 0:
        parser.error("give --vehicle HOST:PORT, or --vehicle-side HOST:PORT for it to write to")
    try:
        up, down = (
            Impairment(**{f.name: getattr(args, f.name)[i] for f in fields(Impairment)})
            for i in (0, 1)
        )
        proxy = ImpairmentProxy(
            listen=args.listen,
            vehicle=args.vehicle,
            vehicle_side=args.vehicle_side,
            client=args.client,
            up=up,
            down=down,
            seed=args.seed,
        )
    except (ValueError, OSError) as exc:
        parser.error(str(exc))
    print(
        f"impair: clients -> {proxy.client_address}, vehicle side {proxy.vehicle_side_address}"
        f" -> {args.vehicle or 'learned'}; up {up}; down {down}",
        flush=True,
    )
    proxy.start()
    try:
        while True:
            time.sleep(args.report_s if args.report_s > 0 else 3600.0)
            if args.report_s > 0:
                print(f"impair: {proxy.report()}", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        proxy.close()
        print(f"impair: {proxy.report()}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
