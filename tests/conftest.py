"""Suite-wide settings: hypothesis judges no test by wall-clock time.

Hypothesis fails an example that takes longer than its ``deadline`` (200 ms by default) and
warns of slow data generation (``HealthCheck.too_slow``), both in wall time: on a machine that
shares its cores (CI beside other work, the suite beside CPU-bound processes) a correct example
then fails (seen: 1035 ms for a trajectory-planning example at load 10). The suite's tests bound
behaviour, never speed (docs/testing.md), so every hypothesis test runs without both.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

settings.register_profile("hgar-suite", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("hgar-suite")
