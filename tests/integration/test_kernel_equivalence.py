"""One truth, two paths (docs/performance.md 4): the compiled kernel and the pure-Python modules
fly the same 60 s closed-loop scenario to the same state, within 1e-9 in every float.

Each path runs in a fresh interpreter (the switch is read once, at import), chosen by
``HGAR_FC_KERNEL``; the child reports which path ran and where the plant module came from, so the
test fails when the compiled path silently fell back to Python, or its plant, sensors or flight
controller to their Python code instead of the typed kernels (``hgar_fc/sim/plant_typed.pyx``,
``sensors_typed.pyx``, ``hgar_fc/firmware/flight_typed.pyx``). The scenario
(``tests/integration/kernel_scenario.py``) uses noisy sensors and the estimator, wind, the ground
model, the arms unfolding, lift-off, flight and touchdown.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hgar_fc import kernel

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = 1e-9

pytestmark = pytest.mark.slow


def _run(path: str) -> dict:
    env = {**os.environ, kernel.ENV: path}
    out = subprocess.run(
        [sys.executable, "-m", "tests.integration.kernel_scenario"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def runs() -> tuple[dict, dict]:
    if importlib.util.find_spec("Cython") is None and not kernel.built():
        pytest.skip("no compiled kernel here: Cython is not installed (pip install cython)")
    return _run("python"), _run("compiled")


def test_each_path_is_the_one_asked_for(runs) -> None:
    python, compiled = runs
    assert python["kernel"] == "python" and python["plant_module"].endswith(".py")
    assert not python["plant_typed"] and not python["sensors_typed"]
    assert not python["flight_typed"]
    assert compiled["kernel"] == "compiled"
    assert compiled["plant_module"].endswith(tuple(importlib.machinery.EXTENSION_SUFFIXES))
    assert compiled["plant_typed"]  # the plant stepped with the typed kernel, not its spec
    assert compiled["sensors_typed"]
    assert compiled["flight_typed"]  # the flight controller updated with its typed kernel
    # every flight update of the scenario ran in the kernel, none handed back to the spec
    # (about 18 s of the 60 are flown: over 5000 updates at 500 Hz)
    assert compiled["flight_typed_updates"] > 5000 and compiled["flight_handed_back"] == 0


def test_the_scenario_exercises_the_kernel(runs) -> None:
    python, _ = runs
    samples = python["samples"]
    assert samples[-1]["t_s"] >= 60.0
    assert python["flew"] and python["touched_down"]
    configurations = {s["facts"][1] for s in samples}
    assert {"ground", "air"} <= configurations  # the arms unfolded under thrust


def test_both_paths_agree_to_1e_9_in_state(runs) -> None:
    python, compiled = runs
    a, b = python["samples"], compiled["samples"]
    assert len(a) == len(b)
    worst = 0.0
    for sa, sb in zip(a, b, strict=True):
        assert sa["t_s"] == sb["t_s"]
        assert sa["facts"] == sb["facts"], f"t = {sa['t_s']}"
        assert len(sa["floats"]) == len(sb["floats"])
        for x, y in zip(sa["floats"], sb["floats"], strict=True):
            if x != x or y != y:  # NaN (a field with no value yet) must be NaN on both
                assert x != x and y != y, f"t = {sa['t_s']}: {x} vs {y}"
                continue
            worst = max(worst, abs(x - y))
    assert worst <= TOLERANCE
