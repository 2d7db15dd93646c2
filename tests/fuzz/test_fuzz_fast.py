"""100,000 hostile inputs per CI run through the sans-IO endpoint and the real firmware.

Issue 10 item 1: the seeded generator of ``tests/fuzz/wire.py`` and the harness of
``tests/fuzz/harness.py`` (input kinds, invariants and when each is checked are listed there and
in docs/testing.md "Fuzzing"). The run is a fixed number of inputs, never a wall-time budget: it
prints the counts per kind, the vehicle time by state and the elapsed time, and fails only on a
broken invariant, with the seed and the input that broke it.

Developers: ``HGAR_FUZZ_SEED=N`` reproduces a run (``HGAR_FUZZ_SEED=random`` draws and prints a
new seed), ``HGAR_FUZZ_COUNT=N`` changes the number of inputs.
"""

from __future__ import annotations

import os
import secrets

from tests.fuzz import wire
from tests.fuzz.harness import BATCH, Campaign, Kind, write_report

DEFAULT_COUNT = 100_000
DEFAULT_SEED = 10_2026


def _seed() -> int:
    raw = os.environ.get("HGAR_FUZZ_SEED", "")
    if raw == "random":
        return secrets.randbelow(2**32)
    return int(raw) if raw else DEFAULT_SEED


def test_fuzzed_inputs_through_endpoint_and_firmware_keep_every_invariant(request) -> None:
    count = int(os.environ.get("HGAR_FUZZ_COUNT", DEFAULT_COUNT))
    campaign = Campaign(_seed())
    try:
        report = campaign.run(count)
    finally:
        write_report(request, campaign.report.lines())
    assert report.total == count
    # Every kind was fed, and the valid requests moved the vehicle out of its boot state.
    assert report.probes == -(-count // BATCH)
    if count >= DEFAULT_COUNT:
        # Every kind was fed, and the valid requests moved the vehicle out of its boot state.
        assert all(report.inputs[k] > 0 for k in Kind), report.inputs
        assert report.messages == set(wire.SPECS), set(wire.SPECS) - report.messages
        assert any("flying" in state for state in report.states), report.states
