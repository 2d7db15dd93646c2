"""Mixer of firmware/mixer.py (docs/model.md 5.6, 2.2): exact allocation when unsaturated, yaw
scaled
first under saturation, bounds always respected, rebuild for a new CG."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc.airframe import (
    GRAVITY_M_S2,
    TABLE_I_ROTOR,
    allocation_matrix,
    hover_rotor_speeds,
    mass_properties,
)
from hgar_fc.firmware.mixer import Mixer

ROTOR = TABLE_I_ROTOR
LO, HI = ROTOR.omega_idle_rad_s, ROTOR.omega_max_rad_s
MP0 = mass_properties(0.0)
WEIGHT = MP0.mass_kg * GRAVITY_M_S2


def _wrench(mp, omegas) -> np.ndarray:
    """A w^2 with numpy, independent of Mixer.wrench."""
    return np.array(allocation_matrix(mp, ROTOR)) @ (np.array(omegas) ** 2)


@given(
    st.floats(0.85, 1.3),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-0.002, 0.002),  # the yaw authority is only about +-6 mN*m at hover
    st.floats(0.0, 0.25),
)
def test_unsaturated_mix_reproduces_the_wrench(t_scale, tau_x, tau_y, tau_z, payload) -> None:
    mp = mass_properties(payload)
    mixer = Mixer(mp, ROTOR)
    demand = np.array([t_scale * mp.mass_kg * GRAVITY_M_S2, tau_x, tau_y, tau_z])
    omegas = mixer.mix(*demand, LO, HI)
    assert all(LO < w < HI for w in omegas)
    assert np.allclose(_wrench(mp, omegas), demand, rtol=1e-12, atol=1e-12)
    assert np.allclose(mixer.wrench(omegas), demand, rtol=1e-12, atol=1e-12)


def test_hover_mix_equals_the_airframe_hover_speeds() -> None:
    omegas = Mixer(MP0, ROTOR).mix(WEIGHT, 0.0, 0.0, 0.0, LO, HI)
    assert omegas == pytest.approx(hover_rotor_speeds(0.0), abs=1e-12)
    assert omegas == pytest.approx((91.15, 97.74, 90.91, 83.79), abs=0.01)


@pytest.mark.parametrize("tau_z", [0.05, -0.05, 1.0])
def test_yaw_is_sacrificed_to_keep_thrust_roll_pitch(tau_z: float) -> None:
    """Far beyond the ~6 mN*m yaw authority: thrust and roll/pitch torques stay exact, the yaw
    torque keeps its sign and shrinks until a rotor sits on a bound."""
    mixer = Mixer(MP0, ROTOR)
    demand = (WEIGHT, 0.3, -0.2, tau_z)
    omegas = mixer.mix(*demand, LO, HI)
    got = _wrench(MP0, omegas)
    assert got[:3] == pytest.approx(demand[:3], rel=1e-12, abs=1e-12)
    assert 0.0 < got[3] / tau_z < 1.0
    assert min(abs(w - LO) for w in omegas) < 1e-9 or min(abs(w - HI) for w in omegas) < 1e-9
    assert all(LO - 1e-12 <= w <= HI + 1e-12 for w in omegas)


def test_yaw_direction_is_neutral_in_thrust_roll_and_pitch() -> None:
    mixer = Mixer(mass_properties(0.2), ROTOR)
    base = np.array(mixer.mix(40.0, 0.1, 0.1, 0.0, LO, HI)) ** 2
    yawed = np.array(mixer.mix(40.0, 0.1, 0.1, 0.002, LO, HI)) ** 2
    delta = yawed - base
    assert np.allclose(delta / delta[1], (-1.0, 1.0, -1.0, 1.0), atol=1e-9)


wide = st.floats(-1e3, 1e3)


@given(st.floats(-100, 200), wide, wide, st.floats(-10, 10))
def test_bounds_are_always_respected(thrust, tau_x, tau_y, tau_z) -> None:
    omegas = Mixer(MP0, ROTOR).mix(thrust, tau_x, tau_y, tau_z, LO, HI)
    assert all(LO - 1e-12 <= w <= HI + 1e-12 for w in omegas)


@pytest.mark.parametrize(
    "demand",
    [
        (math.nan, 0.0, 0.0, 0.0),
        (WEIGHT, math.nan, 0.0, 0.0),
        (WEIGHT, 0.0, 0.0, math.nan),
        (WEIGHT, 0.0, 0.0, math.inf),
        (math.inf, 0.0, 0.0, 0.0),
    ],
)
def test_non_finite_demands_stay_within_bounds(demand) -> None:
    omegas = Mixer(MP0, ROTOR).mix(*demand, LO, HI)
    assert all(LO <= w <= HI for w in omegas)


def test_nan_yaw_is_treated_as_zero() -> None:
    mixer = Mixer(MP0, ROTOR)
    assert mixer.mix(WEIGHT, 0.0, 0.0, math.nan, LO, HI) == mixer.mix(WEIGHT, 0, 0, 0, LO, HI)


def test_transformation_range_allows_stopped_rotors() -> None:
    omegas = Mixer(MP0, ROTOR).mix(0.0, 0.0, 0.0, 0.0, 0.0, HI)
    assert omegas == (0.0, 0.0, 0.0, 0.0)


def test_rebuild_balances_the_new_cg() -> None:
    mp250 = mass_properties(0.25)
    weight = mp250.mass_kg * GRAVITY_M_S2
    mixer = Mixer(MP0, ROTOR)
    stale = mixer.mix(weight, 0.0, 0.0, 0.0, LO, HI)
    pitch_error = _wrench(mp250, stale)[2]
    assert abs(pitch_error) > 0.2  # the 7.5 mm CG shift is an unbalanced pitch torque
    mixer.rebuild(mp250)
    fresh = mixer.mix(weight, 0.0, 0.0, 0.0, LO, HI)
    assert fresh == pytest.approx(hover_rotor_speeds(0.25), abs=1e-12)
    assert np.allclose(_wrench(mp250, fresh), (weight, 0.0, 0.0, 0.0), atol=1e-12)
    assert mixer.mass_properties is mp250


def test_rotor_momentum_sums_signed_speeds() -> None:
    mixer = Mixer(MP0, ROTOR)
    h = mixer.rotor_momentum((91.0, 98.0, 90.0, 84.0), (1, -1, 1, -1))
    assert h == pytest.approx(ROTOR.rotor_inertia_kg_m2 * (91 - 98 + 90 - 84))
