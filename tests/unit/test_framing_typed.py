"""The typed restamp kernel against its specification, ``framing.restamp``
(docs/performance.md 2.1).

Frames of every message of the dialect, packed by pymavlink with random contents (trailing zeros
cut, so every payload length occurs), are restamped from random sequence numbers by the spec and
by ``framing_typed.restamp``: the bytes must be the same, and a frame restamped must be what
pymavlink packs at that sequence number. Loaded from the kernel cache whatever path this process
runs; skips without a built cache, and fails instead under ``HGAR_FC_KERNEL=compiled``.
"""

from __future__ import annotations

import random

import pytest

from hgar_fc import kernel
from hgar_fc.mavlink import framing
from hgar_fc.mavlink.dialect import hgar
from tests.unit.test_unsigned_sender import _message
from tests.unit.typed_kernel_helpers import load_or_skip

MODULE = "hgar_fc.mavlink.framing_typed"


@pytest.fixture(scope="module")
def typed():
    return load_or_skip(MODULE, "restamp")


def _packed(rng: random.Random, n: int) -> list[tuple[object, bytes]]:
    mav = hgar.MAVLink(None, rng.randint(1, 255), rng.randint(0, 255))
    ids = sorted(hgar.mavlink_map)
    out = []
    for _ in range(n):
        msg = _message(hgar.mavlink_map[rng.choice(ids)], rng, zero=rng.random() < 0.1)
        mav.seq = rng.randint(0, 255)
        out.append((msg, msg.pack(mav), mav))
    return out


def test_restamped_frames_are_the_specs_and_pymavlinks(typed) -> None:
    rng = random.Random(11)
    for _ in range(40):
        batch = _packed(rng, rng.randint(0, 30))
        frames = [frame for _, frame, _ in batch]
        seq = rng.randint(0, 255)
        got = typed.restamp(frames, seq)
        assert got == framing.restamp(frames, seq)
        for k, (msg, _, mav) in enumerate(batch):
            mav.seq = (seq + k) % 256
            assert got[k] == msg.pack(mav)


def test_the_endpoint_restamps_through_the_kernel_of_its_path(typed) -> None:
    if kernel.active() == "compiled":
        assert framing.restamp_frames is typed.restamp
    else:
        assert framing.restamp_frames is framing.restamp
