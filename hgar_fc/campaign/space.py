"""The parameter space of a campaign: grid axes, random distributions, and its list of runs.

Role: expand a checked spec into ``Run``s, deterministically. The runs are the Cartesian product of
the grid axes (in spec order, the first axis slowest) times the seeds (fastest). A random input is
drawn per seed from ``numpy.random.default_rng([seed, crc32(key)])``, so seed k draws the same
value at every grid point (common random numbers: a difference between two grid points is never
noise of the draws) and the draws do not depend on the order of the spec's keys.

Each run carries all of its inputs (fixed, swept and drawn), the seed passed to ``Simulation`` and
``run_id``, a digest of everything that determines its result, by which results are resumed.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

TRUNCATION_TRIES = 10_000
"""Draws of a truncated normal before the spec is refused (its window holds almost nothing)."""


class DistKind(Enum):
    """Random distributions of a ``[random]`` key, and their arguments."""

    UNIFORM = "uniform"
    NORMAL = "normal"
    LOGUNIFORM = "loguniform"
    INTEGERS = "integers"
    CHOICE = "choice"


DIST_ARGS: dict[DistKind, tuple[tuple[str, ...], tuple[str, ...]]] = {
    DistKind.UNIFORM: (("low", "high"), ()),
    DistKind.NORMAL: (("mean", "std"), ("low", "high")),
    DistKind.LOGUNIFORM: (("low", "high"), ()),
    DistKind.INTEGERS: (("low", "high"), ()),
    DistKind.CHOICE: (("values",), ()),
}
"""(required, optional) arguments of each distribution."""


@dataclass(frozen=True)
class Axis:
    """A grid axis: every run of the campaign takes one of ``values`` for ``key``."""

    key: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Distribution:
    """A random input: ``key`` drawn from ``kind`` with ``args`` (low/high/mean/std/values)."""

    key: str
    kind: DistKind
    args: Mapping[str, Any]

    def support(self) -> tuple[float, float] | None:
        """The numeric range the draws can take (None for ``choice``)."""
        a = self.args
        if self.kind is DistKind.CHOICE:
            return None
        if self.kind is DistKind.NORMAL:
            return (a.get("low", -math.inf), a.get("high", math.inf))
        return (a["low"], a["high"])

    def draw(self, seed: int) -> Any:
        """The value of seed ``seed`` (a Python int, float or string)."""
        rng = np.random.default_rng([seed, zlib.crc32(self.key.encode())])
        a = self.args
        if self.kind is DistKind.UNIFORM:
            return float(rng.uniform(a["low"], a["high"]))
        if self.kind is DistKind.LOGUNIFORM:
            return float(math.exp(rng.uniform(math.log(a["low"]), math.log(a["high"]))))
        if self.kind is DistKind.INTEGERS:
            return int(rng.integers(a["low"], a["high"], endpoint=True))
        if self.kind is DistKind.CHOICE:
            return a["values"][int(rng.integers(len(a["values"])))]
        low, high = self.support() or (-math.inf, math.inf)
        for _ in range(TRUNCATION_TRIES):
            value = float(rng.normal(a["mean"], a["std"]))
            if low <= value <= high:
                return value
        raise ValueError(
            f"normal({a['mean']:g}, {a['std']:g}) almost never falls in {low:g}..{high:g}"
        )


@dataclass(frozen=True)
class Run:
    """One closed-loop run: its position in the campaign, its identity and its inputs.

    ``inputs`` maps spec keys (docs/campaigns.md) to values; ``data`` is the scenario's prepared
    data (mission items) and ``data_digest`` a digest of where it came from."""

    index: int
    run_id: str
    seed: int
    scenario: str
    inputs: Mapping[str, Any]
    data: Any = None
    data_digest: str = ""


def canonical(value: Any) -> str:
    """A stable text of a JSON-like value (sorted keys, repr floats): the basis of run ids."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id(scenario: str, seed: int, inputs: Mapping[str, Any], data_digest: str) -> str:
    """16 hex digits of SHA-256 over what determines a run's result (not its index)."""
    text = canonical([scenario, seed, dict(inputs), data_digest])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def expand(
    fixed: Mapping[str, Any],
    axes: Sequence[Axis],
    distributions: Sequence[Distribution],
    seeds: Sequence[int],
) -> list[tuple[int, dict[str, Any]]]:
    """(seed, inputs) of every run, in campaign order (grid points x seeds)."""
    draws = {d.key: [d.draw(seed) for seed in seeds] for d in distributions}
    points = itertools.product(*(axis.values for axis in axes))
    runs = []
    for point in points:
        grid = dict(zip((axis.key for axis in axes), point, strict=True))
        for i, seed in enumerate(seeds):
            inputs = {**fixed, **grid, **{key: values[i] for key, values in draws.items()}}
            runs.append((seed, inputs))
    return runs
