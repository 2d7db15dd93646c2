"""In-flight payload estimation and the robust option, closed loop through ``Simulation``
(docs/payload_estimation.md; issue 13's targets).

A true payload the firmware is never told about (``believed_payload_kg=0``, or a SIM_PAYLOAD_KG
change in flight), from takeoff to a hover at the default altitude (MIS_TAKEOFF_ALT). Every
expected value is the plant's truth or a docs/model.md 8 figure, never the estimator's output.
"""

from __future__ import annotations

import numpy as np
import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.types import PayloadSource, StatusEvent

pytestmark = pytest.mark.slow

TRUE_KG = 0.2
ROTOR_STEP_MAX_RAD_S = 1.0
"""Issue 13: no step in rotor speeds larger than 1 rad/s when the estimate is applied."""


def _texts(sim: Simulation) -> list[str]:
    return [e.text for e in sim.events() if isinstance(e, StatusEvent)]


def _takeoff_to_hover(sim: Simulation, timeout_s: float = 20.0) -> float:
    """Arm (once the estimator is ready), take off to MIS_TAKEOFF_ALT, return the time the
    Takeoff mode hands over to Hold (the start of the hover)."""
    sim.run_until(lambda s: sim.firmware.status.estimator_ready, 10.0)
    sim.arm()
    sim.takeoff()
    sim.run_until(lambda s: s.mode == "Hold", timeout_s)
    return sim.t_s


def _station_error(sim: Simulation, window: np.ndarray, altitude_m: float) -> np.ndarray:
    pos = sim.log.pos_ned_m[window]
    target = np.array([0.0, 0.0, -altitude_m])
    return np.linalg.norm(pos - target, axis=1)


def _estimating(sensors: str, gains: str = "default", **params: float) -> Simulation:
    return Simulation(
        payload_kg=TRUE_KG,
        believed_payload_kg=0.0,
        gains=gains,
        sensors=sensors,
        params={"PLD_EST_MODE": 2, **params},
        log_rate_hz=500,
    )


def test_ideal_sensors_estimate_within_10_g_and_station_below_5_cm_after_10_s_of_hover() -> None:
    sim = _estimating("ideal")
    alt = sim.params["MIS_TAKEOFF_ALT"]
    t_hover = _takeoff_to_hover(sim)
    sim.run_for(10.0)
    assert sim.state.payload_estimate_kg == pytest.approx(TRUE_KG, abs=0.010)
    status = sim.firmware.status
    assert status.payload.source is PayloadSource.ESTIMATED
    assert status.payload.payload_kg == pytest.approx(TRUE_KG, abs=0.010)
    sim.run_for(5.0)
    log = sim.log
    after = log.t_s >= t_hover + 10.0
    assert _station_error(sim, after, alt).max() < 0.05
    est = log.payload_estimate_kg[after]
    assert np.abs(est - TRUE_KG).max() < 0.010
    texts = _texts(sim)
    assert any(t.startswith("Payload estimate converged: 0.2") for t in texts)
    assert any(t.startswith("Payload estimate applied: 0.2") for t in texts)
    # the blend: the belief moved from 0 to 0.2 kg in 1 g steps, no rotor-speed step over 1 rad/s
    believed = log.believed_payload_kg
    moving = np.flatnonzero(np.diff(believed) != 0.0)
    assert moving.size > 0
    blend = slice(moving[0] - 5, moving[-1] + 6)
    assert np.abs(np.diff(believed[blend])).max() <= 0.001 + 1e-12
    steps = np.abs(np.diff(log.rotor_omega_rad_s[blend], axis=0))
    assert steps.max() < ROTOR_STEP_MAX_RAD_S


def test_noisy_sensors_estimate_within_15_g_and_mean_station_offset_below_10_cm() -> None:
    sim = _estimating("noisy")
    alt = sim.params["MIS_TAKEOFF_ALT"]
    t_hover = _takeoff_to_hover(sim)
    sim.run_for(10.0)
    assert sim.state.payload_estimate_kg == pytest.approx(TRUE_KG, abs=0.015)
    sim.run_for(10.0)
    log = sim.log
    after = log.t_s >= t_hover + 10.0
    assert np.abs(log.payload_estimate_kg[after] - TRUE_KG).max() < 0.015
    offset = log.pos_ned_m[after] - np.array([0.0, 0.0, -alt])
    assert np.linalg.norm(offset.mean(axis=0)) < 0.10


def test_estimate_only_converges_and_leaves_the_paper_controller_and_its_offset_unchanged() -> None:
    """PLD_EST_MODE 1 with PAPER gains and an unsensed 250 g: the run is bit-identical to the
    estimator-off run, so it settles at docs/model.md 8's 1.63 m north, 0.61 m east."""
    runs = {}
    for mode in (0, 1):
        sim = Simulation(
            payload_kg=0.25,
            believed_payload_kg=0.0,
            gains="paper",
            params={"PLD_EST_MODE": mode},
            log_rate_hz=50,
        )
        sim.start_hover(10.0)
        sim.run_for(45.0)
        runs[mode] = sim
    off, on = runs[0], runs[1]
    assert np.array_equal(off.log.rotor_omega_rad_s, on.log.rotor_omega_rad_s)
    assert np.array_equal(off.log.pos_ned_m, on.log.pos_ned_m)
    north, east, _ = on.state.pos_ned_m
    assert north == pytest.approx(1.63, rel=0.10)
    assert east == pytest.approx(0.61, rel=0.10)
    assert on.state.payload_estimate_kg == pytest.approx(0.25, abs=0.010)
    assert on.state.believed_payload_kg == 0.0
    assert on.firmware.status.payload.source is PayloadSource.COMMANDED
    assert any(t.startswith("Payload estimate converged: 0.25") for t in _texts(on))
    assert off.state.payload_estimate_kg is None


@pytest.mark.parametrize("sensors", ["ideal", "noisy"])
def test_a_payload_dropped_in_flight_is_re_estimated_within_10_s_without_losing_altitude(
    sensors: str,
) -> None:
    sim = _estimating(sensors)
    alt = sim.params["MIS_TAKEOFF_ALT"]
    t_hover = _takeoff_to_hover(sim)
    sim.run_for(10.0)
    assert sim.state.payload_estimate_kg == pytest.approx(TRUE_KG, abs=0.015)
    t_drop = sim.t_s
    sim.set_param("SIM_PAYLOAD_KG", 0.0)  # the firmware is not told: only the plant changes
    sim.run_for(15.0)
    log = sim.log
    after = log.t_s >= t_drop
    est = log.payload_estimate_kg[after]
    t = log.t_s[after] - t_drop
    close = np.abs(est) <= 0.015
    # re-estimated within 10 s and stays there
    assert close[t >= 10.0].all()
    first = t[np.flatnonzero(~close)[-1] + 1] if not close.all() else 0.0
    assert first <= 10.0
    assert sim.firmware.status.payload.payload_kg == pytest.approx(0.0, abs=0.015)
    # no loss of altitude beyond 0.2 m (the lighter vehicle climbs a little, then settles)
    assert -log.pos_ned_m[after, 2].max() >= alt - 0.2
    assert t_hover < t_drop
    assert "Payload change detected: re-estimating" in _texts(sim)


def test_a_commanded_payload_takes_precedence_until_the_mode_is_written_to_2_again() -> None:
    sim = _estimating("ideal")
    sim.set_payload(0.1)  # explicit: MAV_CMD_HGAR_SET_PAYLOAD
    _takeoff_to_hover(sim)
    sim.run_for(8.0)
    assert sim.state.payload_estimate_kg == pytest.approx(TRUE_KG, abs=0.010)
    status = sim.firmware.status
    assert status.payload.source is PayloadSource.COMMANDED
    assert status.payload.payload_kg == pytest.approx(0.1)
    warnings = [t for t in _texts(sim) if "disagrees with the commanded 0.100 kg" in t]
    assert len(warnings) == 1
    sim.set_param("PLD_EST_MODE", 1)
    sim.set_param("PLD_EST_MODE", 2)  # hands the belief back to the estimator
    sim.run_for(3.0)
    status = sim.firmware.status
    assert status.payload.source is PayloadSource.ESTIMATED
    assert status.payload.payload_kg == pytest.approx(TRUE_KG, abs=0.010)


def test_integral_action_removes_the_unsensed_250_g_offset_of_the_paper_gains() -> None:
    """The robust option without any estimate: docs/model.md 8's 1.63 m offset goes to zero."""
    sim = Simulation(
        payload_kg=0.25,
        believed_payload_kg=0.0,
        gains="paper",
        params={"HGAR_XY_KI": 0.4, "HGAR_ALT_KI": 5.0, "HGAR_ATT_KI": 5.0},
        log_rate_hz=50,
    )
    sim.start_hover(10.0)
    sim.run_for(45.0)
    log = sim.log
    late = log.t_s >= 35.0
    err = np.linalg.norm(log.pos_ned_m[late] - np.array([0.0, 0.0, -10.0]), axis=1)
    assert err.max() < 0.05
    # the PD-only run drifts far more than that in the same time (docs/model.md 8: 1.81 m peak)
    assert np.abs(log.pos_ned_m[:, 0]).max() < 1.0
