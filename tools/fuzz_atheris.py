"""Coverage-guided fuzzing of the MAVLink endpoint and the firmware with atheris (a developer tool).

Role: the long-running companion of the CI fuzz run (tests/fuzz, docs/testing.md "Fuzzing").
libFuzzer, through atheris, mutates inputs towards new coverage of the endpoint, the framer, the
command and mission code and the firmware, all instrumented; every input goes through the same
harness as the CI run (``tests.fuzz.harness.Campaign``: a real vehicle in lockstep, the same
invariants), so a crash or a broken invariant is reported with the input that caused it and
libFuzzer saves it (``crash-*``) for replay.

An input's first byte chooses what the rest is: even, raw bytes as one datagram; odd, a CRC-valid
MAVLink 2 frame of the dialect message the next two bytes pick, with the remaining bytes as its
payload, so the fuzzer does not have to discover the X.25 CRC and the CRC extras. What a frame
may change (a parameter, a plan, home) is judged from its decoded fields with the harness's
``allowance``. The vehicle is one stateful instance for the whole run, so an input replayed alone
may behave differently: reproduce with the harness seed and the logged input sequence.

Usage (from the repository root):

    .venv/bin/pip install atheris
    mkdir -p fuzz-out/corpus
    .venv/bin/python tools/fuzz_atheris.py -max_total_time=600 -max_len=300 \
        -artifact_prefix=fuzz-out/ fuzz-out/corpus                        # libFuzzer options
    .venv/bin/python tools/fuzz_atheris.py --fallback -runs=200000        # without atheris

Without atheris installed (or with ``--fallback``) the same target runs in a plain seeded random
loop: ``-runs=N`` inputs (default 100,000) drawn by ``random.Random(HGAR_FUZZ_SEED)``.
"""

from __future__ import annotations

import os
import random
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from the repository root
    sys.path.insert(0, str(ROOT))

try:
    import atheris
except ImportError:  # the fallback loop below needs nothing else
    atheris = None


def _import_target():
    """The harness and the code under test (instrumented for coverage when atheris runs)."""
    from tests.fuzz import harness, wire

    return harness, wire


if atheris is not None and "--fallback" not in sys.argv:
    with atheris.instrument_imports(include=["hgar_fc", "tests.fuzz"]):
        harness, wire = _import_target()
else:
    harness, wire = _import_target()

SEED = int(os.environ.get("HGAR_FUZZ_SEED", "102026"))
CAMPAIGN = harness.Campaign(SEED)
MSG_IDS = tuple(wire.SPECS)


def frame_input(data: bytes) -> bytes:
    """The datagram an input stands for (see the module docstring)."""
    if not data or not data[0] & 1 or len(data) < 3:
        return data[1:]
    spec = wire.SPECS[MSG_IDS[struct.unpack_from("<H", data, 1)[0] % len(MSG_IDS)]]
    payload = data[3 : 3 + spec.packer.size] or b"\0"
    return wire.frame_v2(spec, payload, 0, 255, 190)


def test_one_input(data: bytes) -> None:
    """One input through the endpoint and firmware, then the harness's invariants."""
    datagram = frame_input(data)
    CAMPAIGN.feed_bytes(datagram, harness.allowance_of(datagram))


def _fallback(argv: list[str]) -> int:
    runs = 100_000
    for arg in argv:
        if arg.startswith("-runs="):
            runs = int(arg.split("=", 1)[1])
    rng = random.Random(SEED)
    for i in range(runs):
        n = rng.randint(1, 300)
        test_one_input(bytes((rng.getrandbits(8),)) + rng.randbytes(n))
        if (i + 1) % 10_000 == 0:
            print(f"fallback: {i + 1} inputs, {CAMPAIGN.rig.ticks / 1000:.1f} s vehicle time")
    print("\n".join(CAMPAIGN.report.lines()))
    return 0


def main() -> int:
    argv = [a for a in sys.argv if a != "--fallback"]
    if atheris is None or "--fallback" in sys.argv:
        if atheris is None:
            print("atheris is not installed: running the plain random loop (same harness)")
        return _fallback(argv[1:])
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()
    return 0


if __name__ == "__main__":
    sys.exit(main())
