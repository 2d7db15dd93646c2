"""The in-flight payload estimator over MAVLink (docs/payload_estimation.md 7): a pymavlink
client puts a 200 g payload on the simulated vehicle (SIM_PAYLOAD_KG over PARAM_SET, which the
firmware is never told about), turns on PLD_EST_MODE 2, takes off, and judges the run only by
NAMED_VALUE_FLOAT ``PLD_EST`` and LOCAL_POSITION_NED; then the payload is dropped in flight.
Lockstep, every time is vehicle time."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.e2e

TRUE_KG = 0.2
MIRRORS_PER_BATCH = 7
"""NAMED_VALUE_FLOAT per period while the estimator runs: ARM1-4, PAYLOAD, PLD_EST, PLD_SIG."""


def _track(gcs, seconds: float, step_s: float = 0.1) -> list[tuple[float, float, tuple]]:
    """(vehicle time, PLD_EST, LOCAL_POSITION_NED x/y/z) every ``step_s`` for ``seconds``."""
    samples = []
    end = gcs.vehicle_time_s + seconds
    while gcs.vehicle_time_s < end:
        gcs.sleep(step_s)
        lpn = gcs.latest("LOCAL_POSITION_NED")
        samples.append((gcs.vehicle_time_s, gcs.named_values["PLD_EST"], (lpn.x, lpn.y, lpn.z)))
    return samples


def test_pld_est_finds_an_unsensed_200_g_and_a_drop_and_the_station_is_kept(gcs) -> None:
    assert gcs.set_param("SIM_PAYLOAD_KG", TRUE_KG) == pytest.approx(TRUE_KG)
    assert gcs.set_param("PLD_EST_MODE", 2) == 2
    altitude_m = gcs.get_param("MIS_TAKEOFF_ALT")
    gcs.wait_for(lambda c: "PLD_EST" in c.named_values, 3.0, "PLD_EST mirror")
    gcs.arm()
    gcs.takeoff()
    gcs.wait_altitude(altitude_m, 0.1, timeout_s=30.0)
    gcs.sleep(10.0)  # 10 s of hover

    t0, n0 = gcs.vehicle_time_s, gcs.count("NAMED_VALUE_FLOAT")
    hover = _track(gcs, 5.0)
    rate_hz = (gcs.count("NAMED_VALUE_FLOAT") - n0) / MIRRORS_PER_BATCH / (gcs.vehicle_time_s - t0)
    assert rate_hz >= 2.0 - 0.25  # 2 Hz, one batch of slack at the window's edges
    for _, estimate, (x, y, z) in hover:
        assert estimate == pytest.approx(TRUE_KG, abs=0.010)
        assert math.dist((x, y, z), (0.0, 0.0, -altitude_m)) < 0.05

    assert gcs.set_param("SIM_PAYLOAD_KG", 0.0) == 0.0  # dropped: the firmware is not told
    t_drop = gcs.vehicle_time_s
    after = _track(gcs, 15.0)
    late = [(t, e) for t, e, _ in after if t - t_drop >= 10.0]
    assert late and all(abs(e) <= 0.010 for _, e in late)
    assert min(-z for _, _, (_, _, z) in after) >= altitude_m - 0.2
