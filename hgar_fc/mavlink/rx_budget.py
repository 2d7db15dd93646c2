"""Per-tick receive budget, shared fairly between links (docs/mavlink.md 2, "Load").

Role: bounds the vehicle work that received traffic may take in one tick, the way an
autopilot's MAVLink receiver takes a bounded number of messages per loop, so that a peer
flooding the vehicle cannot make the loop miss its ticks nor starve the other links. Work waits
in a bounded queue per link (datagrams as they arrived, then the frames cut out of a datagram
that need handling, ahead of that link's later datagrams); each tick (one ``t_us``) serves items
costing at most ``budget`` units, one item per link in turn (round robin): a link with one
command queued is served within the first ``number of links`` items of a tick, however much a
flooding link has queued. The turn carries over from tick to tick, so a link served last in one
tick is not served first in the next. Within a link, items keep their order.

What does not fit waits for the next tick (``deferred``: items served in a later tick than the
one they arrived in); a datagram that finds its link's queue full is dropped (``dropped``). The
budget is a count of work units (the caller's ``cost`` of each item), a proxy for vehicle work,
never a wall-clock measure: the same traffic in the same vehicle time is served the same way at
any speed and on any machine.
No units beyond ``t_us`` (the tick's simulation time, us); no docs/model.md equation.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class BudgetCounters:
    """What the budget did since start (mutable)."""

    served: int = 0
    """Items handed out."""
    deferred: int = 0
    """Items served in a later tick than the one they arrived in (each counted once)."""
    dropped: int = 0
    """Items refused because their link's queue was full."""


class FairQueue(Generic[T]):
    """Bounded per-link FIFO queues served round robin within a per-tick budget of work."""

    def __init__(self, budget: int, queue_max: int, bytes_max: int | None = None) -> None:
        """``budget``: work units served per tick (>= 1); ``queue_max``: items ``push`` may
        queue per link, ``bytes_max`` (None: no limit): their summed ``size`` per link."""
        if budget < 1 or queue_max < 1 or (bytes_max is not None and bytes_max < 1):
            raise ValueError(f"budget {budget}, queue_max {queue_max}, bytes_max {bytes_max}")
        self.budget = budget
        self.queue_max = queue_max
        self.bytes_max = bytes_max
        self._bytes: dict[Hashable, int] = {}
        self.counters = BudgetCounters()
        self._queues: dict[Hashable, deque[tuple[int, T]]] = {}
        self._turn: deque[Hashable] = deque()
        """Links with queued items, the next to be served first."""
        self._tick_us: int | None = None
        self._left = budget
        self._queued = 0

    def __len__(self) -> int:
        """Items waiting, all links together."""
        return self._queued

    def _queue(self, key: Hashable) -> deque[tuple[int, T]]:
        q = self._queues.get(key)
        if q is None:
            q = self._queues[key] = deque()
            self._turn.append(key)
        return q

    def push(self, key: Hashable, item: T, t_us: int, size: int = 0) -> bool:
        """Queue ``item`` (of ``size`` bytes) last on ``key``'s queue at ``t_us``; False
        (counted) when the queue holds ``queue_max`` items or would exceed ``bytes_max``."""
        return self.push_all(key, (item,), (size,), t_us) == 1

    def push_all(self, key: Hashable, items: Sequence[T], sizes: Sequence[int], t_us: int) -> int:
        """``push`` each of ``items`` (``sizes[i]`` bytes each) in order; how many were queued.
        One call for a run of one link's datagrams (a flood's): once the queue holds
        ``queue_max`` items the rest are counted dropped at once. An empty queue takes its
        first item whatever its size (so a datagram above ``bytes_max`` is not refused
        forever)."""
        q = self._queues.get(key)
        held = start = self._bytes.get(key, 0)
        bytes_max, queue_max = self.bytes_max, self.queue_max
        n = 0 if q is None else len(q)
        queued = 0
        for item, size in zip(items, sizes, strict=True):
            if n:
                if n >= queue_max:
                    break
                if bytes_max is not None and held + size > bytes_max:
                    continue  # this one does not fit; a smaller one after it may
            if q is None:
                q = self._queue(key)
            q.append((t_us, item))
            held += size
            n += 1
            queued += 1
        if held != start:
            self._bytes[key] = held
        self._queued += queued
        self.counters.dropped += len(items) - queued
        return queued

    def release(self, key: Hashable, size: int) -> None:
        """``size`` bytes of ``key``'s pushed items were served: room for as many."""
        held = self._bytes.get(key, 0) - size
        if held > 0:
            self._bytes[key] = held
        else:
            self._bytes.pop(key, None)

    def push_front(self, key: Hashable, items: list[T], t_us: int) -> None:
        """Queue ``items`` (in order) ahead of ``key``'s other items, outside the bound: the
        parts of an item just served (a datagram's frames), arrived at ``t_us``."""
        if items:
            self._queue(key).extendleft((t_us, item) for item in reversed(items))
            self._queued += len(items)

    def serve(self, t_us: int, cost: Callable[[T], int]) -> Iterator[tuple[Hashable, T]]:
        """Items to handle now, (key, item), round robin, while the budget of the tick at
        ``t_us`` lasts; each costs ``cost(item)`` units (the last one served may overdraw, and
        the overdraft is not carried). Stop consuming early and the rest stays queued; items
        ``push_front`` adds meanwhile are served in the same turn order."""
        if t_us != self._tick_us:
            self._tick_us = t_us
            self._left = self.budget
        queues, turn, counters = self._queues, self._turn, self.counters
        while self._left > 0 and turn:
            key = turn.popleft()
            q = queues[key]
            queued_us, item = q.popleft()
            if q:
                turn.append(key)
            else:
                del queues[key]
            self._queued -= 1
            self._left -= cost(item)
            counters.served += 1
            if queued_us != t_us:
                counters.deferred += 1
            yield key, item

    def take_all(self, key: Hashable) -> list[T]:
        """Remove and return ``key``'s queued items, oldest first, outside the budget."""
        q = self._queues.pop(key, None)
        self._bytes.pop(key, None)
        if not q:
            return []
        self._turn.remove(key)
        self._queued -= len(q)
        return [item for _, item in q]

    def forget(self, key: Hashable) -> int:
        """Drop ``key``'s queue (a link that went away); returns how many items it held."""
        return len(self.take_all(key))
