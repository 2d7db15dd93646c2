"""``PlantState.euler_rad`` and its cache (hgar_fc/sim/state.py): the angles are those of the
state's own quaternion however the state was made, and a changed copy never keeps the old ones."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hgar_fc.frames import quat_to_euler
from hgar_fc.simulation import Simulation


def _flying_state():
    sim = Simulation()
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(1.0)
    sim.goto(3.0, -2.0, 2.0)
    sim.run_for(0.7)  # accelerating: tilted
    return sim.vehicle.state


def test_euler_is_the_quaternions_and_a_replaced_attitude_gets_its_own() -> None:
    state = _flying_state()
    assert state.euler_rad == quat_to_euler(state.quat_wxyz)
    assert max(abs(a) for a in state.euler_rad[:2]) > 1e-3  # tilted
    half = 0.5 * 0.3
    turned = dataclasses.replace(state, quat_wxyz=(math.cos(half), 0.0, 0.0, math.sin(half)))
    assert turned.euler_rad == quat_to_euler(turned.quat_wxyz)
    assert turned.euler_rad == pytest.approx((0.0, 0.0, 0.3), abs=1e-12)  # yaw 0.3, level
    assert state.euler_rad == quat_to_euler(state.quat_wxyz)  # the original is untouched


def test_the_cache_takes_no_part_in_equality_or_repr() -> None:
    state = _flying_state()
    fresh = dataclasses.replace(state)  # the same values, its cache empty
    assert state.euler_rad == quat_to_euler(state.quat_wxyz)  # fills its cache
    assert fresh._euler_rad is None and state._euler_rad is not None
    assert fresh == state and hash(fresh) == hash(state)
    assert "_euler" not in repr(state)
