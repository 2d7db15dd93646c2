"""Hold gives back the ``HoverAt`` of its last tick while nothing it is built from changed
(``HoverMemo``, docs/performance.md 6): a new speed limit or a new point must still reach the
setpoint in the very next tick, as a freshly built one would."""

from __future__ import annotations

from hgar_fc import Simulation
from hgar_fc.firmware.setpoints import HoverAt
from hgar_fc.firmware.types import ModeId

TICK_S = 0.002


def _hovering() -> Simulation:
    sim = Simulation()
    sim.start_hover(5.0)
    sim.run_for(0.1)
    assert sim.firmware.status.mode is ModeId.HOLD
    return sim


def test_a_new_speed_limit_reaches_the_held_setpoint_in_the_next_tick() -> None:
    sim = _hovering()
    before = sim.firmware.status.setpoint
    assert isinstance(before, HoverAt)
    assert before.speed_m_s == sim.params["MPC_XY_VEL_MAX"]
    limit = before.speed_m_s / 2.0
    sim.set_param("MPC_XY_VEL_MAX", limit)
    sim.run_for(TICK_S)
    after = sim.firmware.status.setpoint
    assert isinstance(after, HoverAt)
    assert after.speed_m_s == limit
    assert after.pos_ned_m == before.pos_ned_m


def test_a_new_point_reaches_the_held_setpoint_in_the_next_tick() -> None:
    sim = _hovering()
    sim.goto(1.0, -2.0, 6.0)
    sim.run_for(TICK_S)
    after = sim.firmware.status.setpoint
    assert isinstance(after, HoverAt)
    north, east, down = after.pos_ned_m
    assert (north, east) == (1.0, -2.0)
    assert down < -5.5  # 6 m above home, on the ground at the origin
