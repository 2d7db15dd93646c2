"""Payload belief: the mass the controllers and mixer assume (docs/model.md 3.2, 5.5).

Role: keeps what the firmware *believes* the payload to be, and where that belief comes from:
commanded (MAV_CMD_HGAR_SET_PAYLOAD or the Simulation API), measured by the gripper's force
sensor after a grab, or estimated in flight (``EstimateUse``, docs/payload_estimation.md 5). The
plant keeps the true payload (``SIM_PAYLOAD_KG``), so the two can differ, which is exactly the
paper's "unsensed payload" case (docs/model.md 8). Any change re-derives the mass properties; the
mixer is rebuilt by the firmware when ``version`` changes.

Precedence (docs/payload_estimation.md 5): a gripper measurement or a MAV_CMD_HGAR_SET_PAYLOAD
makes the belief *explicit*, and the estimator never overrides an explicit belief; the boot value
(``Simulation(believed_payload_kg=...)``, the emulator's start) is only a prior. Writing
PLD_EST_MODE to 2 hands an explicit belief back to the estimator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hgar_fc.airframe import (
    GRAVITY_M_S2,
    PAYLOAD_MAX_KG,
    PAYLOAD_MIN_KG,
    MassProperties,
    mass_properties,
)
from hgar_fc.firmware.payload_estimator import PayloadEstimate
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
        self.state = PayloadState(payload_kg, PayloadSource.COMMANDED, mass_properties(payload_kg))
        """The belief: payload, source, mass properties (a plain attribute: read at 500 Hz)."""
        self.version = 0
        self.explicit = False
        """Commanded or measured since boot (or since PLD_EST_MODE was set to 2): the estimator
        leaves it alone."""
        self._grab_started_s: float | None = None
        self.grabbing = False
        """A grab is weighing the payload (``_grab_started_s`` is set); kept with it, since
        the fast loop asks twice per tick and a property costs a call each time."""
        self._force_sum_n = 0.0
        self._force_count = 0

    @property
    def mass(self) -> MassProperties:
        return self.state.mass

    def set(self, payload_kg: float, source: PayloadSource) -> str | None:
        """Believe ``payload_kg``; returns the reason when it is outside the fitted range.

        A COMMANDED or GRIPPER value is explicit (it takes precedence over the estimate)."""
        try:
            mp = mass_properties(payload_kg)
        except ValueError as exc:
            return str(exc)
        self.state = PayloadState(mp.payload_kg, source, mp)
        self.version += 1
        self.explicit = source is not PayloadSource.ESTIMATED
        return None

    def start_grab(self, t_s: float) -> None:
        """The gripper was commanded closed: wait GRIP_SETTLE_S, then average GRIP_AVERAGE_S."""
        self._grab_started_s = t_s
        self.grabbing = True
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
        self.grabbing = False
        measured = self._force_sum_n / (self._force_count * GRAVITY_M_S2)
        clipped = min(max(measured, PAYLOAD_MIN_KG), PAYLOAD_MAX_KG)
        self.set(clipped, PayloadSource.GRIPPER)
        note = "" if clipped == measured else f" (measured {measured:.3f} kg, clipped)"
        return f"Gripper: payload {clipped:.3f} kg from force sensor{note}"


APPLY_DEADBAND_KG = 0.002
"""PLD_EST_MODE 2 starts moving the belief only when the estimate is this far from it (noise of
a converged estimate does not rebuild the mixer at every window)."""
ANNOUNCE_KG = 0.01
"""A completed blend is announced when it moved the belief at least this far (or was the first
since the belief was last set otherwise)."""
DISAGREE_KG = 0.02
"""A converged estimate this far (and 3 sigma) from an explicit belief is reported once."""
APPLY_STEP_KG = 0.001
"""The belief moves in steps of 1 g (docs/payload_estimation.md 5: about 0.02 rad/s of rotor
speed each); a blend is a run of such steps at PLD_EST_RATE."""


class EstimateUse:
    """What the firmware does with the payload estimate (docs/payload_estimation.md 5).

    Announces convergence and detected changes (modes 1 and 2); in mode 2, while the belief is
    not explicit and the estimate has converged, moves the belief towards the estimate at
    ``rate_kg_s`` in ``APPLY_STEP_KG`` steps (source ESTIMATED), so that the mass properties, the
    mixer and hence the rotor speeds change smoothly; announces when a blend is complete.
    """

    __slots__ = (
        "_blend_kg",
        "_changes",
        "_converged",
        "_disagreed",
        "_from_kg",
        "_seen",
        "_target_kg",
    )

    def __init__(self) -> None:
        self._converged = False
        self._changes = 0
        self._blend_kg: float | None = None
        """Continuous value of a blend in progress, None when none runs."""
        self._target_kg = 0.0
        self._from_kg: float | None = None
        """Belief at the start of the blend to announce, None once announced."""
        self._disagreed = -1
        """Belief version whose disagreement with the estimate was last reported."""
        self._seen: tuple[object, int, bool] | None = None
        """(estimate, belief version, explicit) ``step`` last judged with nothing to do."""

    def due(self, belief: PayloadBelief, est: PayloadEstimate) -> bool:
        """Whether ``step`` has anything to do: a blend runs, or the estimate or the belief
        changed since it last found nothing (the 500 Hz fast path is one comparison)."""
        if self._blend_kg is not None:
            return True
        seen = self._seen
        return (
            seen is None
            or seen[0] is not est
            or seen[1] != belief.version
            or seen[2] != belief.explicit
        )

    @property
    def blending(self) -> bool:
        return self._blend_kg is not None

    def announce(self, est: PayloadEstimate, changes: int) -> str | None:
        """The status text of a window that changed what the estimator knows, or None."""
        text = None
        if changes != self._changes:
            self._changes = changes
            text = "Payload change detected: re-estimating"
        if est.converged and not self._converged:
            text = (
                f"Payload estimate converged: {est.payload_kg:.3f} kg (1-sigma {est.sigma_kg:.3f})"
            )
        self._converged = est.converged
        return text

    def disagreement(self, belief: PayloadBelief, est: PayloadEstimate) -> str | None:
        """Once per belief: the warning that a converged estimate contradicts an explicit
        (commanded or measured) belief, which still takes precedence."""
        if not (belief.explicit and est.converged) or belief.version == self._disagreed:
            return None
        state = belief.state
        gap = abs(est.payload_kg - state.payload_kg)
        if gap < DISAGREE_KG or gap < 3.0 * est.sigma_kg:
            return None
        self._disagreed = belief.version
        source = state.source.name.lower()
        return (
            f"Payload estimate {est.payload_kg:.3f} kg disagrees with the {source} "
            f"{state.payload_kg:.3f} kg, which takes precedence"
        )

    def step(
        self, belief: PayloadBelief, est: PayloadEstimate, use: bool, rate_kg_s: float, dt_s: float
    ) -> str | None:
        """One tick of mode 2 (``use``); returns a status text when a blend completes."""
        if not use or belief.explicit or not est.converged:
            self._blend_kg = None
            self._seen = (est, belief.version, belief.explicit)
            return None
        target = min(
            max(round(est.payload_kg / APPLY_STEP_KG) * APPLY_STEP_KG, PAYLOAD_MIN_KG),
            PAYLOAD_MAX_KG,
        )
        current = belief.state.payload_kg
        blend = self._blend_kg
        if blend is None:
            if abs(target - current) < APPLY_DEADBAND_KG and (
                belief.state.source is PayloadSource.ESTIMATED or target == current
            ):
                self._seen = (est, belief.version, belief.explicit)
                return None
            blend = current
            if belief.state.source is not PayloadSource.ESTIMATED:
                self._from_kg = math.inf  # the first estimate over another belief: announce
            elif self._from_kg is None:
                self._from_kg = current  # a correction: announced if large enough
        self._target_kg = target
        step = rate_kg_s * dt_s
        diff = target - blend
        blend = target if abs(diff) <= step else blend + (step if diff > 0.0 else -step)
        quantised = min(
            max(round(blend / APPLY_STEP_KG) * APPLY_STEP_KG, PAYLOAD_MIN_KG), PAYLOAD_MAX_KG
        )
        if quantised != current or belief.state.source is not PayloadSource.ESTIMATED:
            belief.set(quantised, PayloadSource.ESTIMATED)
        if blend == target:
            self._blend_kg = None
            start, self._from_kg = self._from_kg, None
            if start is not None and abs(target - start) >= ANNOUNCE_KG:
                return f"Payload estimate applied: {target:.3f} kg"
            return None
        self._blend_kg = blend
        return None
