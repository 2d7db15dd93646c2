"""What one render frame sends: node and widget writes planned, then applied in one block.

Role: docs/viewer.md 8. Every assignment to a viser handle property is a websocket message, and
viser's setters are costly (validation, a numpy comparison, the message, a wake-up of its event
loop), so the viewer decides per frame what changed enough to be seen and writes only that:

* ``Cached.set`` writes a value that differs from the last one written;
* ``Cached.set_near`` writes a vector (a position) that moved more than ``eps`` in any
  component from the last one written, so the error shown stays below ``eps``;
* ``Cached.set_rotation`` writes a unit quaternion that turned more than ``eps_rad`` from the
  last one written (angle = 2 acos |q . q_last|);
* ``Cached.put`` writes unconditionally (arrays the caller already compared).

The writes go into an ``Outbox``, not to the handle: ``Viewer.frame`` plans them under the
source's lock (reading the tracks) and applies them after releasing it, all in one viser atomic
block -- and opens no block at all when nothing is due, which would otherwise wake viser's event
loop every frame for nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any


class Outbox:
    """Property writes of one frame, in the order planned: (handle, property name, value)."""

    __slots__ = ("writes",)

    def __init__(self) -> None:
        self.writes: list[tuple[Any, str, Any]] = []

    def put(self, handle: Any, name: str, value: Any) -> None:
        self.writes.append((handle, name, value))

    def __len__(self) -> int:
        return len(self.writes)

    def apply(self) -> int:
        """Assign every planned write to its handle; returns how many there were."""
        writes = self.writes
        for handle, name, value in writes:
            setattr(handle, name, value)
        n = len(writes)
        writes.clear()
        return n


class Cached:
    """A handle whose property writes go through an ``Outbox`` only when they are visible."""

    __slots__ = ("_last", "handle", "outbox")

    def __init__(self, handle: Any, outbox: Outbox) -> None:
        self.handle = handle
        self.outbox = outbox
        self._last: dict[str, Any] = {}

    def set(self, name: str, value: Any) -> bool:
        """Write ``value`` when it differs from the last value written."""
        if name in self._last and self._last[name] == value:
            return False
        return self.put(name, value)

    def set_near(self, name: str, value: Sequence[float], eps: float) -> bool:
        """Write a vector when a component moved more than ``eps`` from the last one written."""
        last = self._last.get(name)
        if last is not None and all(abs(a - b) <= eps for a, b in zip(value, last, strict=True)):
            return False
        return self.put(name, tuple(value))

    def set_rotation(self, name: str, q: Sequence[float], eps_rad: float) -> bool:
        """Write a unit quaternion (w, x, y, z) when it turned more than ``eps_rad`` from the last
        one written (q and -q are the same rotation)."""
        last = self._last.get(name)
        if last is not None:
            dot = abs(q[0] * last[0] + q[1] * last[1] + q[2] * last[2] + q[3] * last[3])
            if dot >= math.cos(0.5 * eps_rad):
                return False
        return self.put(name, tuple(q))

    def put(self, name: str, value: Any) -> bool:
        """Write unconditionally (and remember the value)."""
        self._last[name] = value
        self.outbox.put(self.handle, name, value)
        return True
