"""The payload estimator's parts against closed forms (docs/payload_estimation.md 2-6).

Expected values come from the airframe (Table II, hover speeds that solve A w^2 = (mg, 0, 0,
0)), from the weighted least-squares formula the RLS must equal, or from the rate arithmetic
of the blend; never from the estimator itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hgar_fc.airframe import GRAVITY_M_S2, HGAR, TABLE_I, hover_rotor_speeds, mass_properties
from hgar_fc.firmware.control.integral import integrate
from hgar_fc.firmware.payload import APPLY_STEP_KG, EstimateUse, PayloadBelief
from hgar_fc.firmware.payload_estimator import (
    RESET_VARIANCE_SCALE,
    SETTLE_S,
    WINDOW_S,
    CgFitInverse,
    PayloadEstimate,
    PayloadEstimator,
    ScalarRls,
)
from hgar_fc.firmware.types import PayloadSource
from hgar_fc.mavlink import streams
from tests.unit.mavlink_helpers import make_snapshot

LEVEL = (1.0, 0.0, 0.0, 0.0)
ROTOR = HGAR.rotor


def test_rls_equals_the_exponentially_weighted_least_squares_solution() -> None:
    rng = np.random.default_rng(3)
    lam, theta0 = 0.97, 0.05
    rls = ScalarRls(theta0, lam, 1e-3)
    z = 0.2 + 0.01 * rng.standard_normal(200)
    for k, zk in enumerate(z, 1):
        rls.update(float(zk))
        # argmin lam^k (theta - theta0)^2 / P0 + sum_j lam^(k - j) (theta - z_j)^2
        w = lam ** (k - np.arange(1, k + 1))
        prior = lam**k / RESET_VARIANCE_SCALE
        expected = (prior * theta0 + (w * z[:k]).sum()) / (prior + w.sum())
        assert rls.theta == pytest.approx(expected, rel=1e-10, abs=1e-12)


def test_rls_learns_the_noise_and_reports_a_one_sigma_that_covers_the_error() -> None:
    rng = np.random.default_rng(4)
    lam, noise = 0.98, 0.02
    rls = ScalarRls(0.0, lam, 1e-4)
    errors = []
    for zk in 0.1 + noise * rng.standard_normal(3000):
        rls.update(float(zk))
        errors.append(rls.theta - 0.1)
    assert math.sqrt(rls.r) == pytest.approx(noise, rel=0.15)
    # steady-state RLS covariance P = 1 - lam; the exponentially weighted mean's actual spread
    # is sqrt(R (1 - lam) / (1 + lam)): the 1-sigma is conservative by about sqrt(2)
    assert rls.sigma == pytest.approx(math.sqrt((1 - lam) * rls.r), rel=1e-6)
    rms = float(np.sqrt(np.mean(np.square(errors[500:]))))
    assert rms == pytest.approx(noise * math.sqrt((1 - lam) / (1 + lam)), rel=0.2)
    assert rms < rls.sigma < 2.0 * rms


def test_a_step_is_a_change_and_white_noise_is_not() -> None:
    rng = np.random.default_rng(5)
    rls = ScalarRls(0.0, 0.98, 1e-4)
    changes = [rls.update(float(0.2 + 0.01 * rng.standard_normal())) for _ in range(2000)]
    assert not any(changes)
    after = [rls.update(float(0.0 + 0.01 * rng.standard_normal())) for _ in range(20)]
    assert any(after)
    assert after.index(True) < 10  # within 1 s of 0.1 s windows


def test_cg_fit_inverse_recovers_the_payload_of_the_table_ii_cg() -> None:
    fit = CgFitInverse()
    for m in np.linspace(0.0, 0.25, 37):
        got, slope = fit.payload_and_slope(mass_properties(float(m)).cg_frd_m[0])
        assert got == pytest.approx(m, abs=1e-4)  # 0.1 g
        assert 0.025 < slope < 0.036  # m/kg: 0.025 ... 0.036 mm/g (docs/model.md 3.2)


def _estimator(prior_kg: float = 0.0) -> PayloadEstimator:
    mp = mass_properties(prior_kg)
    pe = PayloadEstimator(
        TABLE_I.robot_mass_kg,
        GRAVITY_M_S2,
        ROTOR.k_t_n_s2,
        HGAR.arm_length_m,
        prior_kg,
        mp.cg_frd_m[:2],
    )
    inertia = mp.inertia_frd_kg_m2
    pe.configure(5.0, 0.005, 0.0, (0.0, 0.0), (inertia[0], inertia[1]), 14.13, 141.3)
    return pe


@pytest.mark.parametrize("payload_kg", [0.0, 0.08, 0.2, 0.25])
def test_a_level_hover_at_the_hover_speeds_gives_the_payload_and_its_table_ii_cg(
    payload_kg: float,
) -> None:
    omegas = hover_rotor_speeds(payload_kg, ROTOR)
    pe = _estimator()
    t = 0.0
    for _ in range(round(3.0 / 0.002)):
        t += 0.002
        pe.step(t, omegas, LEVEL, 0.0, (0.0, 0.0, 0.0))
    est = pe.estimate
    cg = mass_properties(payload_kg).cg_frd_m
    assert est.payload_kg == pytest.approx(payload_kg, abs=1e-6)
    assert est.cg_frd_m == pytest.approx(cg[:2], abs=1e-7)  # 0.1 um: the prior's weight
    assert est.converged
    assert est.windows == round((3.0 - SETTLE_S) / WINDOW_S)


def test_a_climb_at_constant_acceleration_is_no_payload_error() -> None:
    """m (g dt - dv) = int T dt: climbing at 1 m/s^2 needs T = m (g + 1), read as the same m."""
    payload_kg = 0.15
    m = TABLE_I.robot_mass_kg + payload_kg
    scale = math.sqrt((GRAVITY_M_S2 + 1.0) / GRAVITY_M_S2)
    omegas = tuple(w * scale for w in hover_rotor_speeds(payload_kg, ROTOR))
    assert sum(ROTOR.k_t_n_s2 * w * w for w in omegas) == pytest.approx(m * (GRAVITY_M_S2 + 1.0))
    pe = _estimator()
    t, v_d = 0.0, 0.0
    for _ in range(1500):
        t += 0.002
        v_d -= 1.0 * 0.002  # up is -z
        pe.step(t, omegas, LEVEL, v_d, (0.0, 0.0, 0.0))
    assert pe.estimate.payload_kg == pytest.approx(payload_kg, abs=1e-6)


def test_saturated_rotors_and_interruptions_give_no_window() -> None:
    pe = _estimator()
    w = hover_rotor_speeds(0.1, ROTOR)
    saturated = (ROTOR.omega_max_rad_s, w[1], w[2], w[3])
    t = 0.0
    for _ in range(1500):
        t += 0.002
        pe.step(t, saturated, LEVEL, 0.0, (0.0, 0.0, 0.0))
    for k in range(1500):  # usable ticks, but interrupted (on the ground) every 0.4 s
        t += 0.002
        if k % 200 == 0:
            pe.interrupt()
        else:
            pe.step(t, w, LEVEL, 0.0, (0.0, 0.0, 0.0))
    assert pe.estimate.windows == 0


def _converged(kg: float) -> PayloadEstimate:
    return PayloadEstimate(kg, 0.001, (0.0, 0.0), (0.0, 0.0), True, 50)


def test_mode_2_blends_the_belief_in_1_g_steps_at_the_rate_and_announces_once() -> None:
    belief = PayloadBelief(0.0)
    use = EstimateUse()
    rate, dt = 0.5, 0.002
    texts, values = [], []
    for _ in range(400):
        text = use.step(belief, _converged(0.2), True, rate, dt)
        values.append(belief.state.payload_kg)
        if text:
            texts.append(text)
    steps = np.diff([0.0, *values])
    assert np.abs(steps).max() <= APPLY_STEP_KG + 1e-12
    assert values[-1] == pytest.approx(0.2)
    ticks = int(np.argmax(np.isclose(values, 0.2))) + 1
    assert ticks == pytest.approx(0.2 / (rate * dt), abs=1)  # 200 ticks at 1 g per tick
    assert texts == ["Payload estimate applied: 0.200 kg"]
    assert belief.state.source is PayloadSource.ESTIMATED


def test_an_explicit_belief_and_mode_1_are_left_alone() -> None:
    belief = PayloadBelief(0.0)
    belief.set(0.1, PayloadSource.COMMANDED)
    use = EstimateUse()
    for _ in range(100):
        use.step(belief, _converged(0.2), True, 0.5, 0.002)
    assert belief.state.payload_kg == 0.1 and belief.state.source is PayloadSource.COMMANDED
    prior = PayloadBelief(0.0)  # the boot value is a prior, but mode 1 does not use it
    for _ in range(100):
        use.step(prior, _converged(0.2), False, 0.5, 0.002)
    assert prior.state.payload_kg == 0.0 and prior.version == 0


def test_a_contradicted_explicit_belief_is_reported_once_and_kept() -> None:
    belief = PayloadBelief(0.0)
    use = EstimateUse()
    assert use.disagreement(belief, _converged(0.2)) is None  # a prior is not contradicted
    belief.set(0.1, PayloadSource.GRIPPER)
    text = use.disagreement(belief, _converged(0.2))
    assert (
        text
        == "Payload estimate 0.200 kg disagrees with the gripper 0.100 kg, which takes precedence"
    )
    assert use.disagreement(belief, _converged(0.2)) is None  # once per belief
    assert use.disagreement(belief, _converged(0.11)) is None
    belief.set(0.15, PayloadSource.COMMANDED)
    assert use.disagreement(belief, _converged(0.16)) is None  # within 20 g
    assert "commanded 0.150 kg" in (use.disagreement(belief, _converged(0.2)) or "")
    assert belief.state.payload_kg == 0.15


def test_integrator_clamps_its_term_to_the_limit() -> None:
    s = 0.0
    for _ in range(1000):
        s = integrate(s, 1.0, 2.0, 0.01, 3.0)
    assert 2.0 * s == pytest.approx(3.0)
    assert integrate(0.25, 1.0, 2.0, 0.5, 3.0) == pytest.approx(0.75)
    assert integrate(0.25, math.nan, 2.0, 0.5, 3.0) == 0.25


def test_named_values_carry_pld_est_and_pld_sig_only_while_the_estimator_runs() -> None:
    off = streams.named_values(None, make_snapshot(), 1_000_000, 0)  # type: ignore[arg-type]
    assert [m.name for m in off] == ["ARM1", "ARM2", "ARM3", "ARM4", "PAYLOAD"]
    snap = make_snapshot(payload_estimate_kg=0.1875, payload_estimate_sigma_kg=0.0021)
    on = {m.name: m.value for m in streams.named_values(None, snap, 1_000_000, 0)}  # type: ignore[arg-type]
    assert on["PLD_EST"] == pytest.approx(0.1875) and on["PLD_SIG"] == pytest.approx(0.0021)
    early = make_snapshot(payload_estimate_kg=0.0, payload_estimate_sigma_kg=math.inf)
    sig = {m.name: m.value for m in streams.named_values(None, early, 0, 0)}["PLD_SIG"]  # type: ignore[arg-type]
    assert math.isnan(sig)
