"""A plain vehicle starts without the packages only other commands use (docs/performance.md 5).

Start-up to the first HEARTBEAT is a benchmark figure (``tools/bench.py --only startup``), not a
timed test; what can be tested without a clock is the import graph that sets most of it: a fresh
interpreter that imports ``hgar_fc.cli`` (the ``hgar-fc`` command, which imports the emulator,
the swarm, the endpoint and the transport), parses a command line and flies the vehicle those
modules build for a few ticks must not have imported the campaign's cluster stack, the viewer,
the plotting or the table libraries, scipy or the kernel's compiler. Each of them costs from a
tenth of a second to seconds of start-up, and none is used by ``hgar-fc`` without ``--view``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

NOT_AT_STARTUP = (
    "scipy",
    "matplotlib",
    "dask",
    "distributed",
    "viser",
    "pandas",
    "Cython",
    "numba",
    "mavsdk",
    "MAVProxy",
    "lxml",
    "hgar_fc.campaign",
    "hgar_view",
    "pymavlink.mavutil",
)
"""Modules (and their packages) a default ``hgar-fc`` run must not import."""

_PROBE = textwrap.dedent(
    """
    import json, sys
    from hgar_fc.cli import build_parser, config_from_args, main
    from hgar_fc import Simulation

    config_from_args(build_parser().parse_args(["--no-default-targets"]), 0)
    try:
        main(["--version"])
    except SystemExit:
        pass
    sim = Simulation(sensors="noisy")
    sim.run_for(0.05)
    print(json.dumps(sorted(sys.modules)))
    """
)


def _loaded(kernel_path: str) -> list[str]:
    env = {**os.environ, "HGAR_FC_KERNEL": kernel_path}
    cmd = [sys.executable, "-c", _PROBE]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout
    return json.loads(out.splitlines()[-1])


def _offending(modules: list[str]) -> list[str]:
    return [
        m
        for m in modules
        if any(m == banned or m.startswith(banned + ".") for banned in NOT_AT_STARTUP)
    ]


@pytest.mark.parametrize("kernel_path", ["python", "auto"])
def test_a_default_vehicle_imports_none_of_the_heavy_packages(kernel_path: str) -> None:
    modules = _loaded(kernel_path)
    assert "hgar_fc.app" in modules and "hgar_fc.mavlink.dialect.hgar" in modules, (
        "the probe must have imported the emulator and its dialect"
    )
    assert "hgar_fc.firmware.firmware" in modules and "hgar_fc.sim.plant" in modules
    assert _offending(modules) == []


def test_the_check_sees_a_banned_import() -> None:
    """The filter itself: a package, its submodules, and nothing that merely shares a prefix."""
    assert _offending(["scipy", "scipy.linalg", "dask.array", "pandas"]) == [
        "scipy",
        "scipy.linalg",
        "dask.array",
        "pandas",
    ]
    assert _offending(["scipyx", "hgar_fc.campaigns", "hgar_view_extra", "numpy"]) == []
