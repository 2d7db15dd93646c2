"""Planning checks in-process: the ``hgar_sim`` fixture (an ``hgar_fc.Simulation``)."""

import pytest


@pytest.mark.hgar_sim(payload_kg=0.1, gains="paper")
def test_takeoff_with_a_payload(hgar_sim):
    hgar_sim.arm()
    hgar_sim.takeoff(2.0)
    hgar_sim.run_for(10.0)
    assert hgar_sim.state.pos_ned_m[2] < -1.5
