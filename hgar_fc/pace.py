"""Speed honesty: notice at once when a paced run cannot keep its ``--speedup``.

Role: issue 9 item 9. ``PaceMonitor`` is fed the scheduler's cumulative simulated and wall times
(``SchedulerStats.sim_time_s`` / ``wall_time_s``; it reads no clock itself) from a slow task and
compares the factor achieved over the last ``window_s`` of wall time, ``d(sim) / d(wall)``, with
the factor requested. It speaks on a change only: once when the factor falls below ``LOW_FRAC``
of the request ("not kept", with the factor achieved), again only if it then falls a further
``WORSE_FRAC`` below what it last reported, and once when it is back above ``RECOVERED_FRAC``
("kept again"). The hysteresis keeps a run near its limit from chattering. Texts fit one
STATUSTEXT (50 characters).
"""

from __future__ import annotations

from dataclasses import dataclass

LOW_FRAC = 0.9
"""Below this fraction of the requested factor, the run is not keeping up."""
RECOVERED_FRAC = 0.97
WORSE_FRAC = 0.8
WINDOW_S = 5.0
"""Wall time over which the achieved factor is measured."""


@dataclass(frozen=True)
class PaceNotice:
    """A change worth telling: ``kept`` False when the run falls behind its request."""

    kept: bool
    requested: float
    achieved: float

    @property
    def text(self) -> str:
        if self.kept:
            return f"Speedup x{self.requested:g} kept again"
        return f"Speedup x{self.requested:g} not kept: x{self.achieved:.3g} achieved"


class PaceMonitor:
    """Compares the achieved real-time factor with the requested one (see module doc)."""

    def __init__(self, requested: float, window_s: float = WINDOW_S) -> None:
        if not requested > 0.0:
            raise ValueError(f"requested speedup must be positive, got {requested}")
        self.requested = requested
        self._window_s = window_s
        self._sim0: float | None = None
        self._wall0 = 0.0
        self._reported: float | None = None
        """The factor last reported as not kept (None: on pace)."""

    def update(self, sim_time_s: float, wall_time_s: float) -> PaceNotice | None:
        """Feed the cumulative times; a notice when the pace changed class, else None."""
        if self._sim0 is None or wall_time_s < self._wall0:
            self._sim0, self._wall0 = sim_time_s, wall_time_s
            return None
        d_wall = wall_time_s - self._wall0
        if d_wall < self._window_s:
            return None
        achieved = (sim_time_s - self._sim0) / d_wall
        self._sim0, self._wall0 = sim_time_s, wall_time_s
        want = self.requested
        if self._reported is None:
            if achieved < LOW_FRAC * want:
                self._reported = achieved
                return PaceNotice(False, want, achieved)
            return None
        if achieved >= RECOVERED_FRAC * want:
            self._reported = None
            return PaceNotice(True, want, achieved)
        if achieved < WORSE_FRAC * self._reported:
            self._reported = achieved
            return PaceNotice(False, want, achieved)
        return None
