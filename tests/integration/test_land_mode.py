"""Land mode (``hgar_fc/firmware/modes/land.py``, docs/mavlink.md 4.1): as PX4's AUTO.LAND it lands
at the point where it was engaged, also when the vehicle was moving; hovering, it descends at
once; without a position estimate (the GPS-loss failsafe) it descends where it is. In process, on
the simulation's vehicle time."""

from __future__ import annotations

import math

import pytest

from hgar_fc.simulation import Simulation

LAND_TOL_M = 0.15
"""Touchdown within this of the engage point (truth). Ideal sensors land 0.5 mm from it; on noisy
sensors the vehicle goes back to the point its estimate held, and the estimate's drift between
engaging and touching down put it 0.008-0.098 m off over seeds 1-8 (this test's seed 3: 0.057).
Landing where the brake ends, as Land did before, put it 0.45-0.48 m past."""


def _flying(sensors: str) -> Simulation:
    sim = Simulation(sensors=sensors, seed=3)
    if sensors == "noisy":
        sim.run_for(3.0)  # the estimator aligns and settles (arming waits for it)
    sim.arm()
    sim.takeoff(3.0)
    sim.run_until(lambda s: s.mode == "Hold", timeout_s=20.0)
    sim.run_for(2.0)
    return sim


def _horizontal(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


@pytest.mark.parametrize("sensors", ["ideal", "noisy"])
def test_land_engaged_while_moving_lands_where_it_was_engaged(sensors: str) -> None:
    sim = _flying(sensors)
    sim.goto(30.0, 0.0, 3.0)
    sim.run_for(5.0)
    vn, ve, _ = sim.state.vel_ned_m_s
    assert math.hypot(vn, ve) > 0.5, "the vehicle must be moving when Land is engaged"
    engaged = sim.state.pos_ned_m
    believed = sim.firmware.status.estimate.pos_ned_m
    sim.land()
    target = sim.firmware.status.position_target_ned_m
    assert target is not None and _horizontal(target, believed) < 1e-9
    went_past = 0.0
    while not sim.state.landed:
        assert sim.t_s < 60.0, "Land never touched down"
        sim.run_for(0.1)
        went_past = max(went_past, _horizontal(sim.state.pos_ned_m, engaged))
    assert went_past > 0.2, "braking from the cruise carries it past the point"
    assert _horizontal(sim.state.pos_ned_m, engaged) < LAND_TOL_M
    assert sim.state.mode == "Land"


def test_land_engaged_in_a_hover_descends_at_once() -> None:
    sim = _flying("ideal")
    sim.land()
    t0 = sim.t_s
    sim.run_until(lambda s: s.vel_ned_m_s[2] > 0.02, timeout_s=2.0, check_every_s=0.002)
    assert sim.t_s - t0 < 0.3  # the descent's own velocity ramp: 0.22 s to 0.02 m/s
    assert sim.firmware.status.position_target_ned_m is None


def test_land_without_a_position_estimate_descends_where_it_is() -> None:
    """The GPS-loss failsafe's Land: no point to go back to, the descent starts at once."""
    sim = _flying("noisy")
    sim.goto(30.0, 0.0, 3.0)
    sim.run_for(5.0)
    sim.set_param("SIM_GPS_FAIL", 1)
    sim.run_until(lambda s: s.mode == "Land", timeout_s=1.0, check_every_s=0.01)
    assert not sim.firmware.status.estimator.position_valid
    assert sim.firmware.status.position_target_ned_m is None
    sim.run_until(lambda s: s.vel_ned_m_s[2] > 0.2, timeout_s=1.0, check_every_s=0.01)
    sim.run_until(lambda s: s.landed, timeout_s=30.0)
