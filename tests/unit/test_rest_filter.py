"""The at-rest low-pass (hgar_fc/firmware/rest.py, docs/model.md 6.4) against its closed forms:
the step response x_k = u (1 - (1 - a)^k) with a = dt / (tau + dt), the white-noise sigma ratio
sqrt(a / (2 - a)), and a non-finite sample leaving the outputs where they are."""

from __future__ import annotations

import math
import random

import pytest

from hgar_fc.firmware.rest import REST_TAU_S, RestFilter

DT_S = 0.002


def test_step_response_is_the_first_order_closed_form() -> None:
    f = RestFilter()
    a = DT_S / (REST_TAU_S + DT_S)
    for k in range(1, 200):
        f.update(0.5, -0.25, DT_S)
        assert f.ground_speed_m_s == pytest.approx(0.5 * (1.0 - (1.0 - a) ** k), rel=1e-12)
        assert f.yaw_rate_rad_s == pytest.approx(-0.25 * (1.0 - (1.0 - a) ** k), rel=1e-12)


def test_white_noise_sigma_shrinks_by_the_closed_form_ratio() -> None:
    rng = random.Random(11)
    f = RestFilter()
    sigma = 0.012
    out = []
    for k in range(60_000):
        f.update(rng.gauss(0.0, sigma), rng.gauss(0.0, sigma), DT_S)
        if k >= 500:  # past the start-up transient
            out.append(f.yaw_rate_rad_s)
    a = DT_S / (REST_TAU_S + DT_S)
    expected = sigma * math.sqrt(a / (2.0 - a))
    measured = math.sqrt(sum(x * x for x in out) / len(out))
    assert measured == pytest.approx(expected, rel=0.05)
    assert expected < 0.25 * sigma  # the reason the filter exists: 4.6x less noise


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_sample_changes_nothing(bad) -> None:
    f = RestFilter()
    for _ in range(10):
        f.update(0.1, 0.1, DT_S)
    before = (f.ground_speed_m_s, f.yaw_rate_rad_s)
    f.update(bad, 0.0, DT_S)
    f.update(0.0, bad, DT_S)
    assert (f.ground_speed_m_s, f.yaw_rate_rad_s) == before
