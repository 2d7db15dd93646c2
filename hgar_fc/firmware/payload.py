"""Payload belief: the mass the controllers and mixer assume (docs/model.md 3.2, 5.5).

Role: keeps what the firmware *believes* the payload to be, and where that belief comes from:
commanded (MAV_CMD_HGAR_SET_PAYLOAD or the Simulation API), or measured by the gripper's force
sensor after a grab. The plant keeps the true payload (``SIM_PAYLOAD_KG``), so the two can differ,
which is exactly the paper's "unsensed payload" case (docs/model.md 8). Any change re-derives the
mass
properties; the mixer is rebuilt by the firmware when ``version`` changes.
"""

from __future__ import annotations

from dataclasses import dataclass

from hgar_fc.airframe import (
    GRAVITY_M_S2,
    PAYLOAD_MAX_KG,
    PAYLOAD_MIN_KG,
    MassProperties,
    mass_properties,
)
from hgar_fc.firmware.types import PayloadSource

GRIP_SETTLE_S = 0.1
"""Time after the gripper closes before its force reading is trusted (the jaws seat)."""
GRIP_AVERAGE_S = 0.1
"""Time the force reading is then averaged before it becomes the belief."""


@dataclass(frozen=True, slots=True)
class PayloadState:
    payload_kg: float
    source: PayloadSource
    mass: MassProperties


class PayloadBelief:
    """The believed payload and its mass properties."""

    def __init__(self, payload_kg: float = 0.0) -> None:
        self._state = PayloadState(payload_kg, PayloadSource.COMMANDED, mass_properties(payload_kg))
        self.version = 0
        self._grab_started_s: float | None = None
        self._force_sum_n = 0.0
        self._force_count = 0

    @property
    def state(self) -> PayloadState:
        return self._state

    @property
    def mass(self) -> MassProperties:
        return self._state.mass

    @property
    def grabbing(self) -> bool:
        return self._grab_started_s is not None

    def set(self, payload_kg: float, source: PayloadSource) -> str | None:
        """Believe ``payload_kg``; returns the reason when it is outside the fitted range."""
        try:
            mp = mass_properties(payload_kg)
        except ValueError as exc:
            return str(exc)
        self._state = PayloadState(mp.payload_kg, source, mp)
        self.version += 1
        return None

    def start_grab(self, t_s: float) -> None:
        """The gripper was commanded closed: wait GRIP_SETTLE_S, then average GRIP_AVERAGE_S."""
        self._grab_started_s = t_s
        self._force_sum_n = 0.0
        self._force_count = 0

    def update_grab(self, t_s: float, force_n: float) -> str | None:
        """Feed one force reading; when the settle time is over, take it as the payload.

        Returns a status text when the grab completes (or the reading is out of range).
        """
        if self._grab_started_s is None:
            return None
        elapsed = t_s - self._grab_started_s
        if elapsed < GRIP_SETTLE_S:
            return None
        self._force_sum_n += force_n
        self._force_count += 1
        if elapsed < GRIP_SETTLE_S + GRIP_AVERAGE_S:
            return None
        self._grab_started_s = None
        measured = self._force_sum_n / (self._force_count * GRAVITY_M_S2)
        clipped = min(max(measured, PAYLOAD_MIN_KG), PAYLOAD_MAX_KG)
        self.set(clipped, PayloadSource.GRIPPER)
        note = "" if clipped == measured else f" (measured {measured:.3f} kg, clipped)"
        return f"Gripper: payload {clipped:.3f} kg from force sensor{note}"
