"""Swarm configuration (``hgar_fc.swarm``): vehicle k of ``--instance I --count N`` is instance
I+k with sysid 1+I+k (or --sysid S + k), per-vehicle parameter and log files, range refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from hgar_fc.app import EmulatorConfig
from hgar_fc.mavlink.transport import PortPlan
from hgar_fc.swarm import numbered_path, vehicle_config


def test_vehicle_k_is_instance_i_plus_k() -> None:
    base = EmulatorConfig(instance=7, tlog=Path("run/swarm.tlog"), params_file=Path("a.params"))
    configs = [vehicle_config(base, 3, k) for k in range(3)]
    assert [c.instance for c in configs] == [7, 8, 9]
    assert [PortPlan.for_instance(c.instance).sysid for c in configs] == [8, 9, 10]
    assert [c.sysid for c in configs] == [None, None, None]  # sysid follows the instance
    assert [c.tlog for c in configs] == [Path(f"run/swarm.{k}.tlog") for k in range(3)]
    assert [c.params_file for c in configs] == [Path(f"a.{k}.params") for k in range(3)]
    assert all(c.params_save is None for c in configs)


def test_explicit_sysid_counts_up_and_one_vehicle_is_unchanged() -> None:
    base = EmulatorConfig(instance=0, sysid=40, tlog=Path("x.tlog"))
    assert [vehicle_config(base, 2, k).sysid for k in range(2)] == [40, 41]
    assert vehicle_config(base, 1, 0) == base  # --count 1: the single-vehicle command
    assert numbered_path(None, 3) is None


@pytest.mark.parametrize(
    ("base", "count", "words"),
    [
        (EmulatorConfig(instance=250), 6, "beyond 254"),
        (EmulatorConfig(instance=0, sysid=254), 3, "beyond 255"),
        (EmulatorConfig(), 0, "outside 1..255"),
    ],
)
def test_swarms_outside_the_ranges_are_refused(base, count, words) -> None:
    with pytest.raises(ValueError, match=words):
        vehicle_config(base, count, 0)
