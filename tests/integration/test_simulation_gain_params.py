"""Gains given by name to ``Simulation(params=...)`` win over the preset (as tuned gains in a
parameter file do for ``hgar-fc``), and the controller flies with them."""

from __future__ import annotations

import pytest

from hgar_fc import Simulation
from hgar_fc.airframe import preset

TUNED_ALT_KP = 9.0


def _climb(sim: Simulation) -> tuple[float, ...]:
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(3.0)
    return (*sim.state.pos_ned_m, *sim.state.vel_ned_m_s)


def test_a_gain_in_params_wins_over_the_preset_and_is_flown() -> None:
    paper = preset("paper").gains
    assert paper.altitude.kp != TUNED_ALT_KP  # else the test could not tell them apart
    given = Simulation(gains="paper", params={"HGAR_ALT_KP": TUNED_ALT_KP})
    assert given.params["HGAR_ALT_KP"] == TUNED_ALT_KP
    assert given.params["HGAR_ALT_KD"] == pytest.approx(paper.altitude.kd)  # the rest: the preset
    assert given.params["HGAR_ROLL_KP"] == pytest.approx(paper.roll.kp)
    assert given.params["HGAR_GAIN_PRESET"] == 1

    set_later = Simulation(gains="paper")
    set_later.params.set("HGAR_ALT_KP", TUNED_ALT_KP)
    untouched = Simulation(gains="paper")
    flown = _climb(given)
    assert flown == _climb(set_later)  # bit for bit: the same gain in the same loop
    assert flown != _climb(untouched)


def test_a_bad_gain_value_is_refused_with_the_parameter_reason() -> None:
    with pytest.raises(ValueError, match="HGAR_ALT_KP"):
        Simulation(params={"HGAR_ALT_KP": -1.0})
